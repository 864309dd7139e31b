"""Where precise mode chooses the launch velocity (flyswatter.planning.precise.launches)."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.errors import Refusal, UnreachableError
from flyswatter.model import ballistics
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.launches import launches

FACTORS = (0.7, 1.0, 1.4, 2.0)


def test_each_launch_lands_on_the_aim_point_at_its_flight_time():
    """The ball centre comes down to z = radius over the basket centre, at T."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), gravity=-9.81)
    t_star = ballistics.min_norm_flight_time(
        scenario.fly_position, scenario.aim_point, scenario.gravity
    )
    found = launches(scenario, FACTORS, max_flight_time=20.0)
    assert [s.flight_time for s in found] == pytest.approx([f * t_star for f in FACTORS])
    for s in found:
        end = ballistics.position_at(
            scenario.fly_position, s.launch_velocity, scenario.gravity, s.flight_time
        )
        np.testing.assert_allclose(end, [2.0, -2.0, WORLD.ball_radius], atol=1e-12)


def test_weak_gravity_flights_are_scaled_to_end_by_the_longest_flight():
    """Under -1e-4 m/s^2, T* runs to minutes: every time is scaled so the longest is 20 s."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), gravity=-1e-4)
    found = launches(scenario, FACTORS, max_flight_time=20.0)
    assert max(s.flight_time for s in found) == pytest.approx(20.0)
    ratios = [s.flight_time / found[0].flight_time for s in found]
    assert ratios == pytest.approx([f / FACTORS[0] for f in FACTORS])


def test_a_drop_is_left_out_and_only_drops_are_refused():
    """A basket right under the fly: at T* the ball just falls; that launch is dropped.
    With only that flight time tried, the scenario is refused as NO_THROW."""
    scenario = Scenario((0.5, 0.5, 0.5), (0.5, 0.5, 0.0), gravity=-9.81)
    found = launches(scenario, FACTORS, max_flight_time=20.0)
    assert len(found) == len(FACTORS) - 1
    assert all(s.speed > 1e-6 for s in found)
    with pytest.raises(UnreachableError) as refusal:
        launches(scenario, (1.0,), max_flight_time=20.0)
    assert refusal.value.kind is Refusal.NO_THROW
