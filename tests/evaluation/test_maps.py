"""Workspace maps of a sweep: the two PNGs, the text summary, rows read back from CSV."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError, Refusal
from flyswatter.evaluation.runner import run_one
from flyswatter.evaluation.specs import ScenarioSpec
from flyswatter.evaluation.sweep import sweep_scenarios
from flyswatter.evaluation.sweep_summary import MAP_FILES, summary, sweep_row
from flyswatter.model.geometry import SHOULDER, hit_reach
from flyswatter.model.scenario import ImpactModel
from helpers.scripts import run_code

BASKET = (2.0, 1.0, 0.0)  # [m]: inside the top view
FAR_BASKET = (6.0, -3.0, 0.0)  # [m]: beyond the top view, drawn as an arrow
COLUMNS = ("fly_x", "fly_y", "fly_z", "status", "in_basket", "error", "refusal")


def matplotlib_or_skip():
    """matplotlib (the viewer extra), or the calling test skips."""
    return pytest.importorskip(
        "matplotlib", reason="the viewer extra (matplotlib) is not installed"
    )


def write_maps(*args, **kwargs) -> list[Path]:
    """:func:`flyswatter.evaluation.maps.write_maps`, the test skipped without matplotlib."""
    matplotlib_or_skip()
    from flyswatter.evaluation.maps import write_maps

    return write_maps(*args, **kwargs)


def map_figures(*args, **kwargs) -> list:
    """:func:`flyswatter.evaluation.maps.map_figures` (top, side), drawn on their canvas."""
    matplotlib_or_skip()
    from flyswatter.evaluation.maps import map_figures

    figures = map_figures(*args, **kwargs)
    for figure in figures:
        figure.canvas.draw()  # the layout settled: the artists' extents are final
    return figures


def imread(path: Path) -> np.ndarray:
    """The PNG's pixels, read by matplotlib."""
    from matplotlib.image import imread

    return imread(path)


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
    matplotlib_or_skip()
    code = "import flyswatter.evaluation.maps, sys; print('matplotlib.pyplot' in sys.modules)"
    out = run_code(code)
    assert out.strip() == "False"


# --- what the maps draw for scale ------------------------------------------------------

REACH = hit_reach()
SHOULDER_Z = float(SHOULDER[2])
CENTRES = ((0.0, 0.0), (0.0, SHOULDER_Z))  # of the reach circle: top view, side view


def from_shoulder(fly) -> float:
    """A fly's distance [m] from the shoulder_lift joint's origin."""
    return float(np.linalg.norm(np.asarray(fly, dtype=float) - SHOULDER))


def cylinder_rows(
    n: int = 600, seed: int = 1, errors: tuple[float, float] = (-6, -4)
) -> list[dict]:
    """The sweep's own flies over its cylinder, each with the outcome its place implies:
    out of reach beyond the reach, else landed, with errors log-uniform over
    10^errors [m] (by default 1 um to 0.1 mm, far below the rim's)."""
    rng = np.random.default_rng(seed)
    rows = []
    for spec in sweep_scenarios(n, seed):
        x, y, z = spec.fly
        row = {"fly_x": x, "fly_y": y, "fly_z": z, "in_basket": False, "error": None}
        if from_shoulder(spec.fly) > REACH:
            row |= {"status": "unreachable", "refusal": "out of reach"}
        else:
            error = float(10.0 ** rng.uniform(*errors))  # [m]
            in_basket = error <= WORLD.basket_tolerance
            row |= {"status": "landed", "refusal": None, "error": error, "in_basket": in_basket}
        rows.append(row)
    return rows


@pytest.fixture(scope="module")
def cylinder_figures() -> list:
    return map_figures(cylinder_rows(), basket=(2.0, -2.0, 0.0), title="t")


@pytest.fixture(scope="module")
def far_basket_figures() -> list:
    return map_figures(cylinder_rows(), basket=FAR_BASKET)


def reach_circles(figure) -> list:
    """The reach circle of each of the figure's three panels."""
    return [p for axes in figure.axes for p in axes.patches if p.get_gid() == "reach"]


def scatter_points(axes) -> dict[str, np.ndarray]:
    """The outcome panel's points [m] by legend name (its count cut off)."""
    return {
        str(c.get_label()).rsplit(" (", 1)[0]: np.asarray(c.get_offsets())
        for c in axes.collections
        if not str(c.get_label()).startswith("_")
    }


def test_the_reach_circle_is_the_farthest_hit_about_the_base_axis_and_the_shoulder(
    cylinder_figures,
):
    """Every panel's dashed circle has hit_reach's radius, about the base axis seen from
    above and about the shoulder from the side, and the legend names it with that radius."""
    for figure, centre in zip(cylinder_figures, CENTRES, strict=True):
        circles = reach_circles(figure)
        assert len(circles) == 3
        for circle in circles:
            assert circle.get_radius() == pytest.approx(REACH, abs=1e-12)
            assert circle.center == pytest.approx(centre, abs=1e-12)
        legend = " ".join(t.get_text() for t in figure.legends[0].get_texts())
        assert f"reach {REACH:.2f} m" in legend


def test_out_of_reach_flies_lie_outside_the_circle_in_the_side_view(cylinder_figures):
    """Seen from the side the circle is the reach's boundary (distances from the shoulder
    are kept): the out-of-reach flies are all outside it, the landed ones all inside; seen
    from above no landed fly is outside it."""
    top, side = cylinder_figures
    for figure, centre in ((top, CENTRES[0]), (side, CENTRES[1])):
        radius = reach_circles(figure)[0].get_radius()
        points = scatter_points(figure.axes[2])
        assert len(points["landed"]) > 50 and len(points["out of reach"]) > 50
        landed = np.hypot(*(points["landed"] - centre).T)
        assert landed.max() < radius
        if figure is side:
            assert np.hypot(*(points["out of reach"] - centre).T).min() > radius


def test_the_planner_refuses_as_out_of_reach_exactly_the_flies_beyond_the_circle():
    """Flies just inside and just outside the reach, run as the sweep runs them: the
    planner refuses those outside as out of reach and none inside, and the side view
    draws each refused one outside its circle."""
    impact = ImpactModel()
    specs, beyond = [], []
    for fraction, elevation, azimuth in itertools.product((0.97, 1.02), (0.15, 0.7), (-0.6, 2.0)):
        direction = (np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                     np.sin(elevation))  # fmt: skip
        fly = tuple(float(c) for c in SHOULDER + fraction * REACH * np.array(direction))
        specs.append(ScenarioSpec(fly, (2.0, -2.0, 0.0), -9.81, impact))
        beyond.append(fraction > 1.0)
    rows = [run_one(spec, "precise", "kinematic") for spec in specs]
    refused = [row.refusal == Refusal.OUT_OF_REACH for row in rows]
    assert refused == beyond
    side = map_figures(rows)[1]
    points = scatter_points(side.axes[2])["out of reach"]
    circle = reach_circles(side)[0]
    assert len(points) == sum(beyond)
    assert np.hypot(*(points - circle.center).T).min() > circle.get_radius()


def test_no_label_on_a_panel_covers_a_fly(cylinder_figures, far_basket_figures):
    """The names drawn on the panels (ground, base, basket) cover none of the flies, in
    any of the three panels of either view (their text's extent on the renderer), with
    the basket in view or beyond it."""
    from matplotlib.text import Text

    for index, figure in enumerate([*cylinder_figures, *far_basket_figures]):
        renderer = figure.canvas.get_renderer()
        flies = np.concatenate(list(scatter_points(figure.axes[2]).values()))
        labels = 0
        for axes in figure.axes:
            pixels = axes.transData.transform(flies)
            for text in axes.texts:
                if text.get_visible() and text.get_text():
                    extent = Text.get_window_extent(text, renderer).padded(2.0)  # no arrow
                    assert extent.count_contains(pixels) == 0, text.get_text()
                    labels += 1
        # the basket in view (top); the base and the ground (side); no name for an arrow
        assert labels == {0: 3, 1: 6, 2: 0, 3: 6}[index]


def test_a_basket_beyond_the_view_is_an_arrow_named_in_the_legend(far_basket_figures):
    """The top view points an arrow from the base axis towards a far basket on every panel,
    and names it with its position in the legend, not on the panel."""
    top = far_basket_figures[0]
    for axes in top.axes:
        (arrow,) = [t for t in axes.texts if t.get_gid() == "basket arrow"]
        head, tail = np.array(arrow.xy), np.array(arrow.xyann)
        direction = np.array(FAR_BASKET[:2]) / np.linalg.norm(FAR_BASKET[:2])
        np.testing.assert_allclose(head / np.linalg.norm(head), direction, atol=1e-9)
        assert np.linalg.norm(head) > np.linalg.norm(tail) > 0.0
    legend = [t.get_text() for t in top.legends[0].get_texts()]
    assert "basket at (6.00, -3.00) m, beyond the view: the arrow points to it" in legend


def error_bar(figure):
    """The median error panel's colour bar."""
    (bar,) = figure.axes[1].child_axes
    return bar


def test_the_rim_is_named_on_the_colour_bar_only_where_it_is_drawn(cylinder_figures):
    """Errors from 1 mm to 1 m: the colour bar draws the black rim line at the basket's
    tolerance and its label says so; errors all far below it: no line, and no word of it."""
    tolerance_mm = 1e3 * WORLD.basket_tolerance
    for figure in map_figures(cylinder_rows(errors=(-3.0, 0.0))):
        bar = error_bar(figure)
        (rim,) = [line for line in bar.lines if line.get_gid() == "rim"]
        assert rim.get_ydata()[0] == pytest.approx(tolerance_mm)
        assert rim.get_color() == "black"
        assert f"black line: the rim, {tolerance_mm:.0f} mm" in bar.get_ylabel()
    for figure in cylinder_figures:
        bar = error_bar(figure)
        assert not [line for line in bar.lines if line.get_gid() == "rim"]
        assert bar.get_ylabel() == "median landing error [mm]"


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
