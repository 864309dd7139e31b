"""Smoke runs of the example scripts: they run as shipped and say what they promise."""

from __future__ import annotations

import re

from helpers.scripts import run_script


def run(script: str, *args: str) -> str:
    return run_script(f"examples/{script}", *args)


def test_task_priority_example_converges_with_the_null_space_invisible():
    """The 5-task step brings the errors below 1 mm and 0.1 deg in 0.4 s, and the
    projected repulsion's task-space image stays at round-off."""
    rows = [line.split() for line in run("task_priority.py").splitlines()[1:]]
    position_error, normal_error = float(rows[-1][1]), float(rows[-1][2])
    assert position_error < 1.0 and normal_error < 0.1
    assert max(float(row[4]) for row in rows) > 0.0  # the repulsion acts near the ground
    assert max(float(row[5]) for row in rows) < 1e-12


def test_inspect_plan_example_confirms_the_hit_state_and_lands():
    """inspect_plan.py's Pinocchio check of the hit state agrees, and the swat lands."""
    out = run("inspect_plan.py")
    off = re.search(r"tip velocity off the launch velocity by (\S+) m/s", out)
    assert off is not None and float(off.group(1)) < 1e-6
    assert "(landed)" in out
