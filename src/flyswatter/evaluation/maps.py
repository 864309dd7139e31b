"""Workspace maps of a sweep: where the flies land in the basket, how far off, and why refused.

* :func:`write_maps` -- ``top.png`` (x, y) and ``side.png`` (r = hypot(x, y), z), each
  three panels over the fly positions: the in-basket rate per cell, the median
  landing error per cell, and the refused flies coloured by the reason;
* :func:`~flyswatter.evaluation.sweep_summary.summary` and
  :func:`~flyswatter.evaluation.sweep_summary.sweep_row` (re-exported here): the numbers.

Every panel draws, for scale, the robot's base, the reach (no contact point, the
ball's centre at the hit, lies beyond it), and in the side view the ground.
Figures are drawn on matplotlib's Agg canvas, never pyplot: no window, no global
state. matplotlib comes with the ``viewer`` extra; the core never imports this module.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from flyswatter.config import WORLD
from flyswatter.errors import Refusal
from flyswatter.evaluation.rows import EpisodeRow
from flyswatter.evaluation.sweep_summary import (
    MAP_FILES,
    SweepRow,
    refusal_name,
    refusal_order,
    summary,
    sweep_row,
)
from flyswatter.model.geometry import BALL_REACH, SHOULDER
from flyswatter.simulation.result import Status

__all__ = ["MAP_FILES", "SweepRow", "summary", "sweep_row", "write_maps"]

FIGURE_DPI = 110
FIGURE_SIZE = (14.6, 5.1)  # [in] -> about 1600 x 560 pixels at FIGURE_DPI
# The robot drawn for scale [m]: no fly the plate can hit is farther than REACH from the
# base axis (the top view's circle) or from the shoulder_lift joint's origin (the side
# view's), which is BASE_HEIGHT above the ground on the base axis
REACH = BALL_REACH
BASE_HEIGHT = float(SHOULDER[2])  # the base drawn up to the shoulder axis
# Binning: about this many flies per cell, and this many cells per axis at least and at most
FLIES_PER_CELL = 4
MIN_BINS, MAX_BINS = 8, 40
DATA_PADDING = 0.04  # of the data's span, around the cells
MIN_PADDING = 0.05  # [m], around the cells and the robot's features
GROUND_BAND = 0.12  # [m] of hatched ground below z = 0 in the side view
BASKET_VIEW_STRETCH = 1.6  # the top view widens by at most this to show the basket
LEGEND_ROWS = 3  # of the outcomes' legend
COLORBAR_BOUNDS = (1.03, 0.0, 0.045, 1.0)  # in the panel's axes coordinates (x, y, w, h)
ERROR_FLOOR_MM = 1e-3  # [mm]: the error scale's lower end; smaller medians show as it
# Colours
RATE_CMAP = "RdYlGn"
ERROR_CMAP = "viridis"
ROBOT_COLOR = "0.55"
ROBOT_EDGE = "0.25"
REACH_STYLE: dict[str, Any] = {"linestyle": "--", "linewidth": 1.2, "edgecolor": "0.15"}
GROUND_COLOR = "saddlebrown"
BASKET_COLOR = "navy"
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


def _padded(low: float, high: float) -> tuple[float, float]:
    """An interval widened by a little of its span, at least :data:`MIN_PADDING`."""
    pad = max(DATA_PADDING * (high - low), MIN_PADDING)
    return low - pad, high + pad


def _cells(u: np.ndarray, v: np.ndarray) -> _Cells:
    """The grid over the flies' extent, about :data:`FLIES_PER_CELL` flies per cell."""
    bins = int(np.clip(round(math.sqrt(len(u) / FLIES_PER_CELL)), MIN_BINS, MAX_BINS))
    u_extent = (float(u.min()), float(u.max())) if len(u) else (-REACH, REACH)
    v_extent = (float(v.min()), float(v.max())) if len(v) else (0.0, REACH)  # all blank
    u_edges = np.linspace(*_padded(*u_extent), bins + 1)
    v_edges = np.linspace(*_padded(*v_extent), bins + 1)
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


class _View(ABC):
    """A projection of the fly positions onto a plane, with the robot drawn on it for scale.

    Attributes:
        title: the view's name, in the figure's title.
        xlabel, ylabel: the plane's axes, with units.
    """

    title: str
    xlabel: str
    ylabel: str

    @abstractmethod
    def project(self, flies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plane's coordinates (horizontal, vertical) [m] of (N, 3) world positions [m]."""

    @abstractmethod
    def limits(
        self, u: np.ndarray, v: np.ndarray, basket: Sequence[float] | None
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The panels' horizontal and vertical limits [m]: the flies and the robot's features."""

    @abstractmethod
    def draw_robot(self, axes: Axes, basket: Sequence[float] | None) -> None:
        """Draw the robot's features on a panel whose limits are set."""


class _TopView(_View):
    """Looking down: x, y; the base, the reach around the base axis, the basket."""

    title = "top view, looking down on the base"
    xlabel = "x [m]"
    ylabel = "y [m]"

    def project(self, flies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The flies' (x, y) [m]."""
        return flies[:, 0], flies[:, 1]

    def limits(
        self, u: np.ndarray, v: np.ndarray, basket: Sequence[float] | None
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The flies and the reach, and the basket unless that widens the view too much."""
        x_low, x_high = float(np.min(u, initial=-REACH)), float(np.max(u, initial=REACH))
        y_low, y_high = float(np.min(v, initial=-REACH)), float(np.max(v, initial=REACH))
        if basket is not None:
            radius = WORLD.basket_radius
            bx, by = float(basket[0]), float(basket[1])
            stretch = BASKET_VIEW_STRETCH - 1.0
            if (
                x_low - stretch * (x_high - x_low) <= bx - radius
                and bx + radius <= x_high + stretch * (x_high - x_low)
                and y_low - stretch * (y_high - y_low) <= by - radius
                and by + radius <= y_high + stretch * (y_high - y_low)
            ):
                x_low, x_high = min(x_low, bx - radius), max(x_high, bx + radius)
                y_low, y_high = min(y_low, by - radius), max(y_high, by + radius)
        return _padded(x_low, x_high), _padded(y_low, y_high)

    def draw_robot(self, axes: Axes, basket: Sequence[float] | None) -> None:
        """The base, the reach and the basket: in the view, or an arrow towards it."""
        axes.add_patch(
            Circle(
                (0.0, 0.0), WORLD.base_radius, facecolor=ROBOT_COLOR, edgecolor=ROBOT_EDGE, zorder=4
            )
        )
        axes.text(0.0, 0.0, "base", ha="center", va="center", fontsize=7, color="white", zorder=5)
        axes.add_patch(Circle((0.0, 0.0), REACH, fill=False, zorder=4, **REACH_STYLE))
        angle = math.radians(135.0)  # the label along the circle, outside it, upper left
        axes.text(
            REACH * math.cos(angle),
            REACH * math.sin(angle),
            f"reach {REACH:.2f} m",
            ha="center",
            va="bottom",
            rotation=math.degrees(angle) - 90.0,
            rotation_mode="anchor",
            fontsize=8,
            color="0.15",
            zorder=5,
        )
        if basket is None:
            return
        (x_low, x_high), (y_low, y_high) = axes.get_xlim(), axes.get_ylim()
        bx, by = float(basket[0]), float(basket[1])
        if x_low <= bx <= x_high and y_low <= by <= y_high:
            _draw_basket(axes, bx, by)
            return
        # beyond the view: an arrow at the edge, from the base axis towards the basket
        direction = np.array([bx, by]) / math.hypot(bx, by)
        to_edge = min(
            (x_high if direction[0] > 0 else x_low) / direction[0] if direction[0] else math.inf,
            (y_high if direction[1] > 0 else y_low) / direction[1] if direction[1] else math.inf,
        )
        head = (0.98 * to_edge * direction[0], 0.98 * to_edge * direction[1])
        tail = (0.86 * to_edge * direction[0], 0.86 * to_edge * direction[1])
        axes.annotate(  # the label on the inner side of the arrow's tail
            f"basket\n({bx:.2f}, {by:.2f}) m",
            head,
            xytext=tail,
            ha="right" if direction[0] > 0.5 else "left" if direction[0] < -0.5 else "center",
            va="top" if direction[1] > 0.5 else "bottom" if direction[1] < -0.5 else "center",
            fontsize=8,
            color=BASKET_COLOR,
            zorder=5,
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.0},
            arrowprops={"arrowstyle": "-|>", "color": BASKET_COLOR, "linewidth": 1.6},
        )


def _label_above(axes: Axes, text: str, xy, lift: float, size: float, color: str) -> None:
    """``text`` centred ``lift`` points above the data point ``xy``."""
    axes.annotate(text, xy, xytext=(0, lift), textcoords="offset points", ha="center",
                  va="bottom", fontsize=size, color=color, zorder=5)  # fmt: skip


def _draw_basket(axes: Axes, bx: float, by: float) -> None:
    """The basket's rim around its centre (bx, by) [m], seen from above, and its name."""
    axes.add_patch(
        Circle(
            (bx, by),
            WORLD.basket_radius,
            fill=False,
            edgecolor=BASKET_COLOR,
            linewidth=1.6,
            zorder=4,
        )
    )
    axes.plot([bx], [by], marker="x", color=BASKET_COLOR, markersize=7, zorder=5)
    _label_above(axes, "basket", (bx, by + WORLD.basket_radius), 3, 8, BASKET_COLOR)


class _SideView(_View):
    """From the side, all azimuths folded: r = hypot(x, y), z; the ground, base and reach."""

    title = "side view, all azimuths folded onto one plane"
    xlabel = "r = horizontal distance from the base axis [m]"
    ylabel = "z [m]"

    def project(self, flies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The flies' (hypot(x, y), z) [m]."""
        return np.hypot(flies[:, 0], flies[:, 1]), flies[:, 2]

    def limits(
        self, u: np.ndarray, v: np.ndarray, basket: Sequence[float] | None
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """The flies, the base, the reach above the ground and a band of ground."""
        r_high = float(np.max(u, initial=REACH))
        z_high = float(np.max(v, initial=BASE_HEIGHT + REACH))
        pad = max(DATA_PADDING * r_high, MIN_PADDING)
        return (-WORLD.base_radius - pad, r_high + pad), (-GROUND_BAND, z_high + pad)

    def draw_robot(self, axes: Axes, basket: Sequence[float] | None) -> None:
        """The ground (hatched), the base and the reach around the shoulder."""
        (r_low, r_high), (z_low, _) = axes.get_xlim(), axes.get_ylim()  # the hatch spans the view
        axes.fill_between(
            [r_low, r_high],
            z_low,
            0.0,
            facecolor="none",
            edgecolor=GROUND_COLOR,
            hatch="///",
            linewidth=0.0,
            zorder=3,
        )
        axes.axhline(0.0, color=GROUND_COLOR, linewidth=1.6, zorder=4)
        axes.text(
            WORLD.base_radius + MIN_PADDING,
            0.5 * z_low,
            "ground",
            ha="left",
            va="center",
            fontsize=8,
            color=GROUND_COLOR,
            zorder=5,
            bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.5},
        )
        axes.add_patch(
            Rectangle(
                (-WORLD.base_radius, 0.0),
                2.0 * WORLD.base_radius,
                BASE_HEIGHT,
                facecolor=ROBOT_COLOR,
                edgecolor=ROBOT_EDGE,
                zorder=4,
            )
        )
        _label_above(axes, "base", (0.0, BASE_HEIGHT), 2, 7, ROBOT_EDGE)
        axes.add_patch(Circle((0.0, BASE_HEIGHT), REACH, fill=False, zorder=4, **REACH_STYLE))
        axes.plot([0.0], [BASE_HEIGHT], marker="+", color="0.15", markersize=7, zorder=5)
        angle = math.radians(60.0)
        axes.text(
            REACH * math.cos(angle),
            BASE_HEIGHT + REACH * math.sin(angle),
            f" reach {REACH:.2f} m\n from the shoulder",
            ha="left",
            va="bottom",
            fontsize=8,
            color="0.15",
            zorder=5,
        )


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
    handles, labels = axes.get_legend_handles_labels()
    if handles:  # under the panel, in the figure's layout (an axes legend there is clipped)
        axes.figure.legend(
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
    view: _View, located: list[SweepRow], basket: Sequence[float] | None, title: str
) -> Figure:
    """One view's three panels: in-basket rate, median error, outcomes."""
    flies = np.array([row.fly for row in located], dtype=float).reshape(-1, 3)
    u, v = view.project(flies)
    cells = _cells(u, v)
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
    _colorbar(panels[0], rate, "in the basket (of all flies in the cell)")
    bar = _colorbar(panels[1], error, "median landing error [mm]; black line: the rim")
    tolerance_mm = 1e3 * WORLD.basket_tolerance  # the largest error still in the basket
    if error.norm.vmin <= tolerance_mm <= error.norm.vmax:
        bar.axhline(tolerance_mm, color="black", linewidth=2.0)
    figure.suptitle(f"{title}: {view.title}" if title else view.title, fontsize=12)
    return figure


VIEWS: tuple[_View, ...] = (_TopView(), _SideView())  # drawn into MAP_FILES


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
    located = [row for row in map(sweep_row, rows) if row.fly is not None]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for view, name in zip(VIEWS, MAP_FILES, strict=True):
        figure = _figure(view, located, basket, title)
        path = out / name
        figure.savefig(path, dpi=FIGURE_DPI)
        paths.append(path)
    return paths
