"""The bag's markers of a sensor-planned fly (flyswatter.export.markers): the sightings topic
read back with rosbags -- the true path, the observations, each call's estimate and aim, the
committed aim in its bound -- and no such topic for a hovering fly."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.flight.sensor import Sensor
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.system import System
from helpers.flies import BASKET, constant

rosbag2 = pytest.importorskip("rosbags.rosbag2")
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from flyswatter.export.markers import SIGHTINGS_NAMESPACES  # noqa: E402
from flyswatter.export.rosbag import write_bag  # noqa: E402

TOPIC = "/flyswatter/sightings"


def _read(mcap):
    """(connections by topic, [(stamp [ns], message)] by topic) of the bag."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with rosbag2.Reader(mcap.parent) as reader:
        connections = {c.topic: c for c in reader.connections}
        for connection, stamp, raw in reader.messages():
            message = store.deserialize_cdr(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append((stamp, message))
    return connections, out


def _xyz(points) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in points]).reshape(-1, 3)


def _at(marker) -> np.ndarray:
    p = marker.pose.position
    return np.array([p.x, p.y, p.z])


@pytest.fixture(scope="module")
def system() -> System:
    return System("precise", "kinematic", sensor=Sensor(), sensor_seed=0)


@pytest.fixture(scope="module")
def bag(system: System, tmp_path_factory):
    """A far fly's bag: many planning calls, several committed."""
    scenario = constant((1.5, 0.3, 0.6), (-0.3, 0.0, 0.0))
    planned = system.plan(scenario)
    result = system.run(scenario, planned)
    assert result.hit and result.replans > 1
    path = write_bag(result, planned.plan, tmp_path_factory.mktemp("bag") / "far.mcap")
    return result, path


def test_the_bag_carries_the_sightings_as_markers(bag):
    result, path = bag
    record, seen = result.record, result.sightings
    connections, messages = _read(path)
    assert connections[TOPIC].msgtype == "visualization_msgs/msg/MarkerArray"
    arrays = messages[TOPIC]
    touch = float(record.t[record.contact_index])
    calls = seen.calls_by(touch)
    assert len(arrays) == len(calls) + 2  # the true path, each call, the last observations
    stamps = [stamp for stamp, _ in arrays]
    assert stamps == sorted(stamps)
    namespaces = {m.ns for _, array in arrays for m in array.markers}
    assert namespaces == set(SIGHTINGS_NAMESPACES)
    # t = 0: the fly's true path until the touch
    (stamp, first) = arrays[0]
    (truth,) = first.markers
    assert stamp == 0 and truth.ns == "true path"
    np.testing.assert_allclose(_xyz(truth.points), record.ball_pos[: record.contact_index + 1])
    # each call at its time: the observations arrived by then, its estimate ending at its aim
    for (stamp, array), call in zip(arrays[1:-1], calls, strict=True):
        assert stamp == round(call.time * 1e9)
        by = {(m.ns, m.id): m for m in array.markers}
        np.testing.assert_allclose(_xyz(by["observations", 0].points),
                                   seen.seen_by(call.time).position)  # fmt: skip
        path_points = _xyz(by["estimate", 0].points)
        np.testing.assert_allclose(
            path_points[0], call.predicted(np.array([call.estimate_time]))[0]
        )
        if call.aim is not None:
            np.testing.assert_allclose(path_points[-1], call.aim)
            assert ("aim", calls.index(call)) in by
        if call.committed:
            np.testing.assert_allclose(_at(by["committed aim", 0]), call.aim)
            assert by["bound", 0].scale.x == pytest.approx(2 * call.bound)
    # at the touch, every observation that had arrived
    (stamp, last) = arrays[-1]
    assert stamp == round(touch * 1e9)
    np.testing.assert_allclose(_xyz(last.markers[0].points), seen.seen_by(touch).position)
    # offered transient-local, deep enough that a late subscriber receives every array
    (qos,) = connections[TOPIC].ext.offered_qos_profiles
    assert qos.durability.name == "TRANSIENT_LOCAL" and qos.depth == len(arrays)


def test_the_last_committed_aim_is_the_executed_plans(bag):
    """Of the committed aims the bag shows, the last is the plan the episode ran."""
    result, path = bag
    _, messages = _read(path)
    committed = [m for _, array in messages[TOPIC] for m in array.markers
                 if m.ns == "committed aim"]  # fmt: skip
    assert len(committed) == result.replans
    np.testing.assert_allclose(_at(committed[-1]), result.sightings.committed.aim)


def test_a_hovering_fly_has_no_sightings_topic(system: System, tmp_path):
    scenario = Scenario((0.6, 0.5, 0.6), BASKET)
    planned = system.plan(scenario)
    result = system.run(scenario, planned)
    connections, _ = _read(write_bag(result, planned.plan, tmp_path / "hover.mcap"))
    assert TOPIC not in connections and "/flyswatter/markers" in connections


def test_swat_record_mcap_of_a_moving_fly_writes_the_sightings(tmp_path, capsys):
    """`flyswatter swat --fly-motion constant ... --record run.mcap`: the bag has the topic."""
    from flyswatter.cli import main

    args = ["swat", "--fly", "0.6", "0.5", "0.6", "--basket", "2", "-2", "0",
            "--fly-motion", "constant", "--fly-velocity", "0", "-0.3", "0"]  # fmt: skip
    assert main([*args, "--record", str(tmp_path / "run.mcap")]) == 0
    capsys.readouterr()
    connections, messages = _read(tmp_path / "run" / "run.mcap")
    assert connections[TOPIC].msgtype == "visualization_msgs/msg/MarkerArray"
    assert {m.ns for _, array in messages[TOPIC] for m in array.markers} == set(
        SIGHTINGS_NAMESPACES
    )


def test_a_refused_fly_shows_every_call_and_no_true_path(system: System, tmp_path):
    """A fly no plan from the observations meets: its record is one sample, so no true
    path; every planning call, none committed, and the last observations at the last call."""
    scenario = constant((2.2, 0.0, 0.6), (0.4, 0.0, 0.0))  # beyond the reach, flying away
    result = system.run(scenario)
    assert result.status == "unreachable" and result.sightings.calls
    calls = result.sightings.calls
    _, messages = _read(write_bag(result, None, tmp_path / "refused.mcap"))
    arrays = messages[TOPIC]
    assert len(arrays) == len(calls) + 1
    namespaces = {m.ns for _, array in arrays for m in array.markers}
    assert namespaces == {"observations", "estimate"}
    stamp, last = arrays[-1]
    assert stamp == round(calls[-1].time * 1e9)
    np.testing.assert_allclose(_xyz(last.markers[0].points),
                               result.sightings.seen_by(calls[-1].time).position)  # fmt: skip
