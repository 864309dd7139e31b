"""Seed mode's planner: the report's plan, as written, with its constants.

* ballistics: scipy.optimize.minimize of ||v0(T)|| from T = 1 s, the ball
  centre aimed at the basket position as given;
* hit pose: 100 Newton-Raphson steps from the home pose, tip on the fly,
  normal along v0; hit velocity from the 5-task inverse;
* motion: cubic joint splines -- setup to the home pose of the fly's side
  (0 s if there, else 2 s), hit (home -> hit state), return (-> home), the
  hit and return times from the report's rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flyswatter.config import SeedConfig
from flyswatter.model import ballistics
from flyswatter.model.robot import SwatterRobot
from flyswatter.model.scenario import ImpactLaw, Scenario
from flyswatter.planning.base import HitState, Plan, Planner
from flyswatter.planning.seed.hit import hit_joint_velocity, newton_raphson_hit_pose
from flyswatter.trajectories.cubic import CubicSpline, seed_sequence_time
from flyswatter.trajectories.trajectory import MotionSequence, Phase, Segment


@dataclass(frozen=True)
class SeedDiagnostics:
    """The seed plan's numbers.

    Attributes:
        newton_position_error: |tip - fly| after the Newton-Raphson steps [m].
        newton_normal_error: the plate normal's angle to the launch [rad].
        setup_time, hit_time: the report's segment times [s].
    """

    newton_position_error: float
    newton_normal_error: float
    setup_time: float
    hit_time: float


class SeedPlanner(Planner):
    """The report's planner; never refuses (it "still attempts to hit")."""

    mode = "seed"

    def __init__(self, robot: SwatterRobot | None = None, config: SeedConfig | None = None):
        super().__init__(robot)
        self.config = config or SeedConfig()

    def home_for(self, scenario: Scenario) -> np.ndarray:
        """The home pose on the fly's side (sign of its y) [rad]."""
        side = (
            self.config.home_positive_y if scenario.fly[1] >= 0.0 else self.config.home_negative_y
        )
        return np.array(side)

    def start_configuration(self, scenario: Scenario) -> np.ndarray:
        """The arm starts at the +y home pose."""
        return np.array(self.config.home_positive_y)

    def plan(self, scenario: Scenario, law: ImpactLaw | None = None) -> Plan:
        """The report's plan, for the impact ``law`` (default: the scenario's model)."""
        law = law or scenario.impact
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
        tip_velocity = law.tip_velocity_for(ballistic.launch_velocity)
        qd_hit = hit_joint_velocity(
            self.robot, newton.q, tip_velocity, cfg.singular_value_threshold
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
            impact_law=law,
            diagnostics=SeedDiagnostics(
                newton.position_error, newton.normal_error, setup_time, hit_time
            ),
        )
