"""When MuJoCo's arm is out of its servo's hands, and the reason its protective stop gives.

A command the motors cannot follow, or a world far from the model, can leave the
torque-driven arm swinging under its saturated servo and gravity. A joint measured
faster than ``RUNAWAY_SPEED`` times its UR10 limit, or a MuJoCo step that diverged (it
warns of a bad position, speed or acceleration and resets its state rather than keep a
NaN), stops the episode, as a real UR's safety system stops on its joint-speed limits;
the backend's brakes then hold the arm
(:meth:`~flyswatter.physics.mujoco.backend.MujocoPhysics.brake`). Every episode that
follows its plan stays far below the speed (its commands are within the limits). The
compiled periods stop on the same test (``cpp/mujoco_periods.cpp``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from flyswatter.config import UR10

RUNAWAY_SPEED = 1.25  # times each joint's UR10 speed limit
_DIVERGED = (  # MuJoCo's warnings of an integration that diverged
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def runaway_speeds() -> np.ndarray:
    """(6,) the joint speeds past which the arm has run away [rad/s]."""
    return RUNAWAY_SPEED * UR10.speed


def runaway(data: mujoco.MjData) -> str | None:
    """Why the arm of ``data`` has run away (its protective stop's reason), or None."""
    if any(data.warning[int(w)].number > 0 for w in _DIVERGED):
        return "MuJoCo's integration diverged: brakes on"
    over = ~(np.abs(data.qvel[:6]) <= runaway_speeds())  # NaN too
    if not over.any():
        return None
    joint = int(np.argmax(over))
    return (
        f"joint {joint + 1} at {abs(data.qvel[joint]):.2f} rad/s, "
        f"over {RUNAWAY_SPEED:g} times its limit: brakes on"
    )
