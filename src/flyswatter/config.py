"""Every constant of the system, with its source.

Four groups:

* :data:`WORLD` -- the physical set-up of SPEC.md (ball, basket, base, swatter).
* :data:`UR10` -- limits of the real UR10 (Universal Robots UR10 user manual).
* :class:`SeedConfig` -- seed mode: the report's constants, as the report
  states them (section "Implementation & Algorithms").
* :class:`PreciseConfig` -- precise mode's choices (planner, checks, tracking),
  grouped: :class:`TrackingConfig`, :class:`LimitsConfig`, :class:`SearchConfig`
  (coarse and fine), :class:`RunUpConfig`, :class:`MarginsConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
N_JOINTS = len(JOINT_NAMES)


@dataclass(frozen=True)
class WorldConfig:
    """Geometry and physics of the scene (SPEC.md, "Conventions")."""

    ball_radius: float = 0.02  # [m]
    basket_radius: float = 0.25  # [m], cylinder standing on the ground
    base_radius: float = 0.25  # [m], sphere at the origin the swatter stays out of
    default_gravity: float = -1.0  # [m/s^2] along world z, the report's choice
    control_period: float = 0.002  # [s], the UR e-Series control rate (500 Hz)
    max_episode_time: float = 60.0  # [s]: a safety net; real episodes end far sooner
    # Swatter: tool0 --handle--> swatter_tip = tool0 moved along its own z.
    tip_offset: float = 0.25  # [m] along tool0 z
    plate_length: float = 0.20  # [m] along the tip's z
    plate_width: float = 0.16  # [m] along the tip's y
    plate_thickness: float = 0.01  # [m] along the tip's x (the face normal)
    handle_radius: float = 0.012  # [m], the handle's cylinder (visual and collision)
    # Masses [kg]: a robot-sized swatter of 0.25 kg in all. The handle is an aluminium
    # tube with its ISO 9409 flange adapter (0.12 kg, taken as a uniform solid cylinder);
    # the plate is a perforated 10 mm plastic plate, about a third of solid polycarbonate
    # (1200 kg/m^3 x 3.2e-4 m^3 / 3 = 0.13 kg, a uniform box).
    handle_mass: float = 0.12
    plate_mass: float = 0.13
    # The fly is a table-tennis ball: 40 mm across (ball_radius), 2.7 g (ITTF rules,
    # 2.3.4), a thin shell (inertia 2/3 m r^2).
    ball_mass: float = 0.0027

    @property
    def plate_half_extents(self) -> np.ndarray:
        """Half sizes of the plate box in the tip frame (x, y, z) [m]."""
        return 0.5 * np.array([self.plate_thickness, self.plate_width, self.plate_length])

    @property
    def basket_tolerance(self) -> float:
        """The largest landing error still in the basket: its radius less the ball's [m]."""
        return self.basket_radius - self.ball_radius

    @property
    def handle_length(self) -> float:
        """From tool0 to the plate's near edge [m]."""
        return self.tip_offset - 0.5 * self.plate_length


WORLD = WorldConfig()


@dataclass(frozen=True)
class UR10Limits:
    """The real UR10's limits.

    Joint speeds: UR10 user manual, "Technical specifications": 120 deg/s for
    base and shoulder, 180 deg/s for elbow and wrists. Torques: the URDF's
    efforts rounded to the manual's 330/330/150/56/56/56 N m. Position limits:
    +-2 pi on every joint (manual), +-pi on the elbow (the URDF's limit, which
    keeps the forearm out of the upper arm).

    Drive dynamics, which the motors must overcome as well as the links'
    inertia: a rotor inertia (armature) of 0.1 kg m^2 on every joint and a
    viscous friction of 10/10/5/2/2/2 N m s/rad, MuJoCo Menagerie's UR10e
    values (``universal_robots_ur10e/ur10e.xml``; the UR10 has the same drive
    sizes). Every torque we compute includes them
    (:meth:`flyswatter.model.robot.SwatterRobot.inverse_dynamics`).
    """

    joint_speed: tuple[float, ...] = (
        math.radians(120.0),
        math.radians(120.0),
        math.pi,
        math.pi,
        math.pi,
        math.pi,
    )  # [rad/s]
    joint_torque: tuple[float, ...] = (330.0, 330.0, 150.0, 56.0, 56.0, 56.0)  # [N m]
    joint_armature: tuple[float, ...] = (0.1,) * 6  # [kg m^2]
    joint_damping: tuple[float, ...] = (10.0, 10.0, 5.0, 2.0, 2.0, 2.0)  # [N m s/rad]
    position_lower: tuple[float, ...] = (
        -2 * math.pi,
        -2 * math.pi,
        -math.pi,
        -2 * math.pi,
        -2 * math.pi,
        -2 * math.pi,
    )  # [rad]
    position_upper: tuple[float, ...] = (
        2 * math.pi,
        2 * math.pi,
        math.pi,
        2 * math.pi,
        2 * math.pi,
        2 * math.pi,
    )  # [rad]

    @property
    def speed(self) -> np.ndarray:
        """Joint speed limits as an array [rad/s]."""
        return np.asarray(self.joint_speed)

    @property
    def torque(self) -> np.ndarray:
        """Joint torque limits as an array [N m]."""
        return np.asarray(self.joint_torque)


UR10 = UR10Limits()


# [rad]: the home pose that faces the swatter towards +y, the arm folded above the base
# (seed mode's +y home, and both modes' start)
HOME_POSITIVE_Y = (math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)


@dataclass(frozen=True)
class SeedConfig:
    """The report's constants, unchanged (report, "Implementation & Algorithms")."""

    task_gain: float = 20.0  # lambda: position/rotation errors are scaled by it
    singular_value_threshold: float = 0.23  # gamma of the targeted removal
    repulsion_gain: float = 0.1  # the factor of all three repulsion forces
    repulsion_decay: float = 0.02  # [m], decay length of the ground forces
    collision_tolerance: float = 0.1  # [m], added to the ball radius, per axis
    time_rule_speed: float = 2.5  # "max joint velocity", not enforced
    time_rule_factor: float = 3.0  # sequence time = 3 sqrt(max|dq|) / 2.5
    max_sequence_time: float = 5.0  # [s], cap of the hit and return times
    setup_time: float = 2.0  # [s], 0 s when already at the home pose
    newton_iterations: int = 100
    ballistic_initial_flight_time: float = 1.0  # [s], scipy.optimize.minimize's x0
    ballistic_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # The two home poses (joint space) of the setup sequence, by the sign of the
    # fly's y. The report gives no numbers; these face the swatter towards +-y
    # with the arm folded above the base.
    home_positive_y: tuple[float, ...] = HOME_POSITIVE_Y
    home_negative_y: tuple[float, ...] = (
        -math.pi / 2,
        -math.pi / 2,
        math.pi / 2,
        -math.pi / 2,
        -math.pi / 2,
        0.0,
    )


@dataclass(frozen=True)
class TrackingConfig:
    """How precise mode's controller follows the plan (flyswatter.controllers.precise)."""

    task_gain: float = 20.0  # [1/s], lambda, as in the report
    # gamma: the feed-forward carries the motion; the task step only corrects
    # small errors, so a small threshold keeps those corrections exact.
    singular_value_threshold: float = 0.05
    # The report's repulsion gains; the tip-base force fades like the ground forces
    # here (flyswatter.controllers.precise)
    repulsion_gain: float = 0.1
    repulsion_decay: float = 0.02  # [m]


@dataclass(frozen=True)
class LimitsConfig:
    """The bounds Ruckig plans within.

    Speeds: the UR10's (:class:`UR10Limits`) times ``speed_margin``, which leaves
    room for the tracking correction. Accelerations and jerks: Universal Robots
    publish none for the arm ("the robot does not inherently have any limits on
    joint accelerations (only on torques)", ur_moveit_config's joint_limits.yaml,
    whose conservative MoveIt default is 10 rad/s^2). We plan with 15 rad/s^2 and
    1000 rad/s^3 (a 15 ms ramp) and check every planned motion's inverse-dynamics
    torques against the UR10's torque limits
    (flyswatter.planning.precise.motion_check): the torques, not these numbers,
    bound how hard the arm is driven.
    """

    speed_margin: float = 0.97
    max_acceleration: tuple[float, ...] = (15.0,) * 6  # [rad/s^2]
    max_jerk: tuple[float, ...] = (1000.0,) * 6  # [rad/s^3]


@dataclass(frozen=True)
class SearchConfig:
    """One search of hit candidates: the launches and paddle rotations it tries."""

    # the flight times tried: the minimum-speed time T* times these factors
    # (shorter: flatter and faster throws; longer: lobs)
    flight_time_factors: tuple[float, ...]
    pan_samples: int  # rotations about the normal tried, evenly over the circle
    max_candidates_checked: int  # full checks before the search gives up


@dataclass(frozen=True)
class RunUpConfig:
    """The optimised run-up search (flyswatter.planning.precise.run_ups).

    It tries run-ups to the ``hits`` least low hit states clear of the ground at
    contact (of ``pan_samples`` pan angles) of the fine search's launches.
    """

    hits: int = 6
    pan_samples: int = 72


@dataclass(frozen=True)
class MarginsConfig:
    """Plan-time safety margins [m].

    The planned motion keeps this far from the obstacles, so that the simulator's
    safety filter never acts.
    """

    ground: float = 0.01
    base: float = 0.01
    self_distance: float = 0.01  # between non-adjacent bodies (flyswatter.safety.self_collision)
    # Until its final approach every body, the swatter's plate included, keeps this far
    # from the waiting ball: a real arm strays from its plan by millimetres, and a pass
    # closer than that would touch the ball early.
    waiting_ball: float = 0.01
    # The final approach is the last stretch before contact in which the plate, at its
    # hit speed along its normal, covers this distance: it closes in on the ball there.
    final_approach: float = 0.02


@dataclass(frozen=True)
class PreciseConfig:
    """Precise mode's choices: its planner's, checks' and tracking's.

    The two switches ``torque_timing`` and ``run_up_search`` say which optional
    stages of the planner run; the groups say how each part is tuned. See the
    documentation's "Precise mode" page.
    """

    # the arm's configuration at t = 0 [rad]: the +y home pose, where seed mode starts too
    start_pose: tuple[float, ...] = HOME_POSITIVE_Y
    tracking: TrackingConfig = TrackingConfig()
    limits: LimitsConfig = LimitsConfig()
    # The chosen approach's path is then re-timed within the UR10's torques (TOPP-RA,
    # flyswatter.planning.precise.retiming) and kept if it passes the same checks;
    # False keeps Ruckig's timing within ``limits``.
    torque_timing: bool = True
    # The share of every motor's torque a plan leaves for feedback: the joint controller's
    # corrections of what the model has wrong (the checks, the re-timing and the run-ups
    # keep a plan's torques within the rest): with 15% the servo's requests stay within
    # the motors when the arm is not the model (a torque a period late, friction, rotor
    # inertia or payload off by tens of percent; the documentation's physics page).
    torque_headroom: float = 0.15
    # After contact the plate must fall behind the ball at once: at the hit it
    # already decelerates along the normal this much more than the ball does.
    separation_acceleration: float = 2.0  # [m/s^2]
    # And the plan's plate must not come back to the ball: in the 40 ms after contact its
    # gap to the ball is proven at least this opening u^2 / 2 at u [s] after contact (0.5 um
    # at 10 ms). A plan whose gap grew to 7 um and shrank back to 0.4 um at 9 ms had the
    # ball struck twice (the executed arm strays from the plan there by microns); this
    # refuses it. It refuses plans whose gap closes again; it is no bound on the executed
    # arm. (0.02 refuses a pre-hit run-up whose plate meets the ball's curvature only after
    # 0.2 ms, nanometres into it, and whose episode keeps its promise.)
    separation_opening: float = 0.01  # [m/s^2]
    # The first search: four flight times, every 30 deg of pan, up to 60 checks.
    coarse: SearchConfig = SearchConfig((0.7, 1.0, 1.4, 2.0), 12, 60)
    # When the coarse search finds no feasible hit, a fine one runs: 20 flight
    # times from 0.4 T* to 3.5 T*, every 7.5 deg of pan, up to 400 checks.
    fine: SearchConfig = SearchConfig(tuple(float(f) for f in np.geomspace(0.4, 3.5, 20)), 48, 400)
    # The longest flight planned [s]: where gravity is so weak that a grid's flight
    # times run longer, the grid is scaled down to end here (the simulator ends an
    # episode after 60 s, and a near-straight throw needs no long flight).
    max_flight_time: float = 20.0
    # Where every hit of the fine search fails and some approach came too close to the
    # ground, an optimised run-up (``run_ups``). Off by default: it takes seconds to half a
    # minute per fly.
    run_up_search: bool = False
    run_ups: RunUpConfig = RunUpConfig()
    margins: MarginsConfig = MarginsConfig()
    check_period: float = 0.01  # [s], first sampling of the planned motion for checks
    # [s] before the planned contact where the plate may touch the ball: the executed
    # touch is within this of the plan (the promise allows 1 ms)
    early_touch_window: float = 0.0005
    # [s], the period of the controller that executes the plan (the UR e-Series rate): the
    # contact is placed in the middle of one, and the checks' margins cover the executed
    # motion's linear interpolation between the plan's samples at this period
    control_period: float = WORLD.control_period
