"""The bag's visualization_msgs markers of an episode: the scene, the contact, the sightings.

Built on a rosbags typestore's types (``types``: the message classes by name) for
:mod:`flyswatter.export.rosbag`, which writes them:

* :func:`scene_markers` -- the basket, the planned ball path and the ball, at t = 0;
* :func:`contact_marker` -- the ball centre at the first touch;
* :func:`sightings_markers` -- for a fly planned from the sensor's observations
  (:class:`~flyswatter.flight.sightings.Sightings`), what its planning saw and decided:
  at t = 0 the fly's true path until the first touch; at each planning call's time the
  observations arrived by then, the call's estimate (its predicted path up to its aim,
  and a sphere of the prediction's bound there), its aimed interception point (one
  marker per call, kept), and the last committed aim highlighted; at the touch (or the
  episode's end) every observation that had arrived by then.
"""

from __future__ import annotations

import math

import numpy as np

from flyswatter.config import WORLD
from flyswatter.flight.sightings import launch_point
from flyswatter.model import ballistics

WORLD_FRAME = "world"
BALL_FRAME = "ball"
SIGHTINGS_NAMESPACES = ("true path", "observations", "estimate", "bound", "aim", "committed aim")
TRUE_PATH_RGBA = (0.15, 0.15, 0.18, 0.9)
OBSERVATION_RGBA = (0.12, 0.43, 0.94, 1.0)
OBSERVATION_SIZE = 0.008  # [m]
ESTIMATE_RGBA = (0.0, 0.63, 0.63, 0.9)
BOUND_RGBA = (0.47, 0.24, 0.86, 0.2)
AIM_RGBA = (0.6, 0.6, 0.6, 1.0)
AIM_SIZE = 0.024  # [m]
COMMITTED_RGBA = (0.47, 0.24, 0.86, 1.0)
COMMITTED_SIZE = 0.04  # [m]
LINE_WIDTH = 0.004  # [m]


def nanoseconds(t: float) -> int:
    """A time [s] in whole nanoseconds, the bag's stamps."""
    return round(t * 1e9)


def stamp(types, t: float):
    """builtin_interfaces/Time of ``t`` [s]."""
    ns = nanoseconds(t)
    return types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def header(types, t: float, frame: str):
    """std_msgs/Header at ``t`` [s] in ``frame``."""
    return types["std_msgs/msg/Header"](stamp=stamp(types, t), frame_id=frame)


def point(types, p):
    """geometry_msgs/Point of a 3-vector [m]."""
    return types["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2]))


def marker(types, t: float, frame: str, ns: str, kind: int, position, scale, rgba, **extra):
    """One visualization_msgs/Marker (ADD) of ``kind`` at ``position`` [m] in ``frame``.

    ``extra``: ``marker_id`` (default 0; a marker replaces the last of its ``ns`` and id),
    ``frame_locked``, ``points`` (geometry_msgs/Point) for lists and strips.
    """
    pose = types["geometry_msgs/msg/Pose"](
        position=point(types, position),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return types["visualization_msgs/msg/Marker"](
        header=header(types, t, frame),
        ns=ns,
        id=extra.get("marker_id", 0),
        type=kind,
        action=0,
        pose=pose,
        scale=types["geometry_msgs/msg/Vector3"](*map(float, scale)),
        color=types["std_msgs/msg/ColorRGBA"](*map(float, rgba)),
        lifetime=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=extra.get("frame_locked", False),
        points=extra.get("points", []),
        colors=[],
        texture_resource="",
        texture=types["sensor_msgs/msg/CompressedImage"](
            header=header(types, t, ""), format="", data=np.zeros(0, dtype=np.uint8)
        ),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=types["visualization_msgs/msg/MeshFile"](
            filename="", data=np.zeros(0, dtype=np.uint8)
        ),
        mesh_use_embedded_materials=False,
    )


def scene_markers(types, result):
    """The basket, the planned ball path and the ball, at t = 0."""
    Marker = types["visualization_msgs/msg/Marker"]
    radius = WORLD.ball_radius
    basket = marker(types, 0.0, WORLD_FRAME, "basket", Marker.CYLINDER,
                    (*result.basket[:2], 0.005), (2 * WORLD.basket_radius,
                    2 * WORLD.basket_radius, 0.01), (0.1, 0.2, 0.6, 0.6))  # fmt: skip
    ball = marker(types, 0.0, BALL_FRAME, "ball", Marker.SPHERE, (0.0, 0.0, 0.0),
                  (2 * radius,) * 3, (1.0, 0.85, 0.1, 1.0), frame_locked=True)  # fmt: skip
    markers = [basket, ball]
    if result.planned_launch_velocity is not None:
        fly = launch_point(result.fly, result.sightings)  # a moving fly's: where it was met
        v0 = np.asarray(result.planned_launch_velocity, float)
        flight, _ = ballistics.landing_point(fly, v0, result.gravity, radius)
        path = [
            point(types, ballistics.position_at(fly, v0, result.gravity, s))
            for s in np.linspace(0.0, flight, 60)
        ]
        markers.append(marker(types, 0.0, WORLD_FRAME, "planned ball path", Marker.LINE_STRIP,
                              (0.0, 0.0, 0.0), (0.005, 0.0, 0.0), (0.2, 0.8, 0.3, 0.9),
                              points=path))  # fmt: skip
    return types["visualization_msgs/msg/MarkerArray"](markers=markers)


def contact_marker(types, record):
    """The ball centre at the first touch, at its time."""
    Marker = types["visualization_msgs/msg/Marker"]
    k = int(record.contact_index)
    t = float(record.t[k])
    touch = marker(types, t, WORLD_FRAME, "contact", Marker.SPHERE, record.ball_pos[k],
                   (0.012,) * 3, (0.9, 0.1, 0.1, 1.0))  # fmt: skip
    return types["visualization_msgs/msg/MarkerArray"](markers=[touch])


def sightings_markers(types, result) -> list[tuple[float, object]]:
    """The sightings of ``result`` as (time [s], MarkerArray), in time order (see the module).

    Empty for a result without sightings (a hovering fly, a fly planned on its true path).
    A refused fly's record is its one waiting sample: no true path, every call, and the
    last observations at the last call's time.
    """
    sightings, record = result.sightings, result.record
    if sightings is None or record is None or len(record) == 0:
        return []
    Marker = types["visualization_msgs/msg/Marker"]
    Array = types["visualization_msgs/msg/MarkerArray"]
    origin = (0.0, 0.0, 0.0)
    touched = record.contact_index >= 0
    end = int(record.contact_index) if touched else len(record) - 1
    refused = len(record) == 1
    until = math.inf if refused else float(record.t[end])

    def dots(t: float):
        seen = sightings.seen_by(t).position
        return marker(types, t, WORLD_FRAME, "observations", Marker.POINTS, origin,
                      (OBSERVATION_SIZE, OBSERVATION_SIZE, 0.0), OBSERVATION_RGBA,
                      points=[point(types, p) for p in seen])  # fmt: skip

    out: list[tuple[float, object]] = []
    if not refused:
        truth = [point(types, p) for p in record.ball_pos[: end + 1]]
        out.append((0.0, Array(markers=[
            marker(types, 0.0, WORLD_FRAME, "true path", Marker.LINE_STRIP, origin,
                   (LINE_WIDTH, 0.0, 0.0), TRUE_PATH_RGBA, points=truth),
        ])))  # fmt: skip
    for index, call in enumerate(sightings.calls):
        if call.time > until:
            break
        path = [point(types, p) for p in call.predicted(call.path_times())]
        markers = [
            dots(call.time),
            marker(types, call.time, WORLD_FRAME, "estimate", Marker.LINE_STRIP, origin,
                   (LINE_WIDTH, 0.0, 0.0), ESTIMATE_RGBA, points=path),
        ]  # fmt: skip
        if call.aim is not None:
            markers.append(marker(types, call.time, WORLD_FRAME, "aim", Marker.SPHERE, call.aim,
                                  (AIM_SIZE,) * 3, AIM_RGBA, marker_id=index))  # fmt: skip
        if call.committed and call.aim is not None:
            markers.append(marker(types, call.time, WORLD_FRAME, "committed aim", Marker.SPHERE,
                                  call.aim, (COMMITTED_SIZE,) * 3, COMMITTED_RGBA))  # fmt: skip
            diameter = 2.0 * float(call.bound or 0.0)
            markers.append(marker(types, call.time, WORLD_FRAME, "bound", Marker.SPHERE,
                                  call.aim, (diameter,) * 3, BOUND_RGBA))  # fmt: skip
        out.append((call.time, Array(markers=markers)))
    if refused:
        until = sightings.calls[-1].time if sightings.calls else 0.0
    out.append((until, Array(markers=[dots(until)])))
    return out
