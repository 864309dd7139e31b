"""What the torque-limited timing buys: the report's cases, Ruckig's timing beside it.

    python bench/torque_timing.py [--physics kinematic mujoco] [--cases 29]

Precise mode re-times its chosen approach within the UR10's torques
(``flyswatter.planning.precise.retiming``); ``PreciseConfig(torque_timing=False)``
keeps Ruckig's timing within the 15 rad/s^2 box. For each valid report case
and each backend, both planners plan and run the episode. Per case: the
contact time of each, whether the ball lands in the basket and how far from
the centre, the peak torque the episode measured (kinematic: inverse
dynamics of the commands; MuJoCo: what the joint controller asked for) over
the limits, and in MuJoCo the swatter's velocity tracking error at the
touch. Then, per backend and timing, the medians over the cases both plan.
"""

from __future__ import annotations

import argparse
import contextlib

import numpy as np

from flyswatter.config import PreciseConfig
from flyswatter.errors import FlyswatterError
from flyswatter.evaluation.report import report_cases
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import System, simulate


def _row(result) -> dict | None:
    if result.planned_contact_time is None:  # refused
        return None
    return {
        "contact": result.contact_time,
        "in": bool(result.in_basket),
        "error": result.error,
        "torque": result.peak_torque_ratio,
        "tracking": getattr(result, "tracking_velocity_error", None),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--physics", nargs="+", default=["kinematic", "mujoco"],
                        choices=["kinematic", "mujoco"])  # fmt: skip
    parser.add_argument("--cases", type=int, default=None, help="the first N report cases")
    args = parser.parse_args()
    planners = {
        "Ruckig": System("precise", config=PreciseConfig(torque_timing=False)).planner,
        "torque": System("precise").planner,
    }
    cases = report_cases()[: args.cases]
    for physics in args.physics:
        print(f"{physics}: contact [s], in basket, error [mm], torque/limit"
              + (", tracking [mm/s]" if physics == "mujoco" else ""))  # fmt: skip
        rows: dict[str, list] = {name: [] for name in planners}
        for case in cases:
            with contextlib.suppress(FlyswatterError):
                scenario = Scenario(case.fly, case.basket)
                out = {}
                for name, planner in planners.items():
                    out[name] = _row(simulate(scenario, planner=planner, physics=physics,
                                              record=False))  # fmt: skip
                if any(row is None for row in out.values()):
                    continue
                fly = "(" + ", ".join(f"{v:g}" for v in case.fly) + ")"
                cells = []
                for name, row in out.items():
                    rows[name].append(row)
                    tracked = physics == "mujoco" and row["tracking"] is not None
                    track = f" {1e3 * row['tracking']:6.2f}" if tracked else ""
                    where = "IN " if row["in"] else "out"
                    cells.append(
                        f"{name} {row['contact']:.3f} {where} {1e3 * row['error']:6.1f} "
                        f"{row['torque']:.3f}{track}"
                    )
                print(f"  {fly:<22}" + " | ".join(cells))
        for name, kept in rows.items():
            if not kept:
                continue
            contact = np.median([r["contact"] for r in kept])
            landed = sum(r["in"] for r in kept)
            error = np.median([r["error"] for r in kept]) * 1e3
            torque = max(r["torque"] for r in kept)
            line = (f"  {name:<7} over {len(kept)} cases: median contact {contact:.3f} s, "
                    f"{landed}/{len(kept)} in the basket, median error {error:.1f} mm, "
                    f"peak torque {torque:.3f}")  # fmt: skip
            tracking = [r["tracking"] for r in kept if r["tracking"] is not None]
            if physics == "mujoco" and tracking:
                line += f", median tracking {1e3 * np.median(tracking):.2f} mm/s"
            print(line)


if __name__ == "__main__":
    main()
