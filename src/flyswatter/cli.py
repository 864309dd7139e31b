"""The ``flyswatter`` command line: a thin layer over the Python API.

Subcommands (SPEC.md, "Command line"):

* ``swat``  -- one episode, headless; a summary, or ``--json``;
* ``batch`` -- a CSV of scenarios in, a CSV of results out, on every core or a Ray cluster;
* ``sweep`` -- flies over the whole workspace: a CSV, maps and a summary;
* ``table`` -- the report's test cases, the report's outcome beside ours;
* ``view``  -- the browser viewer (needs the ``viewer`` extra).

Input that SPEC.md rules out exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Sequence

from flyswatter.errors import FlyswatterError
from flyswatter.simulation.registry import DEFAULT_MODE, DEFAULT_PHYSICS, MODES, PHYSICS

EXIT_OK = 0
EXIT_BAD_INPUT = 2
MAX_PORT = 65535


class _ArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one line and exit 2.

    It also reads ``-1e-3`` as a number: Python 3.11's argparse takes only
    ``-1`` and ``-1.5`` for negative numbers and anything else starting with
    ``-`` for an option (Python 3.14 widened its own pattern to this one).
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"flyswatter: error: {message}\n")


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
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
        default=1.0,
        help="restitution of --impact mirror, 0..1 (default 1; transfer has none)",
    )


def _whole(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} must be >= {minimum}")
        return value

    return parse


_jobs = _whole(1)  # --jobs and --n
_seed = _whole(0)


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
    swat.add_argument("--fly", nargs=3, type=_finite, required=True, metavar=("X", "Y", "Z"))
    swat.add_argument("--basket", nargs=3, type=_finite, required=True, metavar=("X", "Y", "Z"))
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
        "optimised run-ups within the torques (one to three minutes)",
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

    batch = commands.add_parser("batch", help="run a CSV of scenarios")
    batch.add_argument("input", metavar="IN.csv")
    batch.add_argument("-o", "--output", metavar="OUT.csv", required=True)
    _add_physics_arguments(batch)
    _add_executor_arguments(batch)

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
    table.add_argument("--jobs", type=_jobs, default=1)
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

    view = commands.add_parser("view", help="serve the browser viewer")
    view.add_argument("--host", default="127.0.0.1", help="bind address (default 127.0.0.1)")
    view.add_argument("--port", type=_port, default=8080, help="0..65535 (default 8080)")
    return parser


def _scenario(args: argparse.Namespace):
    from flyswatter.model.scenario import ImpactModel, Scenario

    impact = ImpactModel(args.impact, args.restitution)
    return Scenario(tuple(args.fly), tuple(args.basket), args.gravity, impact)


def _swat(args: argparse.Namespace) -> int:
    from flyswatter.simulation.system import System

    scenario = _scenario(args)
    _check_outputs(args)
    config = None
    if args.run_up_search:
        from flyswatter.config import PreciseConfig
        from flyswatter.errors import InvalidScenarioError

        if args.mode != "precise":
            raise InvalidScenarioError("--run-up-search is for --mode precise")
        config = PreciseConfig(run_up_search=True)
    system = System(args.mode, args.physics, config=config)
    planned = system.plan(scenario)  # kept: a bag carries the plan
    result = system.run(scenario, planned)
    if args.record and result.record is not None:
        if args.record.lower().endswith(".mcap"):
            from flyswatter.export.rosbag import write_bag  # the ros extra

            bag = write_bag(result, planned.plan, args.record, inline_meshes=args.inline_meshes)
            print(f"ROS 2 bag -> {bag.parent} (Foxglove: open {bag})", file=sys.stderr)
        else:
            result.record.save(args.record)
    if args.html or args.viser:
        from flyswatter.viewer import replay  # the viewer extra

        if args.html:
            replay.write_html(result, args.html)
        if args.viser:
            replay.write_viser(result, args.viser)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(summary(result))
    if args.urscript:
        _write_urscript(result, args.urscript, args.ur_rate or 500)
    return EXIT_OK


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any planning, an output whose folder is missing or that clashes."""
    from pathlib import Path

    from flyswatter.errors import RecordError

    for option in ("record", "html", "viser", "urscript"):
        value = getattr(args, option)
        if value is None:
            continue
        folder = Path(value).parent
        if not folder.is_dir():
            raise RecordError(f"--{option} {value}: the folder {folder} does not exist")
    if args.ur_rate is not None and args.urscript is None:
        raise RecordError("--ur-rate is for --urscript")
    if args.inline_meshes and not (args.record or "").lower().endswith(".mcap"):
        raise RecordError("--inline-meshes is for --record PATH.mcap (a bag's robot description)")
    if args.urscript is not None and Path(args.urscript).suffix.lower() == ".csv":
        raise RecordError(f"--urscript {args.urscript}: its table goes beside it as .csv; "
                          "give the program another suffix (.script)")  # fmt: skip


def _write_urscript(result, path: str, rate: int) -> None:
    from pathlib import Path

    from flyswatter.atomic import atomic_write
    from flyswatter.errors import InvalidScenarioError
    from flyswatter.export.urscript import (
        describe,
        servo_stream,
        stream_csv,
        urscript,
        within_limits,
    )

    stream = servo_stream(result.record, rate)
    position, speed = within_limits(stream)
    if position > 1.0 or speed > 1.0:
        raise InvalidScenarioError(
            f"the motion needs {max(position, speed):.0%} of a joint's "
            f"{'position' if position > speed else 'speed'} limit at {rate} Hz: no program "
            "written (a UR10 would stop it)"
        )
    with atomic_write(path, "w", encoding="utf-8") as program:
        program.write(urscript(stream))
    table = Path(path).with_suffix(".csv")
    with atomic_write(table, "w", encoding="utf-8") as rows:
        rows.write(stream_csv(stream))
    print(f"{describe(stream)} -> {path}, {table}", file=sys.stderr)


def summary(result) -> str:
    """A few human-readable lines about one episode."""
    from flyswatter.simulation.result import Status

    lines = [
        f"mode {result.mode}, {result.physics} physics: fly {_vec(result.fly)} -> basket "
        f"{_vec(result.basket)}, gravity {result.gravity:g} m/s^2",
        f"  planned in {result.plan_time_ms:.1f} ms",
    ]
    if result.status is Status.UNREACHABLE:
        lines.append(f"  unreachable: {result.reason}")
        return "\n".join(lines)
    for phase, start, end in result.phase_times:
        lines.append(f"  {phase:<7} {start:6.3f} s .. {end:6.3f} s")
    if result.hit:
        planned = result.planned_contact_time
        lines.append(f"  contact at {result.contact_time:.3f} s (planned {planned:.3f} s)")
        if result.impacts > 1:
            lines.append(
                f"  struck {result.impacts} times; released at {result.release_time:.3f} s"
            )
        lines.append(
            f"  launch {_vec(result.launch_velocity)} m/s"
            f" (planned {_vec(result.planned_launch_velocity)})"
        )
        lines.append(
            f"  at the touch the swatter was {result.tracking_position_error * 1e3:.2f} mm, "
            f"{result.tracking_velocity_error * 1e3:.1f} mm/s and "
            f"{result.tracking_normal_error:.2f} deg off its plan"
        )
    else:
        lines.append("  the swatter never touched the ball")
    if result.landing is not None:
        verdict = "IN the basket" if result.in_basket else "missed the basket"
        lines.append(
            f"  landed at {_vec(result.landing)}, {result.error * 100:.1f} cm from the basket "
            f"centre: {verdict}"
        )
    lines.append(
        f"  peak joint speed {100 * result.peak_speed_ratio:.0f}% and torque "
        f"{100 * result.peak_torque_ratio:.0f}% of the UR10 limits, "
        f"lowest point {result.min_ground_clearance * 100:.1f} cm above the ground"
    )
    if result.min_self_clearance is not None:
        touching = " (the arm touches itself)" if result.min_self_clearance < 0.0 else ""
        lines.append(
            f"  closest approach of the arm to itself {result.min_self_clearance * 100:.1f} cm"
            f"{touching}"
        )
    if result.departures:
        lines.append(f"  departed from its plan: {', '.join(result.departures)}")
    elif result.departures is not None:
        lines.append("  kept its plan's promise")
    if result.reason:
        lines.append(f"  {result.reason}")
    return "\n".join(lines)


def _vec(values) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"


def _executor(args: argparse.Namespace):
    from flyswatter.evaluation.executors import make_executor

    return make_executor(args.executor, args.jobs, args.address)


def _show_progress(args: argparse.Namespace) -> bool:
    return not args.quiet and sys.stderr.isatty()


def _batch(args: argparse.Namespace) -> int:
    from flyswatter.evaluation.runs import RowWriter, read_scenarios_csv, run_rows
    from flyswatter.model.scenario import ImpactModel

    impact = ImpactModel(args.impact, args.restitution)
    scenarios = read_scenarios_csv(args.input, gravity=args.gravity, impact=impact)
    executor = _executor(args)
    writer = RowWriter(args.output)
    finished = False
    try:
        results = run_rows(
            scenarios, args.mode, args.physics, executor, writer, _show_progress(args)
        )
        finished = True
    except (KeyboardInterrupt, Exception) as exc:
        what = "interrupted" if isinstance(exc, KeyboardInterrupt) else "a row failed"
        print(
            f"flyswatter: {what}: {writer.rows} of {len(scenarios)} rows are in "
            f"{args.output} (in the order they finished; column index is the input row)",
            file=sys.stderr,
        )
        raise
    finally:
        writer.close(in_order=finished)
    landed = sum(1 for r in results if r.get("in_basket"))
    print(f"{len(results)} scenarios, {landed} in the basket -> {args.output}", file=sys.stderr)
    return EXIT_OK


def _sweep(args: argparse.Namespace) -> int:
    from flyswatter.evaluation.sweep import DEFAULT_BASKET, run_sweep, sweep_scenarios
    from flyswatter.model.scenario import ImpactModel

    impact = ImpactModel(args.impact, args.restitution)
    basket = tuple(args.basket) if args.basket else DEFAULT_BASKET
    ring = tuple(args.basket_ring) if args.basket_ring else None
    specs = sweep_scenarios(
        args.n, args.seed, grid=args.grid, basket=basket, basket_ring=ring,
        gravity=args.gravity, impact=impact,
    )  # fmt: skip
    if not args.no_maps:
        import matplotlib  # noqa: F401  (the viewer extra: say so before the episodes run)
    executor = _executor(args)
    where = f"baskets {ring[0]:g}..{ring[1]:g} m out" if ring else f"basket {_vec(basket)}"
    draw = "a grid" if args.grid else f"seed {args.seed}"
    title = (
        f"{args.mode} mode, {args.physics} physics: {len(specs)} flies ({draw}), {where}, "
        f"gravity {args.gravity:g} m/s^2, {args.impact} impact"
    )
    try:
        result = run_sweep(
            specs, args.out, args.mode, args.physics, executor, _show_progress(args), title,
            None if ring else basket, maps=not args.no_maps,
        )  # fmt: skip
    except (KeyboardInterrupt, Exception) as exc:
        what = "interrupted" if isinstance(exc, KeyboardInterrupt) else "a row failed"
        print(f"flyswatter: {what}: the finished rows are in {args.out}", file=sys.stderr)
        raise
    print(title)
    print(result.summary.read_text().rstrip())
    rate = len(result.rows) / result.wall_s if result.wall_s > 0 else math.inf
    print(
        f"{len(result.rows)} episodes in {result.wall_s:.1f} s ({rate:.1f} a second) on "
        f"{result.jobs} {result.executor} workers -> {args.out}"
    )
    return EXIT_OK


def _table(args: argparse.Namespace) -> int:
    from flyswatter.evaluation.runs import format_table, report_table, write_table_csv

    modes = MODES if args.mode == "both" else (args.mode,)
    rows = report_table(modes, gravity=args.gravity, jobs=args.jobs, physics=args.physics)
    print(format_table(rows, modes))
    if args.csv:
        write_table_csv(args.csv, rows, modes)
    return EXIT_OK


def _urdf(args: argparse.Namespace) -> int:
    from flyswatter.atomic import atomic_write
    from flyswatter.export.urdf import swatter_urdf

    if args.moveit and args.output is None:
        raise FlyswatterError("--moveit writes beside the URDF: give -o FILE.urdf")
    text = swatter_urdf(package_uris=args.package_uris, inline_meshes=args.inline_meshes)
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_OK
    if args.moveit:
        from flyswatter.export.moveit import write_beside

        for path in write_beside(args.output):
            print(f"for MoveIt -> {path}", file=sys.stderr)
    with atomic_write(args.output, "w", encoding="utf-8") as stream:
        stream.write(text)
    print(f"the UR10 with the swatter -> {args.output}", file=sys.stderr)
    return EXIT_OK


def _view(args: argparse.Namespace) -> int:
    from flyswatter.viewer import app  # the viewer extra

    app.serve(host=args.host, port=args.port)
    return EXIT_OK


COMMANDS = {
    "swat": _swat,
    "batch": _batch,
    "sweep": _sweep,
    "table": _table,
    "urdf": _urdf,
    "view": _view,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        status = COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except FlyswatterError as exc:
        print(f"flyswatter: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader went away (`flyswatter table | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as exc:
        print(f"flyswatter: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as exc:
        print(
            f"flyswatter: error: {exc.name or exc} is missing; run `make install`", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
