"""Moving flies for the interception tests: a constant-velocity fly and a toss, each a
scenario with the basket the tests aim at."""

from __future__ import annotations

import numpy as np

from flyswatter.flight.motions import make_motion
from flyswatter.model.scenario import Scenario
from flyswatter.safety.interval_proof import Motion

BASKET = (2.0, -2.0, 0.0)
TOSS_TIME = 0.8  # [s]: a toss is thrown to pass its target this long after the throw


def constant(fly, velocity) -> Scenario:
    """A fly starting at ``fly`` [m] at a constant ``velocity`` [m/s]."""
    motion = make_motion("constant", np.array(fly), velocity=np.array(velocity))
    return Scenario(tuple(fly), BASKET, motion=motion)


def toss(target, offset, gravity: float = -1.0) -> Scenario:
    """A throw from ``target + offset`` that passes ``target`` TOSS_TIME after it."""
    start = np.asarray(target, float) + np.asarray(offset, float)
    drop = np.array([0.0, 0.0, 0.5 * gravity * TOSS_TIME**2])
    velocity = (np.asarray(target, float) - start - drop) / TOSS_TIME
    motion = make_motion("toss", start, velocity=velocity, gravity=gravity)
    return Scenario(tuple(start), BASKET, gravity=gravity, motion=motion)


def accepted_motion(planner, scenario: Scenario):
    """The planner's plan for ``scenario`` and its motion as the check takes it."""
    plan = planner.plan(scenario)
    approach, brake, back = (segment.trajectory for segment in plan.motion.segments)
    return plan, Motion(approach, brake, back)
