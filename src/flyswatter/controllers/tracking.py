"""One control period's command in the compiled core (``cpp/tracking.cpp``).

The tracking controller's step -- the tip's kinematics and Jacobians, the task
rows and their error terms, the null-space repulsion, the task-priority
step, the feed-forward and the speed limiter
(:mod:`flyswatter.model.control`, :class:`~flyswatter.controllers.base.Controller`)
-- runs every control period, and in Python most of its time went to the
calls, not the arithmetic. :class:`CompiledTracking` makes the whole step one
call.

The C++ repeats the Python step's operations in their order: Pinocchio's
kinematics on a model built from the Python model's numbers, the scalar
arithmetic as written, and for the matrix products the very BLAS routines
NumPy calls (SciPy's ``dgemv`` and ``dgemm``, handed over as their function
pointers, with the layouts NumPy gives them). The task-priority step is the
Python step's SVD (LAPACK's ``dgesvd``, by the same means) only where it
matters: when a singular value of the task Jacobian J is below the threshold
gamma or near it, whose targeted removal needs the SVD. Everywhere else (the
arm away from its singularities: 94 % of the periods of the report's and 30
random precise episodes, about three quarters of seed mode's, whose gamma is
the report's larger 0.23) every singular value is above gamma, the step is
the pseudo-inverse's,
J^T (J J^T)^-1 (x - J qd_secondary) + qd_secondary, and the core computes it
from a Cholesky factor of J J^T, for a fraction of the SVD's cost; it
takes that way only where a Cholesky factor of J J^T - gamma^2 (1 + 1e-6) I
proves the smallest singular value above gamma. The tests compare the two
steps bit for bit where the SVD is taken and to 1e-12 of the step's scale
elsewhere, and whole episodes to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cython_blas, cython_lapack

from flyswatter.model.control import RepulsionGains, TaskSet
from flyswatter.model.dynamics import _compiled_core, model_numbers
from flyswatter.model.robot import SwatterRobot


def _placement(M) -> np.ndarray:
    """(12,) a pin.SE3: the rotation row by row, then the translation."""
    return np.concatenate([np.asarray(M.rotation).ravel(), np.asarray(M.translation)])


class CompiledTracking:
    """The command of one control period, computed in the compiled core.

    Args:
        robot: the arm (its model, tip and elbow frames are copied once).
        task_gain, gamma: lambda [1/s] and the singular-value threshold.
        repulsion: the null-space repulsion's gains.
        feedforward: command the reference velocity plus the task step's correction.
        speed_limit: (6,) [rad/s] the limiter's, or None for no limiter.
    """

    def __init__(
        self,
        robot: SwatterRobot,
        task_gain: float,
        gamma: float,
        repulsion: RepulsionGains,
        feedforward: bool,
        speed_limit: np.ndarray | None,
    ) -> None:
        numbers = model_numbers(robot.model)
        tip = robot.model.frames[robot.tip_frame_id]
        elbow = robot.model.frames[robot.elbow_frame_id]
        limit = np.zeros(0) if speed_limit is None else np.asarray(speed_limit, float)
        base_decay = math.nan if repulsion.base_decay is None else float(repulsion.base_decay)
        self._core = _compiled_core().TrackingStep(
            parents=numbers["parents"],
            joint_types=numbers["joint_types"],
            axes=numbers["axes"],
            placements=numbers["placements"],
            tip_joint=int(tip.parentJoint),
            tip=_placement(tip.placement),
            elbow_joint=int(elbow.parentJoint),
            elbow=_placement(elbow.placement),
            task_gain=float(task_gain),
            gamma=float(gamma),
            repulsion_gain=float(repulsion.gain),
            repulsion_decay=float(repulsion.decay),
            base_radius=float(repulsion.base_radius),
            base_decay=base_decay,
            feedforward=bool(feedforward),
            speed_limit=np.ascontiguousarray(limit),
            dgemv=cython_blas.__pyx_capi__["dgemv"],
            dgemm=cython_blas.__pyx_capi__["dgemm"],
            dgesvd=cython_lapack.__pyx_capi__["dgesvd"],
        )

    def command(
        self,
        q: np.ndarray,
        tasks: TaskSet,
        qd_d: np.ndarray,
        position: np.ndarray,
        rotation: np.ndarray,
        twist: np.ndarray,
    ) -> np.ndarray:
        """qd [rad/s] for the period from q toward the reference (a tip target and qd_d).

        Raises:
            numpy.linalg.LinAlgError: the SVD did not converge (a NaN), as NumPy's would.
        """
        q, qd_d = np.asarray(q, dtype=float), np.asarray(qd_d, dtype=float)
        info, qd = self._core.command(q, int(tasks), qd_d, position, rotation, twist)
        if info != 0:
            raise np.linalg.LinAlgError(f"SVD did not converge (dgesvd info {info})")
        return qd

    @property
    def svd_steps(self) -> int:
        """How many commands took the SVD's step (a singular value below gamma or near it)."""
        return int(self._core.svd_steps)
