"""One episode as one row: the columns derived from EpisodeRow's fields, and the writer."""

from __future__ import annotations

import csv
import dataclasses

from flyswatter.evaluation.rows import (
    DETAIL_COLUMNS,
    RESULT_COLUMNS,
    ROW_COLUMNS,
    SCENARIO_COLUMNS,
    EpisodeRow,
    RowWriter,
)
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.model.scenario import ImpactModel

SPEC = ScenarioSpec((0.5, 0.5, 0.5), (2.0, -2.0, 0.0), -1.0, ImpactModel("mirror", 0.7))


def test_columns_are_specs_in_its_order():
    """The derived columns are SPEC.md's: scenario, result, detail columns, then index."""
    assert SCENARIO_COLUMNS == ("fly_x", "fly_y", "fly_z", "basket_x", "basket_y", "basket_z")
    assert RESULT_COLUMNS == (
        "mode", "status", "hit", "contact_time", "landing_x", "landing_y", "landing_z",
        "error", "in_basket", "plan_time_ms", "reason",
    )  # fmt: skip
    assert DETAIL_COLUMNS[:5] == ("physics", "gravity", "impact", "restitution", "refusal")
    assert DETAIL_COLUMNS[-1] == "simulation_s" and len(DETAIL_COLUMNS) == 27
    # the moving fly's (SPEC.md, "A fly that moves"), after the perturbation, then the
    # plans from the sensor's observations ("A fly seen by a sensor"), then the optimised
    # run-up search's ("Optimised run-ups")
    assert DETAIL_COLUMNS[-10:-1] == (
        "perturbation", "fly_motion", "interceptable",
        "replans", "replan_time_ms", "replan_time_p99_ms",
        "run_up_lowest", "run_up_torque_ratio", "run_up_seconds",
    )  # fmt: skip
    assert (*SCENARIO_COLUMNS, *RESULT_COLUMNS, *DETAIL_COLUMNS, "index") == ROW_COLUMNS


def test_an_invalid_row_has_its_inputs_and_no_outcome():
    """A refused spec keeps its inputs, mode and backend; every outcome column is empty."""
    row = EpisodeRow.invalid(SPEC, "seed", "kinematic", "no")
    columns = row.columns()
    assert row.fly == SPEC.fly and row.basket == SPEC.basket
    assert (row.status, row.reason, row.impact, row.restitution) == ("invalid", "no", "mirror", 0.7)
    assert not row.hit and not row.in_basket and row.landing is None
    assert all(columns[c] is None for c in ("contact_time", "error", "plan_time_ms", "impacts"))


def test_writer_passes_extra_columns_after_the_index_and_sorts_by_index(tmp_path):
    """Extra input columns follow ``index``; close puts the rows in input order."""
    path = tmp_path / "rows.csv"
    writer = RowWriter(path, ("note",))
    for index in (1, 0):
        row = EpisodeRow.invalid(SPEC, "seed", "kinematic", "no")
        writer.write(dataclasses.replace(row, index=index, extra=(("note", f"n{index}"),)))
    writer.close()
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == [*ROW_COLUMNS, "note"]
    assert [(r["index"], r["note"]) for r in rows] == [("0", "n0"), ("1", "n1")]
