"""Offline replays of an episode: one self-contained HTML file, or a ``.viser`` file.

Both are recordings made with viser's scene serializer: the scene is built in
a private viser server bound to 127.0.0.1 (on a free port, never shown to
anyone), every display frame of the episode is drawn, and a sleep of one
frame period is recorded between frames. The recording then becomes

* :func:`write_viser`: viser's own binary recording format (play it with
  viser's client, ``?playbackPath=...``);
* :func:`write_html`: viser's client build (one HTML file, its scripts and
  styles inlined) with the recording embedded as base64, so it plays from
  ``file://`` with no server and no network.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import viser

from flyswatter.atomic import atomic_write
from flyswatter.errors import FlyswatterError
from flyswatter.flight.sightings import launch_point
from flyswatter.model.ballistics import BallisticSolution, time_to_height
from flyswatter.simulation.result import EpisodeResult
from flyswatter.viewer.playback import (
    DISPLAY_RATE,
    frame_indices,
    outcome_caption,
    predicted_path,
)
from flyswatter.viewer.scene import SwatScene

LOOPBACK = "127.0.0.1"
ANY_FREE_PORT = 0
END_HOLD = 1.5  # [s]: the last frame stays on screen this long before the replay loops


class ReplayError(FlyswatterError):
    """A replay cannot be written (no record, or the file cannot be written)."""


@contextlib.contextmanager
def _private_server() -> Iterator[viser.ViserServer]:
    """A quiet viser server on the loopback interface, stopped on exit.

    viser prints a banner with its URL to stdout when it starts and a line
    when it stops; both are dropped here, so that ``flyswatter swat --json
    --html ...`` keeps one JSON object on stdout.
    """
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=LOOPBACK, port=ANY_FREE_PORT, verbose=False)
        try:
            yield server
        finally:
            server.stop()


def _planned_flight(result: EpisodeResult) -> np.ndarray | None:
    """The plan's predicted ball path, or None when the episode had no plan."""
    if result.planned_launch_velocity is None or result.record is None:
        return None
    record = result.record
    # The plan's flight time is not in the result; the flight ends where the
    # ball reaches the basket's height (z = 0), which is what the plan aimed at.
    velocity = np.asarray(result.planned_launch_velocity, float)
    start = launch_point(record.fly, result.sightings)
    flight_time = time_to_height(start, velocity, result.gravity, float(record.basket[2]))
    return predicted_path(start, BallisticSolution(flight_time, velocity), result.gravity)


def record_episode(server: viser.ViserServer, result: EpisodeResult, rate: float = DISPLAY_RATE):
    """Draw ``result`` in ``server`` frame by frame, recording it.

    Args:
        server: an empty viser server.
        result: the episode, with its record.
        rate: display frames per second [Hz] of the recording.

    Returns:
        viser's ``StateSerializer`` holding the recording (not yet serialized).
    """
    record = result.record
    if record is None or len(record) == 0:
        raise ReplayError("the episode has no record to replay")
    scene = SwatScene(server)
    scene.place_basket(record.basket)
    scene.set_camera(record.fly, record.basket)
    scene.show_predicted_path(_planned_flight(result))
    scene.show_sightings(result.sightings, record)
    scene.show_caption(f"{result.mode} mode: {outcome_caption(result)}", record.basket)
    _, indices = frame_indices(record, speed=1.0, rate=rate)
    scene.show_frame(record, int(indices[0]))
    serializer = server.get_scene_serializer()
    for index in indices[1:]:
        serializer.insert_sleep(1.0 / rate)
        scene.show_frame(record, int(index))
    serializer.insert_sleep(END_HOLD)
    return serializer


def _write(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (an earlier file kept until then)."""
    try:
        with atomic_write(path, "wb") as stream:
            stream.write(data)
    except OSError as exc:
        raise ReplayError(f"cannot write the replay to {path}: {exc.strerror}") from exc


def write_viser(result: EpisodeResult, path: str | Path) -> None:
    """Write the episode in viser's recording format (``.viser``).

    Args:
        result: the episode, with its record.
        path: the file to write.

    Raises:
        ReplayError: no record, or the file cannot be written.
    """
    with _private_server() as server:
        data = record_episode(server, result).serialize()
    _write(path, data)


def write_html(result: EpisodeResult, path: str | Path) -> None:
    """Write one self-contained HTML file that replays the episode from ``file://``.

    The file holds viser's whole client (scripts, styles, the default
    environment map) and the recording; it needs no server and no network.

    Args:
        result: the episode, with its record.
        path: the file to write.

    Raises:
        ReplayError: no record, or the file cannot be written.
    """
    with _private_server() as server:
        html = record_episode(server, result).as_html()
    _write(path, html.encode("utf-8"))
