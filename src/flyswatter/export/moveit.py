"""What MoveIt needs beside the URDF: the planner's joint limits and the self-collision pairs.

* :func:`joint_limits_yaml` -- MoveIt's ``joint_limits.yaml``: the UR10's
  speeds and torques (:data:`flyswatter.config.UR10`, the limits the URDF of
  :mod:`flyswatter.export.urdf` carries too) and precise mode's Ruckig
  accelerations and jerks (:class:`flyswatter.config.PreciseConfig`). Precise
  mode's torque-limited re-timing, its default, is bounded by the torques
  instead, which MoveIt's time parameterisation does not take: the
  accelerations here are the bound a plan of Ruckig's timing keeps.
* :func:`swatter_srdf` -- the SRDF: the ``manipulator`` group (base_link to
  the swatter tip), the start pose as ``home``, and one ``disable_collisions``
  for each pair of bodies the self-collision check leaves out
  (:func:`flyswatter.safety.excluded_pairs.excluded_pairs`), no more, so that
  MoveIt checks exactly the pairs the planner does. Each carries the nearest
  of MoveIt's reasons (``Adjacent``, ``Never``, ``User``) and, in an XML
  comment before it, the real one.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

from flyswatter.atomic import atomic_write
from flyswatter.config import JOINT_NAMES, UR10, PreciseConfig, UR10Limits
from flyswatter.errors import FlyswatterError
from flyswatter.model.robot import HANDLE_NAME, PLATE_NAME, TIP_FRAME, load_models
from flyswatter.safety.excluded_pairs import Exclusion, excluded_pairs

ROBOT_NAME = "ur10_swatter"  # the URDF's robot name, which the SRDF must repeat
GROUP = "manipulator"
JOINT_LIMITS_FILE = "joint_limits.yaml"  # the name MoveIt's config packages give it
# the URDF link that holds each swatter collision object (flyswatter.export.urdf);
# every other object is its link's own collision mesh
SWATTER_LINKS = {HANDLE_NAME: HANDLE_NAME, PLATE_NAME: TIP_FRAME}
# our reason -> the SRDF's (MoveIt Setup Assistant's words)
SRDF_REASONS = {
    Exclusion.ADJACENT: "Adjacent",
    Exclusion.RIGID: "Adjacent",  # joined by fixed joints, which MoveIt counts as adjacent
    Exclusion.CONSTANT: "Never",  # a constant positive distance: never in collision
    Exclusion.PLACEHOLDER: "User",
}


def joint_limits_yaml(limits: UR10Limits = UR10, config: PreciseConfig | None = None) -> str:
    """MoveIt's ``joint_limits.yaml`` for the arm's six joints.

    Args:
        limits: the speeds [rad/s] and torques [N m].
        config: precise mode's Ruckig accelerations [rad/s^2] and jerks [rad/s^3]
            (default :class:`~flyswatter.config.PreciseConfig`'s).
    """
    config = config or PreciseConfig()
    lines = [
        f"# {ROBOT_NAME}: the joint limits flyswatter's precise mode plans within",
        "# max_velocity, max_effort: the UR10's (UR10 manual); max_acceleration, max_jerk:",
        "# precise mode's Ruckig bounds (its torque-limited timing is bounded by the torques)",
        "joint_limits:",
    ]
    for i, name in enumerate(JOINT_NAMES):
        values = {
            "has_velocity_limits": True,
            "max_velocity": limits.joint_speed[i],
            "has_acceleration_limits": True,
            "max_acceleration": config.limits.max_acceleration[i],
            "has_jerk_limits": True,
            "max_jerk": config.limits.max_jerk[i],
            "has_effort_limits": True,
            "max_effort": limits.joint_torque[i],
        }
        lines.append(f"  {name}:")
        lines += [f"    {key}: {_yaml(value)}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


def swatter_srdf(config: PreciseConfig | None = None) -> str:
    """The SRDF text of the UR10 with the swatter (the URDF's links and robot name).

    Args:
        config: whose ``start_pose`` becomes the ``home`` group state.
    """
    config = config or PreciseConfig()
    model, _, collision_model = load_models()
    link_of = {
        obj.name: SWATTER_LINKS.get(obj.name, model.frames[obj.parentFrame].name)
        for obj in collision_model.geometryObjects
    }
    root = ET.Element("robot", {"name": ROBOT_NAME})
    group = ET.SubElement(root, "group", {"name": GROUP})
    ET.SubElement(group, "chain", {"base_link": "base_link", "tip_link": TIP_FRAME})
    home = ET.SubElement(root, "group_state", {"name": "home", "group": GROUP})
    for name, value in zip(JOINT_NAMES, config.start_pose, strict=True):
        ET.SubElement(home, "joint", {"name": name, "value": repr(float(value))})
    for pair in excluded_pairs(collision_model):
        root.append(ET.Comment(f" {pair.first} / {pair.second}: {pair.why.value} "))
        disabled = {"link1": link_of[pair.first], "link2": link_of[pair.second]}
        ET.SubElement(root, "disable_collisions", {**disabled, "reason": SRDF_REASONS[pair.why]})
    ET.indent(root, "  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_beside(urdf_path: str | Path) -> list[Path]:
    """Write the SRDF (``<stem>.srdf``) and ``joint_limits.yaml`` in the URDF's folder.

    Returns:
        The two paths written.

    Raises:
        FlyswatterError: the URDF has one of those names (nothing is written).
        OSError: the folder cannot be written (nothing is left behind).
    """
    urdf_path = Path(urdf_path)
    files: dict[Path, Callable[[], str]] = {
        urdf_path.with_suffix(".srdf"): swatter_srdf,
        urdf_path.parent / JOINT_LIMITS_FILE: joint_limits_yaml,
    }
    if urdf_path in files:
        raise FlyswatterError(
            f"{urdf_path.name}: the MoveIt files beside it would replace it; "
            f"name the URDF other than *.srdf and {JOINT_LIMITS_FILE}"
        )
    for path, text in files.items():
        with atomic_write(path, "w", encoding="utf-8") as stream:
            stream.write(text())
    return list(files)


def _yaml(value: bool | float) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else repr(float(value))
