"""Optimised run-ups: the low report flies, and the random flies refused for the ground.

    python bench/optimised_runup.py [--n 300] [--seed 0] [--jobs 2] [--report-only]

For the three low report flies (basket (3, -2)), and for every scenario of
``workspace_scenarios(n, seed)`` that precise mode refuses with some approach
too close to the ground, precise mode plans again with
``PreciseConfig(run_up_search=True)`` (:mod:`flyswatter.planning.precise.run_ups`),
through the planner's own path (the fine search, then the run-ups). Each process
builds the run-up optimiser's IPOPT problem once before its first fly (its time
is printed apart); a fly's search time is its ``run_up_seconds``.
A run-up that is planned is run in the kinematic simulator and compared with
its promise (``departures``); for MuJoCo the fly is planned again with the
engine's own impact law (``plan_in``, as ``flyswatter swat --physics mujoco``
does), and run there (the promise's 1 mm does not bind MuJoCo's landings).
Prints one line per fly (planned: its contact time, clearances and landing in
both backends; refused: the closest run-up), then the search's time, median
and worst.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flyswatter.evaluation.generators import workspace_scenarios

LOW_FLIES = ((-1.3, 0.2, 0.2), (0.0, 1.3, 0.2), (-0.92, 0.92, 0.2))  # basket (3, -2)


_SYSTEMS: dict = {}


def build(_: int = 0) -> float:
    """This process's systems, and the optimiser's IPOPT problem built; its time [s]."""
    from flyswatter.config import PreciseConfig
    from flyswatter.simulation.system import System

    start = time.perf_counter()
    if not _SYSTEMS:
        _SYSTEMS["plain"] = System("precise")
        _SYSTEMS["run-ups"] = System(
            "precise", "kinematic", config=PreciseConfig(run_up_search=True)
        )
        _SYSTEMS["run-ups"].planner.run_ups.optimiser.solver  # noqa: B018  # built once
    return time.perf_counter() - start


def run(spec) -> dict:
    """Plan ``spec`` by the fine search, then by run-ups if an approach was too low."""
    from flyswatter.errors import UnreachableError
    from flyswatter.planning.precise.verdicts import CheckFailure
    from flyswatter.simulation.system import System

    build()
    scenario = spec.scenario()
    kinematic = _SYSTEMS["run-ups"]
    planner = kinematic.planner
    row = {"spec": spec, "outcome": "planned without run-ups"}
    try:
        _SYSTEMS["plain"].planner.plan(scenario)
        return row
    except UnreachableError as error:
        refusal = error
    if CheckFailure.APPROACH_GROUND not in refusal.numbers.get("failures", {}):
        return dict(row, outcome="refused, no approach too low")
    try:
        plan = planner.plan(scenario)
    except UnreachableError as error:
        if "run_up_seconds" not in error.numbers:
            return dict(row, outcome="refused, not searched")
        return dict(
            row, outcome="refused", seconds=error.numbers["run_up_seconds"],
            lowest=error.numbers.get("run_up_lowest", np.nan),
            torque=error.numbers.get("run_up_torque_ratio", np.nan),
            reason=error.numbers["run_up"],
        )  # fmt: skip
    seconds = plan.diagnostics.run_up_seconds
    result = kinematic.run(scenario, plan, record=False)
    landings = {"kinematic": (result.in_basket, result.error, tuple(result.departures or ()))}
    # MuJoCo's contact follows its own impact law: the plan is made again for it
    mujoco = System(physics="mujoco", planner=planner)
    planned = mujoco.plan(scenario)
    if planned.plan is None:
        landings["mujoco"] = None
    else:
        result = mujoco.run(scenario, planned, record=False)
        approach = planned.plan.diagnostics.approach
        landings["mujoco"] = (result.in_basket, result.error, approach)
    d = plan.diagnostics
    return dict(
        row, outcome="planned", seconds=seconds, contact=plan.contact_time,
        ruckig=d.ruckig_contact_time, lowest=d.planned_min_ground, torque=d.peak_torque_ratio,
        run_up_lowest=d.run_up_lowest, landings=landings,
    )  # fmt: skip


def line(name: str, row: dict) -> str:
    """One fly's outcome."""
    if row["outcome"] != "planned" and "seconds" not in row:
        return f"{name:<28}{row['outcome']}"
    if row["outcome"] == "refused":
        return (
            f"{name:<28}refused in {row['seconds']:.1f} s: closest {row['lowest'] * 1e3:.1f} mm "
            f"at torque {row['torque']:.2f} -- {row['reason']}"
        )
    k_in, k_err, k_dep = row["landings"]["kinematic"]
    if row["landings"]["mujoco"] is None:
        mujoco = "MuJoCo: refused"
    else:
        m_in, m_err, m_approach = row["landings"]["mujoco"]
        mujoco = f"MuJoCo ({m_approach}) {'in' if m_in else 'OUT'} {m_err * 1e3:.1f} mm"
    return (
        f"{name:<28}planned in {row['seconds']:.1f} s: contact {row['contact']:.3f} s "
        f"(Ruckig's to the same hit {row['ruckig']:.3f} s), lowest {row['lowest'] * 1e3:.1f} mm, "
        f"torque {row['torque']:.3f}; kinematic {'in' if k_in else 'OUT'} {k_err * 1e3:.1f} mm "
        f"{list(k_dep) or 'promise kept'}; {mujoco}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="random scenarios screened")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--report-only", action="store_true", help="only the low report flies")
    args = parser.parse_args()
    from flyswatter.evaluation.specs import ScenarioSpec
    from flyswatter.model.scenario import ImpactModel

    specs = [ScenarioSpec(fly, (3.0, -2.0, 0.0), -1.0, ImpactModel()) for fly in LOW_FLIES]
    names = [f"report {fly}" for fly in LOW_FLIES]
    if not args.report_only:
        drawn = workspace_scenarios(args.n, args.seed)
        specs += drawn
        names += [f"random #{i}" for i in range(len(drawn))]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        builds = list(pool.map(build, [0] * args.jobs))  # may land twice in one process
        rows = list(pool.map(run, specs))
    searched = [(name, row) for name, row in zip(names, rows, strict=True) if "seconds" in row]
    for name, row in searched:
        print(line(name, row))
    planned = [row for _, row in searched if row["outcome"] == "planned"]
    kept = [
        row for row in planned
        if row["landings"]["kinematic"][0] and not row["landings"]["kinematic"][2]
        and row["landings"]["mujoco"] is not None and row["landings"]["mujoco"][0]
    ]  # fmt: skip
    seconds = np.array([row["seconds"] for _, row in searched])
    print(
        f"\n{len(specs)} flies (the 3 report flies first), {len(searched)} refused with an "
        f"approach too low; the run-up search planned {len(planned)}, {len(kept)} in the basket "
        f"in both backends with the kinematic promise kept"
    )
    if len(seconds):
        print(
            f"search time: median {np.median(seconds):.1f} s, worst {seconds.max():.1f} s "
            f"(all {time.perf_counter() - start:.0f} s on {args.jobs} processes; building "
            f"the IPOPT problem took {max(builds):.1f} s per process, before the first fly)"
        )


if __name__ == "__main__":
    main()
