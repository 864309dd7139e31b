"""The episode's ROS 2 bag, read back with rosbags and with mcap, against the npz record."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.cli import main
from flyswatter.config import JOINT_NAMES
from flyswatter.model.scenario import Scenario

rosbag2 = pytest.importorskip("rosbags.rosbag2")
mcap_reader = pytest.importorskip("mcap.reader")
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from flyswatter.export.rosbag import write_bag  # noqa: E402

LATCHED = ("/robot_description", "/tf_static", "/flyswatter/markers", "/flyswatter/plan")


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    from flyswatter.simulation.system import System

    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    system = System("precise")
    planned = system.plan(scenario)
    result = system.run(scenario, planned)
    path = write_bag(result, planned.plan, tmp_path_factory.mktemp("bag") / "swing.mcap")
    return result, planned.plan, path


def _messages(folder):
    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with rosbag2.Reader(folder) as reader:
        connections = {c.topic: c for c in reader.connections}
        for connection, stamp, raw in reader.messages():
            message = store.deserialize_cdr(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append((stamp, message))
    return connections, out


def _samples(record):
    """Every sample of the record (this episode's times are all distinct)."""
    assert np.all(np.diff(record.t) > 0)
    return np.arange(len(record.t))


def _se3(transform):
    t, r = transform.translation, transform.rotation
    rotation = pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix()
    return pin.SE3(rotation, np.array([t.x, t.y, t.z]))


def test_rosbags_reads_every_topic_as_the_record_has_it(episode):
    result, plan, path = episode
    record = result.record
    connections, messages = _messages(path.parent)
    assert set(messages) == {"/joint_states", "/tf", *LATCHED}
    samples = _samples(record)
    states = messages["/joint_states"]
    assert len(states) == len(samples) == len(messages["/tf"])
    for (stamp, state), k in zip(states, samples, strict=True):
        assert stamp == round(record.t[k] * 1e9)
        assert state.header.stamp.sec * 10**9 + state.header.stamp.nanosec == stamp
        assert list(state.name) == list(JOINT_NAMES)
        np.testing.assert_array_equal(state.position, record.q[k])
        np.testing.assert_array_equal(state.velocity, record.qd[k])
    # the TF tree, static and moving, composes to the simulator's tip, and holds the ball
    static = {t.child_frame_id: t for t in messages["/tf_static"][0][1].transforms}
    parents: dict[str, tuple[str, pin.SE3]] = {
        child: (t.header.frame_id, _se3(t.transform)) for child, t in static.items()
    }
    for (_, tf), k in list(zip(messages["/tf"], samples, strict=True))[
        :: max(1, len(samples) // 40)
    ]:
        frames = dict(parents)
        frames.update({t.child_frame_id: (t.header.frame_id, _se3(t.transform))
                       for t in tf.transforms})  # fmt: skip
        pose, frame = pin.SE3.Identity(), "swatter_tip"
        while frame != "world":
            parent, placement = frames[frame]
            pose, frame = placement * pose, parent
        np.testing.assert_allclose(pose.translation, record.tip_pos[k], atol=1e-9)
        np.testing.assert_allclose(pose.rotation, record.tip_rot[k], atol=1e-9)
        ball = frames["ball"]
        assert ball[0] == "world"
        np.testing.assert_allclose(ball[1].translation, record.ball_pos[k], atol=1e-12)
    description = messages["/robot_description"][0][1].data
    assert description.startswith("<?xml") and "swatter_tip" in description
    # the plan, one point a period, its last point the plan's end
    trajectory = messages["/flyswatter/plan"][0][1]
    assert list(trajectory.joint_names) == list(JOINT_NAMES)
    last = trajectory.points[-1]
    assert last.time_from_start.sec + last.time_from_start.nanosec * 1e-9 >= plan.motion.duration
    np.testing.assert_allclose(last.positions, plan.motion.at_time(plan.motion.duration)[1])
    # markers: the scene at t = 0, the contact point at the first touch
    (t0, scene), (t1, touch) = messages["/flyswatter/markers"]
    assert t0 == 0 and {m.ns for m in scene.markers} == {"basket", "ball", "planned ball path"}
    assert t1 == round(record.t[record.contact_index] * 1e9)
    np.testing.assert_allclose(
        [touch.markers[0].pose.position.x, touch.markers[0].pose.position.y,
         touch.markers[0].pose.position.z], record.ball_pos[record.contact_index])  # fmt: skip
    # the latched topics are offered transient-local, the streams volatile
    for topic, connection in connections.items():
        (qos,) = connection.ext.offered_qos_profiles
        assert qos.durability.name == ("TRANSIENT_LOCAL" if topic in LATCHED else "VOLATILE")
        assert qos.reliability.name == "RELIABLE"


def test_mcap_reads_the_file_with_its_definitions(episode):
    result, _, path = episode
    with open(path, "rb") as stream:
        reader = mcap_reader.make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        channels = {c.id: c for c in summary.channels.values()}
        schemas = summary.schemas
        counts = {
            channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()
        }
    assert counts["/joint_states"] == len(_samples(result.record))
    assert counts["/robot_description"] == counts["/tf_static"] == 1
    for channel in channels.values():
        assert channel.message_encoding == "cdr"
        schema = schemas[channel.schema_id]
        assert schema.encoding == "ros2msg" and len(schema.data) > 0
        assert "offered_qos_profiles" in channel.metadata
    joint_state = next(s for s in schemas.values() if s.name == "sensor_msgs/msg/JointState")
    assert b"float64[] position" in joint_state.data


def test_the_bag_ends_where_the_record_does(episode):
    """mcap-ros2-support reads the off-grid samples too: the first touch (its ball and
    its joints), and last the landing, at the record's last time, the ball at its radius."""
    reader = pytest.importorskip("mcap_ros2.reader")
    result, _, path = episode
    record = result.record
    ticks = record.t / record.dt
    off_grid = np.flatnonzero(np.abs(ticks - np.round(ticks)) > 1e-6)
    assert record.contact_index in off_grid and len(record.t) - 1 in off_grid
    states, balls = {}, {}
    for message in reader.read_ros2_messages(str(path), topics=["/joint_states", "/tf"]):
        ros = message.ros_msg
        if message.channel.topic == "/joint_states":
            states[message.log_time_ns] = np.array(ros.position)
        else:
            (ball,) = [t.transform for t in ros.transforms if t.child_frame_id == "ball"]
            at = ball.translation
            balls[message.log_time_ns] = np.array([at.x, at.y, at.z])
    for k in off_grid:
        stamp = round(record.t[k] * 1e9)
        np.testing.assert_array_equal(states[stamp], record.q[k])
        np.testing.assert_array_equal(balls[stamp], record.ball_pos[k])
    last = max(balls)
    assert last == max(states) == round(record.t[-1] * 1e9)
    assert balls[last][2] == pytest.approx(record.ball_radius, abs=1e-9)


def test_metadata_is_humbles(episode):
    """rosbag2 version 5, as Humble writes it: the QoS profiles one YAML string of
    integer enums each, no fields Humble does not know."""
    from ruamel.yaml import YAML

    _, _, path = episode
    info = YAML(typ="safe").load((path.parent / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    assert info["version"] == 5 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == [path.name]
    assert info["files"][0]["path"] == path.name
    assert {"compression_format", "compression_mode", "duration", "starting_time"} <= set(info)
    assert not {"custom_data", "ros_distro"} & set(info)
    depths = {}
    for topic in info["topics_with_message_count"]:
        meta = topic["topic_metadata"]
        assert "type_description_hash" not in meta
        assert isinstance(meta["offered_qos_profiles"], str)
        (qos,) = YAML(typ="safe").load(meta["offered_qos_profiles"])
        assert all(isinstance(qos[k], int) for k in ("history", "reliability", "durability"))
        depths[meta["name"]] = (qos["durability"], qos["depth"])
    assert depths["/robot_description"] == depths["/tf_static"] == (1, 1)  # transient local
    assert depths["/flyswatter/markers"] == (1, 2)  # the scene and the contact point
    assert depths["/joint_states"][0] == 2  # volatile


def test_the_static_tree_has_one_parent_a_frame(episode):
    _, _, path = episode
    _, messages = _messages(path.parent)
    children = [t.child_frame_id for t in messages["/tf_static"][0][1].transforms]
    moving = [t.child_frame_id for t in messages["/tf"][0][1].transforms]
    assert len(children) == len(set(children)) and not set(children) & set(moving)
    assert "base_link" in children


def test_swat_record_mcap_writes_the_bag(tmp_path, capsys):
    args = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    assert main([*args, "--record", str(tmp_path / "run.mcap")]) == 0
    assert (tmp_path / "run" / "run.mcap").is_file()
    assert (tmp_path / "run" / "metadata.yaml").is_file()
    assert "ROS 2 bag" in capsys.readouterr().err
    assert main([*args, "--record", str(tmp_path / "run.mcap")]) == 0  # an earlier bag: replaced
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "keep.txt").write_text("keep")
    assert main([*args, "--record", str(tmp_path / "precious.mcap")]) == 2
    assert "never written over anything else" in capsys.readouterr().err
    assert (precious / "keep.txt").read_text() == "keep"


def test_swat_record_inline_meshes_puts_data_uris_in_the_description(tmp_path, episode):
    """swat --record PATH.mcap --inline-meshes: /robot_description is the inline-mesh URDF,
    every mesh a data: URI; the other topics are the plain bag's."""
    import xml.etree.ElementTree as ET

    from flyswatter.export.urdf import swatter_urdf

    args = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    assert main([*args, "--record", str(tmp_path / "run.mcap"), "--inline-meshes"]) == 0
    _, messages = _messages(tmp_path / "run")
    ((stamp, description),) = messages.pop("/robot_description")
    assert stamp == 0 and description.data == swatter_urdf(inline_meshes=True)
    meshes = [m.get("filename") for m in ET.fromstring(description.data).iter("mesh")]
    assert len(meshes) >= 14 and all(m.startswith("data:model/") for m in meshes)
    _, plain = _messages(episode[2].parent)  # the same scenario, written without them
    plain.pop("/robot_description")
    assert {t: len(m) for t, m in messages.items()} == {t: len(m) for t, m in plain.items()}


def _files(folder):
    """Every file under ``folder`` by its relative path, with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("earlier", [True, False], ids=["earlier bag", "no earlier bag"])
def test_an_interrupted_bag_leaves_the_earlier_one_and_no_partial_bag(
    episode, tmp_path, monkeypatch, earlier
):
    """Interrupted halfway through its messages, a bag leaves an earlier bag of its name
    byte for byte, no bag of its own under the name, and no temporary folder."""
    import flyswatter.export.rosbag as rosbag

    result, plan, _ = episode
    path = tmp_path / "swing.mcap"
    if earlier:
        write_bag(result, plan, path)
    before = _files(tmp_path)
    calls = {"n": 0}
    joint_state = rosbag._joint_state

    def interrupted(*args):
        calls["n"] += 1
        if calls["n"] > len(result.record.t) // 2:
            raise KeyboardInterrupt
        return joint_state(*args)

    monkeypatch.setattr(rosbag, "_joint_state", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_bag(result, plan, path, inline_meshes=True)
    assert calls["n"] > 1  # stopped inside the bag's messages
    assert _files(tmp_path) == before
    assert [p.name for p in tmp_path.iterdir()] == (["swing"] if earlier else [])


def test_a_finished_bag_replaces_the_earlier_one_and_leaves_no_temporary(episode, tmp_path):
    """A complete bag takes the earlier one's place; nothing else is left beside it."""
    result, plan, _ = episode
    path = tmp_path / "swing.mcap"
    write_bag(result, plan, path)
    plain = _files(tmp_path)
    assert write_bag(result, plan, path, inline_meshes=True) == tmp_path / "swing" / "swing.mcap"
    assert [p.name for p in tmp_path.iterdir()] == ["swing"]
    assert sorted(p.name for p in (tmp_path / "swing").iterdir()) == ["metadata.yaml", "swing.mcap"]
    assert _files(tmp_path) != plain
    _, messages = _messages(tmp_path / "swing")
    assert messages["/robot_description"][0][1].data.count("data:model/") >= 14
