"""An episode as a ROS 2 bag in MCAP, for Foxglove, RViz2 and ``ros2 bag play``; no ROS needed.

Written with ``rosbags`` (CDR, the message definitions inside the MCAP file),
the ``ros`` extra. The bag is a folder: ``NAME/NAME.mcap`` (the file Foxglove
opens) and ``NAME/metadata.yaml`` in the format ROS 2 Humble reads (rosbag2
metadata version 5: the QoS profiles as one YAML string, no type hashes).
Every stamp is the episode's own clock, t = 0 at its start. Like every output
of the package (:mod:`flyswatter.atomic`), the folder is written whole or not
at all: under a temporary name beside it, renamed into place once complete.

Topics:

* ``/robot_description`` (std_msgs/String): :func:`flyswatter.export.urdf.swatter_urdf`,
  its meshes as ``file://`` paths, or with ``inline_meshes`` as ``data:`` URIs
  holding them (for Foxglove's and Lichtblick's web apps);
* ``/tf_static`` (tf2_msgs/TFMessage): the URDF's fixed joints (``world``
  -> ``base_link`` among them);

  both once, at t = 0, offered as reliable and transient-local with depth 1,
  as a latching publisher offers them, so that RViz2's robot model (which
  subscribes transient-local) receives them on ``ros2 bag play``;
* ``/joint_states`` (sensor_msgs/JointState): every sample of the record,
  each control period and the events between them (the first touch, the
  landing), so that the bag ends where the record does, the ball on the ground;
* ``/tf`` (tf2_msgs/TFMessage): at the same samples, each revolute joint's
  child link in its parent link, and ``world`` -> ``ball``;
* ``/flyswatter/markers`` (visualization_msgs/MarkerArray, transient-local,
  depth 2: both arrays reach a late subscriber): at t = 0 the basket, the
  planned ball path and the ball (a sphere locked to the ``ball`` frame); at
  the first touch, the contact point;
* ``/flyswatter/plan`` (trajectory_msgs/JointTrajectory): the planned joint
  trajectory, one point per control period, at t = 0;
* ``/flyswatter/sightings`` (visualization_msgs/MarkerArray, transient-local, its depth
  the number of arrays: all reach a late subscriber), only for a fly planned from the
  sensor's observations: the true path, the observations, each planning call's
  estimate, bound and aim, the committed aim
  (:func:`flyswatter.export.markers.sightings_markers`).

The markers are built in :mod:`flyswatter.export.markers`.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from flyswatter.config import JOINT_NAMES
from flyswatter.errors import RecordError
from flyswatter.export.markers import (
    BALL_FRAME,
    WORLD_FRAME,
    contact_marker,
    header,
    nanoseconds,
    scene_markers,
    sightings_markers,
)


def bag_folder(path: str | Path) -> Path:
    """The bag's folder for ``--record NAME.mcap``: NAME, beside it."""
    path = Path(path)
    return path.with_suffix("") if path.suffix == ".mcap" else path


def write_bag(result, plan, path: str | Path, inline_meshes: bool = False) -> Path:
    """Write ``result``'s episode (and its ``plan``, or None) as a bag; its MCAP file's path.

    With ``inline_meshes`` the ``/robot_description`` URDF holds its meshes as
    ``data:`` URIs (:func:`flyswatter.export.urdf.swatter_urdf`'s ``inline_meshes``).
    An earlier bag of the same name is replaced only by a complete one: an
    interrupted write leaves it as it was, and no bag of its own.

    Raises:
        RecordError: the result has no record, or the folder cannot be written.
    """
    try:
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise RecordError(
            "--record PATH.mcap needs rosbags: pip install 'flyswatter[ros]'"
        ) from None
    from flyswatter.export.urdf import swatter_urdf

    record = result.record
    if record is None:
        raise RecordError("the episode has no record to write")
    folder = bag_folder(path)
    if folder.name in ("", ".", ".."):
        raise RecordError(f"--record {path}: name the bag, as NAME.mcap")
    if folder.exists():
        earlier = {"metadata.yaml", f"{folder.name}.mcap"}
        if not folder.is_dir() or not {p.name for p in folder.iterdir()} <= earlier:
            raise RecordError(
                f"--record {path}: {folder} exists and is not an earlier bag of this name; "
                "a bag is never written over anything else"
            )
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    urdf = swatter_urdf()  # the kinematics; the description may carry the meshes inline
    description = swatter_urdf(inline_meshes=True) if inline_meshes else urdf
    never = QosTime(0, 0)

    def qos(depth: int, durability: QosDurability) -> Qos:
        return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, durability, never,
                   never, QosLiveliness.AUTOMATIC, never, False)  # fmt: skip

    latched = qos(1, QosDurability.TRANSIENT_LOCAL)
    # the scene and the contact point: both kept for a subscriber that comes late
    latched_two = qos(2, QosDurability.TRANSIENT_LOCAL)
    volatile = qos(100, QosDurability.VOLATILE)
    topics = {
        "/robot_description": ("std_msgs/msg/String", latched),
        "/tf_static": ("tf2_msgs/msg/TFMessage", latched),
        "/joint_states": ("sensor_msgs/msg/JointState", volatile),
        "/tf": ("tf2_msgs/msg/TFMessage", volatile),
        "/flyswatter/markers": ("visualization_msgs/msg/MarkerArray", latched_two),
        "/flyswatter/plan": ("trajectory_msgs/msg/JointTrajectory", latched),
    }
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    body = pin.FrameType.BODY
    # (parent link, child link, their frames in the model, fixed?), resolved once
    joints = [
        (parent, child, model.getFrameId(parent, body), model.getFrameId(child, body),
         kind == "fixed")
        for parent, child, kind in _urdf_joints(urdf)
    ]  # fmt: skip

    def links(t: float, fixed: bool) -> list:
        """Each fixed (or moving) joint's child link in its parent, at the last kinematics."""
        return [
            _transform(types, t, parent, child, data.oMf[a].actInv(data.oMf[b]))
            for parent, child, a, b, is_fixed in joints
            if is_fixed == fixed
        ]

    samples = _one_per_stamp(record.t)
    sighted = sightings_markers(types, result)  # none for a hovering fly: no topic
    if sighted:  # every array kept for a subscriber that comes late
        topics["/flyswatter/sightings"] = (
            "visualization_msgs/msg/MarkerArray",
            qos(len(sighted), QosDurability.TRANSIENT_LOCAL),
        )
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(
            tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".part", dir=folder.parent)
        )
    except OSError as exc:
        raise RecordError(f"cannot write {folder}: {exc.strerror}") from exc
    bag = staging / folder.name  # the bag's own name: its MCAP file is named after it
    try:
        with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
            connections = {
                topic: writer.add_connection(
                    topic, msgtype, typestore=store, offered_qos_profiles=[qos]
                )
                for topic, (msgtype, qos) in topics.items()
            }

            def write(topic: str, t: float, message) -> None:
                data_bytes = store.serialize_cdr(message, topics[topic][0])
                writer.write(connections[topic], nanoseconds(t), data_bytes)

            write("/robot_description", 0.0, types["std_msgs/msg/String"](data=description))
            pin.framesForwardKinematics(model, data, record.q[0])
            fixed = links(0.0, fixed=True)
            write("/tf_static", 0.0, types["tf2_msgs/msg/TFMessage"](transforms=fixed))
            write("/flyswatter/markers", 0.0, scene_markers(types, result))
            if plan is not None:
                write("/flyswatter/plan", 0.0, _plan_message(types, plan, record.dt))
            for k in samples:
                t = float(record.t[k])
                write("/joint_states", t, _joint_state(types, t, record.q[k], record.qd[k]))
                pin.framesForwardKinematics(model, data, record.q[k])
                moving = links(t, fixed=False)
                ball = pin.SE3(np.eye(3), np.asarray(record.ball_pos[k], float))
                moving.append(_transform(types, t, WORLD_FRAME, BALL_FRAME, ball))
                write("/tf", t, types["tf2_msgs/msg/TFMessage"](transforms=moving))
            if record.contact_index >= 0:
                k = int(record.contact_index)
                write("/flyswatter/markers", float(record.t[k]),
                      contact_marker(types, record))  # fmt: skip
            for t, markers in sighted:
                write("/flyswatter/sightings", t, markers)
        _humble_metadata(bag / "metadata.yaml")
        _move_into_place(bag, folder, staging / "earlier")
    except OSError as exc:
        raise RecordError(f"cannot write {folder}: {exc.strerror}") from exc
    finally:  # whatever is left of an unfinished bag, or the earlier one replaced
        shutil.rmtree(staging, ignore_errors=True)
    return folder / f"{folder.name}.mcap"


def _move_into_place(bag: Path, folder: Path, aside: Path) -> None:
    """Rename the finished ``bag`` to ``folder``, an earlier bag there moved ``aside`` first.

    A folder cannot be renamed over another, so an earlier bag steps aside; if the
    finished one then cannot take its place, the earlier one goes back.
    """
    try:
        if folder.exists():
            os.replace(folder, aside)
        os.replace(bag, folder)
    except BaseException:
        if aside.exists() and not folder.exists():
            os.replace(aside, folder)
        raise


def _one_per_stamp(t: np.ndarray) -> np.ndarray:
    """Indices of every sample but those a later one shares its stamp with [ns].

    Of several samples at one time the last is the state the episode went on from.
    """
    stamps = np.round(np.asarray(t) * 1e9).astype(np.int64)
    return np.flatnonzero(np.append(stamps[1:] != stamps[:-1], True))


def _urdf_joints(urdf: str) -> list[tuple[str, str, str]]:
    """(parent link, child link, type) of every joint of the URDF, in its order."""
    joints = []
    for joint in ET.fromstring(urdf).findall("joint"):  # not the transmissions' references
        parent, child = joint.find("parent"), joint.find("child")
        assert parent is not None and child is not None  # check_urdf's rule
        joints.append((str(parent.get("link")), str(child.get("link")), str(joint.get("type"))))
    return joints


def _transform(types, t: float, parent: str, child: str, placement: pin.SE3):
    x, y, z, w = pin.Quaternion(placement.rotation).coeffs()  # Eigen's order: x, y, z, w
    translation = types["geometry_msgs/msg/Vector3"](*map(float, placement.translation))
    rotation = types["geometry_msgs/msg/Quaternion"](x=float(x), y=float(y), z=float(z),
                                                      w=float(w))  # fmt: skip
    return types["geometry_msgs/msg/TransformStamped"](
        header=header(types, t, parent),
        child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](translation=translation, rotation=rotation),
    )


def _joint_state(types, t: float, q: np.ndarray, qd: np.ndarray):
    return types["sensor_msgs/msg/JointState"](
        header=header(types, t, ""),
        name=list(JOINT_NAMES),
        position=np.asarray(q, dtype=np.float64),
        velocity=np.asarray(qd, dtype=np.float64),
        effort=np.zeros(0, dtype=np.float64),
    )


def _plan_message(types, plan, dt: float):
    """The planned joint trajectory, a point per control period (time from t = 0)."""
    times = np.arange(int(np.ceil(plan.motion.duration / dt)) + 1) * dt
    _, q, qd, qdd = plan.motion.sample(times)
    points = [
        types["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(q[i], np.float64),
            velocities=np.asarray(qd[i], np.float64),
            accelerations=np.asarray(qdd[i], np.float64),
            effort=np.zeros(0, np.float64),
            time_from_start=types["builtin_interfaces/msg/Duration"](
                sec=int(nanoseconds(t) // 10**9), nanosec=int(nanoseconds(t) % 10**9)
            ),
        )
        for i, t in enumerate(times)
    ]
    return types["trajectory_msgs/msg/JointTrajectory"](
        header=header(types, 0.0, "base_link"), joint_names=list(JOINT_NAMES), points=points
    )


def _humble_metadata(path: Path) -> None:
    """Rewrite rosbags' metadata.yaml (version 8) as ROS 2 Humble's version 5.

    Humble's reader takes each topic's ``offered_qos_profiles`` as one YAML
    string (as version 8 writes them) and knows neither ``type_description_hash``
    nor ``custom_data`` nor ``ros_distro``.
    """
    from ruamel.yaml import YAML  # rosbags' own YAML library

    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    document = yaml.load(path.read_text())
    info = document["rosbag2_bagfile_information"]
    info["version"] = 5
    for key in ("custom_data", "ros_distro"):
        info.pop(key, None)
    for topic in info["topics_with_message_count"]:
        topic["topic_metadata"].pop("type_description_hash", None)
    with path.open("w") as stream:
        yaml.dump(document, stream)
