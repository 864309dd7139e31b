"""``flyswatter batch``, ``sweep`` and ``table``: many episodes, on every core or a Ray cluster."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

from flyswatter.cli.parser import EXIT_OK, check_output_path, stopped
from flyswatter.cli.swat import impact_model, perturbation_spec, vector_text
from flyswatter.simulation.registry import MODES


def _executor(args: argparse.Namespace):
    from flyswatter.evaluation.executors import make_executor

    return make_executor(args.executor, args.jobs, args.address)


def _show_progress(args: argparse.Namespace) -> bool:
    return not args.quiet and sys.stderr.isatty()


def batch(args: argparse.Namespace) -> int:
    """Run ``flyswatter batch``: a CSV of scenarios in, a row of results each out."""
    from flyswatter.evaluation.batch import check_output, read_batch
    from flyswatter.evaluation.rows import RowWriter
    from flyswatter.evaluation.runner import run_jobs

    check_output(args.input, args.output)
    impact = impact_model(args)
    perturb = perturbation_spec(args)
    batch = read_batch(args.input, args.mode, args.physics, args.gravity, impact)
    scenarios = batch.jobs
    if perturb is not None:  # each row its own world, from its index
        scenarios = [
            dataclasses.replace(job, perturbation=perturb.draw(index))
            for index, job in enumerate(scenarios)
        ]
    executor = _executor(args)
    writer = RowWriter(args.output, batch.extra_columns)
    finished = False
    try:
        results = run_jobs(scenarios, executor, writer, _show_progress(args), args.mode)
        finished = True
    except (KeyboardInterrupt, Exception) as exc:
        print(
            f"flyswatter: {stopped(exc)}: {writer.rows} of {len(scenarios)} rows are in "
            f"{args.output} (in the order they finished; column index is the input row)",
            file=sys.stderr,
        )
        raise
    finally:
        writer.close(in_order=finished)
    landed = sum(1 for r in results if r.in_basket)
    print(f"{len(results)} scenarios, {landed} in the basket -> {args.output}", file=sys.stderr)
    return EXIT_OK


def sweep(args: argparse.Namespace) -> int:
    """Run ``flyswatter sweep``: flies over the workspace, a CSV, maps and a summary."""
    from flyswatter.evaluation.sweep import DEFAULT_BASKET, run_sweep, sweep_scenarios

    impact = impact_model(args)
    perturb = perturbation_spec(args)
    basket = tuple(args.basket) if args.basket else DEFAULT_BASKET
    ring = tuple(args.basket_ring) if args.basket_ring else None
    specs = sweep_scenarios(
        args.n, args.seed, grid=args.grid, basket=basket, basket_ring=ring,
        gravity=args.gravity, impact=impact,
    )  # fmt: skip
    _make_folder(args.out)
    if not args.no_maps:
        import matplotlib  # noqa: F401  (the viewer extra: say so before the episodes run)
    executor = _executor(args)
    where = f"baskets {ring[0]:g}..{ring[1]:g} m out" if ring else f"basket {vector_text(basket)}"
    draw = "a grid" if args.grid else f"seed {args.seed}"
    title = (
        f"{args.mode} mode, {args.physics} physics: {len(specs)} flies ({draw}), {where}, "
        f"gravity {args.gravity:g} m/s^2, {args.impact} impact"
    )
    try:
        result = run_sweep(
            specs, args.out, args.mode, args.physics, executor, _show_progress(args), title,
            None if ring else basket, maps=not args.no_maps, perturbation=perturb,
        )  # fmt: skip
    except (KeyboardInterrupt, Exception) as exc:
        print(f"flyswatter: {stopped(exc)}: the finished rows are in {args.out}", file=sys.stderr)
        raise
    print(title)
    print(result.summary.read_text().rstrip())
    rate = len(result.rows) / result.wall_s if result.wall_s > 0 else math.inf
    print(
        f"{len(result.rows)} episodes in {result.wall_s:.1f} s ({rate:.1f} a second) on "
        f"{result.jobs} {result.executor} workers -> {args.out}"
    )
    return EXIT_OK


def _make_folder(out: str) -> None:
    """Create ``--out`` before any episode runs, or refuse it in one line."""
    from pathlib import Path

    from flyswatter.errors import InvalidScenarioError

    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise InvalidScenarioError(f"--out {out} is a file; give a folder (made if missing)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidScenarioError(f"--out {out}: cannot create it ({exc.strerror})") from None


def table(args: argparse.Namespace) -> int:
    """Run ``flyswatter table``: the report's cases, the report's outcome beside ours."""
    from flyswatter.evaluation.table import format_table, report_table, write_table_csv

    if args.csv is not None:
        check_output_path("--csv", args.csv)
    modes = MODES if args.mode == "both" else (args.mode,)
    executor = _executor(args)
    try:
        rows = report_table(modes, args.gravity, args.physics, executor, _show_progress(args))
        print(format_table(rows, modes))
        if args.csv:
            write_table_csv(args.csv, rows, modes)
    except KeyboardInterrupt as exc:
        unwritten = f"{args.csv} not written" if args.csv else "no table printed"
        print(f"flyswatter: {stopped(exc)}: {unwritten}", file=sys.stderr)
        raise
    return EXIT_OK
