"""The report's test cases (package data) through seed mode."""

from __future__ import annotations

import pytest

from flyswatter.cli import main
from flyswatter.config import WORLD
from flyswatter.evaluation.executors import LocalExecutor
from flyswatter.evaluation.report import report_cases
from flyswatter.evaluation.table import format_table, report_table

SEED_IN_BASKET_FLOOR = (
    8  # measured with `flyswatter table --mode seed` (README); a regression floor
)


@pytest.fixture(scope="module")
def seed_rows():
    """Every report case run in seed mode."""
    return report_table(["seed"], executor=LocalExecutor(2))


def test_cases_ship_with_the_package():
    """The report's two tables (29 rows) load from package data, not from ../shared."""
    cases = report_cases()
    assert len(cases) == 29
    assert {c.table for c in cases} == {"main", "edge"}
    assert sum(c.report_in_basket for c in cases) == 11  # the report's own count


def test_below_ground_cases_are_refused(seed_rows):
    """Every case with the fly below its radius (z = 0 included) is bad input."""
    for row in seed_rows:
        case = row.case
        refused = row.by_mode["seed"].status == "invalid"
        assert refused == (case.fly[2] < WORLD.ball_radius), case


def test_seed_hits_where_the_report_hit_unless_the_ground_is_in_the_way(seed_rows):
    """Seed mode hits every valid case the report hit, but where it would have to go
    through the ground (then the safety filter holds the arm up, and says so)."""
    for row in seed_rows:
        case, result = row.case, row.by_mode["seed"]
        if result.status == "invalid" or case.report_final is None:
            continue
        if case.report_final[2] <= WORLD.ball_radius + 1e-9:  # the report hit it
            assert result.hit or result.min_ground_clearance < 1e-3, case


def test_seed_in_basket_count_does_not_regress(seed_rows):
    """Seed mode lands at least as many report cases in the basket as measured."""
    assert sum(r.by_mode["seed"].in_basket for r in seed_rows) >= SEED_IN_BASKET_FLOOR


def test_table_prints_report_beside_us(seed_rows):
    """The table has one line per case and a summary."""
    text = format_table(seed_rows, ["seed"])
    assert len(text.splitlines()) == 29 + 5
    assert "report: 11 in the basket" in text


def test_table_command_runs(capsys):
    """`flyswatter table --mode seed` prints the table (smoke)."""
    assert main(["table", "--mode", "seed", "--jobs", "2"]) == 0
    assert "valid cases" in capsys.readouterr().out


# measured with `flyswatter table --mode precise`: 4 with all of the torques, and the two low
# flies behind the robot, (-1.3, 0, 0.3) and (-0.92, -0.92, 0.2), whose hits need more than
# a plan may use when it leaves the default torque headroom for feedback
PRECISE_UNREACHABLE_CEILING = 6


@pytest.fixture(scope="module")
def precise_rows():
    """Every report case run in precise mode."""
    return report_table(["precise"], executor=LocalExecutor(2))


def test_precise_lands_within_a_centimetre_or_says_why(precise_rows):
    """Each valid case lands within 1 cm of the basket centre, or is unreachable with a
    reason; the arm never leaves the speed limits or goes below the ground."""
    for row in precise_rows:
        result = row.by_mode["precise"]
        if result.status == "invalid":
            continue
        if result.status == "unreachable":
            assert result.reason, row.case
            continue
        assert result.status == "landed", row.case
        assert result.error < 0.01, row.case
        assert result.peak_speed_ratio <= 1.0 + 1e-12
        assert result.min_ground_clearance > 0.0


def test_precise_unreachable_count_does_not_regress(precise_rows):
    """No more report cases are unreachable than measured."""
    unreachable = [r for r in precise_rows if r.by_mode["precise"].status == "unreachable"]
    assert len(unreachable) <= PRECISE_UNREACHABLE_CEILING


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--gravity", "5"], "gravity 5.0 m/s^2 must be negative"),
        (["--gravity", "-1e5"], "out of range"),
        (["--csv", "/nonexistent/table.csv"], "does not exist"),
    ],
)
def test_table_refuses_bad_input_before_running(capsys, args, needle):
    """A gravity `swat` refuses, or a CSV into a missing folder: one line, exit 2, and no
    table printed (nothing ran)."""
    assert main(["table", "--mode", "seed", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], captured.err


def test_table_refuses_a_csv_onto_a_folder_before_running(tmp_path, capsys):
    """`table --csv DIR` of an existing folder: one line, exit 2, and no table printed."""
    assert main(["table", "--mode", "seed", "--csv", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.strip().splitlines() == [
        f"flyswatter: error: --csv {tmp_path} is a folder; give a file name"
    ]
    assert list(tmp_path.iterdir()) == []


def test_table_takes_the_batch_executor_options():
    """`table` has batch's --jobs, --executor, --address and --quiet."""
    from flyswatter.cli import build_parser

    args = build_parser().parse_args(["table", "--quiet", "--executor", "local", "--jobs", "3"])
    assert (args.quiet, args.executor, args.jobs, args.address) == (True, "local", 3, None)


def test_summary_of_no_valid_case_has_no_nan(recwarn):
    """With every case refused the summary says "-" for the medians: no NaN, no warning."""
    from flyswatter.evaluation.generators import report_specs
    from flyswatter.evaluation.rows import EpisodeRow
    from flyswatter.evaluation.table import TableRow, summary_line

    rows = [
        TableRow(case, -1.0, {"seed": EpisodeRow.invalid(spec, "seed", "kinematic", "no")})
        for case, spec in zip(report_cases(), report_specs(), strict=True)
    ]
    text = summary_line(rows, ["seed"])
    assert text.startswith("0 valid cases.") and "nan" not in text
    assert len(recwarn) == 0
