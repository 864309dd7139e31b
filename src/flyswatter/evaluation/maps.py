"""Workspace maps of a sweep: where the flies land in the basket, how far off, and why refused.

* :func:`write_maps` -- ``top.png`` (x, y) and ``side.png`` (r = hypot(x, y), z), each
  three panels over the fly positions: the in-basket rate per cell, the median
  landing error per cell, and the refused flies coloured by the reason
  (:func:`map_figures` draws them);
* :func:`~flyswatter.evaluation.sweep_summary.summary` and
  :func:`~flyswatter.evaluation.sweep_summary.sweep_row` (re-exported here): the numbers.

Every panel draws, for scale, the robot's base, the reach (no hit puts the
ball's centre beyond it) and in the side view the ground
(:mod:`flyswatter.evaluation.map_views`).
Figures are drawn on matplotlib's Agg canvas, never pyplot: no window, no global
state. matplotlib comes with the ``viewer`` extra; the core never imports this module.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from flyswatter.atomic import atomic_write
from flyswatter.config import WORLD
from flyswatter.errors import Refusal
from flyswatter.evaluation.map_views import REACH, VIEWS, MapView, padded
from flyswatter.evaluation.rows import EpisodeRow
from flyswatter.evaluation.sweep_summary import (
    MAP_FILES,
    SweepRow,
    refusal_name,
    refusal_order,
    summary,
    sweep_row,
)
from flyswatter.simulation.result import Status

__all__ = ["MAP_FILES", "SweepRow", "map_figures", "summary", "sweep_row", "write_maps"]

FIGURE_DPI = 110
FIGURE_SIZE = (14.6, 5.1)  # [in] -> about 1600 x 560 pixels at FIGURE_DPI
# Binning: about this many flies per cell, and this many cells per axis at least and at most
FLIES_PER_CELL = 4
MIN_BINS, MAX_BINS = 8, 40
LEGEND_ROWS = 3  # of the outcomes' legend
COLORBAR_BOUNDS = (1.03, 0.0, 0.045, 1.0)  # in the panel's axes coordinates (x, y, w, h)
ERROR_FLOOR_MM = 1e-3  # [mm]: the error scale's lower end; smaller medians show as it
# Colours
RATE_CMAP = "RdYlGn"
ERROR_CMAP = "viridis"
RIM_COLOR = "black"  # the rim's landing error on the error scale
REFUSAL_COLORS: dict[str, str] = {  # one colour per reason, the same in every map
    Refusal.NOTHING_TO_THROW: "tab:cyan",
    Refusal.NO_THROW: "tab:purple",
    Refusal.OUT_OF_REACH: "tab:blue",
    Refusal.TOO_FAST: "tab:orange",
    Refusal.GROUND_AT_CONTACT: "tab:red",
    Refusal.NO_CLEAR_POSE: "tab:pink",
    Refusal.CHECKS_FAILED: "tab:green",
}
OTHER_REASON_COLOR = "tab:olive"  # a reason this module does not know, or none given


class _Cells(NamedTuple):
    """A grid of cells over the plane: their edges [m] and each fly's cell."""

    u_edges: np.ndarray
    v_edges: np.ndarray
    fly_cell: np.ndarray  # (N,): each fly's cell, a flat index (u major)

    @property
    def shape(self) -> tuple[int, int]:
        """Cells along (u, v)."""
        return len(self.u_edges) - 1, len(self.v_edges) - 1


def _cells(u: np.ndarray, v: np.ndarray, floor: float | None) -> _Cells:
    """The grid over the flies' extent, about :data:`FLIES_PER_CELL` flies per cell.

    The cells stop at ``floor`` below (unless None), where the flies do too.
    """
    bins = int(np.clip(round(math.sqrt(len(u) / FLIES_PER_CELL)), MIN_BINS, MAX_BINS))
    u_extent = (float(u.min()), float(u.max())) if len(u) else (-REACH, REACH)
    v_extent = (float(v.min()), float(v.max())) if len(v) else (0.0, REACH)  # all blank
    v_low, v_high = padded(*v_extent)
    u_edges = np.linspace(*padded(*u_extent), bins + 1)
    v_edges = np.linspace(v_low if floor is None else max(v_low, floor), v_high, bins + 1)
    iu = np.clip(np.searchsorted(u_edges, u, side="right") - 1, 0, bins - 1)
    iv = np.clip(np.searchsorted(v_edges, v, side="right") - 1, 0, bins - 1)
    return _Cells(u_edges, v_edges, iu * bins + iv)


def _count_per_cell(cells: _Cells, weights: np.ndarray) -> np.ndarray:
    """The sum of the flies' ``weights`` in each cell, shaped (cells along u, along v)."""
    n_u, n_v = cells.shape
    return np.bincount(cells.fly_cell, weights=weights, minlength=n_u * n_v).reshape(n_u, n_v)


def _median_per_cell(cells: _Cells, values: np.ndarray) -> np.ndarray:
    """The median of the flies' ``values`` in each cell; NaN in a cell without flies."""
    n_u, n_v = cells.shape
    median = np.full(n_u * n_v, np.nan)
    for cell in np.unique(cells.fly_cell):
        median[cell] = np.median(values[cells.fly_cell == cell])
    return median.reshape(n_u, n_v)


def _rate_panel(axes: Axes, cells: _Cells, in_basket: np.ndarray) -> Any:
    """The in-basket share of all the flies in each cell (refused ones count as out)."""
    flies = _count_per_cell(cells, np.ones(len(in_basket)))
    hits = _count_per_cell(cells, in_basket.astype(float))
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(flies > 0, hits / flies, np.nan)
    axes.set_title("in the basket, per cell", fontsize=10)
    return axes.pcolormesh(
        cells.u_edges,
        cells.v_edges,
        np.ma.masked_invalid(rate).T,
        cmap=RATE_CMAP,
        norm=Normalize(0.0, 1.0),
        zorder=1,
    )


def _error_panel(axes: Axes, cells: _Cells, landed: np.ndarray, error_mm: np.ndarray) -> Any:
    """The median landing error [mm] of the landed flies in each cell, on a log scale."""
    landed_cells = cells._replace(fly_cell=cells.fly_cell[landed])
    median = _median_per_cell(landed_cells, error_mm[landed])
    median = np.where(np.isnan(median), np.nan, np.maximum(median, ERROR_FLOOR_MM))
    high = float(np.nanmax(median)) if np.isfinite(median).any() else 10.0 * ERROR_FLOOR_MM
    high = max(high, 10.0 * ERROR_FLOOR_MM)
    axes.set_title(f"median landing error ({int(landed.sum())} landed)", fontsize=10)
    if not landed.any():
        # above the centre: clear of the base (top view) and of the ground (side view)
        axes.text(0.5, 0.62, "nothing landed", transform=axes.transAxes, ha="center", fontsize=10)
    return axes.pcolormesh(
        cells.u_edges,
        cells.v_edges,
        np.ma.masked_invalid(median).T,
        cmap=ERROR_CMAP,
        norm=LogNorm(ERROR_FLOOR_MM, high),
        zorder=1,
    )


def _outcome_panel(axes: Axes, u: np.ndarray, v: np.ndarray, located: list[SweepRow]) -> None:
    """The refused flies coloured by reason, the missed and invalid ones, the landed in grey."""
    status = np.array([row.status for row in located], dtype=object)
    reason = np.array([refusal_name(row) for row in located], dtype=object)
    refused = status == Status.UNREACHABLE
    groups: list[tuple[np.ndarray, str, dict[str, Any]]] = [
        (status == Status.LANDED, "landed", {"color": "0.72", "marker": ".", "s": 6}),
        (status == Status.MISSED, "missed", {"color": "black", "marker": "x", "s": 16}),
        (status == Status.INVALID, "invalid input", {"color": "0.35", "marker": "+", "s": 22}),
    ]
    for name in sorted(set(reason[refused]), key=refusal_order):
        color = REFUSAL_COLORS.get(name, OTHER_REASON_COLOR)
        groups.append((refused & (reason == name), name, {"color": color, "marker": "o", "s": 12}))
    for members, name, style in groups:
        if members.any():
            label = f"{name} ({int(members.sum())})"
            axes.scatter(u[members], v[members], label=label, linewidths=0.9, zorder=2, **style)
    axes.set_title(f"refused flies, by reason ({int(refused.sum())} refused)", fontsize=10)


def _legend(figure: Figure, outcomes: Axes, view: MapView, basket: Sequence[float] | None) -> None:
    """What the view draws for scale, then the outcomes, under the panels.

    (An axes legend there is clipped.)
    """
    handles, labels = outcomes.get_legend_handles_labels()
    drawn = view.legend_handles(outcomes, basket)
    handles, labels = [*drawn, *handles], [*(str(h.get_label()) for h in drawn), *labels]
    figure.legend(
        handles,
        labels,
        loc="outside lower right",
        ncols=math.ceil(len(handles) / LEGEND_ROWS),
        fontsize=8,
        frameon=False,
        handletextpad=0.3,
        columnspacing=1.2,
        markerscale=1.6,
    )


def _colorbar(axes: Axes, mappable: Any, label: str) -> Axes:
    """A colour bar as tall as ``axes``, on its right; returns the bar's axes."""
    bar_axes = axes.inset_axes(COLORBAR_BOUNDS)
    bar = axes.figure.colorbar(mappable, cax=bar_axes)
    bar.set_label(label, fontsize=9)
    bar_axes.tick_params(labelsize=8)
    return bar_axes


def _figure(
    view: MapView, located: list[SweepRow], basket: Sequence[float] | None, title: str
) -> Figure:
    """One view's three panels: in-basket rate, median error, outcomes."""
    flies = np.array([row.fly for row in located], dtype=float).reshape(-1, 3)
    u, v = view.project(flies)
    cells = _cells(u, v, view.floor)
    in_basket = np.array([row.in_basket for row in located], dtype=bool)
    landed = np.array(
        [row.status == Status.LANDED and row.error is not None for row in located], dtype=bool
    )
    error_mm = np.array([1e3 * (row.error or 0.0) for row in located], dtype=float)
    xlim, ylim = view.limits(u, v, basket)

    figure = Figure(figsize=FIGURE_SIZE, dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    panels = figure.subplots(1, 3)
    rate = _rate_panel(panels[0], cells, in_basket)
    error = _error_panel(panels[1], cells, landed, error_mm)
    _outcome_panel(panels[2], u, v, located)
    for axes in panels:
        axes.set_xlim(*xlim)
        axes.set_ylim(*ylim)
        axes.set_aspect("equal")
        axes.set_xlabel(view.xlabel, fontsize=9)
        axes.set_ylabel(view.ylabel, fontsize=9)
        axes.tick_params(labelsize=8)
        axes.grid(True, color="0.9", linewidth=0.6, zorder=0)
        axes.set_axisbelow(True)
        view.draw_robot(axes, basket)
    _legend(figure, panels[2], view, basket)
    _colorbar(panels[0], rate, "in the basket (of all flies in the cell)")
    tolerance_mm = 1e3 * WORLD.basket_tolerance  # the largest error still in the basket
    label = "median landing error [mm]"
    if error.norm.vmin <= tolerance_mm <= error.norm.vmax:  # the rim on the scale: marked
        label += f"; {RIM_COLOR} line: the rim, {tolerance_mm:.0f} mm"
        bar = _colorbar(panels[1], error, label)
        bar.axhline(tolerance_mm, color=RIM_COLOR, linewidth=2.0, gid="rim")
    else:
        _colorbar(panels[1], error, label)
    figure.suptitle(f"{title}: {view.title}" if title else view.title, fontsize=12)
    return figure


def map_figures(
    rows: Iterable[EpisodeRow | Mapping[str, object]],
    *,
    basket: Sequence[float] | None = None,
    title: str = "",
) -> list[Figure]:
    """The top and the side map of ``rows`` (see :func:`write_maps`), not yet saved."""
    located = [row for row in map(sweep_row, rows) if row.fly is not None]
    return [_figure(view, located, basket, title) for view in VIEWS]


def write_maps(
    rows: Iterable[EpisodeRow | Mapping[str, object]],
    out_dir: str | Path,
    *,
    basket: Sequence[float] | None = None,
    title: str = "",
) -> list[Path]:
    """Draw the sweep's top and side maps into ``out_dir`` (created if missing).

    Each map has three panels over the fly positions: the share of the flies
    in each cell that ended in the basket (refused flies count as out, so that
    what the arm cannot reach shows as 0); the median landing error [mm] of
    the landed flies in each cell (log scale; blank where none landed); the
    refused flies coloured by reason, with the missed and invalid ones. Rows
    without a fly position are left out of the maps.

    Args:
        rows: result rows, typed or as strings (see :func:`sweep_row`).
        out_dir: the directory for ``top.png`` and ``side.png``.
        basket: the basket's centre (x, y, z) in the world frame [m], drawn in
            the top view when all scenarios share it; None draws none.
        title: the figures' title (the sweep's name), before the view's.

    Returns:
        The paths written: ``top.png``, then ``side.png``.

    Raises:
        InvalidScenarioError: a row :func:`sweep_row` cannot read.
    """
    figures = map_figures(rows, basket=basket, title=title)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for figure, name in zip(figures, MAP_FILES, strict=True):
        path = out / name
        image = io.BytesIO()
        figure.savefig(image, format="png", dpi=FIGURE_DPI)
        with atomic_write(path, "wb") as stream:  # whole or not at all
            stream.write(image.getvalue())
        paths.append(path)
    return paths
