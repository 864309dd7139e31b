"""``flyswatter swat``: one episode, headless, and the files it may write beside its summary."""

from __future__ import annotations

import argparse
import json
import sys

from flyswatter.cli.output import summary
from flyswatter.cli.parser import EXIT_OK, impact_model

RECORD_SUFFIXES = (".npz", ".mcap")  # --record: numpy's npz, or a ROS 2 bag


def _scenario(args: argparse.Namespace):
    from flyswatter.model.scenario import Scenario

    return Scenario(tuple(args.fly), tuple(args.basket), args.gravity, impact_model(args))


def swat(args: argparse.Namespace) -> int:
    """Run ``flyswatter swat``: plan and simulate one episode, print its summary or JSON."""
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
            print(f"episode record -> {args.record}", file=sys.stderr)
    if args.html or args.viser:
        from flyswatter.viewer import replay  # the viewer extra

        if args.html:
            replay.write_html(result, args.html)
            print(f"3-D replay (open it in a browser) -> {args.html}", file=sys.stderr)
        if args.viser:
            replay.write_viser(result, args.viser)
            print(f"viser recording -> {args.viser}", file=sys.stderr)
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
    if args.record is not None and Path(args.record).suffix.lower() not in RECORD_SUFFIXES:
        raise RecordError(
            f"--record {args.record}: give PATH.npz (the episode record) or PATH.mcap (a ROS 2 bag)"
        )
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
