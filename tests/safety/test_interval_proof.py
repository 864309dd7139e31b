"""Conservative advancement (flyswatter.safety.interval_proof): clearances proven over whole
intervals of a planned motion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from flyswatter.model import ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP, plate_ball_distance
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.trajectories.ruckig_motion import time_optimal, time_optimal_stop
from helpers.motions import assert_proof_brackets_the_plate_distance, rest_to_rest

Q = np.array([0.3, -1.2, 1.5, -0.8, 1.2, 0.2])


@pytest.fixture(scope="module")
def planner() -> PrecisePlanner:
    """Its checker (the proof, the bodies, the clearances) and limits."""
    return PrecisePlanner()


@pytest.mark.parametrize("seed", range(4))
def test_interval_proof_agrees_with_dense_sampling(planner, seed):
    """On random motions past a fixed point, the proof of "the plate stays farther than
    m from it" fails whenever a 0.1 ms sampling finds it nearer (the proof cannot miss),
    and succeeds with 1 mm to spare."""
    rng = np.random.default_rng(seed)
    checker, limits = planner.checker, planner.limits
    q0 = Q + rng.uniform(-0.3, 0.3, 6)
    q1 = q0 + rng.uniform(-1.0, 1.0, 6)
    motion = rest_to_rest(limits, q0, q1, q0)
    timeline = Timeline(motion)
    k = int(rng.integers(len(np.arange(0.0, timeline.end, 1e-4))))
    assert_proof_brackets_the_plate_distance(checker, timeline, k)


def test_timeline_holds_the_start_pose_after_the_return(planner):
    """After the return the arm rests where it ended, with zero velocity."""
    motion = rest_to_rest(planner.limits, Q, Q + 0.2, Q)
    timeline = Timeline(motion)
    q, qd = timeline.state(np.array([timeline.end + 0.5, timeline.end + 3.0]))
    np.testing.assert_allclose(q, np.repeat(Q[None], 2, axis=0), atol=1e-9)
    assert not np.any(qd)


# --- adversarial soundness: the fewest samples, rest-to-rest and at full speed ----------
#
# A proof may refuse a safe motion, never accept an unsafe one. Each motion is handed to
# it with two or three samples only, and its verdict is compared with the clearance
# evaluated every 0.1 ms: with the margin just above that dense minimum (an unsafe
# motion) it must refuse; with the margin below, it may go either way. (Any exact value
# at a sample bounds the true minimum from above, so a sparser dense sampling is still a
# fair test, only a less sharp one.)

DENSE_STEP = 1e-4  # [s]
SELF_STRIDE = 10  # dense steps between exact self-distances (coal's GJK, every 1 ms)
GROUND_DOWN = Q + np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])  # the plate 8 cm in the ground


def _motion(limits, rng: np.random.Generator, full_speed: bool) -> Motion:
    """An out-and-back: rest, a hit state (at rest, or with every joint at 60-95% of its
    speed limit), the brake, back to the start."""
    q0 = Q + rng.uniform(-0.3, 0.3, 6)
    q_hit = q0 + rng.uniform(-1.0, 1.0, 6)
    speed = np.asarray(limits.velocity) * rng.uniform(0.6, 0.95, 6) * rng.choice([-1, 1], 6)
    qd_hit = speed if full_speed else np.zeros(6)
    zero = np.zeros(6)
    brake = time_optimal_stop(q_hit, qd_hit, limits)
    q_stop = brake.at_time(brake.duration)[0]
    return Motion(
        time_optimal(q0, zero, q_hit, qd_hit, limits),
        brake,
        time_optimal(q_stop, zero, q0, zero, limits),
    )


def _sample_times(timeline: Timeline, rng: np.random.Generator, count: int, ends: bool):
    """``count`` sample times: the motion's ends (and the contact), or random instants."""
    if ends:
        times = [0.0, timeline.contact, timeline.end][:: 2 if count == 2 else 1]
    else:
        times = np.sort(rng.uniform(0.0, timeline.end, count))
    return np.asarray(times, float)


def _dense(timeline: Timeline, times: np.ndarray) -> dict[str, np.ndarray]:
    """The link placements every DENSE_STEP over the samples' span."""
    dense = np.append(np.arange(times[0], times[-1], DENSE_STEP), times[-1])
    return ur_kinematics.link_placements(timeline.state(dense)[0])


def _moving_ground_columns(monitor) -> list[int]:
    """The ground objects whose height a motion changes (the shoulder turns in place)."""
    return [k for k, name in enumerate(monitor.ground_names) if name != "shoulder_link_0"]


def _dense_self_minimum(bodies, placements: np.ndarray) -> float:
    """The exact smallest hull distance over every pair and placement (branch and bound
    on the capsules, which never exceed it)."""
    capsules = bodies.capsule_distances(placements)
    best = np.inf
    for flat in np.argsort(capsules, axis=None):
        n, p = np.unravel_index(flat, capsules.shape)
        if capsules[n, p] >= best:
            break
        best = min(best, bodies.pair_distance(placements[n], int(p)))
    return best


def _verdict(checker, kind: str, timeline: Timeline, times: np.ndarray, margin_offset: float):
    """(the proof's verdict, the dense minimum, the margin) for one clearance of the check."""
    bodies, monitor = checker.bodies, checker.monitor
    samples = Samples.of(timeline, times, bodies)
    links = _dense(timeline, times)
    columns = None
    if kind == "ground":
        clearance = checker._ground()
        columns = _moving_ground_columns(monitor)
        true_min = float(monitor.ground_heights(links)[:, columns].min())
    elif kind == "base":
        clearance = checker._base()
        true_min = float(monitor.base_clearances(links).min())
    elif kind == "self":
        clearance, _ = checker._self(samples)
        every = {name: T[::SELF_STRIDE] for name, T in links.items()}
        true_min = _dense_self_minimum(bodies, bodies.placements(every))
    else:  # the waiting ball 6 cm off the plate's face at the span's middle
        tip = ur_kinematics.forward_kinematics(timeline.state([times.mean()])[0])[0] @ T_TOOL0_TIP
        fly = tip[:3, 3] + 0.06 * tip[:3, 0]
        clearance, columns = checker._waiting_ball(fly, 0.0), [checker.plate]
        tips = links["tool0"] @ T_TOOL0_TIP
        true_min = float(plate_ball_distance(fly, tips[:, :3, :3], tips[:, :3, 3]).min())
    margin = true_min + margin_offset
    clearance = dataclasses.replace(clearance, margin=margin)
    return checker.proof.prove(timeline, clearance, samples, columns=columns), true_min, margin


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(["ground", "base", "self", "plate"]),
    full_speed=st.booleans(),
    count=st.sampled_from([2, 3]),
    ends=st.booleans(),
    margin_offset=st.floats(-3e-3, 3e-3),
)
def test_a_proof_from_the_fewest_samples_never_accepts_an_unsafe_motion(
    planner, seed, kind, full_speed, count, ends, margin_offset
):
    """Given two or three samples of a motion (at rest or at full speed), a clearance proof
    that accepts it is right: the 0.1 ms minimum of that clearance is above the margin."""
    rng = np.random.default_rng(seed)
    timeline = Timeline(_motion(planner.limits, rng, full_speed))
    times = _sample_times(timeline, rng, count, ends)
    failure, true_min, margin = _verdict(planner.checker, kind, timeline, times, margin_offset)
    event("accepted" if failure is None else "refused")
    if failure is None:
        assert true_min >= margin, (kind, true_min, margin)
    else:
        assert times[0] <= failure <= times[-1]


@pytest.mark.parametrize("kind", ["ground", "base", "self", "plate"])
@pytest.mark.parametrize("full_speed", [False, True])
def test_a_proof_from_its_two_end_samples_refuses_just_above_the_minimum(planner, kind, full_speed):
    """Two samples, the motion's ends: the proof of each clearance refuses a margin 0.1 mm
    above the 0.1 ms minimum, and proves one 3 mm below it."""
    rng = np.random.default_rng(7)
    timeline = Timeline(_motion(planner.limits, rng, full_speed))
    times = np.array([0.0, timeline.end])
    assert _verdict(planner.checker, kind, timeline, times, 1e-4)[0] is not None
    assert _verdict(planner.checker, kind, timeline, times, -3e-3)[0] is None


def test_ground_proof_from_two_resting_samples_refuses_a_dip_into_the_ground(planner):
    """Out and back, 8 cm into the ground and out, handed to the ground proof as its two
    resting ends (every moving object 5 cm clear there): refused, at the dip."""
    checker = planner.checker
    motion = rest_to_rest(planner.limits, Q, GROUND_DOWN, Q)
    timeline = Timeline(motion)
    samples = Samples.of(timeline, np.array([0.0, timeline.end]), checker.bodies)
    ground, columns = checker._ground(), _moving_ground_columns(checker.monitor)
    assert ground.gaps(samples)[:, columns].min() > 0.05
    failure = checker.proof.prove(timeline, ground, samples, columns=columns)
    assert failure is not None
    assert abs(failure - timeline.contact) < 0.1
