"""Shared by the tests of the robot model and its engines: random joint configurations."""

from __future__ import annotations

import numpy as np


def configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    """n joint vectors uniform in [-π, π]^6 [rad]."""
    return rng.uniform(-np.pi, np.pi, size=(n, 6))
