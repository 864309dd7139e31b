"""The package's one error family.

Every message says what was wrong and what is allowed, in one line, so that
the command line can print it as is and exit with status 2.
"""

import importlib.util
from enum import StrEnum


class FlyswatterError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidScenarioError(FlyswatterError, ValueError):
    """The scenario breaks a contract of SPEC.md (fly below ground, NaN, ...)."""


class Refusal(StrEnum):
    """The kinds of :class:`UnreachableError` (``EpisodeResult.refusal``)."""

    NOTHING_TO_THROW = "nothing to throw"  # the fly already rests on the aim point
    NO_THROW = "no throw leaves the fly"  # every flight time tried is a drop
    OUT_OF_REACH = "out of reach"  # no arm pose puts the plate on the fly
    TOO_FAST = "too fast for the UR10"  # no hit within the joint speed limits
    GROUND_AT_CONTACT = "in the ground at contact"  # every fast-enough hit pose is
    NO_CLEAR_POSE = "no hit pose clear of the ground and base"
    CHECKS_FAILED = "no hit passes the checks"  # every motion tried fails its check
    # a moving fly: no aim on its path gives a proven hit the arm makes in time
    NO_INTERCEPTION = "no interception of the moving fly"


class UnreachableError(FlyswatterError):
    """No feasible hit exists for this scenario; the message gives the reason.

    Attributes:
        kind: which reason (a :class:`Refusal`).
        numbers: the reason's numbers by name (speeds [m/s, rad/s], distances
            [m], counts; for ``CHECKS_FAILED``, ``failures``: the count of each
            :class:`~flyswatter.planning.precise.verdicts.CheckFailure`), as the
            message states them.
    """

    def __init__(self, message: str, kind: Refusal, **numbers: object) -> None:
        super().__init__(message)
        self.kind = kind
        self.numbers = numbers


class RecordError(FlyswatterError):
    """An episode record cannot be written or read."""


class MissingExtraError(ImportError):
    """A feature needs an optional part (an extra) that is not installed.

    An :class:`ImportError`, not a :class:`FlyswatterError`: the installation is
    incomplete, whatever the scenario, so a batch stops rather than refusing each
    row. The message names the extra and the command that installs it.
    """


def require_extra(extra: str, feature: str, *modules: str) -> None:
    """Check, without importing them, that the top-level ``modules`` of ``extra`` are installed.

    Raises:
        MissingExtraError: one of them is not, e.g. "--physics mujoco needs the
            mujoco extra: pip install 'flyswatter[mujoco]'".
    """
    if any(importlib.util.find_spec(module) is None for module in modules):
        raise MissingExtraError(
            f"{feature} needs the {extra} extra: pip install 'flyswatter[{extra}]'"
        )
