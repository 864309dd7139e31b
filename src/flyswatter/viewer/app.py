"""The live viewer behind ``flyswatter view``: place the fly and the basket, swat, watch.

The panel holds the scenario (fly and basket as number inputs, kept in sync
with draggable gizmos in the scene; the fly hovering, or a ``constant`` or ``toss`` fly
at a velocity, planned from what a sensor sees of it and drawn with what its planning
saw and decided, :mod:`flyswatter.viewer.sightings`), the mode, gravity, impact model
and physics, the Swat and Reset buttons and the playback speed. Swat plans, draws the
predicted ball path at once, simulates, then animates the episode in real
time (arm, ball, trace, contact point) and shows the outcome and the plots.
Whatever the input, the panel says what happened: invalid placements,
unreachable flies and a mode that is not installed are reported there, never
raised.

One worker thread animates at a time; Swat, Reset and any placement change
cancel it first.
"""

from __future__ import annotations

import threading
import time
import traceback

import numpy as np
import viser

from flyswatter.config import WORLD, PreciseConfig, SeedConfig
from flyswatter.errors import FlyswatterError
from flyswatter.flight.sightings import launch_point
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import IMPACT_KINDS
from flyswatter.planning.base import Planner
from flyswatter.simulation.registry import (
    DEFAULT_MODE,
    DEFAULT_PHYSICS,
    MODES,
    PHYSICS,
)
from flyswatter.simulation.result import EpisodeResult, Status
from flyswatter.simulation.system import System
from flyswatter.viewer import plots
from flyswatter.viewer.playback import (
    DISPLAY_RATE,
    outcome_markdown,
    predicted_path,
    problem_markdown,
    progress_markdown,
    sample_index,
)
from flyswatter.viewer.scene import SwatScene
from flyswatter.viewer.settings import FLY_MOTIONS, Settings, mode_availability

DEFAULT_FLY = (0.63, 0.63, 0.63)  # [m], a case of the report that seed mode lands
DEFAULT_BASKET = (3.0, -2.0)  # [m], x and y; the basket stands on z = 0
DEFAULT_VELOCITY = (0.0, -0.3, 0.0)  # [m/s]: a moving fly's, when one is chosen
POSITION_STEP = 0.01  # [m] of the number inputs
POSITION_DECIMALS = 3  # gizmo positions are rounded to this in the inputs
GRAVITY_STEP = 0.1  # [m/s^2]
RESTITUTION_STEP = 0.05
SPEED_RANGE = (0.1, 3.0)  # playback speed, episode seconds per wall second
SPEED_STEP = 0.05
GIZMO_SCALE = 0.35  # [m]
# The panel covers the right of the window: the default view frames the scene
# in the rest (narrower than the window) and moves right, so the scene sits left.
PANEL_SHIFT = 0.3
VIEW_ASPECT = 1.1
PANEL_TITLE = "flyswatter"
PLACEHOLDER_IMAGE = np.full((8, 8, 3), 255, dtype=np.uint8)
FLY_GIZMO = "/controls/fly"
BASKET_GIZMO = "/controls/basket"


class ViewerApp:
    """The panel, the gizmos and the animation worker of one viser server.

    Args:
        server: the viser server to build the viewer in.
        robot: the robot model (a new :class:`SwatterRobot` if None).
    """

    def __init__(self, server: viser.ViserServer, robot: SwatterRobot | None = None) -> None:
        self.server = server
        self.robot = robot or SwatterRobot()
        self.scene = SwatScene(server, self.robot)
        self._planners: dict[str, Planner] = {}
        self._unavailable = mode_availability()
        self._command_lock = threading.RLock()  # one Swat / Reset / placement at a time
        self._cancel = threading.Event()
        self._worker: threading.Thread | None = None
        self._syncing = False  # True while inputs and gizmos are being matched
        self.last_result: EpisodeResult | None = None
        self._build_panel()
        self._build_gizmos()
        self.scene.set_camera(
            DEFAULT_FLY, (*DEFAULT_BASKET, 0.0), shift_right=PANEL_SHIFT, aspect=VIEW_ASPECT
        )
        self._placement_changed()

    # -- construction -------------------------------------------------------

    def _default_mode(self) -> str:
        if self._unavailable.get(DEFAULT_MODE) is None:
            return DEFAULT_MODE
        return next((m for m in MODES if self._unavailable[m] is None), MODES[0])

    def _build_panel(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        gui.set_panel_label(PANEL_TITLE)
        gui.add_markdown(
            "A UR10 swats a fly (the dark ball) into the green basket. Drag the gizmos "
            "or type positions, then press **Swat**."
        )
        with gui.add_folder("Scenario"):
            self.fly_input = gui.add_vector3(
                "Fly [m]", DEFAULT_FLY, step=POSITION_STEP, hint="ball centre x, y, z"
            )
            self.basket_input = gui.add_vector2(
                "Basket [m]", DEFAULT_BASKET, step=POSITION_STEP, hint="basket centre x, y (z = 0)"
            )
            self.motion_input = gui.add_dropdown(
                "Fly motion", FLY_MOTIONS, initial_value="hover",
                hint="a moving fly is planned from a 100 Hz sensor's noisy observations",
            )  # fmt: skip
            self.velocity_input = gui.add_vector3(
                "Fly velocity [m/s]", DEFAULT_VELOCITY, step=POSITION_STEP, disabled=True
            )
            self.mode_input = gui.add_dropdown("Mode", MODES, initial_value=self._default_mode())
            self.gravity_input = gui.add_number(
                "Gravity [m/s²]", WORLD.default_gravity, step=GRAVITY_STEP, hint="z, negative"
            )
            self.impact_input = gui.add_dropdown("Impact", IMPACT_KINDS, initial_value="transfer")
            self.restitution_input = gui.add_number(
                "Restitution", 1.0, min=0.0, max=1.0, step=RESTITUTION_STEP, disabled=True
            )
            self.physics_input = gui.add_dropdown(
                "Physics", PHYSICS, initial_value=DEFAULT_PHYSICS,
                hint="kinematic: the ideal arm; mujoco: a torque-driven arm and a ball body",
            )  # fmt: skip
        self.swat_button = gui.add_button("Swat", color="green", icon=viser.Icon.PLAYER_PLAY)
        self.reset_button = gui.add_button("Reset", icon=viser.Icon.REFRESH)
        self.speed_input = gui.add_slider(
            "Playback speed", *SPEED_RANGE, step=SPEED_STEP, initial_value=1.0
        )
        self.status = gui.add_markdown("")
        self.progress = gui.add_markdown("")
        with gui.add_folder("Plots"):
            self.joint_plot = gui.add_image(PLACEHOLDER_IMAGE, label="joint speeds", visible=False)
            self.tip_plot = gui.add_image(PLACEHOLDER_IMAGE, label="tip speed", visible=False)

        self.fly_input.on_update(lambda _: self._input_moved())
        self.basket_input.on_update(lambda _: self._input_moved())
        for handle in (
            self.mode_input, self.gravity_input, self.restitution_input, self.physics_input,
            self.velocity_input,
        ):  # fmt: skip
            handle.on_update(lambda _: self._placement_changed())
        self.impact_input.on_update(lambda _: self._impact_changed())
        self.motion_input.on_update(lambda _: self._motion_changed())
        self.swat_button.on_click(lambda _: self.swat())
        self.reset_button.on_click(lambda _: self.reset())

    def _build_gizmos(self) -> None:
        scene = self.server.scene
        self.fly_gizmo = scene.add_transform_controls(
            FLY_GIZMO,
            scale=GIZMO_SCALE,
            disable_rotations=True,
            position=self.fly_input.value,
        )
        self.basket_gizmo = scene.add_transform_controls(
            BASKET_GIZMO,
            scale=GIZMO_SCALE,
            disable_rotations=True,
            active_axes=(True, True, False),
            position=(*self.basket_input.value, 0.0),
        )
        self.fly_gizmo.on_update(lambda _: self._gizmo_moved())
        self.basket_gizmo.on_update(lambda _: self._gizmo_moved())

    # -- reading the panel --------------------------------------------------

    def settings(self) -> Settings:
        """The panel's current values."""
        basket_xy = self.basket_input.value
        return Settings(
            fly=tuple(float(v) for v in self.fly_input.value),  # type: ignore[arg-type]
            basket=(float(basket_xy[0]), float(basket_xy[1]), 0.0),
            mode=str(self.mode_input.value),
            gravity=float(self.gravity_input.value),
            impact=str(self.impact_input.value),
            restitution=float(self.restitution_input.value),
            physics=str(self.physics_input.value),
            fly_motion=str(self.motion_input.value),
            fly_velocity=tuple(float(v) for v in self.velocity_input.value),  # type: ignore[arg-type]
        )

    def _planner(self, mode: str) -> Planner:
        """The (cached) planner of ``mode``; ImportError if it is not installed."""
        if mode not in self._planners:
            self._planners[mode] = System(mode, robot=self.robot).planner
        return self._planners[mode]

    def _problem(self, settings: Settings) -> str | None:
        """Why the panel's settings cannot be swatted, or None."""
        reason = self._unavailable.get(settings.mode)
        if reason is not None:
            return reason
        try:
            settings.scenario()
        except FlyswatterError as exc:
            return str(exc)
        return None

    def _rest_pose(self, settings: Settings) -> np.ndarray:
        """The arm's start configuration for these settings [rad]."""
        try:
            return self._planner(settings.mode).start_configuration(settings.scenario())
        except (ImportError, FlyswatterError):  # the mode's own start, without its planner
            if settings.mode == "precise":
                return np.array(PreciseConfig().start_pose)
            return np.array(SeedConfig().home_positive_y)

    # -- events ---------------------------------------------------------------

    def _input_moved(self) -> None:
        """A number input changed: move its gizmo to match."""
        if self._syncing:
            return
        settings = self.settings()
        self._syncing = True
        try:
            self.fly_gizmo.position = settings.fly
            self.basket_gizmo.position = settings.basket
        finally:
            self._syncing = False
        self._placement_changed()

    def _gizmo_moved(self) -> None:
        """A gizmo was dragged: write its position into the number inputs."""
        if self._syncing:
            return
        fly = np.round(np.asarray(self.fly_gizmo.position, float), POSITION_DECIMALS)
        basket = np.round(np.asarray(self.basket_gizmo.position, float), POSITION_DECIMALS)
        self._syncing = True
        try:
            self.fly_input.value = (float(fly[0]), float(fly[1]), float(fly[2]))
            self.basket_input.value = (float(basket[0]), float(basket[1]))
        finally:
            self._syncing = False
        self._placement_changed()

    def _impact_changed(self) -> None:
        self.restitution_input.disabled = self.impact_input.value != "mirror"
        self._placement_changed()

    def _motion_changed(self) -> None:
        self.velocity_input.disabled = self.motion_input.value == "hover"
        self._placement_changed()

    def _placement_changed(self) -> None:
        """Any setting changed: stop the episode on screen, show the new set-up."""
        with self._command_lock:
            self._stop_worker()
            settings = self.settings()
            self.scene.clear_episode()
            self.scene.place_basket(settings.basket)
            self.scene.show_ball(settings.fly)
            self.scene.show_arm(self._rest_pose(settings))
            problem = self._problem(settings)
            self.status.content = problem_markdown(problem) if problem else "Ready: press **Swat**."
            self.progress.content = ""
            self._show_plots(None)

    # -- commands -------------------------------------------------------------

    def swat(self) -> None:
        """Plan, show the predicted path, simulate and animate (in a worker thread)."""
        with self._command_lock:
            self._stop_worker()
            self._cancel = threading.Event()
            self._worker = threading.Thread(
                target=self._run_episode,
                args=(self.settings(), self._cancel),
                name="flyswatter-swat",
                daemon=True,
            )
            self._worker.start()

    def reset(self) -> None:
        """Stop any episode and put every setting back to its default."""
        with self._command_lock:
            self._stop_worker()
            self._syncing = True
            try:
                self.fly_input.value = DEFAULT_FLY
                self.basket_input.value = DEFAULT_BASKET
                self.mode_input.value = self._default_mode()
                self.gravity_input.value = WORLD.default_gravity
                self.impact_input.value = "transfer"
                self.restitution_input.value = 1.0
                self.restitution_input.disabled = True
                self.physics_input.value = DEFAULT_PHYSICS
                self.motion_input.value = "hover"
                self.velocity_input.value = DEFAULT_VELOCITY
                self.velocity_input.disabled = True
                self.speed_input.value = 1.0
                self.fly_gizmo.position = DEFAULT_FLY
                self.basket_gizmo.position = (*DEFAULT_BASKET, 0.0)
            finally:
                self._syncing = False
            self.last_result = None
            self._placement_changed()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the running episode to end; True if none is running."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
        return worker is None or not worker.is_alive()

    def _stop_worker(self) -> None:
        self._cancel.set()
        if self._worker is not None and self._worker is not threading.current_thread():
            self._worker.join()
        self._worker = None

    # -- the episode (worker thread) ----------------------------------------

    def _run_episode(self, settings: Settings, cancel: threading.Event) -> None:
        """Plan, draw, simulate and animate one swat; report everything in the panel."""
        try:
            problem = self._problem(settings)
            if problem is not None:
                self.status.content = problem_markdown(problem)
                return
            scenario = settings.scenario()
            planner = self._planner(settings.mode)
            self.status.content = "Planning…"
            self.scene.clear_episode()
            system = System(
                settings.mode, settings.physics, planner=planner, sensor=settings.sensor()
            )
            planned = system.plan(scenario)  # a refusal: the result gives its reason
            if planned.plan is not None:
                start = launch_point(scenario.fly, planned.sightings)
                path = predicted_path(start, planned.plan.ballistic, scenario.gravity)
                self.scene.show_predicted_path(path)
            self.status.content = "Simulating…"
            result = system.run(scenario, planned)
            self.last_result = result
            if cancel.is_set():
                return
            self.scene.show_sightings(result.sightings, result.record)
            if result.status is Status.UNREACHABLE:
                self.status.content = outcome_markdown(result)
                return
            self._show_plots(result)
            self.status.content = "Swatting…"
            self._show_gizmos(False)  # they would hide the swatter at the fly
            if self._animate(result, cancel):
                self.status.content = outcome_markdown(result)
        except (FlyswatterError, ImportError) as exc:
            self.status.content = problem_markdown(str(exc))
        except Exception as exc:  # a bug must show in the panel, not hang it on "Planning…"
            traceback.print_exc()
            self.status.content = f"**Internal error:** {type(exc).__name__}: {exc}"
        finally:
            self._show_gizmos(True)

    def _show_gizmos(self, visible: bool) -> None:
        self.fly_gizmo.visible = visible
        self.basket_gizmo.visible = visible

    def _animate(self, result: EpisodeResult, cancel: threading.Event) -> bool:
        """Play the record in real time (times the speed slider); False if cancelled."""
        record = result.record
        assert record is not None
        episode_time = 0.0
        last_wall = time.perf_counter()
        end = float(record.t[-1])
        shown_contact = False
        while not cancel.is_set():
            index = sample_index(record.t, episode_time)
            if not shown_contact and 0 <= record.contact_index < index:
                index, shown_contact = record.contact_index, True  # never skip the impact
                episode_time = float(record.t[index])
            self.scene.show_frame(record, index)
            self.progress.content = progress_markdown(record, index)
            if episode_time >= end:
                return True
            cancel.wait(1.0 / DISPLAY_RATE)
            now = time.perf_counter()
            episode_time = min(
                end, episode_time + (now - last_wall) * float(self.speed_input.value)
            )
            last_wall = now
        return False

    def _show_plots(self, result: EpisodeResult | None) -> None:
        """Draw the plots of ``result``, or hide them (None)."""
        if result is None or result.record is None:
            self.joint_plot.visible = False
            self.tip_plot.visible = False
            return
        planned = result.planned_launch_velocity
        planned_speed = float(np.linalg.norm(planned)) if planned is not None else None
        self.joint_plot.image = plots.joint_speed_image(result.record)
        self.tip_plot.image = plots.tip_speed_image(result.record, planned_speed)
        self.joint_plot.visible = True
        self.tip_plot.visible = True
