"""Precise mode's hit states (flyswatter.planning.precise.hit_states): the plate on the
ball over pans and IK branches, with the five hit tasks' velocity."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import UR10
from flyswatter.model.robot import adjusted_jacobian
from flyswatter.planning.precise.hit_states import (
    HitPoses,
    hit_poses,
    hit_velocities,
)
from reference import hit_states as reference
from reference.ur_inverse import tip_orientations

PANS = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)


def test_minimax_finds_the_best_point_on_the_line(rng):
    """Where the L2 choice is infeasible, the refined α matches a dense scan of f(α),
    also for lines far outside the limit box (a reason's "least demanding hit")."""
    a = rng.normal(scale=2.0, size=(200, 6)) * np.repeat([1.0, 4.0], 100)[:, None]
    b = rng.normal(size=(200, 6))
    qd, ratio = reference.minimax_null_velocity(a, b, UR10.speed)
    alphas = np.linspace(-80.0, 80.0, 160001)
    for i in range(0, 200, 5):
        f = np.abs((a[i] + alphas[:, None] * b[i]) / UR10.speed).max(axis=1)
        assert (ratio[i] <= 1.0) == (f.min() <= 1.0 + 1e-6)
        if ratio[i] > 1.0:
            assert ratio[i] == pytest.approx(f.min(), abs=2e-3)
        assert np.allclose(qd[i], a[i] + b[i] * np.dot(qd[i] - a[i], b[i]) / np.dot(b[i], b[i]))


def test_tip_orientations_have_the_normal_as_x(rng):
    """Every pan rotation is a rotation whose x axis is the normal."""
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    for R in tip_orientations(n, PANS):
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R[:, 0], n)


def test_hit_states_put_the_tip_on_the_contact_with_the_task_velocity(robot):
    """Each hit state places the tip at the contact, normal along n, and moves it with
    v_tip and no tilt/roll rate (the five hit tasks), within the speed limits."""
    n = np.array([0.4, -0.6, 0.69])
    n /= np.linalg.norm(n)
    tip = np.array([0.5, 0.5, 0.5]) - 0.025 * n
    v = 1.7 * n
    poses = hit_poses(
        tip, n, np.zeros(6), np.array(UR10.position_lower), np.array(UR10.position_upper),
        PANS,
    )  # fmt: skip
    found = hit_velocities(poses, v, UR10.speed, least_demanding=True)
    feasible = found.take(found.speed_ratio <= 1.0)
    assert len(feasible) > 10
    for q, qd in zip(feasible.q, feasible.qd, strict=True):
        kin = robot.kinematics(q)
        assert np.allclose(kin.position, tip, atol=1e-9)
        assert np.allclose(kin.normal, n, atol=1e-9)
        J5 = adjusted_jacobian(kin.rotation, kin.J_tip)
        assert np.allclose(J5 @ qd, np.concatenate([v, [0.0, 0.0]]), atol=1e-7)
        assert np.all(np.abs(qd) <= UR10.speed + 1e-9)


def _random_poses(rng, n: int, contacts: int = 7) -> tuple[HitPoses, np.ndarray]:
    """n random configurations as hit poses (the tip's own orientation), of random contacts."""
    from flyswatter.model import ur_kinematics
    from flyswatter.model.geometry import T_TOOL0_TIP

    q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    tip = ur_kinematics.link_placements(q)["tool0"] @ T_TOOL0_TIP
    contact = rng.integers(0, contacts, size=n)
    poses = HitPoses(
        q, rng.uniform(0, 2 * np.pi, n), rng.integers(0, 8, n), tip[:, :3, :3], contact
    )
    velocities = rng.normal(scale=rng.uniform(0.3, 6.0, size=(contacts, 1)), size=(contacts, 3))
    return poses, velocities


@pytest.mark.parametrize("least_demanding", [False, True])
def test_the_compiled_hit_velocities_are_the_numpy_ones(rng, least_demanding):
    """On 12,000 random poses in batches, with tip velocities of every size, the compiled
    core finds the numpy reference's feasible poses exactly, and their velocities, ratios,
    null directions and spin intervals to 1e-12 (relative to 1 + the value). Elsewhere the
    poses are infeasible, many near a singularity, where two LU solves' roundings part by
    the matrix's condition: the least demanding velocities (which only a refusal's reason
    reports) to 1e-10. The batches with no feasible pose take the least demanding ones."""
    feasible_seen = infeasible_seen = 0
    for _ in range(60):
        poses, velocities = _random_poses(rng, 200)
        if rng.uniform() < 0.5:  # a batch of fast hits: few or none within the limits
            velocities = velocities * 6.0
        got = hit_velocities(poses, velocities, UR10.speed, least_demanding)
        want = reference.hit_velocities(poses, velocities, UR10.speed, least_demanding)
        assert np.array_equal(np.isinf(got.speed_ratio), np.isinf(want.speed_ratio))
        feasible = want.speed_ratio <= 1.0
        assert np.array_equal(got.speed_ratio <= 1.0, feasible)
        feasible_seen += int(np.count_nonzero(feasible))
        infeasible_seen += int(np.count_nonzero(~feasible))

        def close(a, b, tolerance):
            return np.all(np.abs(a - b) <= tolerance * (1.0 + np.abs(b)))

        assert close(got.qd[feasible], want.qd[feasible], 1e-12)
        assert close(got.speed_ratio[feasible], want.speed_ratio[feasible], 1e-12)
        assert close(got.null_range[feasible], want.null_range[feasible], 1e-12)
        assert close(got.null_direction[feasible], want.null_direction[feasible], 1e-12)
        assert close(got.qd, want.qd, 1e-10)
        finite = np.isfinite(want.speed_ratio)
        assert close(got.speed_ratio[finite], want.speed_ratio[finite], 1e-10)
        for name in ("q", "pan", "branch", "R_world_tip", "contact"):
            assert np.array_equal(getattr(got, name), getattr(want, name))
    assert feasible_seen > 300 and infeasible_seen > 1000  # both kinds, many times


def test_the_compiled_hit_velocities_of_an_exactly_singular_pose(rng):
    """A pose whose tasks' matrix is exactly singular (here an orientation whose two tilt
    and roll axes coincide, so that two rows are equal) makes the whole batch decide by
    |det|, as the numpy solve's LinAlgError did: the singular pose takes the identity's
    solution (its velocity the tip's, not well posed, infinitely demanding), and both
    give the same velocities for the others."""
    poses, velocities = _random_poses(rng, 50)
    R = poses.R_world_tip.copy()
    R[0, :, 2] = R[0, :, 1]
    poses = HitPoses(poses.q, poses.pan, poses.branch, R, poses.contact)
    got = hit_velocities(poses, velocities, UR10.speed, True)
    with np.errstate(invalid="ignore"):
        want = reference.hit_velocities(poses, velocities, UR10.speed, True)
    for found in (got, want):
        assert np.isinf(found.speed_ratio[0])
        assert np.array_equal(found.qd[0], np.r_[velocities[poses.contact[0]], np.zeros(3)])
    assert np.array_equal(np.isinf(got.speed_ratio), np.isinf(want.speed_ratio))
    assert np.all(np.abs(got.qd - want.qd) <= 1e-10 * (1.0 + np.abs(want.qd)))


def test_the_compiled_hit_velocities_refuse_arrays_of_the_wrong_shape():
    """The binding names the shape it expected: a ValueError, not a crash or a silent read."""
    from flyswatter.model import ur_kinematics
    from flyswatter.model.robot import TILT_ROLL_AXES
    from flyswatter.planning.precise.hit_states import NULL_PROBE, RANK_TOLERANCE

    chain = ur_kinematics.compiled_chain()
    q, R, v = np.zeros((3, 6)), np.tile(np.eye(3), (3, 1, 1)), np.zeros((3, 3))
    point, limit, probe = np.zeros(3), np.asarray(UR10.speed, float), NULL_PROBE[0].copy()

    def call(**changed):
        args = dict(q=q, R=R, v=v, point=point, limit=limit, probe=probe,
                    tilt_roll=TILT_ROLL_AXES, rank_tolerance=RANK_TOLERANCE,
                    least_demanding=False)  # fmt: skip
        args.update(changed)
        return chain.hit_velocities(**args)

    assert call()[0].shape == (3, 6)
    for changed, message in (
        ({"q": np.zeros((3, 5))}, "q must have shape"),
        ({"R": np.zeros((2, 3, 3))}, "R must have shape"),
        ({"v": np.zeros((3, 2))}, "v must have shape"),
        ({"point": np.zeros(4)}, "point must have shape"),
        ({"limit": np.zeros(5)}, "limit must have shape"),
        ({"probe": np.zeros((1, 6))}, "probe must have shape"),
        ({"tilt_roll": (1, 3)}, "tilt_roll axes"),
    ):
        with pytest.raises(ValueError, match=message):
            call(**changed)
