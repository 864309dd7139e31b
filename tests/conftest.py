"""Shared fixtures: one robot model for the session, seeded random states."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.model.robot import SwatterRobot

SEED = 20240611  # every random state in the tests derives from this seed


@pytest.fixture(scope="session")
def robot() -> SwatterRobot:
    """The UR10 + swatter, loaded once; tests may use (and overwrite) its data."""
    return SwatterRobot()


@pytest.fixture
def rng() -> np.random.Generator:
    """A freshly seeded generator, so that every test sees the same samples."""
    return np.random.default_rng(SEED)
