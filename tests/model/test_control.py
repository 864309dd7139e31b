"""The report's task-priority controller (flyswatter.model.control)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyswatter.config import SeedConfig
from flyswatter.model.control import (
    N_SHOULDER_JOINTS,
    RepulsionGains,
    TaskSet,
    TipTarget,
    nullspace_projector,
    orientation_error,
    repulsion_forces,
    repulsion_velocity,
    robust_inverse,
    task_priority_step,
    task_rows,
)
from flyswatter.model.robot import TipKinematics, adjusted_angular_velocity, adjusted_jacobian

SEED = SeedConfig()
GAMMA = SEED.singular_value_threshold  # 0.23, the report's γ
GAIN = SEED.task_gain  # 20, the report's λ
REPORT_GAINS = RepulsionGains(
    gain=SEED.repulsion_gain, decay=SEED.repulsion_decay, base_radius=0.25
)  # 0.1, 0.02 m
N_SAMPLES = 50
MATRIX_TOLERANCE = 1e-10
HYPOTHESIS_SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)
# A height [m] at which the report's ground forces, 0.1 exp(-h / 0.02), vanish
# (exp(-50) ~ 2e-22) next to the tip-base force 0.1 / d.
FAR_ABOVE_GROUND = 1.0
# Random arm configurations keep the elbow and tip this high [m]: below the ground
# the report's exponential forces grow like exp(|h| / 0.02), up to 1e26.
ABOVE_GROUND = 0.02


def random_orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random n x n orthogonal matrix (QR of a Gaussian matrix)."""
    Q, R = np.linalg.qr(rng.normal(size=(n, n)))
    return Q * np.sign(np.diag(R))


def matrix_with_singular_values(
    rng: np.random.Generator, singular_values: np.ndarray, n_columns: int = 6
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(J, U, V): J = U diag(s) V[:, :m]^T with random orthogonal U, V, J of shape (m, n)."""
    m = len(singular_values)
    U, V = random_orthogonal(rng, m), random_orthogonal(rng, n_columns)
    return (U * singular_values) @ V[:, :m].T, U, V


def well_conditioned(rng: np.random.Generator, m: int) -> np.ndarray:
    """An (m, 6) matrix whose singular values are all in [γ, 3]."""
    s = rng.uniform(GAMMA, 3.0, size=m)
    return matrix_with_singular_values(rng, s)[0]


def fake_kinematics(tip: np.ndarray, elbow: np.ndarray) -> TipKinematics:
    """TipKinematics with only the positions that the repulsion reads."""
    return TipKinematics(
        T_world_tip=pin.SE3(np.eye(3), np.asarray(tip, float)),
        J_tip=np.zeros((6, 6)),
        elbow_world=np.asarray(elbow, float),
        J_origin=np.zeros((6, 6)),
    )


def above_ground_configuration(robot, rng: np.random.Generator) -> np.ndarray:
    """A random q with the elbow and the tip above the ground (z > ABOVE_GROUND)."""
    while True:
        q = rng.uniform(-np.pi, np.pi, size=6)
        kin = robot.kinematics(q)
        if min(kin.elbow_world[2], kin.position[2]) > ABOVE_GROUND:
            return q


def regular_configuration(robot, rng: np.random.Generator, tasks: TaskSet) -> np.ndarray:
    """A random q above the ground whose task Jacobian has every singular value >= γ."""
    while True:
        q = above_ground_configuration(robot, rng)
        kin = robot.kinematics(q)
        J = kin.J_tip if tasks is TaskSet.FULL else adjusted_jacobian(kin.rotation, kin.J_tip)
        if np.linalg.svd(J, compute_uv=False).min() >= GAMMA:
            return q


def random_target(rng: np.random.Generator, kin: TipKinematics, offset: float) -> TipTarget:
    """A target near the current tip pose, with random desired velocities."""
    rotation = pin.exp3(offset * rng.normal(size=3)) @ kin.rotation
    return TipTarget(
        position=kin.position + offset * rng.normal(size=3),
        rotation=rotation,
        linear_velocity=rng.normal(size=3),
        angular_velocity=rng.normal(size=3),
    )


# --- robust inverse ------------------------------------------------------------------


@pytest.mark.parametrize("rows", [5, 6])
def test_robust_inverse_is_the_pseudo_inverse_above_gamma(rng, rows):
    """With every singular value >= γ, robust_inverse(J) = pinv(J)."""
    for _ in range(N_SAMPLES):
        J = well_conditioned(rng, rows)
        np.testing.assert_allclose(robust_inverse(J, GAMMA), np.linalg.pinv(J), atol=1e-12)


def test_robust_inverse_scales_small_singular_values_by_s_over_gamma_squared(rng):
    """Below γ a singular value s is inverted as s / γ² (above γ as 1 / s)."""
    for _ in range(N_SAMPLES):
        s = np.concatenate([rng.uniform(GAMMA, 3.0, size=3), rng.uniform(0.0, GAMMA, size=3)])
        J, U, V = matrix_with_singular_values(rng, s)
        s_inverse = np.where(s >= GAMMA, 1.0 / s, s / GAMMA**2)
        expected = (V[:, :6] * s_inverse) @ U.T
        np.testing.assert_allclose(robust_inverse(J, GAMMA), expected, atol=1e-10)


def test_robust_inverse_is_continuous_at_gamma(rng):
    """A singular value just below and just above γ gives inverses within 1e-6."""
    U, V = random_orthogonal(rng, 6), random_orthogonal(rng, 6)
    s = np.array([2.0, 1.5, 1.0, 0.8, 0.5, GAMMA])
    nudge = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1e-9])  # only the last one crosses γ
    below = robust_inverse((U * (s - nudge)) @ V.T, GAMMA)
    above = robust_inverse((U * (s + nudge)) @ V.T, GAMMA)
    np.testing.assert_allclose(below, above, atol=1e-6)


def test_robust_inverse_of_a_singular_matrix_is_finite_and_bounded(rng):
    """A rank-deficient J gets a finite inverse of norm <= 1 / γ (no blow-up)."""
    s = np.array([2.0, 1.0, 0.5, 0.1, 1e-12, 0.0])
    J = matrix_with_singular_values(rng, s)[0]
    J_inv = robust_inverse(J, GAMMA)
    assert np.all(np.isfinite(J_inv))
    assert np.linalg.norm(J_inv, 2) <= 1.0 / GAMMA + 1e-12


# --- null-space projector ------------------------------------------------------------


@pytest.mark.parametrize("rows", [5, 6])
def test_nullspace_projector_is_annihilated_by_a_well_conditioned_jacobian(rng, rows):
    """J N = 0 to 1e-10 when every singular value of J is >= γ."""
    for _ in range(N_SAMPLES):
        J = well_conditioned(rng, rows)
        N = nullspace_projector(J, robust_inverse(J, GAMMA))
        np.testing.assert_allclose(J @ N, 0.0, atol=MATRIX_TOLERANCE)


def test_nullspace_projector_keeps_null_space_velocities(rng):
    """N v = v for v in the null space of a well-conditioned 5 x 6 J."""
    for _ in range(N_SAMPLES):
        J = well_conditioned(rng, 5)
        v = np.linalg.svd(J)[2][-1] * rng.normal()  # J v = 0
        N = nullspace_projector(J, robust_inverse(J, GAMMA))
        np.testing.assert_allclose(N @ v, v, atol=MATRIX_TOLERANCE)


def test_nullspace_projector_leaks_s_times_one_minus_s2_over_gamma2_below_gamma(rng):
    """With targeted removal, J N = U diag(s (1 - s²/γ²)) V^T: only directions below γ leak."""
    for _ in range(N_SAMPLES):
        s = np.concatenate([rng.uniform(GAMMA, 3.0, size=3), rng.uniform(0.0, GAMMA, size=2)])
        J, U, V = matrix_with_singular_values(rng, s)
        N = nullspace_projector(J, robust_inverse(J, GAMMA))
        leak = np.where(s >= GAMMA, 0.0, s * (1.0 - s**2 / GAMMA**2))
        np.testing.assert_allclose(J @ N, (U * leak) @ V[:, :5].T, atol=MATRIX_TOLERANCE)


# --- task-priority step --------------------------------------------------------------


@pytest.mark.parametrize("rows", [5, 6])
def test_task_priority_step_achieves_the_primary_task(rng, rows):
    """J qd = x for a well-conditioned J, whatever the secondary velocity."""
    for _ in range(N_SAMPLES):
        J = well_conditioned(rng, rows)
        x, secondary = rng.normal(size=rows), 10.0 * rng.normal(size=6)
        qd = task_priority_step(J, x, secondary, GAMMA)
        np.testing.assert_allclose(J @ qd, x, atol=MATRIX_TOLERANCE)


def test_task_priority_step_secondary_acts_in_the_null_space_only(rng):
    """Changing the secondary velocity changes qd by a null-space motion of J."""
    for _ in range(N_SAMPLES):
        J = well_conditioned(rng, 5)
        x = rng.normal(size=5)
        without = task_priority_step(J, x, np.zeros(6), GAMMA)
        with_secondary = task_priority_step(J, x, rng.normal(size=6), GAMMA)
        np.testing.assert_allclose(J @ (with_secondary - without), 0.0, atol=MATRIX_TOLERANCE)
        np.testing.assert_allclose(without, np.linalg.pinv(J) @ x, atol=MATRIX_TOLERANCE)


def test_task_priority_step_passes_a_null_space_secondary_through(rng):
    """A secondary velocity in the null space of J is added to qd unchanged."""
    J = well_conditioned(rng, 5)
    x = rng.normal(size=5)
    v = np.linalg.svd(J)[2][-1]
    difference = task_priority_step(J, x, v, GAMMA) - task_priority_step(J, x, 0 * v, GAMMA)
    np.testing.assert_allclose(difference, v, atol=MATRIX_TOLERANCE)


@HYPOTHESIS_SETTINGS
@given(seed=st.integers(0, 2**32 - 1), rows=st.sampled_from([5, 6]))
def test_task_priority_step_primary_task_property(seed, rows):
    """For any well-conditioned J, x and secondary velocity, J qd = x."""
    rng = np.random.default_rng(seed)
    J = well_conditioned(rng, rows)
    x, secondary = rng.normal(size=rows), rng.normal(size=6)
    np.testing.assert_allclose(
        J @ task_priority_step(J, x, secondary, GAMMA), x, atol=MATRIX_TOLERANCE
    )


# --- task rows -----------------------------------------------------------------------


def test_orientation_error_is_sine_times_axis(rng):
    """e_o = sin(θ) r where θ r = log3(R_d R^T) (the world rotation to the target)."""
    for _ in range(N_SAMPLES):
        R = pin.exp3(rng.normal(size=3))
        rotation_vector = rng.normal(size=3)
        rotation_vector *= rng.uniform(0.0, 3.0) / np.linalg.norm(rotation_vector)
        R_desired = pin.exp3(rotation_vector) @ R
        theta = np.linalg.norm(rotation_vector)
        expected = np.sin(theta) * rotation_vector / theta
        np.testing.assert_allclose(orientation_error(R, R_desired), expected, atol=1e-12)


def test_full_task_rows_are_tip_jacobian_and_gained_errors(robot, rng):
    """FULL: J = J_tip and x = [v_d + λ e_p; ω_d + λ e_o]."""
    for _ in range(10):
        kin = robot.kinematics(rng.uniform(-np.pi, np.pi, size=6))
        target = random_target(rng, kin, offset=0.1)
        J, x = task_rows(TaskSet.FULL, kin, target, GAIN)
        np.testing.assert_array_equal(J, kin.J_tip)
        e_p = target.position - kin.position
        e_o = orientation_error(kin.rotation, target.rotation)
        np.testing.assert_allclose(x[:3], target.linear_velocity + GAIN * e_p, atol=1e-12)
        np.testing.assert_allclose(x[3:], target.angular_velocity + GAIN * e_o, atol=1e-12)


def test_hit_task_rows_are_adjusted_jacobian_and_tilt_roll_rates(robot, rng):
    """HIT: J is the 5-row adjusted Jacobian; x[3:] are the tilt/roll rows of R^T(ω_d + λ n×n_d)."""
    for _ in range(10):
        kin = robot.kinematics(rng.uniform(-np.pi, np.pi, size=6))
        target = random_target(rng, kin, offset=0.1)
        J, x = task_rows(TaskSet.HIT, kin, target, GAIN)
        assert J.shape == (5, 6)
        assert x.shape == (5,)
        np.testing.assert_allclose(J, adjusted_jacobian(kin.rotation, kin.J_tip), atol=0)
        e_p = target.position - kin.position
        n_error = np.cross(kin.normal, target.rotation[:, 0])
        omega = (kin.rotation.T @ (target.angular_velocity + GAIN * n_error))[[1, 2]]
        np.testing.assert_allclose(x[:3], target.linear_velocity + GAIN * e_p, atol=1e-12)
        np.testing.assert_allclose(x[3:], omega, atol=1e-12)


def test_hit_task_leaves_the_spin_about_the_normal_free(robot, rng):
    """A target turned about the plate normal only gives no HIT rotation task, a FULL one."""
    kin = robot.kinematics(rng.uniform(-np.pi, np.pi, size=6))
    spun = kin.rotation @ pin.utils.rotate("x", 0.5)  # same normal (tip +x)
    target = TipTarget(kin.position, spun, np.zeros(3), np.zeros(3))
    _, x_hit = task_rows(TaskSet.HIT, kin, target, GAIN)
    _, x_full = task_rows(TaskSet.FULL, kin, target, GAIN)
    np.testing.assert_allclose(x_hit, 0.0, atol=1e-12)
    assert np.linalg.norm(x_full[3:]) > 1.0


@pytest.mark.parametrize("tasks", [TaskSet.FULL, TaskSet.HIT])
def test_task_step_gives_the_tip_the_desired_task_velocity(robot, rng, tasks):
    """At a regular q, the step's qd moves the tip with x_task, despite the repulsion."""
    for _ in range(10):
        q = regular_configuration(robot, rng, tasks)
        kin = robot.kinematics(q)
        target = random_target(rng, kin, offset=0.05)
        J, x = task_rows(tasks, kin, target, GAIN)
        qd = task_priority_step(J, x, 10.0 * repulsion_velocity(kin, REPORT_GAINS), GAMMA)
        twist = kin.J_tip @ qd
        np.testing.assert_allclose(twist[:3], x[:3], atol=1e-9)
        angular = (
            twist[3:]
            if tasks is TaskSet.FULL
            else adjusted_angular_velocity(kin.rotation, twist[3:])
        )
        np.testing.assert_allclose(angular, x[3:], atol=1e-9)


def test_full_task_converges_to_a_static_target(robot, rng):
    """Integrating the FULL step for 0.5 s at 2 ms shrinks a nearby pose error 1000-fold."""
    q = regular_configuration(robot, rng, TaskSet.FULL)
    kin = robot.kinematics(q)
    target = random_target(rng, kin, offset=0.03)
    target = TipTarget(target.position, target.rotation, np.zeros(3), np.zeros(3))

    def pose_error(kin_: TipKinematics) -> float:
        e_p = target.position - kin_.position
        e_o = pin.log3(target.rotation @ kin_.rotation.T)
        return float(np.linalg.norm(np.concatenate([e_p, e_o])))

    initial = pose_error(kin)
    dt = 0.002  # [s]
    for _ in range(250):
        J, x = task_rows(TaskSet.FULL, kin, target, GAIN)
        q = q + dt * task_priority_step(J, x, np.zeros(6), GAMMA)
        kin = robot.kinematics(q)
    assert pose_error(kin) < 1e-3 * initial


# --- repulsion -----------------------------------------------------------------------


def test_ground_forces_push_up_with_the_report_magnitude(rng):
    """Elbow and tip ground forces are 0.1 exp(-h / 0.02) each, straight up."""
    no_base = RepulsionGains(REPORT_GAINS.gain, REPORT_GAINS.decay, 0.25, base_decay=1e-9)
    for _ in range(N_SAMPLES):
        tip = np.array([*rng.uniform(-1.0, 1.0, size=2), rng.uniform(0.0, 0.1)])
        tip[:2] += np.sign(tip[:2]) * 0.5  # well outside the base: no base force
        elbow = np.array([*rng.uniform(-1.0, 1.0, size=2), rng.uniform(0.0, 0.1)])
        force, _ = repulsion_forces(fake_kinematics(tip, elbow), no_base)
        expected_z = 0.1 * np.exp(-elbow[2] / 0.02) + 0.1 * np.exp(-tip[2] / 0.02)
        np.testing.assert_allclose(force, [0.0, 0.0, expected_z], atol=1e-15)


def test_ground_forces_grow_as_the_points_go_down():
    """Lowering the elbow from 0.1 m to 0 m raises the upward force by 0.1 (1 - e^-5)."""
    tip = np.array([0.8, 0.8, FAR_ABOVE_GROUND])
    high, _ = repulsion_forces(fake_kinematics(tip, [0.3, 0.3, 0.1]), REPORT_GAINS)
    low, _ = repulsion_forces(fake_kinematics(tip, [0.3, 0.3, 0.0]), REPORT_GAINS)
    np.testing.assert_allclose(low - high, [0.0, 0.0, 0.1 * (1 - np.exp(-5.0))], atol=1e-15)


def test_tip_base_force_pushes_the_tip_away_from_the_base(rng):
    """Far above the ground, every component is sign(tip_i) 0.1 / |tip|: away from the base."""
    for _ in range(N_SAMPLES):
        tip = np.array([*rng.uniform(-1.3, 1.3, size=2), rng.uniform(FAR_ABOVE_GROUND, 1.5)])
        elbow = np.array([0.0, 0.0, FAR_ABOVE_GROUND])
        force, _ = repulsion_forces(fake_kinematics(tip, elbow), REPORT_GAINS)
        distance = np.linalg.norm(tip)
        np.testing.assert_allclose(force, 0.1 / distance * np.sign(tip), atol=1e-15)
        assert np.dot(force, tip) > 0.0


def test_exponential_tip_base_force_is_the_gain_at_the_base_surface():
    """With base_decay, the per-axis magnitude is 0.1 exp(-(d - 0.25) / decay)."""
    gains = RepulsionGains(0.1, 0.02, base_radius=0.25, base_decay=0.05)
    elbow = np.array([0.0, 0.0, FAR_ABOVE_GROUND])
    for distance in (0.25, 0.35):
        tip = distance * np.array([0.0, 0.6, 0.8]) + [0.0, 0.0, FAR_ABOVE_GROUND]
        d = np.linalg.norm(tip)
        force, _ = repulsion_forces(fake_kinematics(tip, elbow), gains)
        expected = 0.1 * np.exp(-(d - 0.25) / 0.05) * np.array([0.0, 1.0, 1.0])
        np.testing.assert_allclose(force, expected, atol=1e-15)


def test_repulsion_moment_is_of_forces_at_elbow_and_tip(rng):
    """The moment about the origin is elbow × F_elbow + tip × (F_tip_ground + F_tip_base)."""
    for _ in range(N_SAMPLES):
        tip = np.array([*rng.uniform(-1.3, 1.3, size=2), rng.uniform(0.0, 0.1)])
        elbow = np.array([*rng.uniform(-1.0, 1.0, size=2), rng.uniform(0.0, 0.1)])
        _, moment = repulsion_forces(fake_kinematics(tip, elbow), REPORT_GAINS)
        f_elbow = np.array([0.0, 0.0, 0.1 * np.exp(-elbow[2] / 0.02)])
        f_tip = np.array([0.0, 0.0, 0.1 * np.exp(-tip[2] / 0.02)])
        f_tip = f_tip + 0.1 / np.linalg.norm(tip) * np.sign(tip)
        expected = np.cross(elbow, f_elbow) + np.cross(tip, f_tip)
        np.testing.assert_allclose(moment, expected, atol=1e-14)


def test_repulsion_velocity_is_the_joint_torque_of_the_forces(robot, rng):
    """Shoulder joints get J_elbow^T F_elbow + J_tip^T F_tip; the wrist gets zero."""
    for _ in range(20):
        q = above_ground_configuration(robot, rng)
        kin = robot.kinematics(q)
        J_elbow = pin.computeFrameJacobian(
            robot.model,
            robot.data,
            q,
            robot.elbow_frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )[:3]
        tip, elbow = kin.position, kin.elbow_world
        f_elbow = np.array([0.0, 0.0, 0.1 * np.exp(-elbow[2] / 0.02)])
        f_tip = np.array([0.0, 0.0, 0.1 * np.exp(-tip[2] / 0.02)])
        f_tip = f_tip + 0.1 / np.linalg.norm(tip) * np.sign(tip)
        torques = J_elbow.T @ f_elbow + kin.J_tip[:3].T @ f_tip
        qd = repulsion_velocity(kin, REPORT_GAINS)
        np.testing.assert_allclose(qd[:N_SHOULDER_JOINTS], torques[:N_SHOULDER_JOINTS], atol=1e-12)
        np.testing.assert_array_equal(qd[N_SHOULDER_JOINTS:], 0.0)
