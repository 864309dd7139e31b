"""The pairs of collision objects the self-collision check leaves out, and why.

:mod:`flyswatter.safety.self_collision` checks every other pair; the MoveIt
SRDF of :mod:`flyswatter.export.moveit` disables exactly these.
"""

from __future__ import annotations

import enum
import itertools
from dataclasses import dataclass

import pinocchio as pin

from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME

IGNORED = ("ee_link_0",)  # a 1 cm placeholder box inside wrist_3
#: pairs left out because their distance does not depend on the configuration
CONSTANT_PAIRS = (
    ("wrist_2_link_0", HANDLE_NAME),
    ("wrist_2_link_0", PLATE_NAME),
)


class Exclusion(enum.Enum):
    """Why a pair of collision objects is not checked (the value says it in words)."""

    CONSTANT = (
        "their distance does not depend on the configuration: joint 6 turns the swatter "
        "about its own axis"
    )
    ADJACENT = "on consecutive joints: the joint between them moves one about the other"
    RIGID = "on the same joint: they never move against each other"
    PLACEHOLDER = "ee_link_0 is a 1 cm placeholder box inside wrist_3"


@dataclass(frozen=True)
class ExcludedPair:
    """Two collision objects the check leaves out, and why."""

    first: str
    second: str
    why: Exclusion


def excluded_pairs(collision_model: pin.GeometryModel) -> list[ExcludedPair]:
    """Every pair of collision objects the check leaves out, in the model's order.

    The reason is the first that applies: :attr:`Exclusion.CONSTANT` (the
    pairs of :data:`CONSTANT_PAIRS`, which are on consecutive joints too),
    :attr:`~Exclusion.ADJACENT`, :attr:`~Exclusion.RIGID`,
    :attr:`~Exclusion.PLACEHOLDER`. Every other pair is checked.
    """
    objects = [(obj.name, int(obj.parentJoint)) for obj in collision_model.geometryObjects]
    constant = {frozenset(pair) for pair in CONSTANT_PAIRS}
    excluded = []
    for (a, joint_a), (b, joint_b) in itertools.combinations(objects, 2):
        why = (
            Exclusion.CONSTANT if frozenset((a, b)) in constant
            else Exclusion.ADJACENT if abs(joint_a - joint_b) == 1
            else Exclusion.RIGID if joint_a == joint_b
            else Exclusion.PLACEHOLDER if a in IGNORED or b in IGNORED
            else None
        )  # fmt: skip
        if why is not None:
            excluded.append(ExcludedPair(a, b, why))
    return excluded
