"""The registry of modes and physics backends (flyswatter.simulation.registry), and the package's
layering: no import cycle, no module over the size a reader can hold."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from flyswatter.controllers.precise import PreciseController
from flyswatter.controllers.seed import SeedController
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import Scenario
from flyswatter.physics.contact import PlateContact, SeedContact
from flyswatter.physics.kinematic import KinematicPhysics
from flyswatter.simulation.episode import simulate
from flyswatter.simulation.registry import (
    MODES,
    PHYSICS,
    make_controller,
    make_physics,
    make_planner,
)

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "flyswatter"
MAX_MODULE_LINES = 550


@pytest.fixture(scope="module")
def planners(robot):
    return {mode: make_planner(mode, robot) for mode in MODES}


def test_each_mode_builds_its_planner_controller_and_contact_on_one_model(planners):
    """A mode's parts share the planner's robot model; the contact rule is the mode's."""
    expected = {
        "seed": (SeedController, SeedContact),
        "precise": (PreciseController, PlateContact),
    }
    for mode, planner in planners.items():
        controller, physics = make_controller(planner), make_physics("kinematic", planner)
        assert planner.mode == controller.mode == mode
        assert controller.robot is planner.robot is physics.robot
        assert isinstance(controller, expected[mode][0])
        assert isinstance(physics, KinematicPhysics)
        assert isinstance(physics.contact, expected[mode][1])
    assert PHYSICS == ("kinematic", "mujoco")


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: make_planner("fast"), "mode 'fast' is unknown; use one of seed, precise"),
        (lambda: simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), mode="fast"), "mode 'fast'"),
    ],
)
def test_an_unknown_mode_is_refused_in_one_line(call, message):
    with pytest.raises(InvalidScenarioError, match=message):
        call()


def test_an_unknown_physics_backend_is_refused_in_one_line(planners):
    with pytest.raises(InvalidScenarioError, match="physics 'bullet' is unknown; use one of"):
        simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), planner=planners["seed"], physics="bullet")


def test_a_plan_handed_over_is_run_as_planned(planners):
    """simulate(plan=...) runs that plan, not a new one: same episode, bit for bit."""
    scenario = Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0))
    planner = planners["precise"]
    plan = planner.plan(scenario)
    given = simulate(scenario, planner=planner, plan=plan)
    fresh = simulate(scenario, planner=planner)
    assert given.plan_time_ms == 0.0  # a bare Plan is not timed here
    np.testing.assert_array_equal(given.record.q, fresh.record.q)
    assert given.error == fresh.error and given.departures == []


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The flyswatter modules (of ``modules``) a module imports, where it is loaded or
    inside its functions (not under ``if TYPE_CHECKING``)."""
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("flyswatter"):
            # ``from package import module`` imports that module (and loads the package's
            # __init__ as every submodule import does); ``from module import name``, the
            # module
            for alias in node.names:
                submodule = f"{node.module}.{alias.name}"
                names.add(submodule if submodule in modules else node.module or "")
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.startswith("flyswatter"))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return names


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_no_import_cycle_among_the_packages_modules():
    """The import graph has no cycle, counting the imports inside functions too (a
    lazy import that closes a cycle still ties the two modules into one)."""
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {
        name: {m for m in _imports(path, set(files)) if m in files and m != name}
        for name, path in files.items()
    }
    for name in graph:  # every module's closure must not lead back to it
        seen, stack = set(), [(name, [name])]
        while stack:
            node, trail = stack.pop()
            for nxt in graph[node]:
                assert nxt != name, f"import cycle: {' -> '.join([*trail, nxt])}"
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, [*trail, nxt]))


def test_no_module_is_longer_than_a_reader_can_hold():
    long = {
        _module_name(p): n
        for p in PACKAGE.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert not long, long


def test_a_mode_that_is_not_the_planners_is_refused(planners):
    with pytest.raises(InvalidScenarioError, match="mode 'seed' differs from the planner's"):
        simulate(Scenario((0.5, 0.5, 0.5), (2, -2, 0)), mode="seed", planner=planners["precise"])
