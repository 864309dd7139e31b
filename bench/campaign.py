"""The promise campaign: precise mode on random scenarios across the whole workspace.

    python bench/campaign.py [--n 10000] [--seed 0] [--jobs 2] [--out FILE.csv] [--moving]
        [--motions constant,toss]

With ``--out`` every scenario's row (the batch columns) is written as it
finishes, so a long run that is stopped keeps what it did; a progress bar
goes to stderr when it is a terminal.

Scenarios (:func:`flyswatter.evaluation.generators.workspace_scenarios`): the fly
0.3-1.35 m from the base axis at any azimuth and 0.05-1.4 m up; the basket on
the ground 0.6-8 m from the fly in any direction; gravity -0.5 to -12 m/s^2;
half with the transfer impact, half mirror with restitution 0.5-1. Every
accepted plan is run and compared with its promise (``departures``). Prints
accepted, refused (by the kind of their reason) and broken promises (by
kind), and the scenarios that broke one.

With ``--moving`` the flies move (:func:`flyswatter.evaluation.generators.
moving_scenarios`: the same flies, alternately constant flies at 0.1-1 m/s and
tosses; ``--motions`` takes others in turn, ``levy`` among them), each planned from
the default sensor's observations. A plan from an
estimate meets the ball off its plan by the estimate's error, so its launch and
landing depart from the plan by design; what such a plan promises is the safety
part: the joints' speeds and torques, the ground, base, self and waiting-ball
margins, no protective stop. Prints also the interceptable (the perfect-
information reference's verdict), the planned and the landed among them, the
safety breaks (by kind), and the planning calls' times.
"""

from __future__ import annotations

import argparse
import sys
import time

from flyswatter.evaluation.executors import LocalExecutor
from flyswatter.evaluation.generators import moving_scenarios, workspace_scenarios
from flyswatter.evaluation.rows import RowWriter
from flyswatter.evaluation.runner import run_rows
from flyswatter.evaluation.statistics import counts, spread
from flyswatter.safety.promise import Departure
from flyswatter.simulation.result import Status

LABEL = 40  # characters of a line's label
SAFETY = {Departure.SPEED, Departure.TORQUE, Departure.GROUND, Departure.BASE, Departure.SELF,
          Departure.WAITING_BALL, Departure.STOPPED}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", help="write every scenario's row to this CSV as it finishes")
    parser.add_argument("--moving", action="store_true", help="moving flies, from the sensor")
    parser.add_argument(
        "--motions", default="constant,toss", help="the moving flies' motions, in turn"
    )
    args = parser.parse_args()

    motions = tuple(args.motions.split(","))
    if args.moving:
        try:
            specs = moving_scenarios(args.n, seed=args.seed, motions=motions)
        except ValueError as error:
            parser.error(str(error))
    else:
        specs = workspace_scenarios(args.n, seed=args.seed)
    writer = RowWriter(args.out) if args.out else None
    started = time.perf_counter()
    try:
        rows = run_rows(specs, "precise", executor=LocalExecutor(args.jobs), writer=writer,
                        progress=sys.stderr.isatty())  # fmt: skip
    finally:
        if writer is not None:
            writer.close()
    wall = time.perf_counter() - started

    accepted = [r for r in rows if r.status != Status.UNREACHABLE]
    refused = counts(r.refusal for r in rows if r.status == Status.UNREACHABLE)
    broken = [r for r in accepted if r.departures]
    kind = "moving-fly" if args.moving else "workspace"
    print(f"promise campaign: {args.n} {kind} scenarios (seed {args.seed}), {wall:.0f} s")
    if args.moving:
        moving(rows, motions)
        return
    print(f"{'accepted':<{LABEL}}{len(accepted):>7}")
    print(f"{'  kept their promise':<{LABEL}}{len(accepted) - len(broken):>7}")
    print(f"{'  broke it':<{LABEL}}{len(broken):>7}")
    for kind, count in counts(kind for r in broken for kind in r.departures or ()):
        print(f"{'    ' + kind:<{LABEL}}{count:>7}")
    print(f"{'refused (unreachable)':<{LABEL}}{sum(count for _, count in refused):>7}")
    for kind, count in refused:
        print(f"{'    ' + str(kind):<{LABEL}}{count:>7}")
    errors = spread(r.error for r in accepted)
    plan = spread(r.plan_time_ms for r in accepted)
    own = spread(r.min_self_clearance for r in accepted)
    if errors and plan and own:
        print(f"{'landing error [mm], accepted':<{LABEL}}median {1e3 * errors.median:.4f}, "
              f"max {1e3 * errors.max:.4f}")  # fmt: skip
        print(f"{'plan time [ms], accepted':<{LABEL}}median {plan.median:.2f}, "
              f"p99 {plan.percentile(99):.2f}")  # fmt: skip
        print(f"{'smallest self-distance [mm], accepted':<{LABEL}}{1e3 * own.min:.1f}")
    for r in broken:
        s = specs[r.index or 0]
        print(f"broken: fly {s.fly} basket {s.basket} g {s.gravity:.3f} {s.impact} -> "
              f"{list(r.departures or ())} error {r.error}")  # fmt: skip


def moving(rows, motions: tuple[str, ...]) -> None:
    """The moving-fly campaign's lines: the reference, the plans, the safety part."""
    interceptable = [r for r in rows if r.interceptable]
    planned = [r for r in rows if r.status not in (Status.UNREACHABLE, Status.INVALID)]
    broke = [r for r in planned if SAFETY & set(r.departures or ())]
    print(f"{'invalid':<{LABEL}}{sum(r.status == Status.INVALID for r in rows):>7}")
    print(f"{'interceptable (the reference)':<{LABEL}}{len(interceptable):>7}")
    planned_rows = {r.index for r in planned}
    print(f"{'  planned from the sensor':<{LABEL}}"
          f"{sum(r.index in planned_rows for r in interceptable):>7}")  # fmt: skip
    print(f"{'  in the basket':<{LABEL}}{sum(bool(r.in_basket) for r in interceptable):>7}")
    print(f"{'planned from the sensor, all':<{LABEL}}{len(planned):>7}")
    print(f"{'  in the basket':<{LABEL}}{sum(bool(r.in_basket) for r in planned):>7}")
    print(f"{'  safety kept':<{LABEL}}{len(planned) - len(broke):>7}")
    print(f"{'  safety broken':<{LABEL}}{len(broke):>7}")
    for kind, count in counts(k for r in broke for k in r.departures or () if k in SAFETY):
        print(f"{'    ' + kind:<{LABEL}}{count:>7}")
    for motion in dict.fromkeys(motions):
        ref = [r for r in interceptable if r.fly_motion == motion]
        landed = sum(bool(r.in_basket) for r in ref)
        print(f"{'  ' + motion + ': in / interceptable':<{LABEL}}{landed:>7} / {len(ref)}")
    calls = spread(r.replan_time_ms for r in planned)
    tails = spread(r.replan_time_p99_ms for r in planned)
    if calls and tails:
        print(f"{'planning call [ms], per fly':<{LABEL}}median of medians {calls.median:.1f}, "
              f"max p99 {tails.max:.1f}")  # fmt: skip
    for r in broke:
        print(f"safety broken: row {r.index} {r.fly_motion} fly {r.fly} -> "
              f"{[k for k in r.departures or () if k in SAFETY]}")  # fmt: skip


if __name__ == "__main__":
    main()
