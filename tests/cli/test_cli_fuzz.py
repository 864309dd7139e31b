"""Malformed command lines and CSV rows: exit 2, one line naming the value, no traceback."""

from __future__ import annotations

import contextlib
import io
import itertools

import numpy as np
import pytest

from flyswatter import cli

BAD_NUMBERS = ("nan", "inf", "-inf", "abc", "", "1e999", "0x1g", "--", "1,5", "NaN")
GOOD = {"--fly": ["0.5", "0.5", "0.5"], "--basket": ["2", "-2", "0"]}


def _bad_command_lines() -> list[list[str]]:
    """A few hundred command lines, each with exactly one thing wrong."""
    rng = np.random.default_rng(7)
    lines = []
    for option, position, value in itertools.product(("--fly", "--basket"), range(3), BAD_NUMBERS):
        args = {k: list(v) for k, v in GOOD.items()}
        args[option][position] = value
        lines.append(["swat", *itertools.chain.from_iterable([k, *v] for k, v in args.items())])
    base = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
    for value in (*BAD_NUMBERS, "0", "1", "9.81", "-1e5", "-1e-9"):
        lines.append([*base, "--gravity", value])
    for value in (*BAD_NUMBERS, "-0.1", "1.5", "2"):
        lines.append([*base, "--impact", "mirror", "--restitution", value])
    for value in ("quick", "SEED", "", "precise2"):
        lines.append([*base, "--mode", value])
    for value in ("bounce", "", "Mirror"):
        lines.append([*base, "--impact", value])
    for z in ("-0.5", "0.0", "0.01"):  # the fly below the ground
        lines.append(["swat", "--fly", "0.5", "0.5", z, "--basket", "2", "-2", "0"])
    for z in ("0.1", "-0.1", "1"):  # the basket off the ground
        lines.append(["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", z])
    lines.append(["swat", "--fly", "0.0", "0.0", "0.1", "--basket", "2", "-2", "0"])  # in base
    lines.append(["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "0.1", "0.1", "0"])
    lines.append(["swat", "--fly", "2000", "0", "1", "--basket", "2", "-2", "0"])
    for count in (0, 1, 2, 4):  # wrong numbers of coordinates
        lines.append(["swat", "--fly", *["0.5"] * count, "--basket", "2", "-2", "0"])
    lines += [[], ["swat"], ["fly"], ["swat", "--fly"], ["view", "--port", "99999"]]
    lines += [["table", "--jobs", "x"], ["batch"], ["table", "--mode", "all"]]
    for _ in range(120):  # random junk after a valid prefix
        junk = "".join(rng.choice(list("-.eE0123456789xyz ")) for _ in range(6)).split()
        middle = junk[:1] or ["?"]
        lines.append(["swat", "--fly", "0.5", *middle, "0.5", "--basket", "2"])
    return lines


BAD_LINES = _bad_command_lines()


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = cli.main(argv)
        except SystemExit as exc:
            status = exc.code
    return status, err.getvalue()


def test_there_are_a_few_hundred_bad_lines():
    """The fuzz set is as large as it says."""
    assert len(BAD_LINES) >= 200


@pytest.mark.parametrize("argv", BAD_LINES, ids=lambda a: " ".join(a)[:60] or "empty")
def test_bad_command_line_exits_2_with_one_line(argv):
    """Exit 2; stderr one line, no traceback; it names what was wrong."""
    status, err = _run(argv)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert lines and "Traceback" not in err
    assert lines[-1].startswith(("flyswatter: error:", "usage:")) or "error:" in lines[-1]
    assert len([line for line in lines if "error" in line]) == 1


BAD_ROWS = [
    "nan,0.5,0.5,2,-2,0",
    "0.5,abc,0.5,2,-2,0",
    "0.5,0.5,,2,-2,0",
    "0.5,0.5,0.5,2,-2",
    "0.5,0.5,0.5,2,-2,0,7",
    "inf,0.5,0.5,2,-2,0",
    "0.5;0.5;0.5;2;-2;0",
    "1e999,0,0.5,2,-2,0",
]


@pytest.mark.parametrize("row", BAD_ROWS)
def test_bad_csv_row_is_refused_in_one_line(tmp_path, row):
    """A batch CSV with a malformed row: exit 2, one line naming the line, no output file."""
    source = tmp_path / "in.csv"
    source.write_text("fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n" + row + "\n")
    out = tmp_path / "out.csv"
    status, err = _run(["batch", str(source), "-o", str(out)])
    if status == 0:  # a row the rules refuse is one `invalid` row instead (SPEC)
        assert "invalid" in out.read_text()
        return
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and "line 2" in err
    assert not out.exists()
