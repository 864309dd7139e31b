"""Plan one swat in precise mode, look inside the plan, then fly it.

    python examples/inspect_plan.py [--fly X Y Z] [--basket X Y]

Prints the launch the planner chose (flight time and velocity, among those of
its search grid), the hit state (IK branch, pan about the normal, joint
velocities as shares of the UR10 limits), an independent check of that state
with Pinocchio (the plate's face on the ball, the tip moving with the launch
velocity, no tilt or roll rate), the approach, and the planned peak torque.
Then it simulates the plan and compares the contact and the landing.
"""

from __future__ import annotations

import argparse

import numpy as np

from flyswatter import Scenario, System
from flyswatter.config import JOINT_NAMES, UR10
from flyswatter.model.geometry import CONTACT_OFFSET


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fly", nargs=3, type=float, default=(0.5, 0.5, 0.5))
    parser.add_argument("--basket", nargs=2, type=float, default=(2.0, -2.0))
    args = parser.parse_args()
    scenario = Scenario(tuple(args.fly), (*args.basket, 0.0))
    system = System("precise")
    planner = system.planner
    plan = planner.plan(scenario)  # UnreachableError, with its reason, if no hit exists
    d = plan.diagnostics

    launch = plan.ballistic
    print(f"launch: {launch.speed:.3f} m/s along {np.round(launch.direction, 3)}, "
          f"flight {launch.flight_time:.3f} s")  # fmt: skip
    print(f"hit state: IK branch {d.branch}, pan {np.degrees(d.pan):.1f} deg, "
          f"approach {d.approach}, {d.candidates_checked} motion(s) checked")  # fmt: skip
    for name, q, qd, limit in zip(JOINT_NAMES, plan.hit.q, plan.hit.qd, UR10.speed, strict=True):
        print(f"  {name:<20} q {q:+7.3f} rad   qd {qd:+6.3f} rad/s ({abs(qd) / limit:4.0%})")

    # The same hit state, checked with Pinocchio instead of the closed-form kinematics.
    kin = planner.robot.kinematics(plan.hit.q)
    twist = kin.J_tip @ plan.hit.qd  # [v; w] at the tip, world axes
    ball_centre = kin.position + CONTACT_OFFSET * kin.normal
    tilt_roll = kin.rotation[:, 1:].T @ twist[3:]  # about the tip's y and z
    print("pinocchio at the hit state:")
    off_fly = np.linalg.norm(ball_centre - scenario.fly_position)  # [m]
    off_direction = np.linalg.norm(kin.normal - launch.direction)
    print(f"  ball centre off the fly by {off_fly * 1e3:.1e} mm")
    print(f"  normal off the launch direction by {off_direction:.1e}")
    print(f"  tip velocity off the launch velocity by "
          f"{np.linalg.norm(twist[:3] - launch.launch_velocity):.1e} m/s")  # fmt: skip
    print(f"  tilt/roll rate {np.linalg.norm(tilt_roll):.1e} rad/s, "
          f"spin about the normal {twist[3:] @ kin.normal:+.3f} rad/s (free)")  # fmt: skip
    print(f"planned contact at {plan.contact_time:.3f} s, peak torque "
          f"{d.peak_torque_ratio:.0%} of the limits, lowest point "
          f"{d.planned_min_ground * 100:.1f} cm")  # fmt: skip

    result = system.run(scenario, plan)
    print(f"simulated: contact at {result.contact_time:.3f} s, landed "
          f"{result.error * 1e3:.3f} mm from the basket centre ({result.status})")  # fmt: skip


if __name__ == "__main__":
    main()
