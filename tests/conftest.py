"""Shared fixtures: one robot model for the session, seeded random states.

Every run tests the same examples: numpy generators derive from :data:`SEED`, and
Hypothesis runs under the ``deterministic`` profile (``pytest --hypothesis-profile
default`` explores at random instead).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from flyswatter.model.robot import SwatterRobot

SEED = 20240611  # every random state in the tests derives from this seed

# the same examples on every run and every xdist worker (derandomize: no example
# database either); no deadline, since an example that plans or simulates takes seconds
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")


@pytest.fixture(scope="session")
def robot() -> SwatterRobot:
    """The UR10 + swatter, loaded once; tests may use (and overwrite) its data."""
    return SwatterRobot()


@pytest.fixture
def rng() -> np.random.Generator:
    """A freshly seeded generator, so that every test sees the same samples."""
    return np.random.default_rng(SEED)
