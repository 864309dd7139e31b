"""Perturbed worlds: the executed MuJoCo arm differs from the model its plans are made on.

A real UR10 is not the model the planner and the controller use: its joint
friction, rotor inertia and payload are known to a few tens of percent, its
torques arrive a period late, its encoders are noisy. A :class:`Perturbation`
changes only the world MuJoCo executes (:class:`~flyswatter.physics.mujoco.backend.MujocoPhysics`);
the planner and the joint controller keep the nominal model. It is written as
``--perturb`` takes it (``damping=1.5,torque_delay=0.002``), and
``--perturb random`` draws one per episode (:class:`PerturbationSpec`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.model.scenario import number_from_text

MAX_TORQUE_DELAY = 0.1  # [s]: longer delays are not a servo's
MAX_JOINT_NOISE = 0.01  # [rad]: a UR10's encoders resolve far finer
# the largest factor on the friction, the rotors' inertia or the swatter's mass: ten times
# the swatter's is 2.5 kg, within the UR10's 10 kg payload; far beyond, MuJoCo's
# integration of the arm is no longer stable (a friction 10,000 times the model's blows it
# up in its first step)
MAX_FACTOR = 10.0
# --perturb random: each episode draws from these
RANDOM_FACTORS = (0.5, 1.5)  # damping and armature
RANDOM_SWATTER_MASS = (0.8, 1.2)
RANDOM_DELAYS = (0.0, WORLD.control_period)  # [s]
RANDOM_NOISE = 1e-4  # [rad], the largest


@dataclass(frozen=True)
class Perturbation:
    """How the executed arm differs from the nominal model (all nominal by default).

    Attributes:
        damping: factor on the joints' viscous friction.
        armature: factor on the rotors' inertia.
        swatter_mass: factor on the swatter's mass and inertia.
        torque_delay: the motors apply each period's torque this late [s], a
            whole number of control periods.
        joint_noise: standard deviation of the Gaussian noise on the joint
            positions the joint controller measures [rad].
        seed: the encoders' noise generator's seed (not a world value).
    """

    damping: float = 1.0
    armature: float = 1.0
    swatter_mass: float = 1.0
    torque_delay: float = 0.0
    joint_noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("damping", "armature", "swatter_mass", "torque_delay", "joint_noise"):
            if not math.isfinite(getattr(self, name)):
                raise InvalidScenarioError(f"--perturb {name} must be a finite number")
        if not (0.0 <= self.damping <= MAX_FACTOR and 0.0 <= self.armature <= MAX_FACTOR):
            raise InvalidScenarioError(
                f"--perturb damping and armature must be 0 to {MAX_FACTOR:g} (factors)"
            )
        if not 0.0 < self.swatter_mass <= MAX_FACTOR:
            raise InvalidScenarioError(
                f"--perturb swatter_mass must be above 0 and at most {MAX_FACTOR:g} (a factor)"
            )
        periods = self.torque_delay / WORLD.control_period
        if not 0.0 <= self.torque_delay <= MAX_TORQUE_DELAY or abs(periods - round(periods)) > 1e-9:
            raise InvalidScenarioError(
                f"--perturb torque_delay must be a whole number of {WORLD.control_period:g} s "
                f"control periods, 0 to {MAX_TORQUE_DELAY:g} s"
            )
        if not 0.0 <= self.joint_noise <= MAX_JOINT_NOISE:
            raise InvalidScenarioError(
                f"--perturb joint_noise must be 0 to {MAX_JOINT_NOISE:g} rad"
            )

    @property
    def delay_periods(self) -> int:
        """The torque delay in control periods."""
        return round(self.torque_delay / WORLD.control_period)

    @property
    def nominal(self) -> bool:
        """Whether the world is the nominal model's."""
        return self.values() == Perturbation().values()

    def values(self) -> dict[str, float]:
        """The world's values, by ``--perturb``'s names (the JSON's ``perturbation``)."""
        data = asdict(self)
        data.pop("seed")
        return data

    def text(self) -> str:
        """The values as ``--perturb`` writes them (the CSV's ``perturbation``)."""
        return perturbation_text(self.values())


def perturbation_text(values: dict[str, float]) -> str:
    """Perturbation values as ``--perturb`` reads them, exactly (``damping=1.5,...``)."""
    return ",".join(f"{name}={float(value)!r}" for name, value in values.items())


@dataclass(frozen=True)
class PerturbationSpec:
    """What ``--perturb`` asked for: fixed values, or a random world per episode.

    Attributes:
        fixed: the values, for every episode (None: random draws).
        seed: the draws' seed (``--seed``); episode i draws from its own generator.
    """

    fixed: Perturbation | None
    seed: int = 0

    def draw(self, index: int) -> Perturbation:
        """Episode ``index``'s world: the fixed values, or its own random draw.

        A random world has damping and armature factors uniform in [0.5, 1.5],
        a swatter mass factor in [0.8, 1.2], a torque delay of 0 or one control
        period and joint noise uniform up to 1e-4 rad.
        """
        seed = [self.seed, index]
        if self.fixed is not None:
            return Perturbation(**{**asdict(self.fixed), "seed": _noise_seed(seed)})
        rng = np.random.default_rng(seed)
        return Perturbation(
            damping=float(rng.uniform(*RANDOM_FACTORS)),
            armature=float(rng.uniform(*RANDOM_FACTORS)),
            swatter_mass=float(rng.uniform(*RANDOM_SWATTER_MASS)),
            torque_delay=float(RANDOM_DELAYS[int(rng.integers(len(RANDOM_DELAYS)))]),
            joint_noise=float(rng.uniform(0.0, RANDOM_NOISE)),
            seed=_noise_seed(seed),
        )


def _noise_seed(seed: list[int]) -> int:
    """A seed for an episode's encoder noise, from (--seed, episode index)."""
    return int(np.random.default_rng([*seed, 1]).integers(2**63))


def parse_perturbation(text: str, seed: int = 0) -> PerturbationSpec:
    """``--perturb``'s value: ``random``, or ``NAME=VALUE`` pairs separated by commas.

    Raises:
        InvalidScenarioError: one line saying what is wrong.
    """
    text = text.strip()
    if text == "random":
        return PerturbationSpec(None, seed)
    names = [f.name for f in fields(Perturbation) if f.name != "seed"]
    values: dict[str, Any] = {}
    for item in text.split(","):
        name, equals, value = item.strip().partition("=")
        if not equals or name not in names:
            raise InvalidScenarioError(
                f"--perturb {item.strip()!r}: give 'random' or NAME=VALUE pairs, "
                f"NAME one of {', '.join(names)}"
            )
        if name in values:
            raise InvalidScenarioError(f"--perturb gives {name} twice")
        try:
            values[name] = number_from_text(value)
        except ValueError:
            raise InvalidScenarioError(f"--perturb {name}: {value!r} is not a number") from None
    return PerturbationSpec(Perturbation(**values), seed)
