"""The compiled tracking step (flyswatter.controllers.tracking) against the Python step it
replaced (tests/reference/tracking.py) on random states and reference rows of both modes:
bit for bit near a singularity, where both take the SVD's step, and equal to 1e-12
elsewhere, where the core takes the pseudo-inverse's step from a Cholesky factor; and its
errors."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.controllers.precise import PreciseController
from flyswatter.controllers.seed import SeedController
from flyswatter.model.control import TaskSet, TipTarget, repulsion_velocity, task_rows
from helpers.episodes import assert_close_episodes
from reference import tracking as reference

SAMPLES = 10_000  # random (state, reference row) pairs per mode
Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])
TOLERANCE = 1e-12  # of the step's scale (_conditioning): the two ways' rounding
# the core's Cholesky step needs the smallest singular value above gamma by this much
# (tracking.cpp's kAboveThreshold on its square); a sample within BAND of it may take either
ABOVE = np.sqrt(1.0 + 1e-6)
BAND = 1e-9


@pytest.fixture
def rng():
    return np.random.default_rng(47)


def _row(
    controller, rng
) -> tuple[np.ndarray, TaskSet, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A random state and reference row: the reference near the state (tracking) or anywhere,
    at speeds up to beyond the limits, in either task set."""
    q_d = Q + rng.uniform(-1.5, 1.5, 6)
    q = q_d + rng.normal(size=6) * rng.choice([0.0, 1e-6, 1e-3, 0.1, 1.0])
    qd_d = rng.normal(size=6) * rng.choice([0.01, 0.5, 2.0]) * UR10.speed
    kin = controller.robot.kinematics(q_d)
    twist = kin.J_tip @ qd_d
    tasks = TaskSet.HIT if rng.random() < 0.5 else TaskSet.FULL
    rotation = np.ascontiguousarray(kin.rotation)
    return q, tasks, qd_d, kin.position.copy(), rotation, twist


def _conditioning(controller, row) -> tuple[float, float]:
    """(the task Jacobian's smallest singular value, the step's scale) at the row's state.

    The scale bounds the sizes the step is computed from: the reference velocity, the
    null-space repulsion (huge for a tip far below the ground) and the task error through
    the pseudo-inverse. Two ways of computing the step differ by rounding of that size.
    """
    q, tasks, qd_d, position, rotation, twist = row
    kin = controller.robot.kinematics(q)
    target = TipTarget(position, rotation, twist[:3], twist[3:])
    J, x = task_rows(tasks, kin, target, controller.task_gain)
    smallest = float(np.linalg.svd(J, compute_uv=False)[-1])
    secondary = repulsion_velocity(kin, controller.repulsion)
    sizes = np.abs(np.concatenate([qd_d, secondary, x / max(smallest, 1e-300)]))
    return smallest, 1.0 + float(np.max(sizes))


def _assert_step(controller, row) -> bool:
    """The compiled step against the Python one, and the way the core took (its count of SVD
    steps): the SVD's step, bit for bit, for a smallest singular value below the core's
    margin above gamma; the Cholesky factor's, to 1e-12 of the step's scale, above it; either
    within BAND of the margin. True where the SVD's step was taken."""
    tracking = controller.tracking
    before = tracking.svd_steps
    qd = tracking.command(*row)
    took_svd = tracking.svd_steps == before + 1
    assert tracking.svd_steps in (before, before + 1)
    expected = reference.command(controller, *row)
    smallest, scale = _conditioning(controller, row)
    margin = controller.singular_value_threshold * ABOVE
    if smallest < margin * (1.0 - BAND):
        assert took_svd, smallest
    elif smallest > margin * (1.0 + BAND):
        assert not took_svd, smallest
    if took_svd:
        np.testing.assert_array_equal(qd, expected)  # the Python step's very operations
    else:
        np.testing.assert_allclose(qd, expected, rtol=0.0, atol=TOLERANCE * scale)
    return took_svd


@pytest.mark.parametrize("mode", [SeedController, PreciseController])
def test_the_compiled_step_equals_the_python_step(robot, rng, mode):
    """Bit for bit where the SVD's step is taken (a singular value below gamma or just above
    it), to 1e-12 of the step's scale elsewhere; both kinds of state are drawn."""
    controller = mode(robot)
    limited = exact = 0
    for _ in range(SAMPLES):
        row = _row(controller, rng)
        exact += _assert_step(controller, row)
        limited += bool(np.any(np.abs(controller.tracking.command(*row)) == UR10.speed))
    assert SAMPLES // 100 < exact < SAMPLES - SAMPLES // 100  # both steps were taken
    if mode is PreciseController:  # the limiter's branch was taken too
        assert limited > SAMPLES // 20


WRIST, ELBOW = 4, 2  # the joints whose angle 0 is a singularity of the 6 and the 5 tasks


def _turned_row(robot, joint: int, angle: float, tasks: TaskSet):
    """A state on the path from Q that turns one joint to ``angle`` (the wrist's and the
    elbow's 0 are singular: the wrist's for the 6 tasks, the stretched arm's for the 5)."""
    q = Q.copy()
    q[joint] = angle
    kin = robot.kinematics(Q)
    rotation = np.ascontiguousarray(kin.rotation)
    return (q, tasks, np.zeros(6), kin.position + 0.01, rotation, np.full(6, 0.1))


def test_the_step_changes_kind_where_the_margin_is_crossed(robot):
    """Along the wrist's path out of its singularity the smallest singular value rises
    through gamma: the core takes the SVD's step below the margin and the Cholesky
    factor's above it, and each is the Python step's (bit for bit, to 1e-12)."""
    controller = PreciseController(robot)
    kinds = [
        _assert_step(controller, _turned_row(robot, WRIST, wrist, TaskSet.FULL))
        for wrist in np.linspace(0.0, 0.6, 2001)
    ]
    assert kinds[0] and not kinds[-1]  # the SVD's at the singularity, Cholesky's far from it
    assert 10 < sum(kinds) < len(kinds) - 10


@pytest.mark.parametrize("mode", [SeedController, PreciseController])
@pytest.mark.parametrize("tasks", [TaskSet.FULL, TaskSet.HIT])
def test_the_switch_is_at_the_margin(robot, mode, tasks):
    """States whose smallest singular value is placed (by bisection on the wrist for the 6
    tasks, the elbow for the 5) a relative 1e-7 on either side of gamma and of the margin
    above it: the SVD's step up to just below the margin, the Cholesky factor's just above."""
    controller = mode(robot)
    gamma = controller.singular_value_threshold
    joint = WRIST if tasks == TaskSet.FULL else ELBOW

    def smallest(angle: float) -> float:
        return _conditioning(controller, _turned_row(robot, joint, angle, tasks))[0]

    grid = np.linspace(-1.2, 1.2, 2401)
    values = [smallest(w) for w in grid]
    for target, svd in (
        (gamma * (1 - 1e-7), True),
        (gamma * (1 + 1e-7), True),  # above gamma, below the margin: not proven above it
        (gamma * ABOVE * (1 - 1e-7), True),
        (gamma * ABOVE * (1 + 1e-7), False),
    ):
        # the first bracket of the target on the grid, then bisection on the joint's angle:
        # `below` keeps the end under the target, `above` the other
        k = next(
            i for i in range(len(grid) - 1) if (values[i] < target) != (values[i + 1] < target)
        )
        below, above = (grid[k], grid[k + 1]) if values[k] < target else (grid[k + 1], grid[k])
        for _ in range(100):
            middle = 0.5 * (below + above)
            if smallest(middle) < target:
                below = middle
            else:
                above = middle
        angle = below if svd else above  # just below the target, or just above it
        assert abs(smallest(angle) / target - 1.0) < 1e-8
        assert _assert_step(controller, _turned_row(robot, joint, angle, tasks)) is svd


def test_a_singular_arm_is_stepped_as_the_python_step_steps_it(robot):
    """The wrist singular (targeted removal of small singular values), and the arm stretched:
    the SVD's step, bit for bit."""
    controller = PreciseController(robot)
    for q in (np.array([0.3, -1.2, 1.5, -0.8, 0.0, 0.2]), np.array([0.0, -np.pi / 2, 0, 0, 0, 0])):
        kin = robot.kinematics(q)
        rotation = np.ascontiguousarray(kin.rotation)
        row = (q, TaskSet.FULL, np.zeros(6), kin.position + 0.01, rotation, np.full(6, 0.1))
        assert _conditioning(controller, row)[0] < controller.singular_value_threshold
        np.testing.assert_array_equal(
            controller.tracking.command(*row), reference.command(controller, *row)
        )


def test_a_nan_state_fails_as_the_python_step_fails(robot):
    """NaN joints: LAPACK's SVD fails in both, with NumPy's error."""
    controller = PreciseController(robot)
    q = Q.copy()
    q[2] = np.nan
    kin = robot.kinematics(Q)
    row = (
        q,
        TaskSet.FULL,
        np.zeros(6),
        kin.position,
        np.ascontiguousarray(kin.rotation),
        np.zeros(6),
    )
    with pytest.raises(np.linalg.LinAlgError):
        reference.command(controller, *row)
    with pytest.raises(np.linalg.LinAlgError):
        controller.tracking.command(*row)


@pytest.mark.parametrize(
    "which, value",
    [(0, np.zeros(5)), (2, np.zeros(7)), (3, np.zeros(2)), (4, np.zeros((3, 2))), (5, np.zeros(3))],
)
def test_wrong_shapes_are_refused(robot, which, value):
    controller = PreciseController(robot)
    kin = robot.kinematics(Q)
    row = [
        Q,
        TaskSet.FULL,
        np.zeros(6),
        kin.position,
        np.ascontiguousarray(kin.rotation),
        np.zeros(6),
    ]
    row[which] = value
    with pytest.raises(ValueError):
        controller.tracking.command(*row)


def test_a_task_count_other_than_5_or_6_is_refused(robot):
    controller = PreciseController(robot)
    kin = robot.kinematics(Q)
    with pytest.raises(ValueError):
        controller.tracking._core.command(
            Q, 4, np.zeros(6), kin.position, np.ascontiguousarray(kin.rotation), np.zeros(6)
        )


class _PythonStep:
    """The Python step in the compiled step's place (its ``command``)."""

    def __init__(self, controller) -> None:
        self.controller = controller

    def command(self, q, tasks, qd_d, position, rotation, twist) -> np.ndarray:
        return reference.command(self.controller, q, tasks, qd_d, position, rotation, twist)


def _episodes():
    """A seeded handful of random scenarios (precise) and two of the report's (both modes)."""
    from flyswatter.evaluation.generators import random_scenarios, report_specs

    report = [spec.scenario() for spec in report_specs()[:2]]
    drawn = [spec.scenario() for spec in random_scenarios(3, seed=11)]
    return [("precise", s) for s in drawn + report] + [("seed", s) for s in report]


def test_whole_episodes_are_recorded_the_same_with_either_step():
    """Kinematic episodes run with the compiled step and with the Python one: the same
    records, sample for sample, to rounding, and the same results."""
    from flyswatter.simulation.system import System

    systems = {mode: System(mode, physics="kinematic") for mode in ("precise", "seed")}
    for mode, scenario in _episodes():
        system = systems[mode]
        planned = system.plan(scenario)
        compiled = system.run(scenario, planned)
        system.controller.__dict__["tracking"] = _PythonStep(system.controller)
        try:
            python = system.run(scenario, planned)
        finally:
            del system.controller.__dict__["tracking"]
        assert_close_episodes(compiled, python)
