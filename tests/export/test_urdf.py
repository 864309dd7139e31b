"""The exported URDF: urdfdom's check, and the simulator's model when Pinocchio reads it."""

from __future__ import annotations

import base64
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from flyswatter.cli import main
from flyswatter.config import JOINT_NAMES, UR10
from flyswatter.errors import FlyswatterError
from flyswatter.export.urdf import MESH_MEDIA_TYPES, swatter_urdf
from flyswatter.model.robot import TIP_FRAME, SwatterRobot


@pytest.fixture(scope="module")
def text():
    return swatter_urdf()


@pytest.fixture(scope="module")
def inline():
    return swatter_urdf(inline_meshes=True)


@pytest.mark.parametrize("which", ["text", "inline"])
def test_check_urdf_accepts_it(tmp_path, request, which):
    """urdfdom's check_urdf (installed with the robot model) parses the whole tree,
    with file:// meshes and with data: meshes."""
    check = shutil.which("check_urdf", path=os.path.dirname(sys.executable))
    if check is None:
        pytest.skip("check_urdf is not installed")
    path = tmp_path / "ur10_swatter.urdf"
    path.write_text(request.getfixturevalue(which))
    done = subprocess.run([check, str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "robot name is: ur10_swatter" in done.stdout
    assert "swatter_tip" in done.stdout and "swatter_handle" in done.stdout


def test_pinocchio_reads_the_simulators_model(robot, rng, text):
    """Same joints, position limits, tip pose, masses and inertias as SwatterRobot's model."""
    model = pin.buildModelFromXML(text)
    data = model.createData()
    ours: SwatterRobot = robot
    assert list(model.names) == list(ours.model.names)
    np.testing.assert_allclose(model.upperPositionLimit, ours.model.upperPositionLimit)
    assert pin.computeTotalMass(model) == pytest.approx(pin.computeTotalMass(ours.model), abs=1e-12)
    for joint in range(1, model.njoints):  # the swatter's mass and inertia on wrist 3
        np.testing.assert_allclose(
            model.inertias[joint].matrix(), ours.model.inertias[joint].matrix(), atol=1e-12
        )
    tip = model.getFrameId(TIP_FRAME)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(
            data.oMf[tip].homogeneous, ours.tip_placement(q).homogeneous, atol=1e-12
        )


def test_meshes_point_at_files_that_exist(text):
    root = ET.fromstring(text)
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert len(meshes) >= 14
    for uri in meshes:
        assert uri.startswith("file://")
        assert os.path.isfile(uri.removeprefix("file://"))
    kept = ET.fromstring(swatter_urdf(package_uris=True))
    assert all(m.get("filename").startswith("package://example-robot-data/")
               for m in kept.iter("mesh"))  # fmt: skip


def test_urdf_command(tmp_path, capsys):
    out = tmp_path / "robot.urdf"
    assert main(["urdf", "-o", str(out)]) == 0
    assert out.read_text() == swatter_urdf()
    assert main(["urdf"]) == 0
    assert capsys.readouterr().out == swatter_urdf()
    assert main(["urdf", "-o", str(tmp_path / "missing" / "robot.urdf")]) == 2


@pytest.mark.parametrize(
    ("output", "says"),
    [
        (
            "missing/robot.urdf",
            "-o {tmp}/missing/robot.urdf: the folder {tmp}/missing does not exist",
        ),
        ("", "-o '': give a file name"),
        (".", "-o {tmp} is a folder; give a file name"),
    ],
)
@pytest.mark.parametrize("moveit", [[], ["--moveit"]])
def test_urdf_into_a_missing_folder_or_a_folder_is_refused_in_one_line(
    tmp_path, capsys, output, says, moveit
):
    """-o in a missing folder, empty, or a folder: one line naming the problem, exit 2, and
    nothing written (the MoveIt files neither)."""
    target = str(tmp_path / output) if output else ""
    assert main(["urdf", "-o", target, *moveit]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip().splitlines() == [f"flyswatter: error: {says.format(tmp=tmp_path)}"]
    assert captured.out == "" and list(tmp_path.iterdir()) == []


def test_each_arm_joints_limits_are_the_planners(text):
    """Every arm joint has one <limit>: the UR10 speeds, torques and positions of the config."""
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    for i, name in enumerate(JOINT_NAMES):
        (limit,) = joints[name].findall("limit")
        assert float(limit.get("velocity")) == UR10.joint_speed[i]
        assert float(limit.get("effort")) == UR10.joint_torque[i]
        assert float(limit.get("lower")) == UR10.position_lower[i]
        assert float(limit.get("upper")) == UR10.position_upper[i]


def test_pinocchio_and_yourdfpy_read_the_planners_limits(text, tmp_path):
    """Two independent parsers read the config's limits from the URDF."""
    yourdfpy = pytest.importorskip("yourdfpy")
    model = pin.buildModelFromXML(text)
    np.testing.assert_array_equal(model.velocityLimit, UR10.speed)
    np.testing.assert_array_equal(model.effortLimit, UR10.torque)
    np.testing.assert_array_equal(model.lowerPositionLimit, UR10.position_lower)
    path = tmp_path / "ur10_swatter.urdf"
    path.write_text(text)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False)
    for i, name in enumerate(JOINT_NAMES):
        limit = urdf.joint_map[name].limit
        assert (limit.velocity, limit.effort) == (UR10.joint_speed[i], UR10.joint_torque[i])
        assert (limit.lower, limit.upper) == (UR10.position_lower[i], UR10.position_upper[i])


def test_each_arm_joint_carries_the_drives_damping(text):
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    for name, damping in zip(JOINT_NAMES, UR10.joint_damping, strict=True):
        (dynamics,) = joints[name].findall("dynamics")
        assert float(dynamics.get("damping")) == damping
    for transmission in root.findall("transmission"):  # its joint references stay as they were
        assert not transmission.findall("joint/dynamics")


def test_inline_meshes_hold_the_installed_files_bytes(text, inline):
    """Each data: URI decodes to the bytes of the file the file:// URDF names, in its place,
    with the media type of its extension; no file:// or package:// is left."""
    files = [m.get("filename") for m in ET.fromstring(text).iter("mesh")]
    uris = [m.get("filename") for m in ET.fromstring(inline).iter("mesh")]
    assert len(uris) == len(files) >= 14
    assert {os.path.splitext(f)[1] for f in files} == set(MESH_MEDIA_TYPES)  # .dae and .stl
    for path, uri in zip(files, uris, strict=True):
        path = path.removeprefix("file://")
        header, _, payload = uri.partition(",")
        assert header == f"data:{MESH_MEDIA_TYPES[os.path.splitext(path)[1]]};base64"
        with open(path, "rb") as mesh:
            assert base64.b64decode(payload, validate=True) == mesh.read()
    assert "file://" not in inline and "package://" not in inline


def test_inline_urdf_has_the_plain_urdfs_kinematics(rng, text, inline):
    """Pinocchio reads the same joints, limits, inertias and tip poses from both."""
    plain, packed = pin.buildModelFromXML(text), pin.buildModelFromXML(inline)
    assert list(packed.names) == list(plain.names)
    np.testing.assert_array_equal(packed.lowerPositionLimit, plain.lowerPositionLimit)
    np.testing.assert_array_equal(packed.upperPositionLimit, plain.upperPositionLimit)
    np.testing.assert_array_equal(packed.velocityLimit, plain.velocityLimit)
    for joint in range(1, plain.njoints):
        np.testing.assert_array_equal(packed.inertias[joint].matrix(),
                                      plain.inertias[joint].matrix())  # fmt: skip
    plain_data, packed_data = plain.createData(), packed.createData()
    tip = plain.getFrameId(TIP_FRAME)
    assert packed.getFrameId(TIP_FRAME) == tip
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.framesForwardKinematics(plain, plain_data, q)
        pin.framesForwardKinematics(packed, packed_data, q)
        np.testing.assert_array_equal(packed_data.oMf[tip].homogeneous,
                                      plain_data.oMf[tip].homogeneous)  # fmt: skip


def test_urdf_command_inline_meshes(tmp_path, inline):
    out = tmp_path / "robot.urdf"
    assert main(["urdf", "--inline-meshes", "-o", str(out)]) == 0
    assert out.read_text() == inline


def test_inline_meshes_and_package_uris_exclude_each_other(capsys):
    """Both at once: exit 2 and one line on stderr, nothing written."""
    with pytest.raises(SystemExit) as stop:
        main(["urdf", "--inline-meshes", "--package-uris"])
    assert stop.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.strip().splitlines()
    assert "not allowed with" in line
    with pytest.raises(FlyswatterError, match="exclude each other"):
        swatter_urdf(package_uris=True, inline_meshes=True)


@pytest.mark.parametrize("record", [None, "run.npz"])
def test_swat_inline_meshes_needs_a_bag(tmp_path, capsys, record):
    """swat --inline-meshes without --record PATH.mcap: exit 2, one line, before planning."""
    args = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0", "--inline-meshes"]
    if record is not None:
        args += ["--record", str(tmp_path / record)]
    assert main(args) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.strip().splitlines()
    assert "--inline-meshes is for --record PATH.mcap" in line
    assert not list(tmp_path.iterdir())
