"""The outcome of one episode: its status and numbers (the JSON of ``flyswatter swat``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from enum import StrEnum

from flyswatter.errors import Refusal
from flyswatter.flight.sightings import Sightings
from flyswatter.safety.promise import Breach, Departure
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.trajectories.trajectory import Phase


class Status(StrEnum):
    """How an episode ended (``EpisodeResult.status``; a string in JSON and CSV)."""

    LANDED = "landed"  # hit, and the ball came down
    MISSED = "missed"  # never hit, or still in the air at the end
    UNREACHABLE = "unreachable"  # refused by the planner; the arm did not move
    # a batch row whose input the scenario's rules refuse, or whose episode failed (no outcome)
    INVALID = "invalid"


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode (the JSON of ``flyswatter swat --json``).

    Attributes:
        mode: "seed" or "precise".
        physics: the backend that ran it ("kinematic" or "mujoco").
        fly, basket: the inputs [m].
        gravity: [m/s^2].
        status: "landed" (hit, and the ball came down), "missed" (never hit,
            or still in the air at the end) or "unreachable" (refused by the
            planner; the arm did not move).
        hit: whether the swatter touched the ball.
        contact_time: time of the first impact [s from start] or None.
        landing: where the ball centre came down to z = radius [m] or None.
        error: horizontal distance from the landing to the basket centre [m].
        in_basket: error <= basket radius - ball radius.
        plan_time_ms: wall time of planning (scenario in, trajectory out) [ms].
        reason: why unreachable, why the arm stopped, or why the ball was missed, else None.
        planned_contact_time: [s] the plan's contact time.
        launch_velocity: the ball's velocity after the last impact, with
            which it flew to the ground [m/s].
        release_time: time of that last impact [s] (after ``contact_time``
            only when the ball was struck more than once).
        planned_launch_velocity: the ballistic solution's v0 [m/s].
        impacts: number of swatter-ball impacts.
        peak_speed_ratio: max over commands and recorded samples and joints
            of |qd_i| / limit_i.
        peak_torque_ratio: max over control periods and joints of
            |tau_i| / limit_i: with motors (MuJoCo), the torque the joint
            controller asked for; without, tau from inverse dynamics (Earth
            gravity, the arm, swatter and drives) of each period's joint
            velocity and its change from the previous period.
        min_ground_clearance: lowest point of arm and swatter over the episode [m].
        min_base_clearance: closest approach of the swatter to the base sphere [m].
        protective_stop: whether the safety stop halted the arm.
        filtered_periods: control periods whose command the safety filter
            changed to keep the arm out of the ground, the base and itself.
        duration: episode length [s].
        min_self_clearance: the smallest distance between two non-adjacent
            bodies of the arm and swatter over the episode [m] (convex hulls of
            the collision meshes; negative: they interpenetrate).
        min_waiting_ball_clearance: for a precise plan, the smallest gap between the
            waiting ball and the arm or swatter until the plan's final approach [m]
            (:func:`~flyswatter.safety.ball_clearance.smallest_ball_clearance`); None
            in seed mode.
        departures: for an accepted precise plan, every part of its promise the
            episode broke (:class:`~flyswatter.safety.promise.Departure` names; empty:
            the promise was kept); None in seed mode and for a refused scenario.
        departure_sizes: the same departures with their sizes and the tolerances
            they broke (:class:`~flyswatter.safety.promise.Breach`: ``departure``,
            ``size``, ``tolerance``, SI units; the tolerances are the backend's,
            :attr:`flyswatter.physics.base.Physics.tolerances`); None when
            ``departures`` is.
        refusal: for a refused scenario, the kind of its reason
            (:class:`~flyswatter.errors.Refusal` values), else None.
        tracking_position_error, tracking_velocity_error, tracking_normal_error:
            the swatter against its plan at the first touch: tip position [m],
            tip velocity [m/s], plate normal [deg] (:func:`tracking_at_contact`);
            None if it never touched.
        fly_motion: the fly's motion (``hover``, ``constant``, ``levy``, ``toss``).
        interceptable: the perfect-information reference's verdict (precise mode:
            whether it accepted the scenario; True for a hovering fly it accepts);
            None in seed mode, which is no reference. For a fly planned from the
            sensor's observations it is still the reference's verdict, not the
            estimate's.
        replans: for a fly planned from the sensor's observations, how many plans
            were committed while the arm waited at its start pose
            (:mod:`flyswatter.planning.precise.replanning`); None otherwise.
        replan_time_ms: the median wall time of those planning calls [ms]
            (committed or not), beside their budget
            (:data:`~flyswatter.planning.precise.replanning.PLANNING_BUDGET`); None
            when no call was made.
        replan_time_p99_ms: their 99th percentile [ms]; None as above.
        run_up_lowest, run_up_torque_ratio, run_up_seconds: where precise mode
            searched optimised run-ups (:mod:`flyswatter.planning.precise.run_ups`):
            the planned run-up's, or for a refusal the best one's, lowest point [m]
            and peak torque over the limits (None if no run-up ended within the
            torques), and the search's time [s]; all None where none was searched.
        perturbation: how the executed MuJoCo world differed from the model
            (:meth:`Perturbation.values <flyswatter.physics.perturbation.Perturbation.values>`),
            or None for the nominal world of an unperturbed run.
        sightings: for a fly planned from the sensor's observations, the observations
            and every planning call's estimate, aim and verdict
            (:class:`~flyswatter.flight.sightings.Sightings`: what the viewer, the
            replays and a bag draw); None otherwise. Not part of the JSON.
        record: the episode record (not part of the JSON).
    """

    mode: str
    physics: str
    fly: list[float]
    basket: list[float]
    gravity: float
    status: Status
    hit: bool
    contact_time: float | None
    landing: list[float] | None
    error: float | None
    in_basket: bool
    plan_time_ms: float
    reason: str | None = None
    planned_contact_time: float | None = None
    launch_velocity: list[float] | None = None
    release_time: float | None = None
    planned_launch_velocity: list[float] | None = None
    impacts: int = 0
    peak_speed_ratio: float = 0.0
    peak_torque_ratio: float | None = None
    min_ground_clearance: float | None = None
    min_base_clearance: float | None = None
    protective_stop: bool = False
    filtered_periods: int = 0
    duration: float = 0.0
    min_self_clearance: float | None = None
    min_waiting_ball_clearance: float | None = None
    departures: list[Departure] | None = None
    departure_sizes: list[Breach] | None = None
    refusal: Refusal | None = None
    tracking_position_error: float | None = None
    tracking_velocity_error: float | None = None
    tracking_normal_error: float | None = None
    perturbation: dict[str, float] | None = None
    fly_motion: str = "hover"
    interceptable: bool | None = None
    replans: int | None = None
    replan_time_ms: float | None = None
    replan_time_p99_ms: float | None = None
    run_up_lowest: float | None = None
    run_up_torque_ratio: float | None = None
    run_up_seconds: float | None = None
    sightings: Sightings | None = field(default=None, repr=False, compare=False)
    record: EpisodeRecord | None = field(default=None, repr=False, compare=False)

    @property
    def phase_times(self) -> list[tuple[str, float, float]]:
        """(phase name, start [s], end [s]) of each phase the arm went through."""
        if self.record is None or len(self.record) == 0:
            return []
        names = {int(p): p.name.lower() for p in Phase}
        t, phase = self.record.t, self.record.phase
        spans = []
        start = 0
        for i in range(1, len(t) + 1):
            if i == len(t) or phase[i] != phase[start]:
                end = t[i] if i < len(t) else t[-1]
                if names[int(phase[start])] != "done" and end > t[start]:
                    spans.append((names[int(phase[start])], float(t[start]), float(end)))
                start = i
        return spans

    def to_dict(self) -> dict:
        """The JSON-ready fields (everything but the record)."""
        data = asdict(self)
        data.pop("record")
        data.pop("sightings")
        return data
