"""The fly's motions (flyswatter.flight.motions): hover, constant and toss against their
closed forms, every motion reproducible for a seed, bad inputs refused in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.flight.base import DEFAULT_VOLUME, Volume
from flyswatter.flight.levy import LevyFlight
from flyswatter.flight.motions import (
    MOTION_KINDS,
    ConstantVelocity,
    Hover,
    Toss,
    make_motion,
)
from flyswatter.model import ballistics
from flyswatter.model.scenario import MAX_FLY_VELOCITY

N_CASES = 200
TOLERANCE = 1e-12  # [m, m/s]: closed-form arithmetic only


def random_start(rng: np.random.Generator) -> np.ndarray:
    """A fly inside the default volume [m]."""
    return rng.uniform(DEFAULT_VOLUME.low, DEFAULT_VOLUME.high)


def test_hover_stays_at_its_start_with_zero_velocity(rng):
    """hover is today's fly: its start position and a zero velocity, at any times, in the
    shapes the interface promises ((3,) for a time, (N, 3) for N times)."""
    start = random_start(rng)
    motion = make_motion("hover", start)
    assert isinstance(motion, Hover)
    times = rng.uniform(0.0, 100.0, size=50)
    position, velocity = motion.state(times)
    assert position.shape == velocity.shape == (50, 3)
    assert np.array_equal(position, np.broadcast_to(start, (50, 3)))
    assert not velocity.any()
    assert motion.position(3.0).shape == (3,)
    assert np.array_equal(motion.position(3.0), start)


def test_constant_velocity_is_a_straight_line_until_it_lands(rng):
    """constant: start + v t while the ball is above the ground; a downward fly lands at
    the ball's radius at t = (z0 - r) / -vz and rests there, velocity zero."""
    for _ in range(N_CASES):
        start, velocity = random_start(rng), rng.uniform(-2.0, 2.0, size=3)
        motion = make_motion("constant", start, velocity=velocity)
        assert isinstance(motion, ConstantVelocity)
        landing = (start[2] - WORLD.ball_radius) / -velocity[2] if velocity[2] < 0 else np.inf
        assert motion.ground_time == pytest.approx(landing, rel=1e-15)
        times = rng.uniform(0.0, min(landing, 10.0), size=20)
        position, v = motion.state(times)
        np.testing.assert_allclose(position, start + np.outer(times, velocity), atol=TOLERANCE)
        np.testing.assert_array_equal(v, np.broadcast_to(velocity, (20, 3)))
        if np.isfinite(landing):
            after = motion.state(landing + rng.uniform(0.0, 5.0, size=5))
            assert np.allclose(after[0][:, 2], WORLD.ball_radius, atol=TOLERANCE)
            assert not after[1].any()


def test_toss_is_the_closed_form_ballistic_until_it_lands(rng):
    """toss: start + v0 t + g t^2 / 2 (written out here, and model.ballistics' own
    position_at and velocity_at) before it lands; after model.ballistics' time to the
    ball's radius it rests at that landing point."""
    for _ in range(N_CASES):
        start, v0 = random_start(rng), rng.uniform(-3.0, 3.0, size=3)
        gravity = -rng.uniform(0.5, 9.81)
        motion = make_motion("toss", start, velocity=v0, gravity=gravity)
        assert isinstance(motion, Toss)
        landing = ballistics.time_to_height(start, v0, gravity, WORLD.ball_radius)
        assert motion.ground_time == landing
        times = rng.uniform(0.0, landing, size=20)
        g = np.array([0.0, 0.0, gravity])
        position, velocity = motion.state(times)
        expected = start + np.outer(times, v0) + 0.5 * np.outer(times**2, g)
        np.testing.assert_allclose(position, expected, atol=TOLERANCE)
        np.testing.assert_allclose(velocity, v0 + np.outer(times, g), atol=TOLERANCE)
        np.testing.assert_array_equal(position, ballistics.position_at(start, v0, gravity, times))
        rest, still = motion.state(landing + rng.uniform(0.0, 5.0, size=5))
        assert np.allclose(rest[:, 2], WORLD.ball_radius, atol=1e-9)
        assert not still.any()


@pytest.mark.parametrize("kind", MOTION_KINDS)
def test_every_motion_is_reproducible_for_its_seed(kind, rng):
    """The same kind, start, values and seed give the same path, bit for bit, whatever
    times are asked first (a levy flight is built piece by piece as far as it is asked)."""
    start = random_start(rng)
    values = {
        "hover": {},
        "constant": {"velocity": [0.3, -0.2, 0.1]},
        "levy": {"speed": 1.0, "seed": 7},
        "toss": {"velocity": [-1.0, 0.5, 2.0], "gravity": -9.81},
    }[kind]
    times = np.sort(rng.uniform(0.0, 5.0, size=200))
    first = make_motion(kind, start, **values)
    again = make_motion(kind, start, **values)
    late_first = make_motion(kind, start, **values)
    late_first.state(7.5)  # built past the times below before they are asked
    for other in (again, late_first):
        for a, b in zip(first.state(times), other.state(times), strict=True):
            np.testing.assert_array_equal(a, b)
    if kind == "levy":
        different = make_motion(kind, start, speed=1.0, seed=8)
        assert not np.array_equal(first.position(times), different.position(times))


BAD_INPUTS = [
    ({"kind": "spiral"}, "unknown"),
    ({"kind": "hover", "velocity": [0.1, 0.0, 0.0]}, "moving motion"),
    ({"kind": "levy", "velocity": [0.1, 0.0, 0.0]}, "moving motion"),
    ({"kind": "constant", "speed": 1.0, "velocity": [0.1, 0.0, 0.0]}, "levy"),
    ({"kind": "hover", "speed": 1.0}, "levy"),
    ({"kind": "constant"}, "needs a fly velocity"),
    ({"kind": "toss"}, "needs a fly velocity"),
    ({"kind": "constant", "velocity": [np.nan, 0.0, 0.0]}, "non-finite"),
    ({"kind": "toss", "velocity": [0.0, np.inf, 0.0]}, "non-finite"),
    ({"kind": "constant", "velocity": [1.0, 2.0]}, "three numbers"),
    ({"kind": "toss", "velocity": "fast"}, "three numbers"),
    ({"kind": "constant", "velocity": [1e300, 0.0, 0.0]}, r"too fast: .* within \+-1000 m/s"),
    ({"kind": "toss", "velocity": [0.0, 0.0, -1e300]}, r"too fast: .* within \+-1000 m/s"),
    ({"kind": "toss", "velocity": [1.0, 0.0, 1.0], "gravity": 9.81}, "negative"),
    ({"kind": "toss", "velocity": [1.0, 0.0, 1.0], "gravity": np.nan}, "negative"),
    ({"kind": "levy", "speed": -1.0}, "positive"),
    ({"kind": "levy", "speed": 0.0}, "positive"),
    ({"kind": "levy", "speed": np.nan}, "finite"),
    ({"kind": "levy", "speed": 20.0}, "needs a volume"),
    ({"kind": "hover", "start": [0.9, 0.0, 0.01]}, "into the ground"),
    ({"kind": "hover", "start": [0.9, np.nan, 0.5]}, "non-finite"),
    ({"kind": "levy", "start": [3.0, 0.0, 0.8]}, "outside its volume"),
]


@pytest.mark.parametrize(("inputs", "says"), BAD_INPUTS)
def test_bad_inputs_are_refused_in_one_line(inputs, says):
    """A value the motion does not take, or misses, or a NaN, or a speed the volume has no
    room for: the project's InvalidScenarioError, one line saying what is wrong."""
    values = dict(inputs)
    kind, start = values.pop("kind"), values.pop("start", [0.9, 0.0, 0.8])
    with pytest.raises(InvalidScenarioError, match=says) as raised:
        make_motion(kind, start, **values)
    assert "\n" not in str(raised.value)


@pytest.mark.parametrize("kind", ["constant", "toss"])
def test_the_fly_velocity_bound_is_pinned_on_both_sides(kind):
    """A component of exactly MAX_FLY_VELOCITY is taken, one float beyond it is refused."""
    fast = make_motion(kind, [0.9, 0.0, 0.8], velocity=[MAX_FLY_VELOCITY, -MAX_FLY_VELOCITY, 0])
    assert np.array_equal(fast.initial_velocity, [1e3, -1e3, 0.0])
    beyond = math.nextafter(MAX_FLY_VELOCITY, math.inf)
    with pytest.raises(InvalidScenarioError, match="is too fast"):
        make_motion(kind, [0.9, 0.0, 0.8], velocity=[0.0, 0.0, -beyond])


@pytest.mark.parametrize("times", [-0.1, [0.0, np.nan], np.inf])
@pytest.mark.parametrize("kind", MOTION_KINDS)
def test_times_before_the_start_or_not_finite_are_refused(kind, times):
    """A motion starts at t = 0: a negative, NaN or infinite time is refused in one line."""
    velocity = None if kind in ("hover", "levy") else [0.1, 0.0, 0.5]
    motion = make_motion(kind, [0.9, 0.0, 0.8], velocity=velocity)
    with pytest.raises(InvalidScenarioError) as raised:
        motion.state(times)
    assert "\n" not in str(raised.value)


@pytest.mark.parametrize(
    ("low", "high", "says"),
    [
        ((0.0, 0.0, 0.5), (1.0, 1.0, 0.5), "empty"),
        ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), "below the ball's radius"),
        ((0.0, np.nan, 0.5), (1.0, 1.0, 1.0), "non-finite"),
    ],
)
def test_a_volume_must_be_a_box_above_the_ground(low, high, says):
    """A volume with a side of no length, a bottom in the ground or a NaN corner is refused."""
    with pytest.raises(InvalidScenarioError, match=says):
        Volume(low, high)


def test_a_levy_fly_is_built_with_its_volume():
    """make_motion hands the volume to the levy flight, which keeps to it."""
    volume = Volume((0.0, -1.0, 0.5), (2.0, 1.0, 2.0))
    motion = make_motion("levy", [1.0, 0.0, 1.0], speed=0.3, seed=1, volume=volume)
    assert isinstance(motion, LevyFlight)
    assert motion.volume is volume
    assert volume.contains(motion.position(np.linspace(0.0, 20.0, 2001))).all()
