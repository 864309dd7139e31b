"""Workspace maps of a sweep: the two PNGs, the text summary, rows read back from CSV."""

from __future__ import annotations

import csv
import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib", reason="the viewer extra (matplotlib) is not installed")

from matplotlib.image import imread

from flyswatter.errors import InvalidScenarioError, Refusal
from flyswatter.evaluation.maps import MAP_FILES, summary, sweep_row, write_maps

BASKET = (2.0, 1.0, 0.0)  # [m]: inside the top view
FAR_BASKET = (6.0, -3.0, 0.0)  # [m]: beyond the top view, drawn as an arrow
COLUMNS = ("fly_x", "fly_y", "fly_z", "status", "in_basket", "error", "refusal")


def sweep_rows(seed: int = 0) -> list[dict]:
    """300 scenarios on a 10 x 10 x 3 grid of flies, every status and every refusal."""
    rng = np.random.default_rng(seed)
    rows = []
    grid = itertools.product(
        np.linspace(-1.2, 1.2, 10), np.linspace(-1.2, 1.2, 10), (0.1, 0.6, 1.1)
    )
    reasons = list(Refusal)
    for x, y, z in grid:
        row = {"fly_x": float(x), "fly_y": float(y), "fly_z": float(z)}
        row |= {"status": "landed", "in_basket": False, "error": None, "refusal": None}
        draw = rng.uniform()
        if draw < 0.3:
            row |= {"status": "unreachable", "refusal": str(reasons[rng.integers(len(reasons))])}
        elif draw < 0.35:
            row |= {"status": "missed"}
        elif draw < 0.37:
            row |= {"status": "invalid"}
        else:
            error = float(np.exp(rng.normal(np.log(0.01), 2.0)))  # [m]
            row |= {"error": error, "in_basket": error <= 0.23}
        rows.append(row)
    return rows


def as_csv(rows: list[dict], path: Path) -> list[dict]:
    """The rows written to CSV and read back: every value a string, '' for None."""
    with path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    with path.open(newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def rows() -> list[dict]:
    return sweep_rows()


@pytest.fixture(scope="module")
def maps(rows, tmp_path_factory) -> list[Path]:
    return write_maps(rows, tmp_path_factory.mktemp("sweep") / "maps", basket=BASKET, title="t")


def test_write_maps_writes_top_then_side(maps):
    """write_maps returns top.png then side.png, in the directory it creates."""
    assert [path.name for path in maps] == list(MAP_FILES) == ["top.png", "side.png"]
    assert all(path.parent.name == "maps" and path.is_file() for path in maps)


@pytest.mark.parametrize("index", [0, 1])
def test_maps_are_wide_images_with_content(maps, index):
    """Each map is a PNG of three panels side by side (about 1600 x 560) that is not blank."""
    image = imread(maps[index])
    height, width = image.shape[:2]
    assert width > 2 * height
    assert 1400 < width < 1800 and 450 < height < 700
    assert float(np.var(image[..., :3])) > 0.0


def test_maps_of_csv_rows_with_a_far_basket(rows, tmp_path):
    """Rows read back from CSV draw too, with the basket beyond the view (an arrow)."""
    paths = write_maps(as_csv(rows, tmp_path / "sweep.csv"), tmp_path, basket=FAR_BASKET)
    assert all(float(np.var(imread(path)[..., :3])) > 0.0 for path in paths)


def test_maps_of_nothing_landed(tmp_path):
    """A sweep without a landing (or without any row) still draws the robot's maps."""
    refused = {"fly_x": 1.5, "fly_y": 0.5, "fly_z": 1.8, "status": "unreachable"}
    for rows in ([], [refused | {"in_basket": False, "refusal": "out of reach"}]):
        paths = write_maps(rows, tmp_path / str(len(rows)))
        assert [path.is_file() for path in paths] == [True, True]


def test_maps_module_never_imports_pyplot():
    """The maps draw on the Agg canvas: importing the module loads no pyplot (no GUI state)."""
    code = "import flyswatter.evaluation.maps, sys; print('matplotlib.pyplot' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_summary_of_csv_rows_equals_typed(rows, tmp_path):
    """Rows read back from CSV (all strings) give the same summary as the typed rows."""
    strings = as_csv(rows, tmp_path / "sweep.csv")
    assert all(isinstance(value, str) for row in strings for value in row.values())
    assert summary(strings) == summary(rows)


def test_summary_numbers():
    """The summary counts the accepted, refused and in-basket, and the error percentiles."""
    rows = [
        {"status": "landed", "in_basket": True, "error": 0.001, "refusal": None},
        {"status": "landed", "in_basket": True, "error": 0.003, "refusal": None},
        {"status": "missed", "in_basket": False, "error": None, "refusal": None},
        {"status": "unreachable", "in_basket": False, "error": None, "refusal": "out of reach"},
    ]
    text = summary(rows)
    assert text.splitlines()[0] == "4 scenarios: 3 accepted (2 landed, 1 missed), 1 refused"
    assert "2 in the basket: 50.0 % of all, 66.7 % of the accepted" in text
    assert "p50 2.00 mm" in text and "max 3.00 mm" in text
    assert text.splitlines()[-1].split() == ["1", "100.0", "%", "out", "of", "reach"]
    assert "invalid" not in text


def test_summary_sorts_refusals_by_count_and_counts_invalid():
    """Refusal reasons come most frequent first; invalid rows are counted apart."""
    rows = [{"status": "unreachable", "refusal": "too fast for the UR10"}]
    rows += 3 * [{"status": "unreachable", "refusal": "out of reach"}]
    rows += [{"status": "invalid"}]
    lines = summary(rows).splitlines()
    assert lines[0].endswith("4 refused, 1 invalid")
    assert [line.split("%")[1].strip() for line in lines[-2:]] == [
        "out of reach",
        "too fast for the UR10",
    ]
    assert "nothing landed" in summary(rows)


def test_sweep_row_reads_csv_strings():
    """A CSV row becomes floats, a bool and None for the empty values."""
    row = sweep_row(
        {
            "fly_x": "0.5",
            "fly_y": "-1",
            "fly_z": "0.25",
            "status": "landed",
            "in_basket": "True",
            "error": "0.002",
            "refusal": "",
        }
    )
    assert row.fly == (0.5, -1.0, 0.25)
    assert row.in_basket is True and row.error == 0.002 and row.refusal is None
    missing = sweep_row({"fly_x": "", "status": "invalid", "in_basket": "False", "error": ""})
    assert missing.fly is None and missing.in_basket is False and missing.error is None


@pytest.mark.parametrize(
    "row",
    [
        {"status": "swatted"},
        {"status": "landed", "in_basket": "maybe"},
        {"status": "landed", "error": "x"},
    ],
)
def test_sweep_row_refuses_bad_values(row):
    """An unknown status, a non-bool in_basket or a non-number error is an input error."""
    with pytest.raises(InvalidScenarioError, match="must be"):
        sweep_row(row)
