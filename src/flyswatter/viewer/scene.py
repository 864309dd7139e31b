"""The 3-D world of a swat in a viser server.

The UR10 and its swatter are drawn by Pinocchio's ``ViserVisualizer`` from the
very models the simulator uses (:class:`flyswatter.model.robot.SwatterRobot`): the
real UR10 meshes of example-robot-data plus the swatter handle and plate.
Around them: the ground, the faint base sphere the swatter must stay out of,
the basket, the ball (the fly), and what an episode adds -- the predicted
path, the ball's trace and the contact point, and for a fly planned from the
sensor's observations what its planning saw and decided
(:mod:`flyswatter.viewer.sightings`).

:class:`SwatScene` is used alike by the live viewer and by the offline
replays (which record the same calls with viser's scene serializer).
"""

from __future__ import annotations

import importlib.util
import math

import coal
import numpy as np
import pinocchio as pin
import trimesh
import viser
from pinocchio.visualize import ViserVisualizer

from flyswatter.config import WORLD
from flyswatter.flight.sightings import Sightings
from flyswatter.model.geometry import Point
from flyswatter.model.robot import SwatterRobot
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.viewer.playback import ball_trace, trace_segments
from flyswatter.viewer.sightings import SightingsLayer

# Scene node names.
ROBOT_ROOT = "/robot"
GROUND_NODE = "/world/ground"
BASE_NODE = "/world/base_sphere"
BASKET_NODE = "/world/basket"
BALL_NODE = "/ball"
PREDICTED_NODE = "/episode/predicted_path"
TRACE_NODE = "/episode/trace"
CONTACT_NODE = "/episode/contact"
CONTACT_LABEL_NODE = "/episode/contact_label"
CAPTION_NODE = "/episode/caption"

# Colours (RGB 0-255) and looks.
BALL_COLOR = (35, 35, 40)  # a dark fly, against the orange predicted path
BASKET_COLOR = (46, 139, 87)
BASKET_OPACITY = 0.55
BASKET_WALL = 0.012  # [m] thickness of the basket's wall (display only)
BASKET_HEIGHT = 0.15  # [m] the contract gives no height; drawn this tall
BASE_COLOR = (70, 110, 200)
BASE_OPACITY = 0.12
PREDICTED_COLOR = (255, 170, 0)
PREDICTED_POINT_SIZE = 0.022  # [m]
TRACE_COLOR = (210, 40, 60)
TRACE_THICKNESS = 0.008  # [m]
CONTACT_COLOR = (200, 0, 200)
CONTACT_MARKER_RADIUS = 0.035  # [m]
CONTACT_OPACITY = 0.45
CONTACT_LABEL_OFFSET = np.array([0.0, 0.0, 1.5 * CONTACT_MARKER_RADIUS])  # [m]
CAPTION_HEIGHT = 0.45  # [m] above the basket
GROUND_SIZE = 30.0  # [m]
GROUND_CELL = 0.25  # [m]
GROUND_SECTION = 1.0  # [m]
GROUND_COLOR = (238, 238, 234)
GROUND_CELL_COLOR = (215, 215, 210)
GROUND_SECTION_COLOR = (165, 165, 160)

# The default camera: it looks at the middle of the robot's reach, the fly and
# the basket, from the side of the throw and above.
ROBOT_EXTENT = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.2]])  # [m]: base and reach top
CAMERA_ELEVATION = math.radians(24.0)
CAMERA_FOV = math.radians(50.0)
CAMERA_ASPECT = 1.4  # width / height of the view assumed for framing (a browser window)
CAMERA_MARGIN = 1.2  # the framed points' radius is scaled by this
CAMERA_MIN_DISTANCE = 2.5  # [m]
LOOK_AT_HEIGHT = 0.45  # [m]

COLLADA_AVAILABLE = importlib.util.find_spec("collada") is not None
FALLBACK_MESH_COLOR = (0.48, 0.53, 0.6, 1.0)  # RGBA: UR-like grey-blue, when no .dae colours
MESH_GEOMETRIES = (coal.BVHModelBase,)


class RobotVisualizer(ViserVisualizer):
    """Pinocchio's ViserVisualizer, able to draw COLLADA meshes without pycollada.

    trimesh needs pycollada to read the UR10's ``.dae`` visual meshes with
    their materials. Without it, the same meshes are drawn from the triangles
    Pinocchio already loaded into the geometry objects, in one grey-blue.
    """

    def loadViewerGeometryObject(  # noqa: N802 - Pinocchio's name
        self, geometry_object: pin.GeometryObject, prefix: str = "", color=None
    ) -> None:
        """Load one geometry object (see ``ViserVisualizer``)."""
        geometry = geometry_object.geometry
        is_collada = geometry_object.meshPath.lower().endswith(".dae")
        if COLLADA_AVAILABLE or not (is_collada and isinstance(geometry, MESH_GEOMETRIES)):
            super().loadViewerGeometryObject(geometry_object, prefix, color)
            return
        name = f"{prefix}/{geometry_object.name}" if prefix else geometry_object.name
        vertices = np.asarray(geometry.vertices(), dtype=np.float32)
        vertices = vertices * np.asarray(geometry_object.meshScale, dtype=np.float32)
        triangles = [geometry.tri_indices(k) for k in range(geometry.num_tris)]
        faces = np.array([[tri[0], tri[1], tri[2]] for tri in triangles], dtype=np.int32)
        if color is not None:
            rgba = color
        elif geometry_object.overrideMaterial:
            rgba = geometry_object.meshColor
        else:  # the URDF's material lives in the .dae that cannot be read
            rgba = FALLBACK_MESH_COLOR
        self.frames[name] = self.viewer.scene.add_mesh_simple(
            name,
            vertices,
            faces,
            color=tuple(rgba[:3]),
            # An opacity, even 1, makes viser draw the mesh as transparent, and
            # the base sphere around the base and shoulder links would hide them.
            opacity=None if rgba[3] >= 1.0 else float(rgba[3]),
        )


def camera_view(
    fly: Point,
    basket: Point,
    shift_right: float = 0.0,
    aspect: float = CAMERA_ASPECT,
) -> tuple[np.ndarray, np.ndarray]:
    """A camera that frames the robot, the fly and the basket.

    Args:
        fly: the fly [m, world].
        basket: the basket centre [m, world].
        shift_right: moves the view to the right by this fraction of the
            framed half width, so that the scene sits left of a control panel.
        aspect: width / height of the part of the view the scene must fit in.

    Returns:
        (camera position, look-at point) [m, world].
    """
    points = np.vstack([ROBOT_EXTENT, np.asarray(fly, float), np.asarray(basket, float)])
    low, high = points.min(axis=0), points.max(axis=0)
    look_at = 0.5 * (low + high)
    look_at[2] = LOOK_AT_HEIGHT
    offsets = points - look_at
    half_width = CAMERA_MARGIN * float(np.max(np.linalg.norm(offsets[:, :2], axis=1)))
    half_height = CAMERA_MARGIN * float(np.max(np.abs(offsets[:, 2])))
    tan_half_fov = math.tan(0.5 * CAMERA_FOV)
    distance = max(
        CAMERA_MIN_DISTANCE, half_width / (aspect * tan_half_fov), half_height / tan_half_fov
    )
    throw = np.asarray(basket, float)[:2]
    throw = throw / np.linalg.norm(throw) if np.linalg.norm(throw) > 0 else np.array([1.0, 0.0])
    # Across the throw, on the side that puts the robot on the left of the
    # screen and the basket on its right; a little behind the robot.
    side = np.array([throw[1], -throw[0]])
    azimuth = 0.9 * side - 0.25 * throw
    azimuth /= np.linalg.norm(azimuth)
    direction = np.append(math.cos(CAMERA_ELEVATION) * azimuth, math.sin(CAMERA_ELEVATION))
    screen_right = np.array([-azimuth[1], azimuth[0], 0.0])
    look_at = look_at + shift_right * half_width * screen_right
    return look_at + distance * direction, look_at


def basket_mesh() -> trimesh.Trimesh:
    """An open cylinder on a thin floor: the basket, its base centred at the origin."""
    radius = WORLD.basket_radius
    wall = trimesh.creation.annulus(radius - BASKET_WALL, radius, BASKET_HEIGHT)
    wall.apply_translation((0.0, 0.0, 0.5 * BASKET_HEIGHT))
    floor = trimesh.creation.cylinder(radius, BASKET_WALL)
    floor.apply_translation((0.0, 0.0, 0.5 * BASKET_WALL))
    mesh = trimesh.util.concatenate([wall, floor])
    assert isinstance(mesh, trimesh.Trimesh)
    return mesh


class SwatScene:
    """The world, the robot and an episode's drawings in one viser server.

    Args:
        server: the viser server to draw in.
        robot: the robot model to draw (a new :class:`SwatterRobot` if None).
    """

    def __init__(self, server: viser.ViserServer, robot: SwatterRobot | None = None) -> None:
        self.server = server
        self.robot = robot or SwatterRobot()
        scene = server.scene
        scene.set_up_direction("+z")
        scene.add_grid(
            GROUND_NODE,
            width=GROUND_SIZE,
            height=GROUND_SIZE,
            plane="xy",
            cell_size=GROUND_CELL,
            section_size=GROUND_SECTION,
            cell_color=GROUND_CELL_COLOR,
            section_color=GROUND_SECTION_COLOR,
            plane_color=GROUND_COLOR,
            plane_opacity=1.0,
        )
        scene.add_icosphere(
            BASE_NODE,
            radius=WORLD.base_radius,
            color=BASE_COLOR,
            opacity=BASE_OPACITY,
            subdivisions=4,
            cast_shadow=False,
        )
        mesh = basket_mesh()
        self._basket = scene.add_mesh_simple(
            BASKET_NODE,
            mesh.vertices,
            mesh.faces,
            color=BASKET_COLOR,
            opacity=BASKET_OPACITY,
            side="double",
        )
        self._ball = scene.add_icosphere(
            BALL_NODE, radius=WORLD.ball_radius, color=BALL_COLOR, subdivisions=3
        )
        # The robot: Pinocchio's viser visualizer on the simulator's own models.
        # No collision geometry is drawn (an empty model), only the visuals.
        self.visualizer = RobotVisualizer(
            self.robot.model, pin.GeometryModel(), self.robot.visual_model
        )
        self.visualizer.initViewer(viewer=server)
        self.visualizer.loadViewerModel(rootNodeName=ROBOT_ROOT)
        self._predicted: viser.PointCloudHandle | None = None
        self._trace: viser.LineSegmentsHandle | None = None
        self._contact = scene.add_icosphere(
            CONTACT_NODE,
            radius=CONTACT_MARKER_RADIUS,
            color=CONTACT_COLOR,
            opacity=CONTACT_OPACITY,
            cast_shadow=False,
            visible=False,
        )
        self._contact_label = scene.add_label(CONTACT_LABEL_NODE, "contact", visible=False)
        self._caption: viser.LabelHandle | None = None
        self.sightings = SightingsLayer(server)

    # -- placements ---------------------------------------------------------

    def show_arm(self, q: np.ndarray) -> None:
        """Pose the arm and swatter at joint positions ``q`` [rad]."""
        self.visualizer.display(np.asarray(q, float))

    def show_ball(self, position: Point) -> None:
        """Put the ball's centre at ``position`` [m, world]."""
        self._ball.position = (float(position[0]), float(position[1]), float(position[2]))

    def place_basket(self, basket: Point) -> None:
        """Stand the basket at ``basket`` [m, world] (its base centre)."""
        self._basket.position = (float(basket[0]), float(basket[1]), float(basket[2]))

    def set_camera(
        self,
        fly: Point,
        basket: Point,
        shift_right: float = 0.0,
        aspect: float = CAMERA_ASPECT,
    ) -> None:
        """Make the camera of new clients (and "Reset view") frame this swat.

        Args:
            fly: the fly [m, world].
            basket: the basket centre [m, world].
            shift_right: see :func:`camera_view`.
            aspect: see :func:`camera_view`.
        """
        position, look_at = camera_view(fly, basket, shift_right, aspect)
        camera = self.server.initial_camera
        camera.fov = CAMERA_FOV
        camera.look_at = tuple(look_at)
        camera.position = tuple(position)

    # -- episode drawings ---------------------------------------------------

    def show_predicted_path(self, points: np.ndarray | None) -> None:
        """Dot the planned ball flight (None hides it)."""
        if points is None or len(points) == 0:
            if self._predicted is not None:
                self._predicted.visible = False
            return
        self._predicted = self.server.scene.add_point_cloud(
            PREDICTED_NODE,
            np.asarray(points, np.float32),
            colors=PREDICTED_COLOR,
            point_size=PREDICTED_POINT_SIZE,
            point_shape="circle",
        )

    def show_trace(self, points: np.ndarray) -> None:
        """Draw the ball's path so far as a line ((K, 3) points; K < 2 hides it)."""
        if len(points) < 2:
            if self._trace is not None:
                self._trace.visible = False
            return
        self._trace = self.server.scene.add_line_segments(
            TRACE_NODE,
            trace_segments(np.asarray(points, np.float32)),
            colors=TRACE_COLOR,
            thickness=TRACE_THICKNESS,
        )

    def show_contact(self, point: np.ndarray | None) -> None:
        """Mark the ball centre at the impact (None hides the mark)."""
        visible = point is not None
        if visible:
            centre = np.asarray(point, float)
            self._contact.position = tuple(centre)
            self._contact_label.position = tuple(centre + CONTACT_LABEL_OFFSET)
        self._contact.visible = visible
        self._contact_label.visible = visible

    def show_caption(self, text: str | None, basket: Point) -> None:
        """A label above the basket (the outcome in replays); None hides it."""
        if text is None:
            if self._caption is not None:
                self._caption.visible = False
            return
        anchor = np.asarray(basket, float) + np.array([0.0, 0.0, CAPTION_HEIGHT])
        self._caption = self.server.scene.add_label(
            CAPTION_NODE, text, position=tuple(anchor), anchor="bottom-center"
        )

    def show_sightings(self, sightings: Sightings | None, record: EpisodeRecord | None) -> None:
        """Draw what a sensor-planned fly's planning saw and decided (None: nothing).

        :meth:`show_frame` then draws it as it was at each frame's time.
        """
        self.sightings.set(sightings, record)

    def clear_episode(self) -> None:
        """Remove what an episode drew: predicted path, trace, contact, caption, sightings."""
        self.sightings.clear()
        self.show_predicted_path(None)
        self.show_trace(np.zeros((0, 3)))
        self.show_contact(None)
        self.show_caption(None, (0.0, 0.0, 0.0))

    def show_frame(self, record: EpisodeRecord, index: int) -> None:
        """Everything at record sample ``index``: arm, ball, trace, contact mark."""
        with self.server.atomic():
            self.show_arm(record.q[index])
            self.show_ball(record.ball_pos[index])
            self.show_trace(ball_trace(record, index))
            hit = 0 <= record.contact_index <= index
            self.show_contact(record.ball_pos[record.contact_index] if hit else None)
            self.sightings.show_at(float(record.t[index]))
