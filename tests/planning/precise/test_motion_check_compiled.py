"""The motion check on the compiled proofs against the check as it was (the reference
proofs, tests/reference/interval_proof.py) on every candidate motion the planner checks
for random scenarios: the same verdicts and the same reported values."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pytest

from flyswatter.errors import UnreachableError
from flyswatter.evaluation.generators import random_scenarios
from flyswatter.model.scenario import Scenario
from flyswatter.planning.precise import PrecisePlanner
from flyswatter.planning.precise.motion_check import MotionCheck
from reference import interval_proof as reference

SCENARIOS = 24


@pytest.fixture(scope="module")
def checked() -> list[tuple]:
    """(checker, arguments, verdict) of every motion check of SCENARIOS random plans."""
    planner = PrecisePlanner()
    calls: list[tuple] = []
    check = MotionCheck.__call__

    def recorded(self, *arguments):
        verdict = check(self, *arguments)
        calls.append((self, arguments, verdict))
        return verdict

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(MotionCheck, "__call__", recorded)
        for spec in random_scenarios(SCENARIOS, seed=11):
            with contextlib.suppress(UnreachableError):  # a refused plan is checked too
                planner.plan(Scenario(spec.fly, spec.basket))
    return calls


def test_the_compiled_check_gives_the_references_verdicts_and_values(checked):
    """Every field of the CheckResult is the reference's (NaN where it reports none)."""
    failures = set()
    for checker, arguments, verdict in checked:
        expected = reference.check(checker, *arguments)
        np.testing.assert_equal(dataclasses.astuple(verdict), dataclasses.astuple(expected))
        failures.add(verdict.failure)
    assert len(checked) > 50
    assert None in failures and len(failures) >= 4, failures  # passes and several refusals
