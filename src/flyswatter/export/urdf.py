"""The UR10 with the swatter as one URDF: the model the simulator uses, for RViz2 and Foxglove.

example-robot-data's UR10 (the file :func:`flyswatter.model.robot.load_models`
reads), with the swatter the simulator adds to it written out as two links
on fixed joints below ``tool0``:

* ``swatter_handle`` -- at ``tool0``: the handle, a cylinder along tool0's z
  from the flange to the plate's near edge (0.12 kg);
* ``swatter_tip`` -- tool0 moved ``tip_offset`` along its z, the simulator's
  tip frame: the plate, a box centred on it whose normal is its x (0.13 kg).

Masses and inertias are :func:`flyswatter.model.robot.swatter_masses`' (uniform
solids). Each arm joint's ``<limit>`` is the one the planner enforces
(:data:`flyswatter.config.UR10`: the UR10 manual's speeds and torques), not
the upstream description's. The drives' rotor inertia (armature) has no URDF
element; their viscous friction goes into each joint's ``<dynamics damping>``.
:mod:`flyswatter.export.moveit` writes what MoveIt needs beside it.

Mesh references, one of three kinds:

* ``file://`` paths of the meshes installed with example-robot-data (the
  default: RViz2 and Foxglove's desktop app open them on this machine);
* the original ``package://example-robot-data/...`` (for a ROS workspace
  that has the package, ``ros-<distro>-example-robot-data``);
* ``data:`` URIs (RFC 2397) holding each mesh file's bytes, base64-encoded,
  with the media type of its extension: ``model/vnd.collada+xml`` for the
  visual ``.dae`` meshes, ``model/stl`` for the collision ``.stl`` ones. The
  URDF then stands alone, for viewers that run in a
  browser and cannot read this machine's files. Lichtblick (the open-source
  fork of Foxglove Studio) reads them: its 3D panel hands any URI that is not
  ``package://`` to the browser's ``fetch``, which decodes ``data:``, and
  picks the mesh loader by the response's media type, these two among those
  it knows (read in its source, ``MessagePipeline/store.ts`` and
  ``ThreeDeeRender/ModelCache.ts``; docs/lichtblick_bag.png is a bag of
  these drawn by its web app). RViz2 does not: its
  meshes go through ROS's ``resource_retriever``, whose retrievers take
  ``package://``, ``file://``, ``http://`` and ``https://`` only (read in
  its source; its older single retriever hands every URI to libcurl, which
  has no ``data:`` scheme).
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from flyswatter.config import JOINT_NAMES, UR10, WORLD, WorldConfig
from flyswatter.errors import FlyswatterError
from flyswatter.model.robot import (
    ERD_SHARE_NAME,
    HANDLE_COLOR,
    HANDLE_NAME,
    SWATTER_COLOR,
    TIP_FRAME,
    TOOL0_FRAME,
    UR10_URDF,
    find_example_robot_data,
)

PACKAGE_PREFIX = "package://"
# a mesh file's extension -> the media type of its data: URI
MESH_MEDIA_TYPES = {".dae": "model/vnd.collada+xml", ".stl": "model/stl"}


def swatter_urdf(
    world: WorldConfig = WORLD, package_uris: bool = False, inline_meshes: bool = False
) -> str:
    """The URDF text of the UR10 and the swatter.

    Args:
        world: the swatter's dimensions and masses.
        package_uris: keep the meshes' ``package://`` references instead of
            this machine's ``file://`` paths.
        inline_meshes: put each mesh file's bytes into its reference, as a
            base64 ``data:`` URI (for browser-based viewers).

    Raises:
        FlyswatterError: both ``package_uris`` and ``inline_meshes``, or a
            mesh whose extension has no media type here.
    """
    if package_uris and inline_meshes:
        raise FlyswatterError("package URIs and inline meshes exclude each other; choose one")
    share = find_example_robot_data()
    text = (share / ERD_SHARE_NAME / UR10_URDF).read_text()
    if not package_uris:
        text = text.replace(PACKAGE_PREFIX, f"file://{share.as_posix()}/")
    root = ET.fromstring(text)
    if inline_meshes:
        for mesh in root.iter("mesh"):
            path = Path(mesh.get("filename", "").removeprefix("file://"))
            mesh.set("filename", mesh_data_uri(path))
    root.set("name", "ur10_swatter")
    _arm_joints(root)
    half = world.handle_length / 2
    handle = _link(HANDLE_NAME)
    _geometry(handle, "cylinder", {"radius": world.handle_radius, "length": world.handle_length},
              (0.0, 0.0, half), HANDLE_NAME, HANDLE_COLOR)  # fmt: skip
    rod = _cylinder_inertia(world.handle_mass, world.handle_radius, world.handle_length)
    _inertial(handle, world.handle_mass, (0.0, 0.0, half), rod)
    tip = _link(TIP_FRAME)
    size = (world.plate_thickness, world.plate_width, world.plate_length)
    _geometry(tip, "box", {"size": " ".join(_num(v) for v in size)}, (0.0, 0.0, 0.0),
              "swatter_plate", SWATTER_COLOR)  # fmt: skip
    _inertial(tip, world.plate_mass, (0.0, 0.0, 0.0), _box_inertia(world.plate_mass, size))
    root.append(handle)
    root.append(_fixed_joint("swatter_handle_joint", TOOL0_FRAME, HANDLE_NAME, (0.0, 0.0, 0.0)))
    root.append(tip)
    root.append(_fixed_joint("swatter_tip_joint", TOOL0_FRAME, TIP_FRAME,
                             (0.0, 0.0, world.tip_offset)))  # fmt: skip
    ET.indent(root, "  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def mesh_data_uri(path: Path) -> str:
    """The ``data:`` URI of a mesh file: its media type and its bytes, base64.

    Raises:
        FlyswatterError: the extension is not one of :data:`MESH_MEDIA_TYPES`.
    """
    media_type = MESH_MEDIA_TYPES.get(path.suffix.lower())
    if media_type is None:
        raise FlyswatterError(
            f"mesh {path.name}: no media type for {path.suffix!r}; "
            f"inline meshes are {', '.join(MESH_MEDIA_TYPES)}"
        )
    return f"data:{media_type};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _num(value: float) -> str:
    return repr(float(value))


def _link(name: str) -> ET.Element:
    return ET.Element("link", {"name": name})


def _origin(xyz) -> ET.Element:
    return ET.Element("origin", {"xyz": " ".join(_num(v) for v in xyz), "rpy": "0 0 0"})


def _geometry(link: ET.Element, shape: str, attributes: dict, xyz, name: str, rgba) -> None:
    """A visual (with its colour) and the same collision shape."""
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag, {"name": name})
        element.append(_origin(xyz))
        geometry = ET.SubElement(element, "geometry")
        ET.SubElement(geometry, shape, {k: _num(v) if not isinstance(v, str) else v
                                        for k, v in attributes.items()})  # fmt: skip
        if tag == "visual":
            material = ET.SubElement(element, "material", {"name": f"{name}_colour"})
            ET.SubElement(material, "color", {"rgba": " ".join(_num(v) for v in rgba)})


def _inertial(link: ET.Element, mass: float, xyz, inertia: np.ndarray) -> None:
    inertial = ET.SubElement(link, "inertial")
    inertial.append(_origin(xyz))
    ET.SubElement(inertial, "mass", {"value": _num(mass)})
    names = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
             "izz": (2, 2)}  # fmt: skip
    ET.SubElement(inertial, "inertia", {k: _num(inertia[i, j]) for k, (i, j) in names.items()})


def _cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """About the centre, axis along z."""
    side = mass * (3 * radius**2 + length**2) / 12
    return np.diag([side, side, mass * radius**2 / 2])


def _box_inertia(mass: float, size) -> np.ndarray:
    """About the centre, edges along the axes."""
    x, y, z = size
    return mass / 12 * np.diag([y**2 + z**2, x**2 + z**2, x**2 + y**2])


def _fixed_joint(name: str, parent: str, child: str, xyz) -> ET.Element:
    joint = ET.Element("joint", {"name": name, "type": "fixed"})
    ET.SubElement(joint, "parent", {"link": parent})
    ET.SubElement(joint, "child", {"link": child})
    joint.append(_origin(xyz))
    return joint


def _arm_joints(root: ET.Element) -> None:
    """Each arm joint's limits and friction, the planner's (:data:`~flyswatter.config.UR10`).

    ``<limit>`` gets the position limits, the speed limit and the torque limit
    that precise mode's checks enforce, in place of the upstream description's;
    ``<dynamics damping>`` the drives' viscous friction.
    """
    for joint in root.findall("joint"):  # not the transmissions' joint references
        name = joint.get("name")
        if name not in JOINT_NAMES:
            continue
        i = JOINT_NAMES.index(name)
        for old in joint.findall("limit") + joint.findall("dynamics"):
            joint.remove(old)
        limits = {"effort": UR10.joint_torque[i], "lower": UR10.position_lower[i],
                  "upper": UR10.position_upper[i], "velocity": UR10.joint_speed[i]}  # fmt: skip
        ET.SubElement(joint, "limit", {k: _num(v) for k, v in limits.items()})
        damping = _num(UR10.joint_damping[i])
        ET.SubElement(joint, "dynamics", {"damping": damping, "friction": "0.0"})
