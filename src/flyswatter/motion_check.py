"""Is a planned swat safe, within the limits and clean at the ball?

Precise mode plans a hit as three trajectories (:class:`Motion`): the approach
to the hit state, the brake after contact (the follow-through) and the return
to the start. :class:`MotionCheck` samples all three and returns a
:class:`CheckResult`: ``failure`` None if the motion passes, else the first
reason it does not. The checks, cheapest and most often failing first:

* the hit pose clear of the ground and the base sphere;
* the plate clear of the waiting ball before contact;
* the joint positions within their limits;
* every collision object of the arm and swatter above the ground, and the
  swatter outside the base sphere, with margins;
* after contact, the ball's flight clear of the plate (also between samples)
  and of the arm's links;
* inverse-dynamics torques within the UR10's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from flyswatter import ballistics, ur_kinematics
from flyswatter.config import UR10, WORLD, PreciseConfig
from flyswatter.robot import SwatterRobot
from flyswatter.safety import ClearanceMonitor
from flyswatter.scenario import Scenario
from flyswatter.trajectory import ChainedTrajectory, KinematicLimits, RuckigTrajectory

EARTH_GRAVITY = 9.81  # [m/s^2]: the arm's own dynamics (the ball's gravity is the scenario's)
EXACT_CLEARANCE_BELOW = 0.05  # [m]: meshes higher than this are bounded by their spheres
SEPARATION_PERIOD = 0.001  # [s], sampling of the plate-ball gap just after contact
SEPARATION_SAMPLES = 40  # the first 40 ms after contact
RETURN_CHECK_STRIDE = 3  # the return is sampled every 3rd check period (30 ms)
# planned torques stay below this share of the limits: they are checked where the
# accelerations peak and on coarse samples, and the executed motion (a constant velocity per
# 2 ms period) differs slightly from the plan
TORQUE_MARGIN = 0.99
TORQUE_STRIDE = 6  # check samples between the phase boundaries used for the torques
SWEEP_PERIOD = 0.001  # [s], resampling of a post-contact interval the plate may cross the ball in
# [m]: no plate point is farther than this from a joint axis, or from the shoulder_lift
# joint's origin (the arm's lengths after the shoulder height, the handle and the plate's
# half diagonal, end to end)
_DH = ur_kinematics.UR10_DH
SWATTER_LENGTH = (
    abs(_DH.a2) + abs(_DH.a3) + _DH.d4 + _DH.d5 + _DH.d6 + WORLD.tip_offset
    + float(np.linalg.norm(WORLD.plate_half_extents))
)  # fmt: skip
# [m/s]: so no plate point moves faster than this within the UR10 speed limits
MAX_PLATE_SPEED = float(np.sum(UR10.speed)) * SWATTER_LENGTH
APPROACH_GROUND = "approach too close to the ground"


@dataclass(frozen=True)
class Motion:
    """The three trajectories of a planned hit, each starting at its own t = 0."""

    # from the start to the hit state (contact at its end)

    approach: RuckigTrajectory | ChainedTrajectory
    brake: RuckigTrajectory  # the follow-through: from the hit state to rest
    back: RuckigTrajectory  # from there to the start


@dataclass(frozen=True)
class CheckResult:
    """The verdict on one candidate's motion: None if it passes, else why not."""

    failure: str | None
    peak_torque_ratio: float = math.nan
    min_ground: float = math.nan
    min_base: float = math.nan
    lowest: str = ""  # the collision object at min_ground


class MotionCheck:
    """The checks of a planned motion, for one robot model, configuration and limits.

    Args:
        robot: the model (its data is used for the inverse dynamics).
        monitor: the ground and base clearances of the same model.
        config: margins and sampling periods.
        limits: the planning limits (their accelerations bound the sweep).
        position_lower, position_upper: (6,) joint limits [rad].
    """

    def __init__(
        self,
        robot: SwatterRobot,
        monitor: ClearanceMonitor,
        config: PreciseConfig,
        limits: KinematicLimits,
        position_lower: np.ndarray,
        position_upper: np.ndarray,
    ) -> None:
        self.robot, self.monitor, self.config, self.limits = robot, monitor, config, limits
        self.lower, self.upper = position_lower, position_upper

    def __call__(
        self, scenario: Scenario, q_hit: np.ndarray, launch_velocity: np.ndarray, motion: Motion
    ) -> CheckResult:
        """Is the whole motion safe, within the limits, and clean at the ball?

        On samples every ``check_period`` (the return every third), cheapest
        and most often failing first: the hit pose clear of the ground and
        base; the plate clear of the waiting ball before contact; joint
        positions inside their limits; every collision object of the arm and
        swatter above the ground and the swatter outside the base sphere (with
        margins); after contact, the ball's flight clear of the plate (also
        between samples, :meth:`_sweep_clear`) and of the arm's links;
        inverse-dynamics torques (Earth gravity, the arm's own links; the
        swatter's mass is not modelled) within the UR10's.

        Args:
            scenario: the fly (waiting ball) and the gravity of its flight.
            q_hit: the joints at contact [rad].
            launch_velocity: the ball's velocity after contact [m/s, world].
            motion: the approach, brake and return.
        """
        cfg = self.config
        at_hit = self.monitor.clearance(q_hit)
        if at_hit.ground < cfg.ground_margin or at_hit.base < cfg.base_margin:
            return CheckResult(
                "arm in the ground or base at contact",
                min_ground=at_hit.ground,
                min_base=at_hit.base,
                lowest=at_hit.lowest,
            )
        period = cfg.check_period
        ball_radius = WORLD.ball_radius
        fly = scenario.fly_position
        # The most common failure first, on the approach alone: an early touch.
        approach = sample(motion.approach, period)
        before = approach[0] < motion.approach.duration - cfg.early_touch_window
        frames_approach = ur_kinematics.dh_frames(approach[1])
        early = frames_approach[before, ur_kinematics.N_JOINTS] @ T_TOOL0_TIP
        if np.any(plate_gap(early, fly[None, :], ball_radius) <= 0.0):
            return CheckResult("plate touches the ball before contact")
        samples = [
            approach,
            sample(motion.brake, period),
            sample(motion.back, RETURN_CHECK_STRIDE * period),  # far from the ball
        ]
        # The first instants after contact decide whether the plate falls behind the
        # ball: sampled densely.
        t_close = np.arange(1, SEPARATION_SAMPLES + 1) * SEPARATION_PERIOD
        t_close = t_close[t_close < motion.brake.duration]
        q_close, qd_close = (
            motion.brake.sample(t_close)[:2] if len(t_close) else (np.zeros((0, 6)),) * 2
        )
        q = np.concatenate([s[1] for s in samples])
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            return CheckResult("beyond the joint position limits")
        # One batch of closed-form link placements serves every geometric check.
        n_a = len(samples[0][1])
        frames = np.concatenate(
            [frames_approach, ur_kinematics.dh_frames(np.concatenate([q[n_a:], q_close]))]
        )
        links = ur_kinematics.link_placements(frames=frames)
        tips = links["tool0"] @ T_TOOL0_TIP
        main = {name: T[: len(q)] for name, T in links.items()}
        ground, base = self.monitor.batch_clearance(
            q, exact_below=EXACT_CLEARANCE_BELOW, links=main
        )
        min_ground, min_base = float(ground.min()), float(base.min())
        if min_ground < cfg.ground_margin:
            lowest = int(np.argmin(ground))
            return CheckResult(
                APPROACH_GROUND
                if lowest < n_a
                else "follow-through or return too close to the ground",
                min_ground=min_ground,
                lowest=self.monitor.clearance(q[lowest]).lowest,
            )
        if min_base < cfg.base_margin:
            return CheckResult(
                "approach or return too close to the base",
                min_base=min_base,
            )
        # After contact: the ball flies from the fly position with the launch velocity.
        # Post-contact samples in time order (the dense ones first, then the brake's
        # and the return's), as rows of `links`.
        t_after = np.concatenate([t_close, samples[1][0], motion.brake.duration + samples[2][0]])
        order = np.argsort(t_after, kind="stable")
        t_after = t_after[order]
        after = np.r_[len(q) : len(q) + len(t_close), n_a : len(q)][order]
        qd_after = np.concatenate([qd_close, samples[1][2], samples[2][2]])[order]
        launch = launch_velocity
        landing_time = ballistics.time_to_height(fly, launch, scenario.gravity, ball_radius)
        flying = (t_after > 0.0) & (t_after < landing_time)
        ball = ballistics.position_at(fly, launch, scenario.gravity, t_after[flying])
        gaps = plate_gap(tips[after[flying]], ball, ball_radius)
        if np.any(gaps < 0.0) or not self._sweep_clear(
            scenario,
            launch_velocity,
            motion,
            t_after[flying],
            gaps,
            frames[after[flying]],
            qd_after[flying],
        ):
            return CheckResult("follow-through catches up with the ball")
        chain = {name: T[after[flying]] for name, T in links.items()}
        clearances = (cfg.arm_link_radius + ball_radius, WORLD.handle_radius + ball_radius)
        if np.any(arm_gap(chain, ball, *clearances) < 0.0):
            return CheckResult("ball's flight crosses the arm or the handle")
        torque_ratio = self._peak_torque_ratio(samples, motion)
        if torque_ratio > TORQUE_MARGIN:
            return CheckResult(
                "above a UR10 joint torque limit",
                peak_torque_ratio=torque_ratio,
            )
        return CheckResult(None, torque_ratio, min_ground, min_base)

    def _sweep_clear(
        self,
        scenario: Scenario,
        launch_velocity: np.ndarray,
        motion: Motion,
        times: np.ndarray,
        gaps: np.ndarray,
        frames: np.ndarray,
        qd: np.ndarray,
    ) -> bool:
        """No plate-ball touch *between* the post-contact samples either.

        Between two samples the gap can close by at most the relative
        displacement: (plate speed bound + ball speed) times half the interval
        from the nearer end. A plate point moves at most at sum_i |qd_i| r_i
        (r_i its distance from joint axis i); within the interval |qd_i| is at
        most the larger end value + A_i dt / 2, and r_i grows at most at the
        point's speed relative to axis i, itself at most sum_j |qd_j| times the
        swatter's length end to end. Intervals whose end gaps are not larger
        than that are resampled every ``SWEEP_PERIOD`` and checked exactly.

        Args:
            times: sample times after contact [s], increasing; gaps: the
                plate-ball gaps there [m]; frames: ``dh_frames`` there; qd: the
                joint velocities there.
        """
        if len(times) < 2:
            return True
        axes, origins = frames[:, :6, :3, 2], frames[:, :6, :3, 3]
        tip = (frames[:, 6] @ T_TOOL0_TIP)[:, :3, 3]
        offset = tip[:, None, :] - origins
        along = np.einsum("nji,nji->nj", offset, axes)[..., None] * axes
        lever = np.linalg.norm(offset - along, axis=2) + _PLATE_RADIUS  # (N, 6) [m]
        dt = np.diff(times)[:, None]
        joint_speed = np.maximum(np.abs(qd[:-1]), np.abs(qd[1:]))
        joint_speed = joint_speed + 0.5 * self.limits.acceleration * dt
        growth = joint_speed.sum(axis=1, keepdims=True) * SWATTER_LENGTH  # [m/s]
        reach = np.maximum(lever[:-1], lever[1:]) + growth * dt
        plate_speed = np.sum(joint_speed * reach, axis=1)
        launch = launch_velocity
        ball_speed = np.linalg.norm(ballistics.velocity_at(launch, scenario.gravity, times), axis=1)
        speed = plate_speed + np.maximum(ball_speed[:-1], ball_speed[1:])
        risky = np.nonzero(np.minimum(gaps[:-1], gaps[1:]) <= 0.5 * speed * dt[:, 0])[0]
        if not len(risky):
            return True
        fine = np.concatenate([np.arange(times[k], times[k + 1], SWEEP_PERIOD) for k in risky])
        brake, back = motion.brake, motion.back
        in_brake = fine <= brake.duration
        q_fine = np.concatenate(
            [brake.sample(fine[in_brake])[0], back.sample(fine[~in_brake] - brake.duration)[0]]
        )
        fine = np.concatenate([fine[in_brake], fine[~in_brake]])
        tips = ur_kinematics.forward_kinematics(q_fine) @ T_TOOL0_TIP
        ball = ballistics.position_at(scenario.fly_position, launch, scenario.gravity, fine)
        return bool(np.all(plate_gap(tips, ball, WORLD.ball_radius) >= 0.0))

    def _peak_torque_ratio(self, samples, motion: Motion) -> float:
        """max |tau_i| / limit_i by inverse dynamics (Earth gravity) wherever some
        joint's planned acceleration peaks (``peak_acceleration_times``), and on
        every ``TORQUE_STRIDE``-th check sample."""
        switches = [
            (None, *segment.sample(segment.peak_acceleration_times()))
            for segment in (motion.approach, motion.brake, motion.back)
        ]
        model, data = self.robot.model, self.robot.data
        gravity = model.gravity.linear.copy()
        model.gravity.linear = np.array([0.0, 0.0, -EARTH_GRAVITY])
        peak = 0.0
        try:
            coarse = [(t, q[::TORQUE_STRIDE], qd[::TORQUE_STRIDE], a[::TORQUE_STRIDE])
                      for t, q, qd, a in samples]  # fmt: skip
            for _, q, qd, qdd in [*coarse, *switches]:
                for k in range(len(q)):
                    tau = pin.rnea(model, data, q[k], qd[k], qdd[k])
                    peak = max(peak, float(np.max(np.abs(tau) / UR10.torque)))
        finally:
            model.gravity.linear = gravity
        return peak


def sample(trajectory: RuckigTrajectory, period: float):
    """(times, q, qd, qdd) of a trajectory every ``period``, both ends included."""
    n = max(2, math.ceil(trajectory.duration / period) + 1)
    times = np.linspace(0.0, trajectory.duration, n)
    return (times, *trajectory.sample(times))


_PLATE_RADIUS = float(np.linalg.norm(WORLD.plate_half_extents))  # [m], tip to plate corners
T_TOOL0_TIP = np.eye(4)
T_TOOL0_TIP[2, 3] = WORLD.tip_offset
T_TIP_TOOL0 = np.linalg.inv(T_TOOL0_TIP)


def plate_gap(T_world_tip: np.ndarray, ball: np.ndarray, ball_radius: float) -> np.ndarray:
    """Signed plate-ball distance for each tip placement (N, 4, 4) [m]; ball (N, 3) or (1, 3)."""
    if len(T_world_tip) == 0:
        return np.zeros(0) + np.inf
    T = T_world_tip
    local = np.einsum("nji,nj->ni", T[:, :3, :3], ball - T[:, :3, 3])
    excess = np.abs(local) - WORLD.plate_half_extents
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
    inside = np.minimum(excess.max(axis=1), 0.0)
    return outside + inside - ball_radius


_CHAIN = ur_kinematics.LINK_NAMES  # shoulder ... wrist_3, tool0


def arm_gap(
    links: dict[str, np.ndarray], ball: np.ndarray, arm_clearance: float, handle_clearance: float
) -> np.ndarray:
    """Distance from the ball centre to the arm and the swatter's handle, minus their
    clearances [m] (negative: the ball is within one of them).

    The arm is the polyline through its link frames, shoulder to flange
    (``tool0``), a conservative stand-in for the link meshes when fattened by
    ``arm_clearance``. The handle is the segment from the flange along its z
    to the plate's near edge, fattened by ``handle_clearance``. The plate
    itself is checked exactly (:func:`plate_gap`).

    Args:
        links: ``ur_kinematics.link_placements`` of the configurations.
        ball: (N, 3) ball centres [m].
        arm_clearance, handle_clearance: [m].
    """
    if len(ball) == 0:
        return np.zeros(0) + np.inf
    points = np.stack([links[name][:, :3, 3] for name in _CHAIN], axis=1)  # (N, 7, 3)
    arm = _segment_distance(points[:, :-1], points[:, 1:], ball).min(axis=1)
    flange = links["tool0"]
    handle_end = flange[:, :3, 3] + WORLD.handle_length * flange[:, :3, 2]
    handle = _segment_distance(flange[:, None, :3, 3], handle_end[:, None], ball)[:, 0]
    return np.minimum(arm - arm_clearance, handle - handle_clearance)


def _segment_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, K): distance from each point p (N, 3) to the segments a-b (N, K, 3) [m]."""
    ab = b - a
    offset = p[:, None, :] - a
    s = np.clip(
        np.einsum("nki,nki->nk", offset, ab) / np.maximum(np.einsum("nki,nki->nk", ab, ab), 1e-12),
        0.0,
        1.0,
    )
    return np.linalg.norm(offset - s[..., None] * ab, axis=2)
