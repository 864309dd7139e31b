"""One episode: a plan run by a tracking controller in a physics backend.

:func:`run_episode` runs a plan (a :class:`~flyswatter.simulation.system.System`
composes the parts and calls it), every period of ``dt`` (2 ms by default):

1. the controller (:mod:`flyswatter.controllers`) turns the measured joints
   into a velocity command;
2. the safety filter checks the state the command leads to (nothing of the
   arm below the ground, the swatter outside the base sphere and out of the
   arm itself) and, if it is unsafe, replaces the command by the nearest safe
   one, or stops the arm (:class:`~flyswatter.safety.safety_filter.SafetyFilter`) -- no
   input can drive the arm there;
3. the physics backend (:mod:`flyswatter.physics`) runs the period: the
   swatter's touch of the ball, the impact, the flight, the joints' motion;
   the instants it reports are recorded.

In the kinematic backend, the periods whose every step is the common one (the
filter passes the command unchanged, no touch, no landing) run in the compiled
core, many in one call (:mod:`flyswatter.simulation.stretch`); the loop runs
the others. Once the plan is over, a backend may run the periods of the arm
held at rest many at once (:meth:`~flyswatter.physics.base.Physics.hold`:
MuJoCo's quiet periods).

The episode ends when the arm has finished (or stopped) and the ball is at
rest, or never hit. The result compares the episode with its plan's promise
(:mod:`flyswatter.safety.promise`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flyswatter.config import UR10, WORLD
from flyswatter.controllers.base import Controller
from flyswatter.model import ur_dh, ur_kinematics
from flyswatter.model.geometry import T_TOOL0_TIP
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import Scenario, in_basket, landing_error
from flyswatter.physics.ball import BallState
from flyswatter.physics.base import Instant, Physics
from flyswatter.planning.base import Plan, Planned, Planner
from flyswatter.safety.ball_clearance import smallest_ball_clearance
from flyswatter.safety.promise import breaches
from flyswatter.safety.safety_filter import SafetyFilter
from flyswatter.safety.self_collision import SelfCollision
from flyswatter.simulation.record import EpisodeRecord, Recorder
from flyswatter.simulation.result import EpisodeResult, Status
from flyswatter.simulation.stretch import KinematicStretch
from flyswatter.trajectories.trajectory import Phase

MAX_EPISODE_TIME = WORLD.max_episode_time  # [s]
_TOOL0 = ur_dh.LINK_NAMES.index("tool0")  # its row in the stacked link frames


def run_episode(
    planner: Planner,
    controller: Controller,
    world: Physics,
    scenario: Scenario,
    planned: Planned,
    dt: float = WORLD.control_period,
    max_time: float = MAX_EPISODE_TIME,
    safety_filter: bool = True,
    keep_record: bool = True,
) -> EpisodeResult:
    """Run ``planned`` for ``scenario``: every period, command, safety filter, physics, record.

    A refused scenario's episode is the arm waiting where it is (no period runs).

    Args:
        planner: the planner that planned it (its robot, its checks' bodies,
            its start configuration and its promise).
        controller: the tracking controller of the planner's mode.
        world: the physics backend.
        scenario: the scenario planned.
        planned: the planner's answer: a plan, or a refusal.
        dt: control period [s].
        max_time: hard end of the episode [s].
        safety_filter: keep every command out of the ground, the base and the
            arm itself (only analysis turns it off).
        keep_record: keep the episode record in the result.
    """
    q = planner.start_configuration(scenario)
    if planned.plan is None:
        assert planned.refusal is not None
        refused = _unreachable(planner, scenario, q, planned, dt, world.name)
        return refused if keep_record else dataclasses.replace(refused, record=None)
    plan = planned.plan
    robot = planner.robot
    monitor, self_collision = planner.monitor, planner.bodies
    safety = SafetyFilter(monitor, self_collision=self_collision)
    filtered_periods = 0
    world.reset(scenario, q)
    ball = world.ball
    recorder = Recorder()
    speed_limit = UR10.speed
    stop_reason: str | None = None
    peak_ratio = 0.0
    plan_end = plan.motion.duration  # from then on the plan holds its last state: DONE
    held = False  # the last period's command was zero and the arm is at rest
    no_coast = -1  # the flight (by its impact count) the backend could not coast
    # the kinematic backend's periods that need no Python code run in the compiled core
    stretch = KinematicStretch.of(controller, plan, safety, world, dt, max_time, safety_filter)
    if world.name == "mujoco":  # and MuJoCo's quiet ones
        from flyswatter.physics.mujoco.stretch import MujocoStretch  # the mujoco extra's

        stretch = MujocoStretch.of(controller, plan, safety, world, dt, max_time, safety_filter)

    while world.t <= max_time:
        t, q = world.t, world.q
        if held and ball.state is BallState.FLYING and ball.impacts != no_coast:
            coasted = world.coast(dt, max_time, samples=keep_record)
            if coasted is None:
                no_coast = ball.impacts  # not again in this flight
            else:
                recorder.extend(
                    t=coasted.t, q=coasted.q, qd=coasted.qd, ball_pos=coasted.ball_position,
                    ball_vel=coasted.ball_velocity, phase=np.full(len(coasted.t), int(Phase.DONE)),
                )  # fmt: skip
                if ball.state is BallState.FLYING:
                    continue  # the episode's time ran out first
                break
        if stretch is not None and stop_reason is None and t < plan_end:
            periods, peak, _ = stretch.run(recorder)
            _record(recorder, stretch.events(), Phase.DONE)  # a period it finished otherwise
            if periods:  # they ran as this loop would have run them; on with the next one
                peak_ratio, held = max(peak_ratio, peak), False
                t, q = world.t, world.q
                stop_reason = world.brake_if_run_away(stop_reason)
                if t > max_time:
                    break
        if stop_reason is not None or t >= plan_end:
            holding = world.hold(dt, max_time)  # the periods of the arm held, at once
            if holding is not None:
                rows, events = holding
                recorder.extend(
                    t=rows.t, q=rows.q, qd=rows.qd, ball_pos=rows.ball_position,
                    ball_vel=rows.ball_velocity, phase=np.full(len(rows.t), int(Phase.DONE)),
                )  # fmt: skip
                _record(recorder, events, Phase.DONE)
                stop_reason = world.brake_if_run_away(stop_reason)
                held = world.at_rest
                if ball.state is not BallState.FLYING and held:
                    break
                continue
        if stop_reason is None and t < plan_end:
            phase, qd = controller.command(plan, t, dt, q)
            acceleration = controller.acceleration(plan, t, dt)
        else:
            phase, qd, acceleration = Phase.DONE, np.zeros_like(q), None
        if safety_filter and stop_reason is None and qd.any():
            # a stretch that stopped in this period may already have filtered its command
            kept = stretch.filtered() if stretch is not None else None
            filtered = safety(q, qd, dt) if kept is None else kept
            qd = filtered.qd
            filtered_periods += filtered.modified
            if filtered.modified:  # the plan's acceleration is no longer the command's
                acceleration = None
            after = filtered.clearance
            if filtered.stopped:
                own = filtered.self_distance
                if own is not None:
                    where = f"{own.pair[0]} would touch {own.pair[1]}"
                elif after.ground < after.base:
                    where = f"{after.lowest} is {after.ground * 1e3:.1f} mm above the ground"
                else:
                    where = f"the swatter is {after.base * 1e3:.1f} mm from the base sphere"
                stop_reason = f"protective stop at t={t:.3f} s: {where}"
                phase = Phase.DONE
                world.brake()
        peak_ratio = max(peak_ratio, float((np.abs(qd) / speed_limit).max()))

        _record(recorder, world.step(dt, qd, phase, acceleration), phase)
        stop_reason = world.brake_if_run_away(stop_reason)
        held = phase == Phase.DONE and not qd.any() and world.at_rest
        if phase == Phase.DONE and ball.state is not BallState.FLYING and world.at_rest:
            break
    _record(recorder, world.finish(), Phase.DONE)

    # the kinematics of every recorded state and of the last one, once for the record's tip
    # states and every closing measurement
    placed = _PlacedStates(self_collision, world.q)
    record = recorder.build(
        scenario.fly, scenario.basket, scenario.gravity, WORLD.ball_radius, dt, placed.tips
    )
    # the clearances of every recorded state and of the last one, exactly
    min_ground, min_base = monitor.smallest_clearances(placed.qs, links=placed.links)
    hit = ball.impacts > 0
    landed = ball.state is BallState.RESTING
    landing = ball.landing_position if landed else None
    error = landing_error(landing, scenario.basket_position) if landing is not None else None
    launch = record.ball_vel[record.release_index] if hit else None
    tracking = tracking_at_contact(robot, plan, record) if hit else None
    measured_torque = world.peak_torque_ratio
    run_up = _run_up_numbers(planned)
    result = EpisodeResult(
        mode=planner.mode,
        physics=world.name,
        fly=list(scenario.fly),
        basket=list(scenario.basket),
        gravity=scenario.gravity,
        status=Status.LANDED if landed else Status.MISSED,
        hit=hit,
        contact_time=float(record.t[record.contact_index]) if hit else None,
        landing=landing.tolist() if landing is not None else None,
        error=error,
        in_basket=in_basket(error),
        plan_time_ms=planned.time_ms,
        reason=stop_reason or (None if landed else _miss_reason(hit, float(record.t[-1]))),
        fly_motion=scenario.fly_motion,
        interceptable=_interceptable(planner, planned, True),
        replans=planned.replans,
        replan_time_ms=_percentile(planned.replan_times_ms, 50),
        replan_time_p99_ms=_percentile(planned.replan_times_ms, 99),
        run_up_lowest=run_up[0],
        run_up_torque_ratio=run_up[1],
        run_up_seconds=run_up[2],
        sightings=planned.sightings,
        planned_contact_time=plan.contact_time,
        launch_velocity=launch.tolist() if launch is not None else None,
        release_time=float(record.t[record.release_index]) if hit else None,
        planned_launch_velocity=plan.ballistic.launch_velocity.tolist(),
        impacts=ball.impacts,
        peak_speed_ratio=max(peak_ratio, float(np.max(np.abs(record.qd) / speed_limit))),
        peak_torque_ratio=(
            peak_torque_ratio(robot, record) if measured_torque is None else measured_torque
        ),
        min_ground_clearance=min_ground,
        min_base_clearance=min_base,
        protective_stop=stop_reason is not None,
        filtered_periods=filtered_periods,
        duration=float(record.t[-1]),
        min_self_clearance=self_collision.episode_minimum(placed.qs, placed.placements),
        min_waiting_ball_clearance=waiting_ball_clearance(
            self_collision, plan, record, placed.placements[:-1]
        ),
        tracking_position_error=tracking[0] if tracking else None,
        tracking_velocity_error=tracking[1] if tracking else None,
        tracking_normal_error=tracking[2] if tracking else None,
        record=record if keep_record else None,
    )
    promise = planner.promise()
    if promise is None:
        return result
    broken = breaches(result, promise, world.tolerances)
    return dataclasses.replace(
        result,
        departures=[breach.departure for breach in broken],
        departure_sizes=list(broken),
    )


def waiting_ball_clearance(
    bodies: SelfCollision, plan: Plan, record: EpisodeRecord, placements: np.ndarray | None = None
) -> float | None:
    """The smallest gap to the ball up to the plan's final approach [m].

    None for a plan without one (seed mode's). ``placements`` (N, K, 4, 4): the
    bodies' placements at the record's configurations, if already computed.
    """
    final = getattr(plan.diagnostics, "final_approach", None)
    if final is None:
        return None
    before = record.t <= plan.contact_time - final
    placed = None if placements is None else placements[before]
    return smallest_ball_clearance(bodies, record.q[before], record.ball_pos[before], placed)


class _PlacedStates:
    """The link frames and the bodies' placements of a record's states and the last one.

    Computed once, in one call into the compiled core, when the record is built
    (:meth:`tips` is its ``tips``), for the record's tip states and the episode's
    closing measurements (the clearances, the self-distance, the waiting ball's gap):
    the same rows of the same closed-form kinematics each of them computed for itself.
    """

    def __init__(self, bodies: SelfCollision, last: np.ndarray) -> None:
        self.bodies, self.last = bodies, last
        self.qs = np.zeros((0, 6))
        self.links = np.zeros((0, len(ur_dh.LINK_NAMES), 4, 4))
        self.placements = np.zeros((0, len(bodies.names), 4, 4))

    def tips(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`tip_states` of the record's samples, placing them and the last state."""
        self.qs = np.vstack([q, self.last])
        self.links, self.placements = self.bodies.placements_at(self.qs)
        return tip_states(q, qd, tool0=self.links[:-1, _TOOL0])


def peak_torque_ratio(robot: SwatterRobot, record: EpisodeRecord) -> float:
    """max |tau_i| / limit_i over the record's control periods (see EpisodeResult).

    The periods' own samples, at t = k dt: a touch or a landing recorded just
    before a period's start is not a period (taken for one, its velocity step
    would span two periods' command changes in one period's time). Of samples
    at the same period start, the last one carries the period's command.
    """
    last = record.period_starts()
    return robot.peak_torque_ratio(record.q[last], record.qd[last], record.t[last])


def tracking_at_contact(
    robot: SwatterRobot, plan: Plan, record: EpisodeRecord
) -> tuple[float, float, float]:
    """How far the swatter was from its plan at the first touch.

    Returns:
        (position error [m], velocity error [m/s], angle between the plate's
        normals [deg]): the swatter tip's, measured at the recorded touch,
        against the plan's at the same time.
    """
    k = record.contact_index
    _, q_plan, qd_plan, _ = plan.motion.at_time(float(record.t[k]))
    planned = robot.kinematics(q_plan)
    velocity = planned.J_tip[:3] @ qd_plan
    cosine = float(np.clip(np.dot(planned.normal, record.tip_rot[k][:, 0]), -1.0, 1.0))
    return (
        float(np.linalg.norm(record.tip_pos[k] - planned.position)),
        float(np.linalg.norm(record.tip_vel[k] - velocity)),
        float(np.degrees(np.arccos(cosine))),
    )


def _record(recorder: Recorder, instants: list[Instant], phase: Phase) -> None:
    for instant in instants:
        index = _append_sample(recorder, instant, phase if instant.phase is None else instant.phase)
        if instant.impact:
            if recorder.contact_index < 0:
                recorder.contact_index = index
            recorder.release_index = index


def _append_sample(recorder: Recorder, instant: Instant, phase: Phase) -> int:
    return recorder.append(
        t=instant.t,
        q=instant.q,
        qd=instant.qd,
        ball_pos=instant.ball_position,
        ball_vel=instant.ball_velocity,
        phase=int(phase),
    )


def tip_states(
    q: np.ndarray, qd: np.ndarray, tool0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tip position [m], linear velocity [m/s], rotation) of every sample, at once.

    The closed-form kinematics (:mod:`flyswatter.model.ur_kinematics`, equal to
    Pinocchio's to 1e-11), vectorised over the record; ``tool0`` (N, 4, 4): the
    samples' ``tool0`` placements, if already computed.
    """
    if tool0 is None:
        tool0 = ur_kinematics.link_placements(q)["tool0"]
    tip = tool0 @ T_TOOL0_TIP
    velocity = ur_kinematics.point_velocities(q, qd, T_TOOL0_TIP[:3, 3])[:, :3]
    return tip[:, :3, 3], velocity, tip[:, :3, :3]


def _unreachable(
    planner: Planner,
    scenario: Scenario,
    q: np.ndarray,
    planned: Planned,
    dt: float,
    physics: str,
) -> EpisodeResult:
    """The result of a refused scenario: the arm stays where it is."""
    refusal, plan_time_ms = planned.refusal, planned.time_ms
    run_up = _run_up_numbers(planned)
    assert refusal is not None
    recorder = Recorder()
    rest = np.zeros_like(q)
    waiting = Instant(0.0, q, rest, scenario.fly_position, np.zeros(3))
    _append_sample(recorder, waiting, Phase.DONE)
    record = recorder.build(
        scenario.fly, scenario.basket, scenario.gravity, WORLD.ball_radius, dt, tip_states
    )
    clearance = planner.monitor.clearance(q)
    return EpisodeResult(
        mode=planner.mode,
        physics=physics,
        fly=list(scenario.fly),
        basket=list(scenario.basket),
        gravity=scenario.gravity,
        status=Status.UNREACHABLE,
        hit=False,
        contact_time=None,
        landing=None,
        error=None,
        in_basket=False,
        plan_time_ms=plan_time_ms,
        reason=str(refusal),
        refusal=refusal.kind,
        fly_motion=scenario.fly_motion,
        interceptable=_interceptable(planner, planned, False),
        replans=planned.replans,
        replan_time_ms=_percentile(planned.replan_times_ms, 50),
        replan_time_p99_ms=_percentile(planned.replan_times_ms, 99),
        run_up_lowest=run_up[0],
        run_up_torque_ratio=run_up[1],
        run_up_seconds=run_up[2],
        sightings=planned.sightings,
        min_ground_clearance=clearance.ground,
        min_base_clearance=clearance.base,
        record=record,
    )


def _miss_reason(hit: bool, end: float) -> str:
    """Why an episode no protective stop ended missed: no touch, or no landing by ``end`` [s]."""
    if hit:
        return f"the ball was still in the air when the episode ended at t={end:.3f} s"
    return "the arm ran its whole plan without touching the ball"


def _interceptable(planner: Planner, planned: Planned, accepted: bool) -> bool | None:
    """The reference's verdict: the plan's own, or the one beside a plan from the sensor."""
    if not planner.reference:
        return None
    return accepted if planned.reference is None else planned.reference


def _run_up_numbers(planned: Planned) -> tuple[float | None, float | None, float | None]:
    """The optimised run-up search's numbers: the plan's diagnostics', or the refusal's.

    ``run_up_lowest``, ``run_up_torque_ratio``, ``run_up_seconds``; None where no search ran.
    """
    names = ("run_up_lowest", "run_up_torque_ratio", "run_up_seconds")
    if planned.plan is not None:
        found = [getattr(planned.plan.diagnostics, name, None) for name in names]
    else:
        numbers = planned.refusal.numbers if planned.refusal is not None else {}
        found = [numbers.get(name) for name in names]
    lowest, ratio, seconds = (None if v is None else float(v) for v in found)  # type: ignore[arg-type]
    return lowest, ratio, seconds


def _percentile(times_ms: tuple[float, ...], q: float) -> float | None:
    """The ``q``-th percentile of the planning calls' times [ms]; None without a call."""
    return float(np.percentile(times_ms, q)) if times_ms else None
