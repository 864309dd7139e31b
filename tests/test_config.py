"""Precise mode's configuration: each group configures the part it names."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flyswatter.config import (
    UR10,
    LimitsConfig,
    MarginsConfig,
    PreciseConfig,
    RunUpConfig,
    SearchConfig,
    TrackingConfig,
)
from flyswatter.safety.promise import Promise
from flyswatter.simulation.system import System


def test_config_groups_are_frozen():
    """A configuration cannot be changed in place, nor can its groups."""
    config = PreciseConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.coarse = config.fine  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.margins.ground = 0.0  # type: ignore[misc]


def test_searches_are_built_from_the_coarse_and_fine_groups():
    """The planner's two searches are the configured coarse and fine ones, in that order."""
    coarse = SearchConfig((1.0,), pan_samples=4, max_candidates_checked=5)
    fine = SearchConfig((0.5, 2.0), pan_samples=8, max_candidates_checked=9)
    planner = System("precise", config=PreciseConfig(coarse=coarse, fine=fine)).planner
    first, last = planner.searches
    assert (first.flight_time_factors, len(first.pans), first.max_checks) == ((1.0,), 4, 5)
    assert (last.flight_time_factors, len(last.pans), last.max_checks) == ((0.5, 2.0), 8, 9)
    assert last.pre_hit and not first.pre_hit


def test_limits_group_sets_the_planning_bounds():
    """Ruckig's bounds are the UR10's speeds times the margin and the configured box."""
    limits = LimitsConfig(speed_margin=0.5, max_acceleration=(7.0,) * 6, max_jerk=(70.0,) * 6)
    planner = System("precise", config=PreciseConfig(limits=limits)).planner
    np.testing.assert_allclose(planner.limits.velocity, 0.5 * UR10.speed)
    np.testing.assert_allclose(planner.limits.acceleration, 7.0)
    np.testing.assert_allclose(planner.limits.jerk, 70.0)


def test_switches_turn_the_optional_stages_on_and_off():
    """torque_timing and run_up_search decide whether retiming and run-ups exist."""
    plain = System("precise", config=PreciseConfig(torque_timing=False)).planner
    assert plain.retiming is None and plain.run_ups is None
    config = PreciseConfig(run_up_search=True, run_ups=RunUpConfig(hits=2))
    searching = System("precise", config=config).planner
    assert searching.retiming is not None
    assert searching.run_ups is not None and searching.run_ups.hits == 2


def test_promise_keeps_the_margins_group():
    """An accepted plan promises the configured margins."""
    margins = MarginsConfig(ground=0.02, base=0.03, self_distance=0.04, waiting_ball=0.05)
    assert Promise.of(PreciseConfig(margins=margins)) == Promise(0.02, 0.03, 0.04, 0.05)


def test_controller_tracks_with_the_tracking_group():
    """The precise controller's gains are the tracking group's."""
    tracking = TrackingConfig(task_gain=7.0, singular_value_threshold=0.2)
    controller = System("precise", config=PreciseConfig(tracking=tracking)).controller
    assert (controller.task_gain, controller.singular_value_threshold) == (7.0, 0.2)
