"""The kinematic backend: joints that follow the command, a ball in closed form.

Each period [t, t + dt] the joints move at the commanded velocity, q(s) = q +
qd s, exactly (an ideal velocity-controlled arm); the contact model looks for
the first swatter-ball touch in the period; at the touch the ball takes the
impact model's velocity from the swatter's real velocity at that instant, and
flies in closed form until its centre comes down to z = radius. The ball
moves only because the swatter touched it, or, for a fly that moves (the
scenario's motion), along its motion's true path until the first touch, where
the impact law meets its incoming velocity
(:func:`~flyswatter.physics.ball.incoming_launch_velocity`). Once the arm rests and the ball
flies clear of it, the periods to the landing run at once (:meth:`coast`).
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import ImpactLaw, ImpactModel, Scenario
from flyswatter.physics.ball import Ball, BallState
from flyswatter.physics.base import ArmAtTouch, Instant, Instants, Physics
from flyswatter.physics.contact import ContactModel, GapCertificate, PlateContact
from flyswatter.safety.promise import CONTRACT
from flyswatter.trajectories.trajectory import Phase

COAST_CHECKS = 200  # gap evaluations a coast may take to prove the flight clear
COAST_CLEARANCE = 1e-3  # [m]: a held plate nearer the ball than this is left to the periods


class KinematicPhysics(Physics):
    """An ideal velocity-controlled UR10 and a closed-form ball.

    Its tolerances are the contract's (:data:`~flyswatter.safety.promise.CONTRACT`):
    1 ms on the contact time, 1 mm/s on the launch velocity, 1 mm on the landing,
    0.5 mm on the clearances. The arm moves exactly as commanded and the ball in
    closed form, so an episode strays from its plan only by the control period's
    sampling of the plan.

    Args:
        robot: the arm and swatter model.
        contact: when the swatter touches the ball (the mode's).
    """

    name = "kinematic"
    ball: Ball
    tolerances = CONTRACT

    def __init__(self, robot: SwatterRobot, contact: ContactModel) -> None:
        self.robot, self.contact = robot, contact

    def impact_law(
        self, impact: ImpactModel, gravity: float, arm: ArmAtTouch | None = None
    ) -> ImpactLaw:
        """The scenario's own law: this world applies it exactly, whatever the arm does."""
        return impact

    def reset(self, scenario: Scenario, q: np.ndarray) -> None:
        """The arm at rest at ``q``, the ball waiting at the fly (or on its motion's path)."""
        self.scenario = scenario
        self.q = np.array(q, dtype=float)
        self.ball = Ball(
            scenario.fly_position, WORLD.ball_radius, scenario.gravity, scenario.motion
        )
        self.periods = 0
        self.t = 0.0
        self._gap: GapCertificate | None = None

    def step(
        self, dt: float, qd: np.ndarray, phase: Phase, acceleration: np.ndarray | None = None
    ) -> list[Instant]:
        """The period's start, the touch in it (if any) and the landing in it (if any)."""
        t, q, ball = self.t, self.q, self.ball
        instants = [Instant(t, q, qd, ball.position(t), ball.velocity(t))]
        touch = self._first_contact(q, qd, t, dt, phase)
        if touch is not None:
            q_touch = q + qd * (touch - t)
            kin = self.robot.kinematics(q_touch)
            tip_velocity = kin.J_tip[:3] @ qd
            where = ball.position(touch)
            side = np.sign(np.dot(where - kin.position, kin.normal)) or 1.0
            velocity = self.contact.ball_velocity_after(
                self.scenario.impact, ball, touch, tip_velocity, side * kin.normal
            )
            if velocity is not None:
                ball.launch(touch, velocity)  # from here: ball.velocity(touch) is the launch
            at_touch = Instant(
                touch, q_touch, qd, where, ball.velocity(touch), impact=velocity is not None
            )
            if touch > t:
                instants.append(at_touch)
            else:  # the touch at the period's start: that instant is the touch
                instants[0] = at_touch
        t_next = (self.periods + 1) * dt
        t_land = ball.landing_time
        if ball.state is BallState.FLYING and t_land is not None and t_land <= t_next:
            if t_land > instants[-1].t:
                instants.append(
                    Instant(t_land, q + qd * (t_land - t), qd, ball.position(t_land), np.zeros(3))
                )
            ball.update(t_land)
        self.q = q + qd * dt
        self.periods += 1
        self.t = t_next
        return instants

    def _first_contact(
        self, q: np.ndarray, qd: np.ndarray, t: float, dt: float, phase: Phase
    ) -> float | None:
        """The contact model's first touch in the period, or None.

        With :class:`~flyswatter.physics.contact.PlateContact`, a period the
        last measured gap proves clear (:class:`~flyswatter.physics.contact.GapCertificate`)
        is not searched: the search would find no touch in it. Otherwise the
        gap at the period's start is measured, kept as the new certificate, and
        the search starts from it.
        """
        contact, ball = self.contact, self.ball
        if not isinstance(contact, PlateContact):
            return contact.first_contact(self.robot, q, qd, t, dt, ball, phase)
        if ball.state is BallState.RESTING:
            return None
        if ball.state is BallState.WAITING and ball.motion is not None:
            # a moving fly's gap is not certified across periods (the certificate
            # holds a waiting ball still): every period is searched
            return contact.first_contact(self.robot, q, qd, t, dt, ball, phase)
        certificate = self._gap
        if certificate is not None and certificate.covers(qd, ball, t, dt, contact.reach):
            return None
        gap = contact.start_gap(self.robot, q, qd, t, ball)
        self._gap = GapCertificate(gap, ball, t, qd, dt)
        return contact.first_contact_from(gap, self.robot, q, qd, t, dt, ball)

    def gap_state(self) -> np.ndarray:
        """(5,) the gap certificate for the ball's present flight (or wait), as numbers.

        (certified 1 or 0, the gap [m], its time [s], the ball's speed then [m/s] (NaN
        while it waits), the joints' path since [rad]): what a compiled stretch of
        periods (:mod:`flyswatter.simulation.stretch`) proves its periods clear with.
        """
        certificate = self._gap
        if certificate is None or certificate.launch_time != self.ball.launch_time:
            return np.zeros(5)
        speed = np.nan if certificate.speed is None else certificate.speed
        return np.array([1.0, certificate.gap, certificate.t, speed, certificate.path])

    def ball_numbers(self) -> np.ndarray:
        """(17,) the ball, as a compiled stretch reads it.

        (state: 0 waiting, 1 flying, 2 resting; launched 1 or 0; the launch time, the
        landing time [s], gravity [m/s^2]; the fly, the launch position, the launch
        velocity and the landing position), zeros where the ball has none yet.
        """
        ball = self.ball
        state = {BallState.WAITING: 0.0, BallState.FLYING: 1.0, BallState.RESTING: 2.0}
        launched = ball.launch_time is not None
        numbers = [state[ball.state], float(launched), ball.launch_time or 0.0,
                   ball.landing_time or 0.0, ball.gravity]  # fmt: skip
        vectors = [ball.fly, ball.launch_position, ball.launch_velocity, ball.landing_position]
        return np.concatenate(
            [numbers, *(np.zeros(3) if v is None else np.asarray(v, float) for v in vectors)]
        )

    def advance(self, q: np.ndarray, periods: int, gap: np.ndarray, dt: float) -> None:
        """The periods of ``dt`` up to ``periods`` run elsewhere (a compiled stretch), to ``q``.

        None of them touched the ball or saw it land: the gap certificate covered each or
        the contact search found no touch, as :meth:`step` would have found; ``gap`` is
        the certificate they leave, as :meth:`gap_state` gives it.
        """
        self.q = q
        self.periods = periods
        self.t = periods * dt  # step's clock: (k + 1) dt after period k
        if gap[0]:
            speed = None if np.isnan(gap[3]) else float(gap[3])
            self._gap = GapCertificate.restored(
                float(gap[1]), float(gap[2]), self.ball.launch_time, speed, float(gap[4])
            )

    def coast(self, dt: float, until: float, samples: bool) -> Instants | None:
        """The held arm's periods to the landing at once, when the ball is proven to fly clear.

        Conservative advancement along the flight: where the plate-ball gap is
        g and the ball moves at most v (its speed is convex in time, so the
        larger of the ends'), no touch comes before g / v. If the gap stays
        above ``COAST_CLEARANCE`` to the landing, within ``COAST_CHECKS`` steps,
        the flight is clear; otherwise None, and the periods run one by one.
        The periods and the landing are placed by :meth:`step`'s own rules, so
        the instants are the ones stepping would record (with ``samples``
        False: the first and last periods' starts and the landing).
        Only with :class:`~flyswatter.physics.contact.PlateContact` (the seed
        contact tests only in the hit, and the held arm is done).
        """
        ball, t = self.ball, self.t
        if ball.state is not BallState.FLYING or not isinstance(self.contact, PlateContact):
            return None
        t_land = ball.landing_time
        if t_land is None:
            return None
        speed = max(float(np.linalg.norm(ball.velocity(t))), float(np.linalg.norm(
            ball.velocity(np.nextafter(t_land, -np.inf)))))  # fmt: skip
        plate = self.robot.tip_placement(self.q)
        check, tau = 0, t
        while tau < t_land:
            gap = float(self.contact.distance_at(plate, ball.position(tau)))
            check += 1
            if gap <= COAST_CLEARANCE or check > COAST_CHECKS:
                return None
            tau += gap / max(speed, 1e-12)
        first = self.periods
        # step's own rules: the landing is in the first period k with t_land <= (k + 1) dt,
        # and periods run while k dt <= until
        landing = max(first, int(np.ceil(t_land / dt)) - 1)
        while (landing + 1) * dt < t_land:
            landing += 1
        while landing > first and landing * dt >= t_land:
            landing -= 1
        end = int(np.floor(until / dt))
        while (end + 1) * dt <= until:
            end += 1
        while end >= 0 and end * dt > until:
            end -= 1
        last = min(landing, end)
        if last < first:
            return None
        # unsampled, the first period's start (the rest's torques) and the last one's
        # (where an episode that runs out of time ends) stand for them all
        periods = np.arange(first, last + 1) if samples else np.array(sorted({first, last}))
        times = periods * dt  # step's clock, k dt
        if last == landing:
            times = np.append(times, t_land)
        positions, velocities = ball.positions(times), ball.velocities(times)
        if last == landing:
            velocities[-1] = 0.0  # the landing: at rest
            ball.update(t_land)
        held = np.tile(self.q, (len(times), 1))
        coasted = Instants(times, held, np.zeros_like(held), positions, velocities)
        self.periods = last + 1
        self.t = self.periods * dt
        return coasted
