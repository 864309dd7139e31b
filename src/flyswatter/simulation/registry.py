"""The modes and physics backends, registered in one place.

A *mode* is a planner, a tracking controller and the contact rule its
physics uses: ``seed`` is the report's system as written, ``precise`` keeps
its task structure and makes it exact, limit-respecting and proven. A
*physics* backend runs the commands (:mod:`flyswatter.physics`). The command
line, the viewer, the executors and :func:`flyswatter.simulate` build
everything through :class:`~flyswatter.simulation.system.System`, which
builds its parts with the functions here; nothing else imports a mode's
modules by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flyswatter.errors import InvalidScenarioError, require_extra

DEFAULT_MODE = "precise"
DEFAULT_PHYSICS = "kinematic"

if TYPE_CHECKING:  # the types only; importing them here would load every mode at once
    from flyswatter.controllers.base import Controller
    from flyswatter.model.robot import SwatterRobot
    from flyswatter.physics.base import Physics
    from flyswatter.physics.contact import ContactModel
    from flyswatter.physics.perturbation import Perturbation
    from flyswatter.planning.base import Planner


@dataclass(frozen=True)
class Mode:
    """How one mode builds its parts, each from the planner's robot model."""

    planner: Callable[[SwatterRobot | None, Any], Planner]
    controller: Callable[[Planner], Controller]
    contact: Callable[[Planner], ContactModel]


def _seed() -> Mode:
    from flyswatter.config import WORLD
    from flyswatter.controllers.seed import SeedController
    from flyswatter.physics.contact import SeedContact
    from flyswatter.planning.seed.planner import SeedPlanner

    def controller(planner: Planner) -> Controller:
        assert isinstance(planner, SeedPlanner)
        return SeedController(planner.robot, planner.config)

    def contact(planner: Planner) -> ContactModel:
        assert isinstance(planner, SeedPlanner)
        return SeedContact(WORLD.ball_radius + planner.config.collision_tolerance)

    return Mode(planner=SeedPlanner, controller=controller, contact=contact)


def _precise() -> Mode:
    from flyswatter.config import WORLD
    from flyswatter.controllers.precise import PreciseController
    from flyswatter.physics.contact import PlateContact
    from flyswatter.planning.precise import PrecisePlanner

    def controller(planner: Planner) -> Controller:
        assert isinstance(planner, PrecisePlanner)
        return PreciseController(planner.robot, planner.config)

    def contact(planner: Planner) -> ContactModel:
        return PlateContact(WORLD.plate_half_extents, WORLD.ball_radius)

    return Mode(planner=PrecisePlanner, controller=controller, contact=contact)


def _kinematic(planner: Planner, perturbation: Perturbation | None) -> Physics:
    from flyswatter.physics.kinematic import KinematicPhysics

    if perturbation is not None:
        raise InvalidScenarioError(
            "--perturb changes the executed MuJoCo world only; use it with --physics mujoco"
        )
    return KinematicPhysics(planner.robot, mode(planner.mode).contact(planner))


def _mujoco(planner: Planner, perturbation: Perturbation | None) -> Physics:
    require_extra("mujoco", "--physics mujoco", "mujoco")
    from flyswatter.physics.mujoco.backend import MujocoPhysics

    return MujocoPhysics(planner.robot, perturbation=perturbation)


# the registry: each name, and how to build it (imported only when built)
_MODES: dict[str, Callable[[], Mode]] = {"seed": _seed, "precise": _precise}
_PHYSICS: dict[str, Callable[[Planner, Perturbation | None], Physics]] = {
    "kinematic": _kinematic,
    "mujoco": _mujoco,
}
MODES: tuple[str, ...] = tuple(_MODES)
PHYSICS: tuple[str, ...] = tuple(_PHYSICS)


def mode(name: str) -> Mode:
    """The parts of mode ``name``.

    Raises:
        InvalidScenarioError: for a mode that is not registered.
    """
    if name not in _MODES:
        raise InvalidScenarioError(f"mode {name!r} is unknown; use one of {', '.join(MODES)}")
    return _MODES[name]()


def make_planner(name: str, robot: SwatterRobot | None = None, config: Any = None) -> Planner:
    """The planner of mode ``name`` ("seed" or "precise").

    Args:
        name: the mode.
        robot: the arm and swatter model (default: a new one).
        config: the mode's configuration (:class:`~flyswatter.config.SeedConfig`
            or :class:`~flyswatter.config.PreciseConfig`; default: the mode's own).
    """
    return mode(name).planner(robot, config)


def make_controller(planner: Planner) -> Controller:
    """The tracking controller of the planner's mode, on its robot model."""
    return mode(planner.mode).controller(planner)


def make_physics(name: str, planner: Planner, perturbation: Perturbation | None = None) -> Physics:
    """The physics backend ``name``, with the contact rule of the planner's mode.

    Args:
        name: the backend.
        planner: whose robot model and mode the backend serves.
        perturbation: how the executed world differs from the model (MuJoCo only).

    Raises:
        InvalidScenarioError: for a backend that is not registered, or a
            perturbation of the kinematic one.
        MissingExtraError: for one whose extra is not installed.
    """
    if name not in _PHYSICS:
        raise InvalidScenarioError(f"physics {name!r} is unknown; use one of {', '.join(PHYSICS)}")
    return _PHYSICS[name](planner, perturbation)
