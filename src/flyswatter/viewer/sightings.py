"""What a sensor-planned fly's planning saw and decided, drawn in the 3-D scene.

Beside the episode (:mod:`flyswatter.viewer.scene`), for a fly planned from the sensor's
observations (:class:`~flyswatter.flight.sightings.Sightings` on the result):

* the fly's true path before the first touch (the record's ball), a thin dark line;
* the observations that have arrived, as blue dots;
* the latest planning call's estimate: its predicted path up to its planned contact, a
  teal line, inside a translucent tube of the prediction's bound along it (the bound's
  standard deviations of the predicted position's spread);
* every planning call's aimed interception point so far, a small grey sphere each, and
  the last committed one highlighted (violet, larger) inside a translucent sphere of
  its bound.

Drawn as time passes (:meth:`SightingsLayer.show_at`): the observations as they arrive,
each call's aim once it begins, until the first touch, after which the drawing stays as
the planning left it. A layer with no sightings (a hovering fly) draws nothing.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh
import viser

from flyswatter.flight.sightings import PlanningCall, Sightings
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.viewer.playback import trace_segments

ROOT = "/episode/sightings"
TRUE_PATH_NODE = f"{ROOT}/true_path"
OBSERVATIONS_NODE = f"{ROOT}/observations"
ESTIMATE_NODE = f"{ROOT}/estimate"
TUBE_NODE = f"{ROOT}/tube"
AIMS_NODE = f"{ROOT}/aims"
COMMITTED_NODE = f"{ROOT}/committed"
BOUND_NODE = f"{ROOT}/bound"
NODES = (TRUE_PATH_NODE, OBSERVATIONS_NODE, ESTIMATE_NODE, TUBE_NODE, AIMS_NODE,
         COMMITTED_NODE, BOUND_NODE)  # fmt: skip

TRUE_PATH_COLOR = (35, 35, 40)  # the fly's own colour
TRUE_PATH_THICKNESS = 0.004  # [m]
OBSERVATION_COLOR = (30, 110, 240)
OBSERVATION_SIZE = 0.01  # [m]
ESTIMATE_COLOR = (0, 160, 160)
ESTIMATE_THICKNESS = 0.005  # [m]
TUBE_OPACITY = 0.15
TUBE_SPHERES = 12  # spheres of the bound along the estimate's path
AIM_COLOR = (150, 150, 150)
AIM_RADIUS = 0.012  # [m]
COMMITTED_COLOR = (120, 60, 220)
COMMITTED_RADIUS = 0.02  # [m]
BOUND_OPACITY = 0.2
MAX_TRUE_PATH_POINTS = 240


def true_path(record: EpisodeRecord, max_points: int = MAX_TRUE_PATH_POINTS) -> np.ndarray:
    """The ball's true path until the first touch (the whole record without one) [m], (K, 3)."""
    end = record.contact_index if record.contact_index >= 0 else len(record) - 1
    stride = max(1, math.ceil((end + 1) / max_points))
    picked = list(range(0, end + 1, stride))
    if picked[-1] != end:
        picked.append(end)
    return record.ball_pos[picked]


def tube_mesh(centres: np.ndarray, radii: np.ndarray) -> trimesh.Trimesh:
    """Spheres of ``radii`` [m] at ``centres`` [m], as one mesh (the bound's tube)."""
    spheres = []
    for centre, radius in zip(centres, radii, strict=True):
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=max(float(radius), 1e-4))
        sphere.apply_translation(centre)
        spheres.append(sphere)
    mesh = trimesh.util.concatenate(spheres)
    assert isinstance(mesh, trimesh.Trimesh)
    return mesh


class SightingsLayer:
    """The sightings' drawings in one viser server (see the module).

    Args:
        server: the viser server to draw in.
    """

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.sightings: Sightings | None = None
        self._until = math.inf  # the first touch: nothing new is drawn after it
        self._shown: tuple[int, int] | None = None  # (observations, calls) on screen
        self._whole = False  # a refused fly's episode has no time: all is drawn at once

    def set(self, sightings: Sightings | None, record: EpisodeRecord | None) -> None:
        """Draw ``sightings`` of the episode of ``record`` from its start (None: clear).

        A refused fly's record is its one waiting sample: everything is drawn at once.
        """
        self.clear()
        if sightings is None or record is None or len(record) == 0:
            return
        self.sightings = sightings
        touched = record.contact_index >= 0
        self._until = float(record.t[record.contact_index]) if touched else math.inf
        self._whole = len(record) == 1
        if not self._whole:
            self.server.scene.add_line_segments(
                TRUE_PATH_NODE, trace_segments(true_path(record).astype(np.float32)),
                colors=TRUE_PATH_COLOR, thickness=TRUE_PATH_THICKNESS,
            )  # fmt: skip
        self.show_at(0.0)

    def clear(self) -> None:
        """Remove every drawing of the sightings."""
        for node in NODES:
            self.server.scene.remove_by_name(node)
        self.sightings, self._shown = None, None

    def show_at(self, t: float) -> None:
        """Draw what had been seen and decided by ``t`` [s] (``inf``: everything)."""
        sightings = self.sightings
        if sightings is None:
            return
        until = math.inf if self._whole else min(t, self._until)
        seen = sightings.seen_by(until)
        calls = sightings.calls_by(until)
        before, self._shown = self._shown, (len(seen.measured_at), len(calls))
        scene = self.server.scene
        if self._shown[0] and (before is None or before[0] != self._shown[0]):
            scene.add_point_cloud(
                OBSERVATIONS_NODE, seen.position.astype(np.float32), colors=OBSERVATION_COLOR,
                point_size=OBSERVATION_SIZE, point_shape="circle",
            )  # fmt: skip
        if not calls or (before is not None and before[1] == len(calls)):
            return
        self._draw_estimate(sightings, calls[-1])
        aims = [call.aim for call in calls if call.aim is not None]
        if aims:
            scene.add_point_cloud(
                AIMS_NODE, np.array(aims, np.float32), colors=AIM_COLOR,
                point_size=2 * AIM_RADIUS, point_shape="circle",
            )  # fmt: skip
        committed = next((call for call in reversed(calls) if call.committed), None)
        if committed is None or committed.aim is None:
            return
        aim = np.asarray(committed.aim, float)
        scene.add_icosphere(COMMITTED_NODE, radius=COMMITTED_RADIUS, color=COMMITTED_COLOR,
                            position=aim, cast_shadow=False)  # fmt: skip
        if committed.bound:
            scene.add_icosphere(
                BOUND_NODE, radius=committed.bound, color=COMMITTED_COLOR,
                opacity=BOUND_OPACITY, position=aim, cast_shadow=False,
            )  # fmt: skip

    def _draw_estimate(self, sightings: Sightings, call: PlanningCall) -> None:
        """The call's predicted path and the tube of its bound along it."""
        times = call.path_times()
        path = call.predicted(times)
        scene = self.server.scene
        scene.add_line_segments(
            ESTIMATE_NODE, trace_segments(path.astype(np.float32)), colors=ESTIMATE_COLOR,
            thickness=ESTIMATE_THICKNESS,
        )  # fmt: skip
        picks = np.linspace(0, len(times) - 1, TUBE_SPHERES).round().astype(int)
        tube = tube_mesh(path[picks], sightings.bound_along(call, times[picks]))
        scene.add_mesh_simple(
            TUBE_NODE, tube.vertices, tube.faces, color=ESTIMATE_COLOR, opacity=TUBE_OPACITY,
            cast_shadow=False, receive_shadow=False,
        )  # fmt: skip
