"""The argument parser of every subcommand, and the exit statuses (SPEC.md, "Command line")."""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from flyswatter.config import WORLD
from flyswatter.model.scenario import number_from_text
from flyswatter.simulation.registry import DEFAULT_MODE, DEFAULT_PHYSICS, MODES, PHYSICS

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a Ctrl-C
EXIT_TERMINATED = 143  # 128 + SIGTERM
MAX_PORT = 65535


class Terminated(KeyboardInterrupt):
    """A SIGTERM, raised where the run is: it stops the run as a Ctrl-C does."""


def stopped(exc: BaseException) -> str:
    """What ended a run early, as its one-line notice says it."""
    if isinstance(exc, Terminated):
        return "terminated"
    return "interrupted" if isinstance(exc, KeyboardInterrupt) else "a row failed"


def check_output_path(option: str, value: str) -> None:
    """Refuse, before any work, an output file that has no name, no folder, or is a folder.

    ``option`` names it as the user wrote it (``--csv``, ``-o``).

    Raises:
        RecordError: one of these, in one line.
    """
    from flyswatter.errors import RecordError

    if not value:
        raise RecordError(f"{option} '': give a file name")
    path = Path(value)
    if not path.parent.is_dir():
        raise RecordError(f"{option} {value}: the folder {path.parent} does not exist")
    if path.is_dir():
        raise RecordError(f"{option} {value} is a folder; give a file name")


class _ArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one line and exit 2.

    It also reads ``-1e-3`` as a number: Python 3.11's argparse takes only
    ``-1`` and ``-1.5`` for negative numbers and anything else starting with
    ``-`` for an option (Python 3.14 widened its own pattern to this one). It
    reads ``-inf`` and ``-nan`` as values too, so that a number option refuses
    them by name rather than as a missing argument.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\.?\d|(inf|infinity|nan)$)", re.IGNORECASE)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"flyswatter: error: {message}\n")


def _finite(text: str) -> float:
    try:
        value = number_from_text(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _no_underscore(text: str) -> str:
    """``text`` for ``int``; a ValueError if it has an underscore (``int("1_0")`` is 10)."""
    if "_" in text:
        raise ValueError(text)
    return text


def _port(text: str) -> int:
    try:
        value = int(_no_underscore(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number") from None
    if not 0 <= value <= MAX_PORT:
        raise argparse.ArgumentTypeError(f"port {value} is not in 0..{MAX_PORT}")
    return value


def _add_engine_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--physics",
        choices=PHYSICS,
        default=DEFAULT_PHYSICS,
        help="the world the arm and ball move in: the ideal kinematic one (default) or "
        "MuJoCo's torque-driven arm and ball",
    )


def _add_physics_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mode",
        choices=MODES,
        default=DEFAULT_MODE,
        help="planner and controller: the report's (seed) or precise",
    )
    _add_engine_argument(parser)
    parser.add_argument(
        "--gravity", type=_finite, default=-1.0, help="z gravity [m/s^2], negative (default -1)"
    )
    parser.add_argument(
        "--impact",
        choices=("transfer", "mirror"),
        default="transfer",
        help="impact model (docs/SPEC.md; default transfer)",
    )
    parser.add_argument(
        "--restitution",
        type=_finite,
        default=None,  # given without --impact mirror: refused (cli.swat.impact_model)
        help="restitution of --impact mirror, 0..1 (default 1; transfer has none)",
    )


def _add_perturb_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--perturb", metavar="SPEC",
        help="with --physics mujoco: execute a world that differs from the model: "
        "NAME=VALUE pairs, comma-separated (damping=F, armature=F, swatter_mass=F, "
        "torque_delay=S, joint_noise=RAD), or 'random' (drawn per episode from --seed)",
    )  # fmt: skip


def _whole(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(_no_underscore(text))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} must be >= {minimum}")
        return value

    return parse


_jobs = _whole(1)  # --jobs and --n
_seed = _whole(0)


def _add_fly_motion_arguments(parser: argparse.ArgumentParser) -> None:
    from flyswatter.flight.motions import MOTION_KINDS

    parser.add_argument(
        "--fly-motion", choices=MOTION_KINDS, default="hover",
        help="how the fly moves until the swatter touches it (default hover: it stays put)",
    )  # fmt: skip
    parser.add_argument(
        "--fly-velocity", nargs=3, type=_finite, metavar=("VX", "VY", "VZ"),
        help="constant's velocity, or a toss's initial velocity from --fly [m/s]",
    )  # fmt: skip
    parser.add_argument(
        "--fly-speed", type=_finite, metavar="V", help="a levy fly's speed [m/s] (default 1)"
    )


def _add_sensor_arguments(parser: argparse.ArgumentParser) -> None:
    from flyswatter.flight import sensor

    parser.add_argument(
        "--sensor-rate", type=_finite, default=sensor.DEFAULT_RATE, metavar="HZ",
        help="the fly sensor's measurements per second, > 0 (default 100); a constant or "
        "toss fly is planned from its observations",
    )  # fmt: skip
    parser.add_argument(
        "--sensor-noise", type=_finite, default=sensor.DEFAULT_NOISE, metavar="M",
        help="the sensor's noise sigma per axis [m], >= 0 (default 0.003)",
    )  # fmt: skip
    parser.add_argument(
        "--latency", type=_finite, default=sensor.DEFAULT_LATENCY, metavar="S",
        help="from a measurement to its arrival [s], >= 0 (default 0.02)",
    )  # fmt: skip
    parser.add_argument(
        "--dropout", type=_finite, default=sensor.DEFAULT_DROPOUT, metavar="P",
        help="the probability that a measurement is lost, in [0, 1) (default 0.05)",
    )  # fmt: skip


def _add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    from flyswatter.evaluation.executors import EXECUTORS

    parser.add_argument(
        "--jobs", type=_jobs, default=None,
        help="worker processes (default: every core; with --executor ray, the cluster's CPUs)",
    )  # fmt: skip
    parser.add_argument(
        "--executor", choices=EXECUTORS, default="local",
        help="local worker processes (default) or an existing Ray cluster (the ray extra)",
    )  # fmt: skip
    parser.add_argument(
        "--address", metavar="HOST:PORT",
        help="the Ray cluster's address (default: start a private local instance)",
    )  # fmt: skip
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _ArgumentParser(
        prog="flyswatter",
        description="A UR10 with a swatter hits a fly into a basket.",
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_ArgumentParser)

    swat = commands.add_parser("swat", help="plan and simulate one swat")
    swat.add_argument(
        "--fly", nargs=3, type=_finite, required=True, metavar=("X", "Y", "Z"),
        help=f"the fly (the ball's centre) [m, base frame]; z >= {WORLD.ball_radius:g} "
        "(the ball's radius)",
    )  # fmt: skip
    swat.add_argument(
        "--basket", nargs=3, type=_finite, required=True, metavar=("X", "Y", "Z"),
        help="the basket's centre [m, base frame]; it stands on the ground, z = 0",
    )  # fmt: skip
    _add_physics_arguments(swat)
    swat.add_argument("--json", action="store_true", help="print one JSON object")
    swat.add_argument(
        "--record", metavar="PATH.npz|PATH.mcap",
        help="save the episode record (npz), or a ROS 2 bag: PATH/PATH.mcap (the ros extra)",
    )  # fmt: skip
    swat.add_argument(
        "--inline-meshes", action="store_true",
        help="with --record PATH.mcap: the bag's /robot_description carries its meshes as "
        "data: URIs (as `flyswatter urdf --inline-meshes`), for browser-based viewers",
    )  # fmt: skip
    swat.add_argument(
        "--run-up-search", action="store_true",
        help="precise mode: where every hit's approach comes too close to the ground, search "
        "optimised run-ups within the torques (seconds to half a minute)",
    )  # fmt: skip
    swat.add_argument("--html", metavar="PATH.html", help="save a self-contained 3-D replay")
    swat.add_argument("--viser", metavar="PATH", help="save viser's own recording")
    swat.add_argument(
        "--urscript", metavar="PATH.script",
        help="save the arm's motion as a URScript program (servoj at --ur-rate), and beside it "
        "PATH.csv of (t, q, qd) for examples/rtde_replay.py",
    )  # fmt: skip
    swat.add_argument(
        "--ur-rate", type=int, choices=(500, 125), default=None,
        help="the UR controller's rate [Hz]: 500 e-Series (default), 125 CB3",
    )  # fmt: skip
    _add_fly_motion_arguments(swat)
    _add_sensor_arguments(swat)
    _add_perturb_argument(swat)
    swat.add_argument(
        "--seed", type=_seed, default=0,
        help="the seed of --perturb random, of a levy fly's flight and of the sensor's "
        "noise and dropouts (default 0)",
    )  # fmt: skip

    batch = commands.add_parser("batch", help="run a CSV of scenarios")
    batch.add_argument("input", metavar="IN.csv")
    batch.add_argument("-o", "--output", metavar="OUT.csv", required=True)
    _add_physics_arguments(batch)
    _add_executor_arguments(batch)
    _add_perturb_argument(batch)
    batch.add_argument("--seed", type=_seed, default=0, help="--perturb random's seed (default 0)")

    sweep = commands.add_parser("sweep", help="flies over the whole workspace, with maps")
    sweep.add_argument("--n", type=_jobs, default=1000, help="flies (default 1000)")
    sweep.add_argument("--seed", type=_seed, default=0, help="the draws' seed (default 0)")
    sweep.add_argument("--out", metavar="DIR", required=True, help="folder for CSV, maps, summary")
    sweep.add_argument(
        "--grid", action="store_true", help="a lattice of about N flies instead of draws"
    )
    where = sweep.add_mutually_exclusive_group()
    where.add_argument(
        "--basket", nargs=3, type=_finite, metavar=("X", "Y", "Z"),
        help="every fly's basket (default the report's 2 -2 0)",
    )  # fmt: skip
    where.add_argument(
        "--basket-ring", nargs=2, type=_finite, metavar=("MIN", "MAX"),
        help="a basket for each fly, at a uniform distance MIN..MAX m from the base axis",
    )  # fmt: skip
    _add_physics_arguments(sweep)
    _add_executor_arguments(sweep)
    _add_perturb_argument(sweep)
    sweep.add_argument("--no-maps", action="store_true", help="CSV and summary only")

    table = commands.add_parser("table", help="the report's cases, the report beside us")
    table.add_argument(
        "--mode",
        choices=(*MODES, "both"),
        default="both",
        help="which of our modes to run (default both)",
    )
    table.add_argument("--gravity", type=_finite, default=-1.0)
    _add_engine_argument(table)
    _add_executor_arguments(table)
    table.add_argument("--csv", metavar="OUT.csv", help="also write the rows as CSV")

    urdf = commands.add_parser("urdf", help="the UR10 with the swatter as one URDF")
    urdf.add_argument("-o", "--output", metavar="FILE.urdf", help="write it here (default stdout)")
    meshes = urdf.add_mutually_exclusive_group()
    meshes.add_argument(
        "--package-uris", action="store_true",
        help="keep the meshes' package://example-robot-data/ references (default: file:// "
        "paths of this machine's copies)",
    )  # fmt: skip
    meshes.add_argument(
        "--inline-meshes", action="store_true",
        help="each mesh's bytes inside the URDF as a base64 data: URI, for browser-based "
        "viewers (Foxglove, Lichtblick); RViz2 does not read them",
    )  # fmt: skip
    urdf.add_argument(
        "--moveit", action="store_true",
        help="also write MoveIt's FILE.srdf and joint_limits.yaml beside -o FILE.urdf",
    )  # fmt: skip

    plot = commands.add_parser(
        "plot", help="a figure of a saved record: joints against their limits, tip, ball"
    )
    plot.add_argument("record", metavar="RECORD.npz", help="a record of `swat --record`")
    plot.add_argument(
        "-o", "--output", metavar="FIGURE.png", required=True,
        help="the figure (its suffix gives the format: .png, .pdf, .svg, ...)",
    )  # fmt: skip

    view = commands.add_parser("view", help="serve the browser viewer")
    view.add_argument("--host", default="127.0.0.1", help="bind address (default 127.0.0.1)")
    view.add_argument("--port", type=_port, default=8080, help="0..65535 (default 8080)")
    return parser
