"""The MuJoCo backend (flyswatter.physics.mujoco): the same robot, the ball, the contact law.

The MuJoCo model is checked against what it must equal (Pinocchio's
kinematics and dynamics of the same URDF and swatter, the closed-form flight),
the contact law against a fresh measurement, and episodes against their plans.
"""

from __future__ import annotations

import copy
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from flyswatter import simulate
from flyswatter.cli import main
from flyswatter.config import UR10, WORLD
from flyswatter.model import ballistics
from flyswatter.model.robot import (
    ERD_SHARE_NAME,
    HANDLE_NAME,
    PLATE_NAME,
    UR10_URDF,
    find_example_robot_data,
    load_models,
)
from flyswatter.model.scenario import ImpactModel, Scenario
from flyswatter.physics.ball import BallState
from flyswatter.physics.mujoco.backend import (
    CONTACT_DURATION,
    FINE_STEP,
    MujocoPhysics,
    contact_settings,
)
from flyswatter.physics.mujoco.impact import EngineImpact, calibrate, strike
from flyswatter.physics.mujoco.model import (
    EARTH_GRAVITY,
    ContactSettings,
    build_model,
)
from flyswatter.simulation.registry import make_physics, make_planner
from flyswatter.trajectories.trajectory import Phase
from helpers.configurations import configurations

KINEMATICS_TOLERANCE = 1e-9  # [m], [1]
DYNAMICS_TOLERANCE = 1e-9  # [N m]
MIRROR = ImpactModel("mirror", 0.8)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return copy.copy(build_model(contact_settings(MIRROR), 1e-3))


@pytest.fixture(scope="module")
def precise():
    return make_planner("precise")


def _state(model, q, v=None):
    data = mujoco.MjData(model)
    data.qpos[:6] = q
    data.qpos[6:9] = [5.0, 5.0, 5.0]  # the ball out of the way
    data.qpos[9] = 1.0
    if v is not None:
        data.qvel[:6] = v
    mujoco.mj_forward(model, data)
    return data


def test_the_model_is_the_urdf_arm_with_the_swatter_and_the_drives(model):
    """Same joints, UR10 torque limits on the motors, Menagerie's armature and friction."""
    names = [model.joint(i).name for i in range(6)]
    assert names == [model.actuator(i).name for i in range(6)]
    np.testing.assert_array_equal(model.actuator_ctrlrange[:, 1], UR10.joint_torque)
    np.testing.assert_array_equal(model.actuator_ctrlrange[:, 0], -np.asarray(UR10.joint_torque))
    np.testing.assert_array_equal(model.dof_armature[:6], UR10.joint_armature)
    np.testing.assert_array_equal(model.dof_damping[:6], UR10.joint_damping)
    share = find_example_robot_data()
    urdf = pin.buildModelFromUrdf(str(share / ERD_SHARE_NAME / UR10_URDF))  # no swatter
    links = sum(urdf.inertias[j].mass for j in range(1, 7))
    arm = model.body_mass[1:7].sum()  # the swatter's mass is welded onto wrist 3
    assert arm == pytest.approx(links + 0.25, abs=1e-12)


def test_forward_kinematics_equals_pinocchio(model, robot, rng):
    """Every link's frame and the plate's and handle's pose match Pinocchio's."""
    pin_model, _, _ = load_models()
    pin_data = pin_model.createData()
    for q in configurations(rng, 20):
        data = _state(model, q)
        pin.forwardKinematics(pin_model, pin_data, q)
        for j in range(1, 7):
            body = model.jnt_bodyid[model.joint(pin_model.names[j]).id]
            placement = pin_data.oMi[j]
            np.testing.assert_allclose(data.xpos[body], placement.translation, atol=1e-9)
            np.testing.assert_allclose(
                data.xmat[body].reshape(3, 3), placement.rotation, atol=KINEMATICS_TOLERANCE
            )
        tip = robot.tip_placement(q)
        plate = model.geom(PLATE_NAME).id
        np.testing.assert_allclose(data.geom_xpos[plate], tip.translation, atol=1e-9)
        np.testing.assert_allclose(data.geom_xmat[plate].reshape(3, 3), tip.rotation, atol=1e-9)
        handle = model.geom(HANDLE_NAME).id
        axis = data.geom_xmat[handle].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(axis, tip.rotation[:, 2], atol=KINEMATICS_TOLERANCE)


def test_mj_inverse_equals_the_servos_inverse_dynamics(model, robot, rng):
    """mj_inverse (constraints off) == RNEA + armature + joint friction, to 1e-9 N m."""
    inverse = copy.copy(model)
    inverse.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    for q in configurations(rng, 20):
        qd, qdd = rng.normal(size=6), rng.normal(scale=5.0, size=6)
        data = _state(inverse, q, qd)
        data.qacc[:6] = qdd
        data.qacc[6:] = 0.0
        mujoco.mj_inverse(inverse, data)
        np.testing.assert_allclose(
            data.qfrc_inverse[:6], robot.inverse_dynamics(q, qd, qdd), atol=DYNAMICS_TOLERANCE
        )


@pytest.mark.parametrize("gravity", [-1.0, -9.81, -3.7, -25.0])
def test_a_free_balls_flight_is_the_closed_form(gravity):
    """Launched, the ball follows ballistics under the scenario's gravity (RK4: exact)."""
    physics = MujocoPhysics(make_planner("seed").robot)
    scenario = Scenario((0.5, 0.5, 1.5), (2.0, -2.0, 0.0), gravity)
    physics.reset(scenario, np.array([0.0, -1.2, 1.5, -1.0, -1.57, 0.0]))
    model, data = physics.model, physics.data
    model.body_gravcomp[physics.ball_body] = 1.0 - gravity / EARTH_GRAVITY
    v0 = np.array([0.4, -0.3, 1.1])
    data.qvel[physics.ball_dof : physics.ball_dof + 3] = v0
    start = physics._ball_position()
    steps = 300  # 0.3 s: above the ground in every gravity here
    for _ in range(steps):
        mujoco.mj_step(model, data)
    elapsed = steps * model.opt.timestep
    expected = ballistics.position_at(start, v0, gravity, elapsed)
    np.testing.assert_allclose(physics._ball_position(), expected, atol=1e-9)
    np.testing.assert_allclose(
        physics._ball_velocity(), ballistics.velocity_at(v0, gravity, elapsed), atol=1e-9
    )


def test_the_fly_does_not_move_before_it_is_touched(precise):
    """Over the whole approach the waiting ball stays exactly where the fly is."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1.0, MIRROR)
    record = simulate(scenario, planner=precise, physics="mujoco").record
    before = slice(0, record.contact_index)
    assert record.contact_index > 100  # the approach is recorded
    np.testing.assert_array_equal(
        record.ball_pos[before], np.tile(scenario.fly_position, (record.contact_index, 1))
    )
    np.testing.assert_array_equal(record.ball_vel[before], 0.0)


def test_a_ball_nothing_touches_hovers_for_good(precise):
    """With the arm held still the ball hovers at the fly for seconds (gravity compensated)."""
    scenario = Scenario((0.9, 0.4, 0.3), (2.0, -2.0, 0.0), -9.81, MIRROR)
    physics = make_physics("mujoco", precise)
    q = precise.start_configuration(scenario)
    physics.reset(scenario, q)
    for _ in range(1000):
        instants = physics.step(WORLD.control_period, np.zeros(6), Phase.DONE)
    np.testing.assert_array_equal(instants[0].ball_position, scenario.fly_position)
    assert physics.ball.state is BallState.WAITING
    np.testing.assert_allclose(physics.q, q, atol=1e-4)  # the servo holds the arm


@pytest.mark.parametrize("impact", [ImpactModel(), MIRROR, ImpactModel("mirror", 1.0)])
def test_the_calibrated_law_predicts_a_fresh_strike(impact):
    """A strike off the calibration sweep (speed, angle, acceleration) is predicted to 1%."""
    settings = contact_settings(impact)
    fit = calibrate(settings, FINE_STEP)
    assert 0.0 <= fit.restitution <= 1.001  # an elastic spring may give a hair above 1
    assert fit.relative_residual < 0.03
    assert 0.0 < fit.acceleration_gain < 2 * CONTACT_DURATION
    velocity = np.array([2.2, 0.25, -0.15])
    out = strike(settings, FINE_STEP, velocity, acceleration=-17.0)
    normal, tangential = fit.launch_velocity(velocity[0], velocity[1:], -17.0)
    predicted = np.array([normal, *tangential])
    assert np.linalg.norm(out - predicted) < 0.01 * np.linalg.norm(out)


def test_mirror_restitution_is_about_what_was_asked():
    """The spring-damper chosen for e = 0.8 bounces with e within 0.02 of it."""
    fit = calibrate(contact_settings(MIRROR), FINE_STEP)
    assert fit.restitution == pytest.approx(0.8, abs=0.02)


def test_the_spring_damper_lasts_and_bounces_as_designed():
    """ContactSettings.for_restitution's spring, simulated alone: its bounce and length."""
    settings = ContactSettings.for_restitution(0.6, CONTACT_DURATION)
    d = settings.impedance
    omega = np.sqrt(d * settings.stiffness)
    zeta = d * settings.damping / (2.0 * omega)
    dt, x, v, t = 1e-7, 0.0, -1.0, 0.0  # a unit mass meeting a rigid wall at 1 m/s
    while x <= 0.0 and t < 1.0:
        v += (-d * settings.stiffness * x - d * settings.damping * v) * dt
        x += v * dt
        t += dt
    assert v == pytest.approx(0.6, rel=1e-3)
    assert t == pytest.approx(CONTACT_DURATION, rel=1e-3)
    assert 0.0 < zeta < 1.0


def test_the_engine_law_inverts_itself():
    """tip_velocity_for and launch_velocity are each other's inverse along the normal."""
    law = EngineImpact(restitution=0.81, offset=-0.004, mass_ratio=0.997)
    launch = np.array([0.6, -1.0, 1.0])
    tip = law.tip_velocity_for(launch)
    n = launch / np.linalg.norm(launch)
    np.testing.assert_allclose(law.launch_velocity(tip, n), launch, atol=1e-12)


def test_the_engine_law_of_a_drop_needs_no_tip_velocity():
    """A zero launch has no direction to move the tip along: zero, not a division by zero."""
    law = EngineImpact(restitution=0.81, offset=-0.004, mass_ratio=0.997)
    np.testing.assert_array_equal(law.tip_velocity_for(np.zeros(3)), np.zeros(3))


@pytest.mark.parametrize(
    ("fly", "basket"), [((0.5, 0.5, 0.5), (0.5, 0.5, 0.0)), ((0.6, 0, 0.3), (0.6, 0, 0))]
)
def test_swat_in_mujoco_throws_into_a_basket_right_under_the_fly(capsys, fly, basket):
    """A basket right under the fly: precise mode in MuJoCo throws the ball down into it."""
    argv = ["swat", "--fly", *map(str, fly), "--basket", *map(str, basket), "--physics", "mujoco"]
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["status"] == "landed" and data["in_basket"]
    assert captured.err == ""


@pytest.mark.parametrize(
    ("fly", "basket", "impact"),
    [
        ((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), MIRROR),
        ((0.63, 0.63, 0.63), (2.0, 0.0, 0.0), ImpactModel()),
    ],
)
def test_a_precise_episode_in_mujoco_lands_in_the_basket_as_planned(precise, fly, basket, impact):
    """One impact near the planned time, tracked to a fraction of a mm, within 1 cm."""
    result = simulate(Scenario(fly, basket, -1.0, impact), planner=precise, physics="mujoco")
    assert result.physics == "mujoco"
    assert result.impacts == 1 and result.in_basket
    assert result.error < 0.01
    assert abs(result.contact_time - result.planned_contact_time) < 1e-3
    assert result.tracking_position_error < 1e-4
    assert result.tracking_velocity_error < 5e-3
    assert result.tracking_normal_error < 0.1
    assert 0.0 < result.peak_torque_ratio <= 1.0
    assert not result.protective_stop and result.filtered_periods == 0
    record = result.record
    k = record.contact_index
    np.testing.assert_allclose(record.ball_pos[k], fly, atol=1e-9)  # touched where the fly was
    assert np.all(np.diff(record.t) >= 0.0)
    # after the contact the ball flies free under the scenario's gravity (the arm keeps
    # Earth's): two samples well after it are one closed-form flight apart, and the
    # velocity held at the touch is the one it left with
    flying = np.flatnonzero((record.t > record.t[k] + 0.01) & (record.t < result.duration - 0.1))
    a, b = flying[0], flying[-1]
    elapsed = record.t[b] - record.t[a]
    expected = ballistics.position_at(record.ball_pos[a], record.ball_vel[a], -1.0, elapsed)
    np.testing.assert_allclose(record.ball_pos[b], expected, atol=1e-8)
    since = record.t[a] - record.t[k]
    launch = ballistics.velocity_at(record.ball_vel[k], -1.0, since)
    np.testing.assert_allclose(record.ball_vel[a], launch, atol=0.01)


def test_swat_with_physics_mujoco_prints_the_physics_and_the_tracking(capsys):
    argv = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    assert main([*argv, "--physics", "mujoco", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["physics"] == "mujoco" and data["in_basket"]
    for key in ("tracking_position_error", "tracking_velocity_error", "tracking_normal_error"):
        assert data[key] is not None
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--physics", "bullet"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'bullet'" in capsys.readouterr().err


def test_batch_with_physics_mujoco_writes_the_physics_and_the_tracking(tmp_path, capsys):
    """flyswatter batch --physics mujoco: each row says its physics and its tracking."""
    import csv

    from flyswatter.cli import build_parser

    source = tmp_path / "in.csv"
    source.write_text("fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n0.5,0.5,0.5,2,-2,0\n")
    out = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(out), "--physics", "mujoco"]) == 0
    (row,) = csv.DictReader(out.open())
    assert row["physics"] == "mujoco" and row["in_basket"] == "True"
    assert float(row["tracking_velocity_error"]) < 5e-3
    assert build_parser().parse_args(["table", "--physics", "mujoco"]).physics == "mujoco"


def test_swat_in_mujoco_gives_each_departures_size(capsys):
    """In MuJoCo a departure comes with its size and the backend's tolerance: in the JSON
    (``departure_sizes``, beside the unchanged ``departures``) and in the summary."""
    from flyswatter.physics.mujoco.backend import MujocoPhysics

    argv = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0", "--physics", "mujoco"]
    assert main([*argv, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    sizes = data["departure_sizes"]
    assert [entry["departure"] for entry in sizes] == data["departures"]
    tolerances = MujocoPhysics.tolerances
    for entry in sizes:
        if entry["departure"] in ("contact_time", "launch_velocity", "landing"):
            assert entry["tolerance"] == getattr(tolerances, entry["departure"])
            assert entry["size"] > entry["tolerance"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    if sizes:
        assert "(tolerance" in text.split("departed from its plan:")[1]
    else:
        assert "kept its plan's promise" in text


def test_an_arm_out_of_its_servos_hands_is_stopped_and_held_by_its_brakes():
    """Seed mode's commands for a low fly next to the base ask the motors for many times
    their torques: the arm, swinging under the saturated servo and gravity, passes 1.25
    times a joint's speed limit. The episode then stops it and its brakes hold it where it
    is (before, it swung on to 1.2 m through the ground and into itself): the arm stays out
    of itself and within millimetres of the ground, and does not move after the stop."""
    from flyswatter.physics.mujoco.brakes import RUNAWAY_SPEED

    result = simulate(Scenario((0.0, 0.0, 0.28), (2.0, -2.0, 0.0)), "seed", physics="mujoco")
    assert result.protective_stop
    assert result.reason.endswith("brakes on") and f"over {RUNAWAY_SPEED:g} times" in result.reason
    stop = float(result.reason.split("t=")[1].split(" s")[0])
    assert result.min_ground_clearance > -0.01 and result.min_self_clearance > 0.0
    # the episode ends at once, the ball untouched
    assert result.status == "missed" and result.duration == pytest.approx(stop)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled periods", "python periods"])
def test_braked_joints_stay_where_they_were_whatever_the_command(precise, compiled):
    """Once braked, the arm does not move: periods of a fast command leave every joint at
    its braked position, at rest, and ask nothing of the motors."""
    from flyswatter.physics.mujoco.backend import MujocoPhysics

    world = MujocoPhysics(precise.robot)
    world.compiled = compiled
    q = np.array(precise.config.start_pose)
    world.reset(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), q)
    for _ in range(5):  # moving first, so that the brakes stop a moving arm
        world.step(WORLD.control_period, np.full(6, 0.5), Phase.HIT)
    assert np.abs(world.data.qvel[:6]).max() > 0.1
    world.brake()
    held, torque = world.data.qpos[:6].copy(), world.peak_torque_ratio
    for _ in range(20):
        world.step(WORLD.control_period, np.full(6, 2.0), Phase.HIT)
        assert np.array_equal(world.data.qpos[:6], held) and not world.data.qvel[:6].any()
    assert world.at_rest and world.peak_torque_ratio == torque and world.runaway() is None


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled periods", "python periods"])
def test_a_world_far_from_the_model_is_stopped_where_its_joints_run_away(precise, compiled):
    """A swatter ten times heavier than the model's: the servo's arm overshoots its
    speeds; the episode stops it at the same period whether its periods run in the compiled
    core or in Python, its brakes on, clear of the ground, the base and itself."""
    from flyswatter.physics.mujoco.backend import MujocoPhysics
    from flyswatter.physics.perturbation import Perturbation

    world = MujocoPhysics(precise.robot, perturbation=Perturbation(swatter_mass=10.0))
    world.compiled = compiled
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    result = simulate(scenario, physics=world, planner=precise)
    assert result.protective_stop and "brakes on" in result.reason
    assert result.reason.startswith("protective stop at t=0.114 s: joint 5")
    assert min(result.min_ground_clearance, result.min_base_clearance) > 0.0
    assert result.min_self_clearance > 0.0
