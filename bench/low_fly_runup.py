"""Why the low report flies stay unreachable: no straight run-up clears the ground.

    python bench/low_fly_runup.py [--cases N]

For each valid report case that precise mode refuses because the arm comes
too close to the ground, every hit state of the fine search grid (within the
speed limits, not certainly in the ground) gets the most direct run-up there
is: the swatter moves along the hit's own screw (the tip on a straight line
along its hit velocity, the paddle turning only about its normal), from rest,
with uniform acceleration, reaching the hit velocity after T = max_i |qd_i| / A.
The joint motion follows by closed-form IK on the hit's branch; joint
velocities and accelerations by the tip Jacobian (qd = J^-1 s' xi,
qdd = J^-1 (s'' xi - Jdot qd)); torques by Pinocchio's inverse dynamics with
Earth gravity on the arm (the swatter's mass not modelled).

A shorter run-up starts higher but needs larger torques. The table gives, for
each A, the highest lowest point of the arm over the case's run-ups, and the
same among the run-ups whose torques stay within the UR10's limits.
"""

from __future__ import annotations

import argparse
import contextlib

import numpy as np

from flyswatter.config import UR10
from flyswatter.errors import FlyswatterError, Refusal, UnreachableError
from flyswatter.evaluation.report import report_cases
from flyswatter.model import ur_inverse
from flyswatter.model.geometry import T_TIP_TOOL0
from flyswatter.model.robot import rotation_exp
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.candidates import Candidate
from flyswatter.planning.precise.hit_states import unwrap_towards
from flyswatter.planning.precise.verdicts import CheckFailure
from flyswatter.simulation.system import System

ACCELERATIONS = (15.0, 20.0, 30.0, 45.0)  # A [rad/s^2]: the fastest joint's mean acceleration
SAMPLES = 100  # along each run-up
MAX_STEP = 0.2  # [rad] between samples: more means the IK branch jumped

# the refusals of a fly too low for every direct approach
GROUND_REFUSALS = {Refusal.GROUND_AT_CONTACT, Refusal.NO_CLEAR_POSE}
GROUND_FAILURES = {
    CheckFailure.GROUND_AT_CONTACT,
    CheckFailure.APPROACH_GROUND,
    CheckFailure.AFTER_CONTACT_GROUND,
}


def run_up(
    planner: PrecisePlanner, candidate: Candidate, duration: float
) -> tuple[float, float] | None:
    """(lowest point of the arm [m], peak torque / limit) of the screw run-up, or
    None if the hit's IK branch does not follow it."""
    robot = planner.robot
    xi = robot.tip_jacobian(candidate.q) @ candidate.qd  # hit twist [v; w], world axes at the tip
    tip = robot.tip_placement(candidate.q)
    t = np.linspace(0.0, duration, SAMPLES)
    back = (duration**2 - t**2) / (2.0 * duration)  # twist units still to go to the hit
    T_world_tip = np.tile(np.eye(4), (SAMPLES, 1, 1))
    T_world_tip[:, :3, :3] = [rotation_exp(-b * xi[3:]) @ tip.rotation for b in back]
    T_world_tip[:, :3, 3] = tip.translation - back[:, None] * xi[:3]
    solutions, valid = ur_inverse.inverse_kinematics(T_world_tip @ T_TIP_TOOL0)
    if not np.all(valid[:, candidate.branch]):
        return None
    q = np.empty((SAMPLES, 6))
    reference = candidate.q
    for k in range(SAMPLES - 1, -1, -1):  # from the hit backwards, each near the next
        q[k] = unwrap_towards(
            solutions[k, candidate.branch], reference, planner.lower, planner.upper
        )
        reference = q[k]
    if np.max(np.abs(np.diff(q, axis=0))) > MAX_STEP:
        return None
    ground, _ = planner.monitor.batch_clearance(q)
    peak = 0.0  # the model's gravity is Earth's (robot.SwatterRobot)
    for k in range(SAMPLES):
        J = robot.tip_jacobian(q[k])
        qd = np.linalg.solve(J, (t[k] / duration) * xi)
        _, _, bias_linear, bias_angular = robot.tip_acceleration_terms(q[k], qd)
        bias = np.concatenate([bias_linear, bias_angular])
        qdd = np.linalg.solve(J, xi / duration - bias)
        tau = robot.inverse_dynamics(q[k], qd, qdd)
        peak = max(peak, float(np.max(np.abs(tau) / UR10.torque)))
    return float(ground.min()), peak


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=None, help="only the first N such cases")
    args = parser.parse_args()
    planner = System("precise").planner
    low = []
    for case in report_cases():
        with contextlib.suppress(FlyswatterError):
            scenario = Scenario(case.fly, case.basket)
            try:
                planner.plan(scenario)
            except UnreachableError as refusal:
                checks = set(refusal.numbers.get("failures", {}))
                if refusal.kind in GROUND_REFUSALS or checks & GROUND_FAILURES:
                    low.append(scenario)
    for scenario in low[: args.cases]:
        q0 = planner.start_configuration(scenario)
        candidates, _ = planner.candidates(scenario, q0, planner.searches[-1])
        fly = ", ".join(f"{v:g}" for v in scenario.fly)
        basket = ", ".join(f"{v:g}" for v in scenario.basket[:2])
        print(f"\nfly ({fly}) -> basket ({basket}): {len(candidates)} hit states")
        print(f"{'A [rad/s^2]':>12}{'run-ups':>9}{'highest lowest [mm]':>21}{'its torque':>12}"
              f"{'within torque [mm]':>20}")  # fmt: skip
        for acceleration in ACCELERATIONS:
            results = []
            for k in range(len(candidates)):
                c = candidates[k]
                duration = float(np.max(np.abs(c.qd))) / acceleration
                result = run_up(planner, c, duration)
                if result is not None:
                    results.append(result)
            if not results:
                print(f"{acceleration:>12.0f}{0:>9}")
                continue
            lowest, torque = np.array(results).T
            best = int(np.argmax(lowest))
            within = lowest[torque <= 1.0]
            feasible = f"{within.max() * 1e3:.0f}" if len(within) else "none"
            print(
                f"{acceleration:>12.0f}{len(results):>9}{lowest[best] * 1e3:>21.0f}"
                f"{torque[best]:>12.2f}{feasible:>20}"
            )
    if not low:
        print("no report case is refused for the ground")
    margin = planner.config.margins.ground * 1e3
    print(
        "\nlowest point: of any collision object of the arm and swatter "
        f"(the plan keeps {margin:.0f} mm)"
    )


if __name__ == "__main__":
    main()
