"""The kinematic backend: joints that follow the command, a ball in closed form.

Each period [t, t + dt] the joints move at the commanded velocity, q(s) = q +
qd s, exactly (an ideal velocity-controlled arm); the contact model looks for
the first swatter-ball touch in the period; at the touch the ball takes the
impact model's velocity from the swatter's real velocity at that instant, and
flies in closed form until its centre comes down to z = radius. The ball
moves only because the swatter touched it.
"""

from __future__ import annotations

import numpy as np

from flyswatter.config import WORLD
from flyswatter.physics.ball import Ball, BallState
from flyswatter.physics.base import Instant, Physics
from flyswatter.physics.contact import ContactModel
from flyswatter.robot import SwatterRobot
from flyswatter.scenario import Scenario
from flyswatter.trajectory import Phase


class KinematicPhysics(Physics):
    """An ideal velocity-controlled UR10 and a closed-form ball.

    Args:
        robot: the arm and swatter model.
        contact: when the swatter touches the ball (the mode's).
    """

    name = "kinematic"
    ball: Ball

    def __init__(self, robot: SwatterRobot, contact: ContactModel) -> None:
        self.robot, self.contact = robot, contact

    def reset(self, scenario: Scenario, q: np.ndarray) -> None:
        """The arm at rest at ``q``, the ball waiting at the fly."""
        self.scenario = scenario
        self.q = np.array(q, dtype=float)
        self.ball = Ball(scenario.fly_position, WORLD.ball_radius, scenario.gravity)
        self.periods = 0
        self.t = 0.0

    def step(
        self, dt: float, qd: np.ndarray, phase: Phase, acceleration: np.ndarray | None = None
    ) -> list[Instant]:
        """The period's start, the touch in it (if any) and the landing in it (if any)."""
        t, q, ball = self.t, self.q, self.ball
        instants = [Instant(t, q, qd, ball.position(t), ball.velocity(t))]
        touch = self.contact.first_contact(self.robot, q, qd, t, dt, ball, phase)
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
