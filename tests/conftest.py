"""Shared fixtures: one robot model for the session, seeded random states.

Every run tests the same examples: numpy generators derive from :data:`SEED`, and
Hypothesis runs under the ``deterministic`` profile (``pytest --hypothesis-profile
default`` explores at random instead).

Also narrows a mutation run (``make mutation``): a mutant of a module is tried against
the test files of that module only.
"""

from __future__ import annotations

import os
import re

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


# Mutation testing (`make mutation`, [tool.mutmut] in pyproject.toml): the test files that
# exercise each mutated module. A mutant is tried against these only, not against every test
# that happens to reach its function (a whole episode reaches nearly all of them), so that a
# survivor names a gap in the module's own tests and the run stays tractable.
MUTATION_TESTS = {
    "flyswatter.planning.precise.motion_check": (
        "test_motion_check.py",
        "test_motion_check_ball_gaps.py",
        "test_motion_check_compiled.py",
        "test_interval_proof_compiled.py",
    ),
    "flyswatter.safety.interval_proof": (
        "test_interval_proof.py",
        "test_interval_proof_compiled.py",
    ),
    "flyswatter.safety.clearance": ("test_safety.py", "test_clearance_geometry.py"),
    "flyswatter.safety.clearance_geometry": (
        "test_clearance_geometry.py",
        "test_clearance_geometry_compiled.py",
        "test_safety.py",
    ),
    "flyswatter.safety.safety_filter": ("test_safety.py", "test_self_collision.py"),
    "flyswatter.safety.excluded_pairs": ("test_excluded_pairs.py", "test_self_collision.py"),
    "flyswatter.safety.self_collision": ("test_self_collision.py", "test_safety.py"),
    "flyswatter.safety.promise": ("test_promise.py",),
    "flyswatter.physics.contact": ("test_contact.py", "test_ball.py"),
    "flyswatter.physics.ball": ("test_ball.py", "test_contact.py"),
    "flyswatter.model.scenario": ("test_scenario.py",),
    "flyswatter.model.ballistics": ("test_ballistics.py",),
}
MUTANT_TEST_TIMEOUT = 60  # [s]: a mutant that loops forever (a bisection that never ends) fails
_MUTANT = re.compile(r"^(?P<module>[\w.]+?)\.x[_\u01c1].*__mutmut_\d+$")


# The longest test files, run first: `make test` hands whole files to its workers in
# collection order, so a long file collected last would run alone at the end while the
# other worker idles (longest first is the classic schedule for this).
LONGEST_FIRST = (
    "test_packaging.py",  # builds the wheel from the sdist: the compiled core from scratch
    "test_viewer_browser.py",
    "test_promise.py",
    "test_sweep.py",
    "test_docs.py",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Run the longest files first (LONGEST_FIRST); under a mutant, keep only the tests
    of the mutated module's own test files, each failing after MUTANT_TEST_TIMEOUT."""
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: else as collected
    match = _MUTANT.match(os.environ.get("MUTANT_UNDER_TEST", ""))
    if match is None or match["module"] not in MUTATION_TESTS:
        return
    files = MUTATION_TESTS[match["module"]]
    keep = [item for item in items if item.path.name in files]
    for item in keep:
        item.add_marker(pytest.mark.timeout(MUTANT_TEST_TIMEOUT))
    if len(keep) < len(items):
        config.hook.pytest_deselected(items=[item for item in items if item not in keep])
        items[:] = keep
