"""The motors' inverse dynamics of whole batches of samples, in the compiled core.

A plan's torques are checked at every control period of its motion, and an
episode's are measured the same way: hundreds of inverse dynamics per motion.
:class:`InverseDynamics` evaluates them in one call into the compiled core
(the ``_flyswatter_core`` extension: C++ on Pinocchio's API, ``cpp/`` in the
repository), which runs Pinocchio's RNEA over the batch without returning to
Python between samples.

The C++ side builds its Pinocchio model from the numbers of the Python one,
joint by joint: parent, joint type and axis, placement, the body's mass,
centre of mass and rotational inertia, then the rotors' armature and gravity.
Both sides therefore compute with the same model, whatever file it was loaded
from; the tests compare the two on random states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from flyswatter.errors import FlyswatterError


@dataclass(frozen=True)
class TorquePeak:
    """The largest |tau_i| / limit_i of a batch, and where it is.

    Attributes:
        ratio: max over samples and joints of |tau_i| / limit_i (0 for no sample).
        sample: the batch row of the first sample at the peak (-1 for no sample).
        joint: the joint at the peak (-1 for no sample).
    """

    ratio: float
    sample: int
    joint: int


def _compiled_core():
    """The ``_flyswatter_core`` extension module, or a one-line error saying how to build it."""
    try:
        import _flyswatter_core
    except ImportError as error:
        raise FlyswatterError(
            f"flyswatter's compiled core cannot be loaded ({error}); build it with `make install` "
            "(or pip install --no-build-isolation -e .)"
        ) from error
    return _flyswatter_core


def doubles(array) -> np.ndarray:
    """``array`` as the compiled core takes it: C-contiguous float64 (a view if it is)."""
    return np.ascontiguousarray(array, dtype=np.float64)


def indices(array) -> np.ndarray:
    """Indices as the compiled core takes them: C-contiguous int64 (a view if they are)."""
    return np.ascontiguousarray(array, dtype=np.int64)


def model_numbers(model: pin.Model) -> dict[str, object]:
    """The numbers of ``model`` that its inverse dynamics depends on, joint by joint.

    Index 0, the universe, is included (and skipped by the compiled core) so that the
    rows line up with Pinocchio's joint indices.
    """
    joints = range(model.njoints)
    placements = [model.jointPlacements[i] for i in joints]
    inertias = [model.inertias[i] for i in joints]

    def axis(i: int) -> np.ndarray:
        joint = model.joints[i]
        extract = getattr(joint, "extract", None)
        value = getattr(extract(), "axis", None) if extract is not None else None
        return np.zeros(3) if value is None else np.asarray(value, float)

    return {
        "parents": [int(p) for p in model.parents],
        "joint_types": [model.joints[i].shortname() for i in joints],
        "axes": np.array([axis(i) for i in joints]).reshape(-1, 3),
        "placements": np.array(
            [np.concatenate([m.rotation.ravel(), m.translation]) for m in placements]
        ),
        "masses": np.array([y.mass for y in inertias]),
        "levers": np.array([y.lever for y in inertias]),
        "rotational": np.array([np.asarray(y.inertia).ravel() for y in inertias]),
        "armature": np.array(model.armature, float),
        "gravity": np.array(model.gravity.linear, float),
    }


class InverseDynamics:
    """The motors' torques of batches of (q, qd, qdd): RNEA plus the drives' viscous friction.

    Args:
        model: the Pinocchio model whose numbers the compiled core copies.
        damping: (nv,) viscous friction [N m s/rad], added as ``damping * qd``.
        limits: (nv,) the torque limits [N m] of :meth:`peak`.
    """

    def __init__(self, model: pin.Model, damping: np.ndarray, limits: np.ndarray) -> None:
        numbers = model_numbers(model)
        self._core = _compiled_core().InverseDynamics(
            **numbers,
            damping=np.ascontiguousarray(damping, float),
            limits=np.ascontiguousarray(limits, float),
        )
        self.nv = int(self._core.nv)
        self._commands: Any = None

    def _rows(self, *arrays: np.ndarray) -> list[np.ndarray]:
        return [np.ascontiguousarray(np.reshape(x, (-1, self.nv)), float) for x in arrays]

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """(N, nv) motor torques [N m] of the N rows of q, qd, qdd."""
        return np.asarray(self._core.torques(*self._rows(q, qd, qdd)))

    def peak(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> TorquePeak:
        """The largest |tau_i| / limit_i over the rows of q, qd, qdd, and where it is."""
        ratio, sample, joint = self._core.peak(*self._rows(q, qd, qdd))
        return TorquePeak(float(ratio), int(sample), int(joint))

    def command_peak(
        self,
        timeline: Any,
        period: float,
        periods: int,
        contact: int,
        qd_hit: np.ndarray,
        above: float = math.inf,
    ) -> float:
        """max_k,i |tau_i| / limit_i of a planned motion's velocity commands, exactly.

        The commands are one per control period ``period`` [s], at t_k = k period
        (k = 0..periods): the average velocity over each period of the compiled
        ``timeline`` (:meth:`Timeline.compiled
        <flyswatter.safety.interval_proof.Timeline.compiled>`), ``qd_hit`` in the
        period ``contact``, at rest after the last. The torques are those of
        :meth:`~flyswatter.model.robot.SwatterRobot.peak_torque_ratio` on that sequence:
        at t_1..t_periods, each period's change of command as the acceleration.

        The compiled core (``CommandTorques``) bounds the torques over spans of
        periods by interval arithmetic on Pinocchio's RNEA (the span's smallest and
        largest configuration, velocity and acceleration of every joint) and runs the
        RNEA itself, best first, only on the spans whose bound is above the largest
        ratio found: the peak is the one of every period, to the last bit, and a NaN
        torque makes it NaN. The search stops at the first ratio found above ``above``
        (a check that refuses such a peak needs no more of it), which is then returned:
        one the commands reach, at most their peak.
        """
        ratio, _, _ = self._command_torques().peak(
            timeline, float(period), int(periods), int(contact), doubles(qd_hit), float(above)
        )
        return float(ratio)

    def peak_ratio(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> float:
        """:meth:`peak`'s ratio of the rows of q, qd, qdd, to the last bit, with fewer RNEAs.

        Found best first as :meth:`command_peak` finds it: spans of consecutive rows are
        bounded by interval arithmetic, and the RNEA runs only on the spans whose bound is
        above the largest ratio found so far. Rows next to one another (an episode's
        periods) make narrow spans and tight bounds; a NaN torque makes the ratio NaN.
        """
        ratio, _, _ = self._command_torques().peak_of(*self._rows(q, qd, qdd))
        return float(ratio)

    def _command_torques(self) -> Any:
        """The compiled branch and bound over spans of states (built on first use)."""
        if self._commands is None:
            self._commands = _compiled_core().CommandTorques(self._core)
        return self._commands
