"""Seed mode: the report's system, as written, with its constants.

* ballistics: scipy.optimize.minimize of ||v0(T)|| from T = 1 s, the ball
  centre aimed at the basket position as given;
* hit pose: 100 Newton-Raphson steps from the home pose, tip on the fly,
  normal along v0; hit velocity from the 5-task inverse;
* motion: cubic joint splines -- setup to the home pose of the fly's side
  (0 s if there, else 2 s), hit (home -> hit state), return (-> home), the
  hit and return times from the report's rule;
* control: joint -> task -> joint with lambda = 20, gamma = 0.23, and the
  repulsion (gains 0.1, decay 0.02 m) in the null space; no speed limit.
"""

from __future__ import annotations

import numpy as np

from flyswatter import ballistics
from flyswatter.config import WORLD, SeedConfig
from flyswatter.contact import SeedContact
from flyswatter.control import RepulsionGains
from flyswatter.controllers.base import Controller, Plan
from flyswatter.hit import HitState, hit_joint_velocity, newton_raphson_hit_pose
from flyswatter.robot import SwatterRobot
from flyswatter.scenario import Scenario
from flyswatter.trajectory import CubicSpline, MotionSequence, Phase, Segment, seed_sequence_time


class SeedController(Controller):
    """The report's controller."""

    mode = "seed"

    def __init__(self, robot: SwatterRobot | None = None, config: SeedConfig | None = None):
        super().__init__(robot)
        self.config = config or SeedConfig()
        self.task_gain = self.config.task_gain
        self.singular_value_threshold = self.config.singular_value_threshold
        self.repulsion = RepulsionGains(
            gain=self.config.repulsion_gain,
            decay=self.config.repulsion_decay,
            base_radius=WORLD.base_radius,
            base_decay=None,  # the report's 0.1 / d
        )

    def contact_model(self) -> SeedContact:
        """The report's per-axis box: ball radius + 0.1 m."""
        return SeedContact(WORLD.ball_radius + self.config.collision_tolerance)

    def home_for(self, scenario: Scenario) -> np.ndarray:
        """The home pose on the fly's side (sign of its y) [rad]."""
        side = (
            self.config.home_positive_y if scenario.fly[1] >= 0.0 else self.config.home_negative_y
        )
        return np.array(side)

    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The arm starts at the +y home pose."""
        return np.array(self.config.home_positive_y)

    def plan(self, scenario: Scenario) -> Plan:
        """The report's plan; never refuses (it "still attempts to hit")."""
        cfg = self.config
        fly = scenario.fly_position
        ballistic = ballistics.seed_flight(
            fly,
            scenario.basket_position,
            scenario.gravity,
            cfg.ballistic_weights,
            cfg.ballistic_initial_flight_time,
        )
        q_start = self.start_configuration(scenario)
        home = self.home_for(scenario)
        setup_time = 0.0 if np.allclose(q_start, home) else cfg.setup_time

        newton = newton_raphson_hit_pose(
            self.robot, fly, ballistic.direction, home, cfg.newton_iterations
        )
        tip_velocity = scenario.impact.tip_velocity_for(ballistic.launch_velocity)
        qd_hit = hit_joint_velocity(
            self.robot, newton.q, tip_velocity, self.singular_value_threshold
        )
        hit = HitState(newton.q, qd_hit, fly.copy(), ballistic.direction)

        zero = np.zeros_like(home)
        hit_time = seed_sequence_time(
            home, newton.q, cfg.time_rule_factor, cfg.time_rule_speed, cfg.max_sequence_time
        )
        motion = MotionSequence(
            (
                Segment(Phase.SETUP, CubicSpline(q_start, zero, home, zero, setup_time)),
                Segment(Phase.HIT, CubicSpline(home, zero, newton.q, qd_hit, hit_time)),
                Segment(Phase.RETURN, CubicSpline(newton.q, qd_hit, home, zero, hit_time)),
            )
        )
        return Plan(
            ballistic=ballistic,
            hit=hit,
            motion=motion,
            contact_time=setup_time + hit_time,
            q_start=q_start,
            diagnostics={
                "newton_position_error": newton.position_error,
                "newton_normal_error": newton.normal_error,
                "setup_time": setup_time,
                "hit_time": hit_time,
            },
        )
