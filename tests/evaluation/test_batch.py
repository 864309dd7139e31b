"""Batch CSVs: a bad cell is an invalid row that names it, columns vary per line, extra
columns pass through, and the output never overwrites the input."""

from __future__ import annotations

import csv
import math

import pytest

from flyswatter.cli import main
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.batch import check_output, read_batch
from flyswatter.model.scenario import ImpactModel

HEADER = "fly_x,fly_y,fly_z,basket_x,basket_y,basket_z"


def write(tmp_path, text: str):
    path = tmp_path / "in.csv"
    path.write_text(text)
    return path


def test_a_bad_cell_is_a_problem_naming_its_line_and_column(tmp_path):
    """One unreadable cell marks its own line (line and column named); the others read."""
    path = write(tmp_path, f"{HEADER}\n0.5,0.5,0.5,2,-2,0\n0.5,abc,0.5,2,-2,0\n0.5,0.5,,2,-2,0\n")
    jobs = read_batch(path).jobs
    assert [job.problem is None for job in jobs] == [True, False, False]
    assert jobs[1].problem == "line 3: column fly_y: 'abc' is not a number"
    assert jobs[2].problem == "line 4: column fly_z: no value"
    assert math.isnan(jobs[1].spec.fly[1])


def test_a_number_with_an_underscore_is_a_bad_cell(tmp_path):
    """'0_5' is no number (float() would read 5): the line's problem names the column."""
    path = write(tmp_path, f"{HEADER},impact,restitution\n0.5,0.5,0_5,2,-2,0,,\n"
                           "0.5,0.5,0.5,2,-2,0,mirror,0_5\n")  # fmt: skip
    jobs = read_batch(path).jobs
    assert [job.problem for job in jobs] == [
        "line 2: column fly_z: '0_5' is not a number",
        "line 3: column restitution: '0_5' is not a number",
    ]


def test_a_line_with_too_many_values_is_a_problem_of_its_own(tmp_path):
    path = write(tmp_path, f"{HEADER}\n0.5,0.5,0.5,2,-2,0,9\n0.5,0.5,0.5,2,-2,0\n")
    jobs = read_batch(path).jobs
    assert jobs[0].problem == "line 2: 7 values, the header has 6"
    assert jobs[1].problem is None


def test_mode_gravity_impact_restitution_vary_per_line(tmp_path):
    """The optional columns override the command's values; an empty cell keeps them."""
    path = write(
        tmp_path,
        f"{HEADER},mode,gravity,impact,restitution\n"
        "0.5,0.5,0.5,2,-2,0,seed,-2.5,mirror,0.6\n"
        "0.5,0.5,0.5,2,-2,0,,,,\n"
        "0.5,0.5,0.5,2,-2,0,fast,,bounce,\n"
        "0.5,0.5,0.5,2,-2,0,,,mirror,2\n",
    )
    batch = read_batch(path, "precise", gravity=-1.0, impact=ImpactModel("mirror", 0.9))
    first, plain, unknown, outside = batch.jobs
    assert (first.mode, first.spec.gravity, first.spec.impact) == (
        "seed", -2.5, ImpactModel("mirror", 0.6)
    )  # fmt: skip
    assert (plain.mode, plain.spec.gravity, plain.spec.impact) == (
        "precise", -1.0, ImpactModel("mirror", 0.9)
    )  # fmt: skip
    assert "column mode: 'fast'" in unknown.problem and "column impact: 'bounce'" in unknown.problem
    assert outside.problem == "line 5: column restitution: restitution 2.0 is outside [0, 1]"
    assert batch.extra_columns == ()


def test_a_restitution_without_the_mirror_impact_is_a_problem(tmp_path):
    """A restitution cell is refused on a line whose impact is not mirror, as --restitution
    without --impact mirror is; a transfer line without one does not take the command's."""
    path = write(
        tmp_path,
        f"{HEADER},impact,restitution\n"
        "0.5,0.5,0.5,2,-2,0,transfer,0.5\n"
        "0.5,0.5,0.5,2,-2,0,,0.5\n"
        "0.5,0.5,0.5,2,-2,0,transfer,\n",
    )
    given, inherited, plain = read_batch(path).jobs
    expected = "column restitution: '0.5' is for impact mirror; the transfer model has none"
    assert given.problem == f"line 2: {expected}"
    assert inherited.problem == f"line 3: {expected}"
    assert plain.problem is None and plain.spec.impact == ImpactModel("transfer")
    given, inherited, plain = read_batch(path, impact=ImpactModel("mirror", 0.9)).jobs
    assert given.problem == f"line 2: {expected}"
    assert inherited.problem is None and inherited.spec.impact == ImpactModel("mirror", 0.5)
    assert plain.problem is None and plain.spec.impact == ImpactModel("transfer")


def test_batch_runs_past_a_restitution_on_a_transfer_line(tmp_path):
    """`batch`: the transfer line with a restitution is an invalid row naming its column,
    the other line runs, exit 0."""
    source = write(
        tmp_path,
        f"{HEADER},impact,restitution\n"
        "0.5,0.5,0.5,2,-2,0,transfer,0.5\n"
        "0.5,0.5,0.5,2,-2,0,mirror,0.5\n",
    )
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target), "--mode", "seed", "--jobs", "1",
                 "--quiet"]) == 0  # fmt: skip
    with open(target, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["status"] for r in rows] == ["invalid", "landed"]
    assert rows[0]["reason"].startswith("line 2: column restitution: '0.5' is for impact mirror")
    assert (rows[1]["impact"], rows[1]["restitution"]) == ("mirror", "0.5")


def test_extra_columns_are_the_ones_not_in_the_output(tmp_path):
    path = write(tmp_path, f"label,{HEADER},status,note\nA,0.5,0.5,0.5,2,-2,0,old,x y\n")
    batch = read_batch(path)
    assert batch.extra_columns == ("label", "note")
    assert batch.jobs[0].extra == (("label", "A"), ("note", "x y"))


def test_batch_runs_past_a_bad_cell_and_passes_extra_columns(tmp_path):
    """`batch`: the bad line is an invalid row naming its column, the rest run, exit 0;
    an extra input column comes out after ``index``."""
    source = write(tmp_path, f"{HEADER},label\n0.5,0.5,0.5,2,-2,0,good\n0.5,0.5,x,2,-2,0,bad\n")
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target), "--mode", "seed", "--jobs", "1",
                 "--quiet"]) == 0  # fmt: skip
    with open(target, newline="") as stream:
        reader = csv.DictReader(stream)
        rows = list(reader)
    assert reader.fieldnames[-2:] == ["index", "label"]
    assert [r["label"] for r in rows] == ["good", "bad"]
    assert rows[0]["status"] == "landed"
    assert rows[1]["status"] == "invalid" and "line 3: column fly_z" in rows[1]["reason"]


def test_batch_mode_column_picks_each_lines_mode(tmp_path):
    """A ``mode`` column runs each line in its own mode."""
    source = write(tmp_path, f"{HEADER},mode\n0.5,0.5,0.5,2,-2,0,seed\n0.5,0.5,-1,2,-2,0,precise\n")
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target), "--jobs", "1", "--quiet"]) == 0
    with open(target, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["mode"] for r in rows] == ["seed", "precise"]
    assert [r["status"] for r in rows] == ["landed", "invalid"]


def test_batch_runs_past_a_row_whose_episode_fails(tmp_path, capsys, monkeypatch):
    """An episode that raises unexpectedly is an invalid row saying so in one line; the rows
    after it still run and the batch exits 0."""
    import numpy as np

    from flyswatter.simulation.system import System

    run = System.run

    def failing(self, scenario, *args, **kwargs):
        if scenario.fly[0] == 0.6:
            raise np.linalg.LinAlgError("SVD did not converge\nin the hit pose")
        return run(self, scenario, *args, **kwargs)

    monkeypatch.setattr(System, "run", failing)
    flies = ("0.5,0.5,0.5", "0.6,0.5,0.5", "0.5,0.6,0.5")
    source = write(tmp_path, f"{HEADER}\n" + "".join(f"{fly},2,-2,0\n" for fly in flies))
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target), "--mode", "seed", "--jobs", "1",
                 "--quiet"]) == 0  # fmt: skip
    with open(target, newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["status"] for r in rows] == ["landed", "invalid", "landed"]
    assert rows[1]["reason"] == (
        "the episode failed: LinAlgError: SVD did not converge in the hit pose"
    )
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("3 scenarios")


@pytest.mark.parametrize("same", ["in.csv", "./in.csv"])
def test_output_equal_to_input_is_refused(tmp_path, capsys, monkeypatch, same):
    """`-o` naming the input file: exit 2, one line, and the input untouched."""
    source = write(tmp_path, f"{HEADER}\n0.5,0.5,0.5,2,-2,0\n")
    monkeypatch.chdir(tmp_path)
    assert main(["batch", "in.csv", "-o", same]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is the input" in err[0]
    assert source.read_text() == f"{HEADER}\n0.5,0.5,0.5,2,-2,0\n"


def test_output_through_a_link_to_the_input_is_refused(tmp_path):
    source = write(tmp_path, f"{HEADER}\n")
    (tmp_path / "link.csv").symlink_to(source)
    with pytest.raises(InvalidScenarioError, match="is the input"):
        check_output(source, tmp_path / "link.csv")
    check_output(source, tmp_path / "out.csv")  # another file is fine
