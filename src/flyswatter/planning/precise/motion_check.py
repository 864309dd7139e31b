"""Is a planned swat safe, within the limits and clean at the ball? Proven, not sampled.

Precise mode plans a hit as three trajectories (:class:`Motion`): the approach
to the hit state, the brake after contact (the follow-through) and the return
to the start; after the return the arm rests there. :class:`MotionCheck`
returns a :class:`CheckResult`: ``failure`` None if the motion passes, else
the first reason it does not.

Every clearance is proven over whole time intervals by conservative
advancement (:mod:`flyswatter.safety.interval_proof`; the compiled core's ``MotionProof``),
and every check after the hit pose's runs in one call into the compiled core
(``MotionChecks``, which samples the motion as the checks reach it), from the joint speeds over
each interval and the lengths of the chain (``SelfCollision.reach``): between
two bodies only the joints between them count, the pan joint (about the
vertical axis through the base) changes no height and no distance from the
base, and a flying ball adds its own speed.

What is proven, each with its margin:

* every collision object of the arm and swatter above the ground, and the
  swatter outside the base sphere (``margins.ground``, ``margins.base``);
* every pair of non-adjacent bodies apart (``margins.self_distance``,
  :mod:`flyswatter.safety.self_collision`);
* before contact: every body by ``margins.waiting_ball`` from the waiting ball
  (for a path predicted from a sensor, widened by the aimed scenario's
  ``uncertainty``, and the final approach's travel with it) until the final approach
  (:mod:`flyswatter.planning.precise.final_approach`), then the plate clear of it
  until ``early_touch_window`` before the planned contact, and the handle and every
  link clear of it up to the contact (a moving fly's ball on its way in,
  :mod:`~flyswatter.planning.precise.incoming`);
* after contact: the handle and every link clear of the flying ball, the
  plate too (opening at least at ``separation_opening`` until
  ``SEPARATION_WINDOW`` has passed, then by its margin), until the ball lands
  (the arm at rest after its return included).

The ball margins cover the executed motion, which interpolates the plan's
samples linearly (the execution tolerance, from the motion's acceleration
bound). Within ``SEPARATION_WINDOW`` after
the contact the plate leaves the ball with no relative velocity (the
``transfer`` impact) and a first-order bound proves nothing; there the plate is
proven clear of the ball to second order, from the gap's curvature and a bound
on its third derivative, and opening: the gap at least ``separation_opening`` u^2 / 2 at
u after contact (:mod:`flyswatter.safety.separation`), and the episode
itself is compared with the plan (:mod:`flyswatter.safety.promise`). Joint
positions are checked on the trajectories' exact position extrema (computed
from Ruckig's phases, not taken from Ruckig, whose own are sometimes off), and
a torque-limited approach's speeds on its exact bound. Ruckig's approach and
return keep the planning speeds; its brake from the hit state, which starts
at the braking acceleration, can pass them by a little, and the episode's
own speeds are held within the UR10's by the controller's limiter and
checked by the promise. Torques by inverse dynamics (Earth gravity) of the
commands the simulator will execute, every control period, as the episode
measures them.
"""

from __future__ import annotations

import math

import numpy as np

from flyswatter.config import WORLD, PreciseConfig
from flyswatter.model import ballistics
from flyswatter.model.dynamics import _compiled_core as compiled_core
from flyswatter.model.dynamics import doubles
from flyswatter.model.robot import PLATE_NAME, SwatterRobot
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise.final_approach import (
    final_approach_length,
    plate_normal_speed,
    within_position_limits,
    within_speed_limits,
)
from flyswatter.planning.precise.incoming import AimedScenario
from flyswatter.planning.precise.verdicts import CheckFailure, CheckResult, Proven, torque_limit
from flyswatter.safety.clearance import Clearance as PoseClearance
from flyswatter.safety.clearance import ClearanceMonitor
from flyswatter.safety.interval_proof import Motion, Samples, Timeline
from flyswatter.safety.pair_bounds import DisplacementRates
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.safety.separation import SeparationProof
from flyswatter.trajectories.ruckig_motion import KinematicLimits

EXACT_CLEARANCE_BELOW = 0.10  # [m]: meshes higher than this are bounded by their spheres
# [s] after contact in which the plate is proven clear of the ball to second order; the
# margin is proven from then on
SEPARATION_WINDOW = 0.04
HOLD_PERIOD = 0.05  # [s], first sampling of the arm at rest while the ball still flies
ANCHOR_STRIDE = 8  # samples between exact distances of a close pair (self-collision)
ACCELERATION_SLACK = 1e-6  # relative: Ruckig's accelerations may exceed the limit by rounding
_FAR = 1e3  # [m]: a clearance that does not apply at a sample (the ball not yet flying)


class MotionCheck:
    """The checks of a planned motion, for one robot model, configuration and limits.

    Args:
        robot: the model (its data is used for the inverse dynamics).
        monitor: the ground and base clearances of the same model.
        config: margins and sampling periods.
        limits: the planning limits (their accelerations bound the joint speeds
            between samples).
        position_lower, position_upper: (6,) joint limits [rad].
        bodies: the self-collision bodies of the same model (built here if not given).
    """

    def __init__(
        self,
        robot: SwatterRobot,
        monitor: ClearanceMonitor,
        config: PreciseConfig,
        limits: KinematicLimits,
        position_lower: np.ndarray,
        position_upper: np.ndarray,
        bodies: SelfCollision | None = None,
    ) -> None:
        self.robot, self.monitor, self.config, self.limits = robot, monitor, config, limits
        self.lower, self.upper = position_lower, position_upper
        self.bodies = bodies or SelfCollision(robot)
        self.acceleration = np.asarray(limits.acceleration) * (1.0 + ACCELERATION_SLACK)
        names = self.bodies.names
        self.plate = names.index(PLATE_NAME)
        self.others = [k for k in range(len(names)) if k != self.plate]  # all but the plate
        self.capsule_columns = np.array([k != self.plate for k in range(len(names))])
        # the ball gaps of _ball_gaps, in the compiled core
        self._ball_clearance = compiled_core().BallClearance(
            self.bodies.capsules,
            self.bodies.capsule_radii,
            self.plate,
            np.asarray(monitor.plate_half_extents, float),
            WORLD.ball_radius,
        )
        self.reach = self.bodies.reach[:, 1:]  # (K, 6): joints 1..6
        rates = DisplacementRates.of(self.bodies, monitor.ground_names)
        self.ground_rates, self.base_rates, self.self_rates = rates.ground, rates.base, rates.pairs
        self.speed = np.asarray(limits.velocity, float)
        # the proofs of every clearance, the refinement loop included, in the compiled core
        broad_phase, hulls = self.bodies.compiled
        self._proof = compiled_core().MotionProof(
            bodies=broad_phase,
            hulls=hulls,
            ground=monitor.compiled,
            balls=self._ball_clearance,
            ground_rates=doubles(self.ground_rates),
            base_rates=doubles(self.base_rates),
            self_rates=doubles(self.self_rates),
            reach=doubles(self.reach),
            exact_below=EXACT_CLEARANCE_BELOW,
            ball_radius=WORLD.ball_radius,
            plate=self.plate,
            anchor_stride=ANCHOR_STRIDE,
        )
        # the last hit pose's verdict (hit_pose), by the pose's bytes and the margins
        self._last_hit: tuple[tuple, CheckResult | None] | None = None
        self._last_speed: tuple[tuple[bytes, bytes], float] | None = None  # by the hit state
        self.separation = SeparationProof(
            robot,
            self.reach[self.plate],
            np.asarray(limits.jerk, float),
            np.asarray(monitor.plate_half_extents, float),
            WORLD.ball_radius,
            config.separation_opening,
        )
        # every check of __call__ after the hit pose's, in one call into the compiled core
        self._checks = compiled_core().MotionChecks(
            self._proof, robot.dynamics._core, self.separation._core, self.plate
        )

    def __call__(
        self,
        scenario: Scenario,
        q_hit: np.ndarray,
        launch_velocity: np.ndarray,
        motion: Motion,
        repeats_from: float | None = None,
    ) -> CheckResult:
        """Is the whole motion safe, within the limits, and clean at the ball?

        The checks, cheapest and most often failing first: the hit pose clear
        of the ground, the base and itself; the plate and arm clear of the waiting ball;
        the joint positions within their limits; the ground and base clearances;
        inverse-dynamics torques within the UR10's; the self clearance; the
        ball's flight clear of the swatter and the arm (see the module's text). All
        but the hit pose's in one call into the compiled core, which calls back for the
        joint limits.

        Args:
            scenario: the fly (waiting ball) and the gravity of its flight.
            q_hit: the joints at contact [rad].
            launch_velocity: the ball's velocity after contact [m/s, world].
            motion: the approach, brake and return.
            repeats_from: when the motion repeats, from this time [s] on, the configurations
                of one that passed (a re-timed approach's, from Ruckig's tail on), the self
                clearance (of the configuration alone) is proven and measured only before.
        """
        cfg = self.config
        at_hit = self.hit_pose(q_hit)
        if at_hit is not None:
            return at_hit
        timeline = Timeline(motion)
        contact = timeline.contact
        # the executed motion's deviation from the plan: linear interpolation between
        # samples one control period apart, |q - q_plan| <= A dt^2 / 8 per joint
        acceleration = timeline.peak_acceleration(self.acceleration)
        tolerance = float(self.reach[self.plate] @ acceleration) * cfg.control_period**2 / 8
        fly = scenario.fly_position
        flight = ballistics.time_to_height(
            fly, launch_velocity, scenario.gravity, WORLD.ball_radius
        )
        landing = contact + flight
        separated = contact + SEPARATION_WINDOW  # the plate's gap proven from then on
        qd_hit = motion.brake.at_time(0.0)[1]
        # a path predicted from a sensor's: the bound on the true ball's distance from it
        widening = scenario.uncertainty if isinstance(scenario, AimedScenario) else 0.0
        final = final_approach_length(
            self.plate_normal_speed(q_hit, qd_hit), cfg.margins, contact,
            cfg.early_touch_window, widening,
        )  # fmt: skip
        period = cfg.check_period
        # a moving fly's waiting ball: on its way in, in pieces whose spans' ends are samples
        incoming = scenario.before_contact(contact) if isinstance(scenario, AimedScenario) else None
        spans = [] if incoming is None else [t for piece in incoming for t in piece[3:5]]
        # the pieces tile their span up to the contact: every interval is one piece's
        ends, starts = spans[1:-1:2], spans[2::2]
        if incoming is not None and (
            spans[-1] != contact or any(a != b for a, b in zip(ends, starts, strict=True))
        ):
            raise ValueError("a moving fly's pieces must follow each other up to the contact")
        # the samples every check proves from: the motion every check period, the arm at
        # rest after it while the ball still flies, and the instants that bound the spans
        times = np.unique(
            np.concatenate(
                [
                    np.linspace(0.0, timeline.end, max(2, math.ceil(timeline.end / period) + 1)),
                    np.arange(timeline.end, landing, HOLD_PERIOD),
                    [contact - final, contact - cfg.early_touch_window, contact],
                    [separated, landing],
                    spans,
                ]
            )
        )
        margins, dt = cfg.margins, cfg.control_period
        failure, at, min_ground, min_base, min_self, torque_ratio = self._checks.check(
            timeline.proven(self.acceleration), times[times >= 0.0], contact=contact,
            end=timeline.end, final_start=contact - final,
            plate_until=contact - cfg.early_touch_window, separated=separated, landing=landing,
            repeats_from=repeats_from, fly=doubles(fly), incoming=incoming,
            waiting_margin=margins.waiting_ball + widening, tolerance=tolerance,
            ground_margin=margins.ground, base_margin=margins.base,
            self_margin=margins.self_distance,
            flying_margin=POST_CONTACT_TOLERANCE_FACTOR * tolerance,
            launch=doubles(launch_velocity), gravity=float(scenario.gravity), period=dt,
            periods=math.ceil(timeline.end / dt) + 1, contact_period=int(contact // dt),
            qd_hit=doubles(qd_hit), torque_limit=torque_limit(cfg),
            after=[motion.brake.compiled(), motion.back.compiled()],
            limits=lambda: self._limits(motion),
        )  # fmt: skip
        if failure == "":
            return CheckResult(None, torque_ratio, min_ground, min_base, "", min_self, final)
        if failure == "GROUND":
            lowest = self.clearance_at(timeline.state(np.array([at]))[0][0])
            return CheckResult(
                CheckFailure.APPROACH_GROUND if at < contact else CheckFailure.AFTER_CONTACT_GROUND,
                min_ground=min(min_ground, lowest.ground),
                lowest=lowest.lowest,
            )
        if failure == "BASE":
            return CheckResult(CheckFailure.BASE, min_base=min_base)
        if failure == "TORQUE":
            return CheckResult(CheckFailure.TORQUE, peak_torque_ratio=torque_ratio)
        if failure == "SELF":
            return CheckResult(CheckFailure.SELF, min_ground=min_ground, min_base=min_base)
        return CheckResult(CheckFailure[failure])

    def _limits(self, motion: Motion) -> str:
        """The joint limits' failure name, or "" if they hold.

        The positions on the exact extrema; a re-timed approach's speeds on its exact bound.
        """
        if not within_position_limits(motion, self.lower, self.upper):
            return CheckFailure.JOINT_LIMITS.name
        if not within_speed_limits(motion, self.speed):
            return CheckFailure.JOINT_SPEEDS.name
        return ""

    def hit_pose(self, q_hit: np.ndarray) -> CheckResult | None:
        """The hit pose's own checks: clear of the ground, the base and itself at contact.

        None if it passes, else the failed check's result. The verdict depends on the pose
        alone, so the last pose's is kept: a passing motion's re-timed approach and an
        approach put back through its pre-hit pose end at the same hit pose, which is not
        measured again.
        """
        cfg = self.config
        margins = cfg.margins
        pose = np.asarray(q_hit, float).tobytes()
        key = (pose, margins.ground, margins.base, margins.self_distance)
        if self._last_hit is not None and self._last_hit[0] == key:
            return self._last_hit[1]
        # placed once: the clearances and the self-distance read the same placements
        links, placements = self.bodies.placements_at(np.asarray(q_hit, float)[None])
        at_hit = self._clearance_of(links)
        verdict: CheckResult | None = None
        if at_hit.ground < cfg.margins.ground or at_hit.base < cfg.margins.base:
            verdict = CheckResult(
                CheckFailure.GROUND_AT_CONTACT,
                min_ground=at_hit.ground,
                min_base=at_hit.base,
                lowest=at_hit.lowest,
            )
        elif self.bodies.nearest(placements=placements[0], below=margins.self_distance) is not None:
            verdict = CheckResult(
                CheckFailure.SELF_AT_CONTACT, min_ground=at_hit.ground, min_base=at_hit.base
            )
        self._last_hit = (key, verdict)
        return verdict

    def plate_normal_speed(self, q_hit: np.ndarray, qd_hit: np.ndarray) -> float:
        """The plate's speed along its normal at the hit state [m/s].

        It sets the final approach's length
        (:func:`~flyswatter.planning.precise.final_approach.final_approach_time`). The
        last hit state's is kept, as :meth:`hit_pose` keeps its verdict: a re-timed
        approach ends at the same hit state.
        """
        key = (np.asarray(q_hit, float).tobytes(), np.asarray(qd_hit, float).tobytes())
        if self._last_speed is None or self._last_speed[0] != key:
            self._last_speed = (key, plate_normal_speed(self.robot, q_hit, qd_hit))
        return self._last_speed[1]

    def arm_in_waiting_ball_at_start(self, scenario: Scenario, motion: Motion) -> bool:
        """Whether the waiting ball is within its margin of the arm or handle at the start.

        The check's proof at its sample t = 0 (the start pose, at rest) with the waiting
        ball's margin: the check's own at t = 0 is never below (the final approach
        starts at t = 0 at the earliest), so every motion from that pose then fails.
        """
        timeline = Timeline(motion)
        first = Samples.of(timeline, np.zeros(1), self.bodies)
        at = (doubles(scenario.fly_position),)
        margin = self.config.margins.waiting_ball
        return not isinstance(scenario, AimedScenario) and (  # a moving fly's ball: elsewhere
            self.prove(Proven.WAITING_BALL, timeline, first, margin, self.others, at)[0] is not None
        )

    # --- the clearances ----------------------------------------------------------------

    def clearance_at(self, q: np.ndarray) -> PoseClearance:
        """The exact ground and base clearances at one configuration.

        On the closed-form placements the proofs sample (``SelfCollision.placements_at``),
        every mesh vertex by vertex, in the compiled core; they agree with
        :meth:`ClearanceMonitor.clearance` (Pinocchio's placements) to rounding.
        """
        return self._clearance_of(self.bodies.placements_at(np.asarray(q, float)[None])[0])

    def _clearance_of(self, links: np.ndarray) -> PoseClearance:
        """:meth:`clearance_at` of one configuration's link frames (1, 7, 4, 4)."""
        monitor = self.monitor
        return monitor.summary(monitor.ground_heights(links)[0], monitor.base_clearances(links)[0])

    def prove(
        self,
        clearance: Proven,
        timeline: Timeline,
        samples: Samples,
        margin: float,
        columns: list[int] | None = None,
        ball: tuple = (),
    ) -> tuple[float | None, float]:
        """Proves one clearance over the samples' span, in one call into the compiled core.

        Returns (None if it holds, else a time [s] where it fails; the smallest of the
        clearance's values at the samples [m], NaN if one cannot be measured). It fails at
        a sample below the margin, or at an interval it cannot prove.

        The clearances (:class:`Proven`), each over its columns:

        * ``GROUND``: every collision object's lowest point (``ground_names``: meshes
          higher than ``EXACT_CLEARANCE_BELOW`` by their bounding spheres);
        * ``BASE``: the plate's and the handle's distance to the base sphere;
        * ``SELF``: every pair of :attr:`SelfCollision.pairs`: capsules, and for a pair
          whose capsules come within the margin the extents of both hulls along the
          direction of coal's nearest points at the nearest of every ``ANCHOR_STRIDE``-th
          sample (:meth:`SelfCollision.separating_bounds`); coal's exact distances where
          these bounds cannot prove an interval;
        * ``WAITING_BALL``, ``ball`` = (fly,): the waiting ball's clearance to every
          object (:meth:`_ball_gaps`; coal's exact distances where it cannot prove);
        * ``FLYING_BALL``, ``ball`` = (fly, launch velocity, gravity, contact, landing):
          the flying ball's, from contact to landing (``_FAR`` outside that span); its
          speed adds to the rates.

        Args:
            clearance: which clearance.
            timeline: the motion, sampled where an interval is split.
            samples: the first samples, in time order.
            margin: the smallest clearance allowed [m].
            columns: the clearance's columns to prove (default: all).
            ball: the ball's numbers, as above.
        """
        return getattr(self._proof, clearance.value)(
            timeline.proven(self.acceleration),
            doubles(samples.t),
            doubles(samples.qd),
            doubles(samples.links),
            doubles(samples.placements),
            columns,
            float(margin),
            *ball,
        )

    def _ball_gaps(self, ball: np.ndarray, placements: np.ndarray) -> np.ndarray:
        """(N, K): the ball's centres (N, 3) against every object placed (N, K, 4, 4) [m].

        The plate's clearance is exact (its box), the others' to their capsules.
        """
        return self._ball_clearance.gaps(
            np.ascontiguousarray(ball, float), np.ascontiguousarray(placements, float)
        )


# the post-contact ball margin, in execution tolerances: after contact the executed arm is
# also offset from the plan by the contact period's constant velocity
POST_CONTACT_TOLERANCE_FACTOR = 8.0
