"""MoveIt's files beside the URDF: the planner's joint limits and the self-collision pairs."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET

import pytest

from flyswatter.cli import main
from flyswatter.config import JOINT_NAMES, UR10, LimitsConfig, PreciseConfig
from flyswatter.errors import FlyswatterError
from flyswatter.export.moveit import joint_limits_yaml, swatter_srdf, write_beside
from flyswatter.export.urdf import swatter_urdf
from flyswatter.safety.self_collision import SelfCollision

yaml = pytest.importorskip("yaml")


@pytest.fixture(scope="module")
def srdf():
    """The SRDF's tree, its comments kept."""
    keep_comments = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    return ET.fromstring(swatter_srdf(), parser=keep_comments)


@pytest.fixture(scope="module")
def urdf():
    return ET.fromstring(swatter_urdf())


def _object_links(urdf: ET.Element) -> dict[str, str]:
    """Each collision object's name as the simulator's model has it -> its URDF link.

    Pinocchio names an unnamed <collision> of link L ``L_0``; the swatter's are named.
    """
    links = {}
    for link in urdf.findall("link"):
        for i, collision in enumerate(link.findall("collision")):
            links[collision.get("name") or f"{link.get('name')}_{i}"] = link.get("name")
    return links


def test_joint_limits_are_the_configs():
    """Every joint's velocity, acceleration, jerk and effort limit is the config's, and on."""
    limits = yaml.safe_load(joint_limits_yaml())["joint_limits"]
    config = PreciseConfig()
    assert list(limits) == list(JOINT_NAMES)
    for i, name in enumerate(JOINT_NAMES):
        joint = limits[name]
        assert joint["has_velocity_limits"] is True
        assert joint["max_velocity"] == UR10.joint_speed[i]
        assert joint["has_acceleration_limits"] is True
        assert joint["max_acceleration"] == config.limits.max_acceleration[i]
        assert joint["has_jerk_limits"] is True
        assert joint["max_jerk"] == config.limits.max_jerk[i]
        assert joint["has_effort_limits"] is True
        assert joint["max_effort"] == UR10.joint_torque[i]


def test_joint_limits_follow_a_given_config():
    """Another config's accelerations go into the file (nothing is written in by hand)."""
    config = PreciseConfig(limits=LimitsConfig(max_acceleration=(7.5,) * 6))
    limits = yaml.safe_load(joint_limits_yaml(config=config))["joint_limits"]
    assert {joint["max_acceleration"] for joint in limits.values()} == {7.5}


def test_srdf_disables_exactly_the_pairs_the_check_leaves_out(robot, srdf, urdf):
    """The SRDF's disabled link pairs are the self-collision check's unchecked pairs, and
    every pair it checks stays enabled."""
    links = _object_links(urdf)
    checker = SelfCollision(robot)
    checked = {frozenset(links[checker.names[a]] for a in pair) for pair in checker.pairs}
    objects = [obj.name for obj in robot.collision_model.geometryObjects]
    every = {frozenset((links[a], links[b])) for a, b in itertools.combinations(objects, 2)}
    entries = srdf.iter("disable_collisions")
    disabled = [frozenset((d.get("link1"), d.get("link2"))) for d in entries]
    assert len(set(disabled)) == len(disabled)  # one entry per pair
    assert set(disabled) == every - checked
    assert not set(disabled) & checked
    assert len(disabled) == 20 and len(checked) == 25


def test_srdf_reasons_and_comments(srdf):
    """Each pair has one of MoveIt's reasons and, just before it, a comment naming it and why."""
    children = list(srdf)
    entries = [i for i, child in enumerate(children) if child.tag == "disable_collisions"]
    reasons = {children[i].get("reason") for i in entries}
    assert reasons <= {"Adjacent", "Never", "User", "Always", "Default"}
    assert {"Adjacent", "Never", "User"} <= reasons
    for i in entries:
        comment = children[i - 1]
        assert comment.tag is ET.Comment
        assert ":" in comment.text and len(comment.text.split(":", 1)[1].strip()) > 10
        assert "--" not in comment.text
    never = [children[i] for i in entries if children[i].get("reason") == "Never"]
    assert {frozenset((d.get("link1"), d.get("link2"))) for d in never} == {
        frozenset(("wrist_2_link", "swatter_handle")),
        frozenset(("wrist_2_link", "swatter_tip")),
    }


def test_srdf_names_the_urdfs_robot_and_links(srdf, urdf):
    """Robot name, group chain, home state and every disabled link exist in the URDF."""
    assert srdf.get("name") == urdf.get("name") == "ur10_swatter"
    links = {link.get("name") for link in urdf.findall("link")}
    (chain,) = srdf.iter("chain")
    assert {chain.get("base_link"), chain.get("tip_link")} <= links
    for entry in srdf.iter("disable_collisions"):
        assert {entry.get("link1"), entry.get("link2")} <= links
    (home,) = srdf.iter("group_state")
    values = {j.get("name"): float(j.get("value")) for j in home.findall("joint")}
    assert values == dict(zip(JOINT_NAMES, PreciseConfig().start_pose, strict=True))


def test_urdf_command_writes_moveits_files_beside(tmp_path, capsys):
    """--moveit: FILE.srdf and joint_limits.yaml in FILE's folder, one line each."""
    out = tmp_path / "robot.urdf"
    assert main(["urdf", "-o", str(out), "--moveit"]) == 0
    assert out.read_text() == swatter_urdf()
    assert (tmp_path / "robot.srdf").read_text() == swatter_srdf()
    assert (tmp_path / "joint_limits.yaml").read_text() == joint_limits_yaml()
    assert len(capsys.readouterr().err.strip().splitlines()) == 3


def test_moveit_without_an_output_file_is_refused(tmp_path, capsys):
    """--moveit to stdout: exit 2, one line, nothing written."""
    assert main(["urdf", "--moveit"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.strip().splitlines()
    assert "--moveit" in line


@pytest.mark.parametrize("name", ["robot.srdf", "joint_limits.yaml"])
def test_a_urdf_named_like_a_moveit_file_is_refused(tmp_path, capsys, name):
    """The MoveIt files never replace the URDF they go beside: exit 2, nothing written."""
    assert main(["urdf", "-o", str(tmp_path / name), "--moveit"]) == 2
    assert "would replace it" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    with pytest.raises(FlyswatterError, match="would replace it"):
        write_beside(tmp_path / name)
