"""Perturbed worlds (flyswatter.physics.perturbation): ``--perturb`` read and refused, the
random draws, and what each value changes in the executed MuJoCo world, and only there."""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import numpy as np
import pytest

from flyswatter.config import UR10, WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.rows import DETAIL_COLUMNS, EpisodeRow
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.model.scenario import Scenario
from flyswatter.physics.mujoco.backend import MujocoPhysics, contact_settings
from flyswatter.physics.mujoco.model import build_model
from flyswatter.physics.perturbation import (
    RANDOM_FACTORS,
    RANDOM_NOISE,
    RANDOM_SWATTER_MASS,
    Perturbation,
    PerturbationSpec,
    parse_perturbation,
)
from flyswatter.simulation.registry import make_physics, make_planner
from flyswatter.simulation.system import System
from flyswatter.trajectories.trajectory import Phase

SCENARIO = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
SWATTER_MASS = 0.25  # [kg]: the handle's 0.12 and the plate's 0.13 (SPEC.md)


@pytest.fixture(scope="module")
def system():
    return System("precise", "mujoco")


@pytest.fixture(scope="module")
def planned(system):
    planned = system.plan(SCENARIO)
    assert planned.plan is not None
    return planned


# --- --perturb -------------------------------------------------------------------------


def test_pairs_are_read_and_the_rest_stays_nominal():
    spec = parse_perturbation("damping=1.5, torque_delay=0.004,joint_noise=1e-4", seed=7)
    assert spec.fixed == Perturbation(damping=1.5, torque_delay=0.004, joint_noise=1e-4)
    assert spec.seed == 7 and spec.fixed.delay_periods == 2
    assert spec.fixed.values() == {
        "damping": 1.5, "armature": 1.0, "swatter_mass": 1.0, "torque_delay": 0.004,
        "joint_noise": 1e-4,
    }  # fmt: skip
    assert spec.fixed.text() == (
        "damping=1.5,armature=1.0,swatter_mass=1.0,torque_delay=0.004,joint_noise=0.0001"
    )
    assert parse_perturbation(spec.fixed.text()).fixed == spec.fixed  # the text reads back
    assert parse_perturbation("random").fixed is None
    assert Perturbation().nominal and not spec.fixed.nominal


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("damp=2", "give 'random' or NAME=VALUE pairs"),
        ("damping", "give 'random' or NAME=VALUE pairs"),
        ("", "give 'random' or NAME=VALUE pairs"),
        ("seed=3", "give 'random' or NAME=VALUE pairs"),
        ("damping=1,damping=2", "gives damping twice"),
        ("armature=x", "armature: 'x' is not a number"),
        ("damping=1_5", "damping: '1_5' is not a number"),  # float() would read 15
        ("damping=nan", "damping must be a finite number"),
        ("damping=-0.1", "damping and armature must be 0 to 10"),
        ("armature=10.5", "damping and armature must be 0 to 10"),
        ("damping=1e4", "damping and armature must be 0 to 10"),
        ("swatter_mass=0", "swatter_mass must be above 0 and at most 10"),
        ("swatter_mass=100", "swatter_mass must be above 0 and at most 10"),
        ("torque_delay=0.003", "whole number of 0.002 s control periods"),
        ("torque_delay=-0.002", "whole number of 0.002 s control periods"),
        ("torque_delay=0.2", "whole number of 0.002 s control periods"),
        ("joint_noise=0.1", "joint_noise must be 0 to 0.01 rad"),
    ],
)
def test_bad_values_are_refused_in_one_line(text, says):
    with pytest.raises(InvalidScenarioError, match=says) as refused:
        parse_perturbation(text)
    assert "\n" not in str(refused.value)


def test_random_worlds_are_drawn_per_episode_within_their_ranges():
    """Episode i's world depends on (seed, i) only: the same in any order, on any worker."""
    spec = PerturbationSpec(None, seed=5)
    worlds = [spec.draw(i) for i in range(200)]
    assert [spec.draw(i) for i in reversed(range(200))] == worlds[::-1]
    assert PerturbationSpec(None, seed=6).draw(0) != worlds[0]
    assert len({w.seed for w in worlds}) == 200  # each episode's own encoder noise
    for name, (low, high) in (
        ("damping", RANDOM_FACTORS), ("armature", RANDOM_FACTORS),
        ("swatter_mass", RANDOM_SWATTER_MASS), ("joint_noise", (0.0, RANDOM_NOISE)),
    ):  # fmt: skip
        values = np.array([getattr(w, name) for w in worlds])
        assert values.min() >= low and values.max() <= high
        assert values.max() - values.min() > 0.8 * (high - low)  # spread over the range
    delays = {w.torque_delay for w in worlds}
    assert delays == {0.0, WORLD.control_period}
    fixed = PerturbationSpec(Perturbation(damping=2.0), seed=5)
    assert fixed.draw(3).values() == Perturbation(damping=2.0).values()
    assert fixed.draw(3).seed != fixed.draw(4).seed


# --- the executed world ----------------------------------------------------------------


def test_a_nominal_perturbation_changes_nothing(system, planned):
    plain = system.run(SCENARIO, planned, record=False)
    physics = MujocoPhysics(system.robot, perturbation=Perturbation())
    same = System(planner=system.planner, physics=physics).run(SCENARIO, planned, record=False)
    assert same.error == plain.error and same.contact_time == plain.contact_time
    assert same.peak_torque_ratio == plain.peak_torque_ratio
    assert plain.perturbation is None and same.perturbation is None


def test_a_backend_built_perturbed_reports_its_world(system, planned):
    world = Perturbation(armature=1.5)
    physics = MujocoPhysics(system.robot, perturbation=world)
    result = System(planner=system.planner, physics=physics).run(SCENARIO, planned, record=False)
    assert result.perturbation == world.values()


def test_friction_armature_and_swatter_mass_scale_the_executed_model_only(system):
    nominal = MujocoPhysics(system.robot)
    nominal.reset(SCENARIO, np.zeros(6))
    world = Perturbation(damping=1.5, armature=0.5, swatter_mass=1.2)
    perturbed = MujocoPhysics(system.robot, perturbation=world)
    perturbed.reset(SCENARIO, np.zeros(6))
    np.testing.assert_allclose(perturbed.model.dof_damping[:6], 1.5 * np.array(UR10.joint_damping))
    np.testing.assert_allclose(
        perturbed.model.dof_armature[:6], 0.5 * np.array(UR10.joint_armature)
    )
    np.testing.assert_allclose(nominal.model.dof_damping[:6], UR10.joint_damping)
    wrist = nominal.model.body("wrist_3_link").id  # the swatter is fused into it
    added = perturbed.model.body_mass[wrist] - nominal.model.body_mass[wrist]
    assert added == pytest.approx(0.2 * SWATTER_MASS, abs=1e-12)
    assert perturbed.model.body_mass[:wrist].tolist() == nominal.model.body_mass[:wrist].tolist()
    # the cached model every episode copies is untouched
    cached = build_model(contact_settings(SCENARIO.impact), nominal.coarse_step)
    np.testing.assert_allclose(cached.dof_damping[:6], UR10.joint_damping)


def _stepped(physics, requests):
    """The torques the motors got each period when the servo asks ``requests`` in turn
    (and the joint positions it was given to measure): every period in Python, which
    calls the servo's torque replaced here."""
    physics.compiled = False
    physics.reset(SCENARIO, np.array(make_planner("precise").config.start_pose))
    asked = iter(requests)
    measured = []

    def torque(q, qd, command, acceleration, dt):
        measured.append((q.copy(), physics.data.qpos[:6].copy()))
        return next(asked)

    physics.servo.torque = torque
    applied = []
    for _ in requests:
        physics.step(WORLD.control_period, np.zeros(6), Phase.HIT)
        applied.append(physics.data.ctrl[:6].copy())
    return np.array(applied), measured


def test_torques_reach_the_motors_whole_periods_late(system):
    requests = [np.full(6, float(k + 1)) for k in range(6)]
    late, _ = _stepped(
        MujocoPhysics(system.robot, perturbation=Perturbation(torque_delay=0.004)), requests
    )
    on_time, _ = _stepped(MujocoPhysics(system.robot), requests)
    np.testing.assert_array_equal(on_time, np.array(requests))
    # two periods late; before the first request arrives, the motors hold it
    np.testing.assert_array_equal(late, np.array([requests[0]] * 2 + requests[:4]))


def test_the_joint_controller_measures_with_seeded_noise(system):
    requests = [np.zeros(6)] * 200
    world = Perturbation(joint_noise=1e-4, seed=11)
    _, measured = _stepped(MujocoPhysics(system.robot, perturbation=world), requests)
    errors = np.array([q - true for q, true in measured])
    assert errors.std() == pytest.approx(1e-4, rel=0.15) and abs(errors.mean()) < 2e-5
    _, again = _stepped(MujocoPhysics(system.robot, perturbation=world), requests)
    np.testing.assert_array_equal(errors, np.array([q - true for q, true in again]))
    _, exact = _stepped(MujocoPhysics(system.robot), requests)
    assert all(np.array_equal(q, true) for q, true in exact)


def test_a_perturbed_episode_reports_its_world_and_differs(system, planned):
    world = Perturbation(damping=1.5, torque_delay=0.002)
    perturbed = System(planner=system.planner, physics="mujoco", perturbation=world)
    result = perturbed.run(SCENARIO, planned, record=False)
    assert result.perturbation == world.values()
    assert result.hit and result.error != system.run(SCENARIO, planned, record=False).error
    row = EpisodeRow.from_result(ScenarioSpec(SCENARIO.fly, SCENARIO.basket), "precise",
                                 "mujoco", result, 1.0)  # fmt: skip
    assert "perturbation" in DETAIL_COLUMNS
    assert row.perturbation == world.text()


def test_the_kinematic_world_takes_no_perturbation(system):
    with pytest.raises(InvalidScenarioError, match="--physics mujoco"):
        make_physics("kinematic", system.planner, Perturbation(damping=2.0))
    with pytest.raises(InvalidScenarioError, match="backend's name"):
        System(planner=system.planner, physics=copy.copy(system.physics),
               perturbation=Perturbation())  # fmt: skip


# --- the command line ------------------------------------------------------------------


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flyswatter.cli", *args],
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_perturb_without_mujoco_exits_2_in_one_line():
    for command in (
        ("swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"),
        ("sweep", "--out", "unused", "--n", "1"),
    ):
        done = _cli(*command, "--perturb", "damping=1.5")
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr.count("\n") == 1 and "--physics mujoco" in done.stderr


def test_swat_json_carries_the_random_world_it_drew():
    done = _cli("swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0",
                "--physics", "mujoco", "--perturb", "random", "--seed", "4", "--json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["perturbation"] == PerturbationSpec(None, 4).draw(0).values()


def test_batch_rows_each_run_their_own_world(tmp_path):
    source = tmp_path / "in.csv"
    source.write_text("fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n"
                      "0.5,0.5,0.5,2,-2,0\n0.6,0.4,0.5,2,-2,0\n")  # fmt: skip
    out = tmp_path / "out.csv"
    done = _cli("batch", str(source), "-o", str(out), "--physics", "mujoco", "--perturb",
                "random", "--seed", "2", "--jobs", "1", "--quiet")  # fmt: skip
    assert done.returncode == 0, done.stderr
    import csv

    rows = list(csv.DictReader(out.open()))
    spec = PerturbationSpec(None, 2)
    assert [row["perturbation"] for row in rows] == [spec.draw(0).text(), spec.draw(1).text()]
