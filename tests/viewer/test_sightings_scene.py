"""A sensor-planned fly's sightings in the 3-D scene (flyswatter.viewer.sightings): the true
path, the observations, the estimate with its bound and each planning call's aim, drawn
as time passes, in the scene and in the HTML replay; nothing for a hovering fly."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.result import EpisodeResult
from flyswatter.simulation.system import System
from helpers.flies import BASKET, constant

pytest.importorskip("viser", reason="the viewer extra (viser) is not installed")

from flyswatter.viewer import replay, sightings
from flyswatter.viewer.scene import SwatScene

FLOAT16_TOLERANCE = 2e-3  # [m]: viser sends point clouds as float16


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic", sensor=Sensor(), sensor_seed=0)


@pytest.fixture(scope="module")
def far_fly(system: System) -> EpisodeResult:
    """A fly that comes into reach late: many planning calls, several committed."""
    result = system.run(constant((1.5, 0.3, 0.6), (-0.3, 0.0, 0.0)))
    assert result.hit and result.sightings is not None and result.replans > 1
    return result


def _decode(data: bytes) -> tuple[list, list[bytes]]:
    """viser's recording: its messages (time, message) and its binary buffers (each at
    the next 8-byte boundary after the last)."""
    import msgspec
    import zstandard

    size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=size)
    length = int.from_bytes(inner[:8], "little")
    recording = msgspec.msgpack.decode(inner[8 : 8 + length])
    buffers, at = [], 8 + length
    for n in recording["binaryBufferLengths"]:
        at += -at % 8
        buffers.append(inner[at : at + n])
        at += n
    return recording["messages"], buffers


def _last(messages: list, buffers: list[bytes], name: str, kind: str) -> dict:
    """The props of the last ``kind`` message of node ``name``, its arrays decoded."""
    found = [m for _, m in messages if m.get("name") == name and m["type"] == kind]
    assert found, f"no {kind} of {name}"
    props = dict(found[-1].get("props", {}))
    for key, value in props.items():
        if isinstance(value, dict) and "__binary_index" in value:
            props[key] = np.frombuffer(buffers[value["__binary_index"]], dtype=value["dtype"])
    return props


def _position(messages: list, name: str) -> np.ndarray:
    moves = [m for _, m in messages if m.get("name") == name and m["type"] == "SetPositionMessage"]
    return np.array(moves[-1]["position"], float)


def _drawn(result: EpisodeResult, index: int) -> tuple[list, list[bytes]]:
    """What the scene sends for ``result``'s sightings and its frame at sample ``index``."""
    with replay._private_server() as server:
        scene = SwatScene(server)
        serializer = server.get_scene_serializer()
        scene.show_sightings(result.sightings, result.record)
        scene.show_frame(result.record, index)
        return _decode(serializer.serialize())


def test_the_true_path_runs_from_the_start_to_the_touch(far_fly: EpisodeResult):
    record = far_fly.record
    path = sightings.true_path(record)
    np.testing.assert_array_equal(path[0], record.ball_pos[0])
    np.testing.assert_array_equal(path[-1], record.ball_pos[record.contact_index])
    assert len(path) <= sightings.MAX_TRUE_PATH_POINTS + 1


def test_the_scene_draws_what_the_planning_saw_and_decided(far_fly: EpisodeResult):
    """At the end: the observations that arrived before the touch, every call's aim, the
    last committed aim inside its bound, and the estimate's path ending at that aim."""
    record, seen = far_fly.record, far_fly.sightings
    messages, buffers = _drawn(far_fly, len(record) - 1)
    touch = float(record.t[record.contact_index])
    true = _last(messages, buffers, sightings.TRUE_PATH_NODE, "LineSegmentsMessage")
    ends = true["points"].reshape(-1, 2, 3)
    np.testing.assert_allclose(ends[-1, 1], record.ball_pos[record.contact_index], atol=1e-6)
    dots = _last(messages, buffers, sightings.OBSERVATIONS_NODE, "PointCloudMessage")
    observed = seen.seen_by(touch).position
    np.testing.assert_allclose(dots["points"].reshape(-1, 3), observed, atol=FLOAT16_TOLERANCE)
    aims = _last(messages, buffers, sightings.AIMS_NODE, "PointCloudMessage")["points"]
    expected = [call.aim for call in seen.calls_by(touch) if call.aim is not None]
    np.testing.assert_allclose(aims.reshape(-1, 3), expected, atol=FLOAT16_TOLERANCE)
    committed = seen.committed
    assert committed is not None and committed.aim is not None
    np.testing.assert_allclose(_position(messages, sightings.COMMITTED_NODE), committed.aim)
    np.testing.assert_allclose(_position(messages, sightings.BOUND_NODE), committed.aim)
    bound = _last(messages, buffers, sightings.BOUND_NODE, "IcosphereMessage")
    assert bound["radius"] == pytest.approx(committed.bound)
    # the latest call is the committed one here; its path ends at its aim, in its tube
    assert seen.calls_by(touch)[-1] is committed
    path = _last(messages, buffers, sightings.ESTIMATE_NODE, "LineSegmentsMessage")["points"]
    np.testing.assert_allclose(path.reshape(-1, 2, 3)[-1, 1], committed.aim, atol=1e-6)
    tube = _last(messages, buffers, sightings.TUBE_NODE, "MeshMessage")["vertices"].reshape(-1, 3)
    # its last sphere is the bound's at the aim (the bound is the tube's worse end)
    last = tube[-len(trimesh.creation.icosphere(subdivisions=2).vertices) :]
    radii = np.linalg.norm(last - committed.aim, axis=1)
    assert radii == pytest.approx(committed.bound, abs=1e-6)  # float32 vertices about 1 m out


def test_the_drawing_follows_the_episodes_time(far_fly: EpisodeResult):
    """Before the first planning call only the observations so far are drawn; no aim."""
    record, seen = far_fly.record, far_fly.sightings
    first = seen.calls[0].time
    index = int(np.searchsorted(record.t, first) - 2)
    messages, buffers = _drawn(far_fly, index)
    names = {m.get("name") for _, m in messages}
    assert sightings.OBSERVATIONS_NODE in names and sightings.TRUE_PATH_NODE in names
    assert not names & {sightings.ESTIMATE_NODE, sightings.AIMS_NODE, sightings.COMMITTED_NODE}
    dots = _last(messages, buffers, sightings.OBSERVATIONS_NODE, "PointCloudMessage")
    assert len(dots["points"]) // 3 == len(seen.seen_by(float(record.t[index])).measured_at)


def test_the_planned_flight_starts_at_the_committed_aim(far_fly: EpisodeResult):
    """The replay's planned ball path leaves from where the plan met the ball on its
    prediction, not from the fly's start."""
    from flyswatter.flight.sightings import launch_point

    aim = far_fly.sightings.committed.aim
    np.testing.assert_array_equal(launch_point(far_fly.record.fly, far_fly.sightings), aim)
    flight = replay._planned_flight(far_fly)
    assert flight is not None
    np.testing.assert_allclose(flight[0], aim)
    assert flight[-1][2] == pytest.approx(far_fly.record.basket[2], abs=1e-9)
    np.testing.assert_array_equal(launch_point(far_fly.record.fly, None),
                                  far_fly.record.fly)  # fmt: skip


def test_the_html_replay_carries_the_sightings(far_fly: EpisodeResult, tmp_path: Path):
    path = tmp_path / "replay.html"
    replay.write_html(far_fly, path)
    html = path.read_text(encoding="utf-8")
    embedded = re.search(r'__VISER_EMBED_DATA__="([^"]+)"', html)
    assert embedded is not None
    messages, _ = _decode(base64.b64decode(embedded.group(1)))
    names = {m.get("name") for _, m in messages}
    assert set(sightings.NODES) <= names


def test_a_hovering_fly_draws_no_sightings(system: System):
    result = system.run(Scenario((0.6, 0.5, 0.6), BASKET))
    assert result.sightings is None
    with replay._private_server() as server:
        messages, _ = _decode(replay.record_episode(server, result).serialize())
    assert not any(str(m.get("name", "")).startswith(sightings.ROOT) for _, m in messages)


def test_clearing_the_episode_removes_the_sightings(far_fly: EpisodeResult):
    with replay._private_server() as server:
        scene = SwatScene(server)
        scene.show_sightings(far_fly.sightings, far_fly.record)
        scene.show_frame(far_fly.record, len(far_fly.record) - 1)
        serializer = server.get_scene_serializer()
        scene.clear_episode()
        messages, _ = _decode(serializer.serialize())
    removed = {m["name"] for _, m in messages if m["type"] == "RemoveSceneNodeMessage"}
    assert set(sightings.NODES) <= removed


def test_a_refused_fly_is_drawn_whole_without_a_true_path(system: System):
    """A fly no plan from the observations meets has a one-sample record: every
    observation and the last call's estimate are drawn at once, no aim, no true path."""
    result = system.run(constant((2.2, 0.0, 0.6), (0.4, 0.0, 0.0)))
    assert result.status == "unreachable" and result.sightings.committed is None
    messages, buffers = _drawn(result, 0)
    names = {m.get("name") for _, m in messages}
    assert {sightings.OBSERVATIONS_NODE, sightings.ESTIMATE_NODE} <= names
    assert not names & {sightings.TRUE_PATH_NODE, sightings.AIMS_NODE, sightings.COMMITTED_NODE}
    dots = _last(messages, buffers, sightings.OBSERVATIONS_NODE, "PointCloudMessage")
    assert len(dots["points"]) // 3 == len(result.sightings.observations.measured_at)
