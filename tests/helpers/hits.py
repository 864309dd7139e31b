"""Shared by the tests of the separation proof: random hits and balls on the plate's face."""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.trajectories.ruckig_motion import time_optimal, time_optimal_stop


def hit(planner, rng: np.random.Generator):
    """A random moving state and its brake and return (Ruckig's, as the planner makes them)."""
    limits = planner.limits
    while True:
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-0.9, 0.9, 6) * limits.velocity * rng.uniform(0.05, 1.0)
        qdd = rng.uniform(-0.5, 0.5, 6) * limits.acceleration
        try:
            brake = time_optimal_stop(q, qd, limits, qdd)
            stop = brake.at_time(brake.duration)[0]
            back = time_optimal(stop, np.zeros(6), q, np.zeros(6), limits)
        except Exception:  # a state Ruckig cannot brake from: draw another
            continue
        return q, qd, qdd, (brake, back)


def ball_on_the_face(planner, q, qd, rng, push: float):
    """(fly, launch): a ball on the plate's face at q, moving with the face's point it
    touches plus ``push`` [m/s] along the face's outward normal."""
    T = ur_kinematics.forward_kinematics(q[None])[0] @ T_TOOL0_TIP
    normal = rng.choice([-1.0, 1.0]) * T[:3, 0]
    fly = T[:3, 3] + normal * (WORLD.plate_half_extents[0] + WORLD.ball_radius)
    twist = planner.robot.tip_jacobian(q) @ qd  # world axes at the tip
    launch = twist[:3] + np.cross(twist[3:], fly - T[:3, 3]) + push * normal
    return fly, launch
