"""``flyswatter swat``: one episode: its scenario from the arguments, its summary, its files."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from flyswatter.cli.parser import EXIT_OK, check_output_path, stopped

RECORD_SUFFIXES = (".npz", ".mcap")  # --record: numpy's npz, or a ROS 2 bag
OUTPUT_OPTIONS = ("record", "html", "viser", "urscript")


def _scenario(args: argparse.Namespace):
    from flyswatter.model.scenario import Scenario

    return Scenario(
        tuple(args.fly), tuple(args.basket), args.gravity, impact_model(args), fly_motion(args)
    )


def fly_motion(args: argparse.Namespace):
    """The fly's motion of ``--fly-motion``, ``--fly-velocity``, ``--fly-speed``, ``--seed``.

    Raises:
        InvalidScenarioError: a value the motion does not take (a velocity without a
            moving motion, a speed without ``levy``) or misses, in one line.
    """
    import numpy as np

    from flyswatter.flight.motions import make_motion
    from flyswatter.model.scenario import check_gravity

    velocity = None if args.fly_velocity is None else np.array(args.fly_velocity, float)
    return make_motion(
        args.fly_motion, np.array(args.fly, float), velocity=velocity, speed=args.fly_speed,
        seed=args.seed, gravity=check_gravity(args.gravity),
    )  # fmt: skip


def sensor(args: argparse.Namespace):
    """The fly sensor of ``--sensor-rate``, ``--sensor-noise``, ``--latency``, ``--dropout``.

    Raises:
        InvalidScenarioError: a rate that is not positive or above
            :data:`~flyswatter.flight.sensor.MAX_RATE`, a negative noise or latency, a
            dropout outside [0, 1).
    """
    from flyswatter.flight.sensor import Sensor

    return Sensor(args.sensor_rate, args.sensor_noise, args.latency, args.dropout)


def perturbation_spec(args: argparse.Namespace):
    """``--perturb`` read (None when not given); refused in one line without MuJoCo."""
    from flyswatter.errors import InvalidScenarioError
    from flyswatter.physics.perturbation import parse_perturbation

    if args.perturb is None:
        return None
    if args.physics != "mujoco":
        raise InvalidScenarioError(
            "--perturb changes the executed MuJoCo world only; use it with --physics mujoco"
        )
    return parse_perturbation(args.perturb, args.seed)


def swat(args: argparse.Namespace) -> int:
    """Run ``flyswatter swat``: plan and simulate one episode, print its summary or JSON."""
    from flyswatter.simulation.system import System

    scenario = _scenario(args)
    sensing = sensor(args)
    _check_outputs(args)
    perturb = perturbation_spec(args)
    config = None
    if args.run_up_search:
        from flyswatter.config import PreciseConfig
        from flyswatter.errors import InvalidScenarioError

        if args.mode != "precise":
            raise InvalidScenarioError("--run-up-search is for --mode precise")
        config = PreciseConfig(run_up_search=True)
    perturbation = None if perturb is None else perturb.draw(0)
    system = System(
        args.mode, args.physics, config=config, perturbation=perturbation,
        sensor=sensing, sensor_seed=args.seed,
    )  # fmt: skip
    written: list[str] = []  # the outputs already in place, for an interrupted run's notice
    try:
        planned = system.plan(scenario)  # kept: a bag carries the plan
        result = system.run(scenario, planned)
        _write_outputs(args, result, planned.plan, written)
        if args.json:
            print(json.dumps(result.to_dict()))
        else:
            print(summary(result))
        if args.urscript:
            _write_urscript(result, args.urscript, args.ur_rate or 500)
            written.append(args.urscript)
    except KeyboardInterrupt as exc:
        print(f"flyswatter: {stopped(exc)}: {_unwritten(args, written)}", file=sys.stderr)
        raise
    return EXIT_OK


def _write_outputs(args: argparse.Namespace, result, plan, written: list[str]) -> None:
    """Write the record (npz or bag) and the replays asked for, adding each to ``written``."""
    if args.record and result.record is not None:
        if args.record.lower().endswith(".mcap"):
            from flyswatter.export.rosbag import write_bag  # the ros extra

            bag = write_bag(result, plan, args.record, inline_meshes=args.inline_meshes)
            print(f"ROS 2 bag -> {bag.parent} (Foxglove: open {bag})", file=sys.stderr)
        else:
            result.record.save(args.record, sightings=result.sightings)
            print(f"episode record -> {args.record}", file=sys.stderr)
        written.append(args.record)
    if args.html or args.viser:
        from flyswatter.viewer import replay  # the viewer extra

        if args.html:
            replay.write_html(result, args.html)
            print(f"3-D replay (open it in a browser) -> {args.html}", file=sys.stderr)
            written.append(args.html)
        if args.viser:
            replay.write_viser(result, args.viser)
            print(f"viser recording -> {args.viser}", file=sys.stderr)
            written.append(args.viser)


def _unwritten(args: argparse.Namespace, written: list[str]) -> str:
    """An interrupted run's notice: the outputs it did not write (earlier files kept)."""
    asked = [getattr(args, option) for option in OUTPUT_OPTIONS if getattr(args, option)]
    missing = [path for path in asked if path not in written]
    if missing:
        kept = "any earlier file of that name is left as it was"
        return f"not written: {', '.join(missing)} ({kept})"
    return f"written: {', '.join(written)}" if written else "nothing was written"


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any planning, an output whose folder is missing or that clashes."""
    from flyswatter.errors import RecordError

    for option in ("html", "viser", "urscript"):
        if getattr(args, option) is not None:
            check_output_path(f"--{option}", getattr(args, option))
    if args.record is not None and Path(args.record).suffix.lower() not in RECORD_SUFFIXES:
        raise RecordError(
            f"--record {args.record}: give PATH.npz (the episode record) or PATH.mcap (a ROS 2 bag)"
        )
    if args.record is not None and not args.record.lower().endswith(".mcap"):
        check_output_path("--record", args.record)
    elif args.record is not None and not Path(args.record).parent.is_dir():  # a bag's folder
        folder = Path(args.record).parent
        raise RecordError(f"--record {args.record}: the folder {folder} does not exist")
    if args.ur_rate is not None and args.urscript is None:
        raise RecordError("--ur-rate is for --urscript")
    if args.inline_meshes and not (args.record or "").lower().endswith(".mcap"):
        raise RecordError("--inline-meshes is for --record PATH.mcap (a bag's robot description)")
    if args.urscript is not None and Path(args.urscript).suffix.lower() == ".csv":
        raise RecordError(f"--urscript {args.urscript}: its table goes beside it as .csv; "
                          "give the program another suffix (.script)")  # fmt: skip
    _check_distinct(_output_files(args))


def _output_files(args: argparse.Namespace) -> list[tuple[str, Path]]:
    """(option, path) of each file the outputs write; a bag's folder stands for its files."""
    files = []
    if args.record is not None:
        if args.record.lower().endswith(".mcap"):
            from flyswatter.export.rosbag import bag_folder

            files.append((f"--record {args.record}", bag_folder(args.record)))
        else:
            files.append((f"--record {args.record}", Path(args.record)))
    for option in ("html", "viser"):
        if getattr(args, option) is not None:
            files.append((f"--{option} {getattr(args, option)}", Path(getattr(args, option))))
    if args.urscript is not None:
        program = Path(args.urscript)
        files += [
            (f"--urscript {program}", program),
            (f"--urscript {program}", program.with_suffix(".csv")),
        ]
    return files


def _check_distinct(files: list[tuple[str, Path]]) -> None:
    """Refuse two outputs that write one file (or one inside the other's bag folder)."""
    from flyswatter.errors import RecordError

    for i, (first, one) in enumerate(files):
        for second, other in files[i + 1 :]:
            a, b = one.resolve(), other.resolve()
            if first != second and (a == b or a in b.parents or b in a.parents):
                inner = one if len(a.parts) >= len(b.parts) else other
                raise RecordError(
                    f"{first} and {second} both write {inner}: give each output its own file"
                )


def _write_urscript(result, path: str, rate: int) -> None:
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


def impact_model(args: argparse.Namespace):
    """The impact model of ``--impact`` and ``--restitution``.

    Raises:
        InvalidScenarioError: ``--restitution`` without ``--impact mirror`` (it would
            be ignored), or a restitution outside 0..1.
    """
    from flyswatter.errors import InvalidScenarioError
    from flyswatter.model.scenario import ImpactModel

    if args.restitution is None:
        return ImpactModel(args.impact)
    if args.impact != "mirror":
        raise InvalidScenarioError(
            f"--restitution is for --impact mirror; the {args.impact} model has none"
        )
    return ImpactModel(args.impact, args.restitution)


def summary(result) -> str:
    """A few human-readable lines about one episode."""
    from flyswatter.simulation.result import Status

    lines = [
        f"mode {result.mode}, {result.physics} physics: fly {vector_text(result.fly)} -> basket "
        f"{vector_text(result.basket)}, gravity {result.gravity:g} m/s^2",
        f"  planned in {result.plan_time_ms:.1f} ms",
    ]
    if result.fly_motion != "hover":
        said = {True: "interceptable", False: "not interceptable", None: "no verdict"}
        lines.insert(1, f"  the fly moves ({result.fly_motion}): {said[result.interceptable]}")
    if result.replans is not None:
        timing = (
            ""
            if result.replan_time_ms is None
            else f", {result.replan_time_ms:.1f} ms a call (p99 {result.replan_time_p99_ms:.1f})"
        )
        lines.insert(2, f"  planned from the sensor: {result.replans} plan(s) committed{timing}")
    if result.perturbation is not None:
        from flyswatter.physics.perturbation import perturbation_text

        lines.insert(1, f"  executed world perturbed: {perturbation_text(result.perturbation)}")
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
            f"  launch {vector_text(result.launch_velocity)} m/s"
            f" (planned {vector_text(result.planned_launch_velocity)})"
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
            f"  landed at {vector_text(result.landing)}, {result.error * 100:.1f} cm from the "
            f"basket centre: {verdict}"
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
        broken = result.departure_sizes or result.departures
        lines.append(f"  departed from its plan: {'; '.join(map(str, broken))}")
    elif result.departures is not None:
        lines.append("  kept its plan's promise")
    if result.reason:
        lines.append(f"  {result.reason}")
    return "\n".join(lines)


def vector_text(values) -> str:
    """A vector as ``(x, y, z)``, three decimals each."""
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"
