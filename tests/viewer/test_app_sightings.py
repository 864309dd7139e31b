"""The live viewer with a moving fly (flyswatter.viewer.app): the panel's fly motion and
velocity, the fly planned from the sensor, and its sightings drawn; a hover unchanged."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer extra (viser) is not installed")

from flyswatter.viewer.app import DEFAULT_VELOCITY, ViewerApp
from flyswatter.viewer.server import start
from flyswatter.viewer.settings import Settings

EPISODE_TIMEOUT = 90.0  # [s] for a swat in the app to finish
FAST_PLAYBACK = 3.0  # episode seconds per wall second


@pytest.fixture(scope="module")
def app():
    server, viewer = start(port=0)
    yield viewer
    server.stop()


def test_a_hover_is_planned_without_a_sensor():
    settings = Settings((0.6, 0.5, 0.6), (2.0, -2.0, 0.0), "precise", -9.81, "transfer", 1.0)
    assert settings.sensor() is None and settings.scenario().motion is None
    moving = Settings((0.6, 0.5, 0.6), (2.0, -2.0, 0.0), "precise", -9.81, "transfer", 1.0,
                      fly_motion="constant", fly_velocity=(0.0, -0.3, 0.0))  # fmt: skip
    assert moving.sensor() is not None and moving.scenario().fly_motion == "constant"


def test_a_moving_fly_is_swatted_from_the_sensor_and_its_sightings_drawn(app: ViewerApp):
    app.reset()
    assert app.motion_input.value == "hover" and app.velocity_input.disabled
    app.mode_input.value = "precise"
    app.motion_input.value = "constant"
    assert not app.velocity_input.disabled
    assert np.allclose(app.velocity_input.value, DEFAULT_VELOCITY)
    app.speed_input.value = FAST_PLAYBACK
    app.swat()
    assert app.wait(EPISODE_TIMEOUT)
    result = app.last_result
    assert result is not None and result.fly_motion == "constant", app.status.content
    assert result.sightings is not None and result.replans is not None
    assert app.scene.sightings.sightings is result.sightings
    assert app.status.content.startswith("**Status:")
    app.reset()
    assert app.motion_input.value == "hover" and app.velocity_input.disabled
    assert app.scene.sightings.sightings is None


def test_a_velocity_the_motion_refuses_is_explained_in_the_panel(app: ViewerApp):
    app.reset()
    app.motion_input.value = "constant"
    app.velocity_input.value = (float("nan"), 0.0, 0.0)
    assert "Cannot swat" in app.status.content
    app.reset()
