"""What the maps draw for scale, and how they project: a top view and a side view.

* :class:`TopView` -- x, y: the base, the reach about the base axis, the basket;
* :class:`SideView` -- r = hypot(x, y), z: the ground, the base, the reach about
  the shoulder.

The reach drawn is :func:`flyswatter.model.geometry.hit_reach`, the farthest
a hit puts the ball's centre from the shoulder: the planner refuses every fly
beyond it (and may refuse one just within it, which only hit orientations
its search does not try would reach). The side view keeps distances from the shoulder, so there the
circle is the reach's boundary itself; seen from above it is the widest the
reach gets, and flies inside it can still be out of reach, too high or too
low. The circle is named in the figure's legend (:meth:`MapView.legend_handles`),
not on the panel, where it would cover data; so are the top view's base, which
flies above it are drawn over, and a basket beyond the view, which an arrow at
the panel's edge points to.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from flyswatter.config import WORLD
from flyswatter.model.geometry import SHOULDER, hit_reach

# The robot drawn for scale [m]: no hit puts the ball's centre farther than REACH from
# the shoulder_lift joint's origin (the side view's circle), BASE_HEIGHT above the
# ground on the base axis, so none farther from the base axis (the top view's)
REACH = hit_reach()
BASE_HEIGHT = float(SHOULDER[2])  # the base drawn up to the shoulder axis
DATA_PADDING = 0.04  # of the data's span, around the cells
MIN_PADDING = 0.05  # [m], around the cells and the robot's features
GROUND_BAND = 0.12  # [m] of hatched ground below z = 0 in the side view
BASKET_VIEW_STRETCH = 1.6  # the top view widens by at most this to show the basket
ROBOT_COLOR = "0.55"
ROBOT_EDGE = "0.25"
REACH_COLOR = "0.15"
REACH_STYLE: dict[str, Any] = {"linestyle": "--", "linewidth": 1.2}
GROUND_COLOR = "saddlebrown"
BASKET_COLOR = "navy"


def padded(low: float, high: float) -> tuple[float, float]:
    """An interval widened by a little of its span, at least :data:`MIN_PADDING`."""
    pad = max(DATA_PADDING * (high - low), MIN_PADDING)
    return low - pad, high + pad


class MapView(ABC):
    """A projection of the fly positions onto a plane, with the robot drawn on it for scale.

    Attributes:
        title: the view's name, in the figure's title.
        xlabel, ylabel: the plane's axes, with units.
        reach_centre: the reach circle's centre in the plane [m].
        reach_label: what the circle is, for the legend (``{reach}``: its radius [m]).
        floor: where the cells stop below [m] (None: a little below the lowest fly).
    """

    title: str
    xlabel: str
    ylabel: str
    reach_centre: tuple[float, float]
    reach_label: str
    floor: float | None = None  # [m]: the cells' lowest vertical coordinate, if any

    def draw_reach(self, axes: Axes) -> Circle:
        """The reach circle (dashed, unlabelled: the legend names it)."""
        circle = Circle(self.reach_centre, REACH, fill=False, zorder=4, gid="reach",
                        edgecolor=REACH_COLOR, **REACH_STYLE)  # fmt: skip
        axes.add_patch(circle)
        return circle

    def legend_handles(self, axes: Axes, basket: Sequence[float] | None) -> list[Artist]:
        """The legend entries of what the view draws on ``axes`` for scale: the reach first."""
        label = self.reach_label.format(reach=REACH)
        return [Line2D([], [], color=REACH_COLOR, label=label, **REACH_STYLE)]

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


class TopView(MapView):
    """Looking down: x, y; the base, the reach around the base axis, the basket."""

    title = "top view, looking down on the base"
    xlabel = "x [m]"
    ylabel = "y [m]"
    reach_centre = (0.0, 0.0)
    reach_label = (
        "reach {reach:.2f} m from the base axis: no hit puts the ball farther;"
        "\nflies inside it are still out of reach if too high or too low"
    )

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
        return padded(x_low, x_high), padded(y_low, y_high)

    def legend_handles(self, axes: Axes, basket: Sequence[float] | None) -> list[Artist]:
        """The reach circle, the base, and the basket where an arrow stands for it."""
        base = Patch(
            facecolor=ROBOT_COLOR, edgecolor=ROBOT_EDGE, label="base (flies above it drawn over it)"
        )
        handles: list[Artist] = [*super().legend_handles(axes, basket), base]
        if basket is not None and not _in_view(axes, basket):
            bx, by = float(basket[0]), float(basket[1])
            label = f"basket at ({bx:.2f}, {by:.2f}) m, beyond the view: the arrow points to it"
            handles.append(Line2D([], [], color=BASKET_COLOR, linewidth=1.6, label=label))
        return handles

    def draw_robot(self, axes: Axes, basket: Sequence[float] | None) -> None:
        """The base, the reach and the basket: in the view, or an arrow towards it.

        The base is filled below the data and outlined above it: flies above
        the base stay in view.
        """
        axes.add_patch(Circle((0.0, 0.0), WORLD.base_radius, facecolor=ROBOT_COLOR,
                              edgecolor="none", zorder=0.5))  # fmt: skip
        axes.add_patch(Circle((0.0, 0.0), WORLD.base_radius, fill=False, edgecolor=ROBOT_EDGE,
                              linewidth=1.2, zorder=4, gid="base"))  # fmt: skip
        self.draw_reach(axes)
        if basket is None:
            return
        (x_low, x_high), (y_low, y_high) = axes.get_xlim(), axes.get_ylim()
        bx, by = float(basket[0]), float(basket[1])
        if _in_view(axes, basket):
            _draw_basket(axes, bx, by)
            return
        # beyond the view: an arrow at the edge, from the base axis towards the basket (named
        # in the legend: a label here would cover flies)
        direction = np.array([bx, by]) / math.hypot(bx, by)
        to_edge = min(
            (x_high if direction[0] > 0 else x_low) / direction[0] if direction[0] else math.inf,
            (y_high if direction[1] > 0 else y_low) / direction[1] if direction[1] else math.inf,
        )
        head = (0.98 * to_edge * direction[0], 0.98 * to_edge * direction[1])
        tail = (0.86 * to_edge * direction[0], 0.86 * to_edge * direction[1])
        arrow = {"arrowstyle": "-|>", "color": BASKET_COLOR, "linewidth": 1.6}
        axes.annotate("", head, xytext=tail, zorder=5, gid="basket arrow", arrowprops=arrow)


def _in_view(axes: Axes, basket: Sequence[float]) -> bool:
    """Whether the basket's centre is within the panel's limits (seen from above)."""
    (x_low, x_high), (y_low, y_high) = axes.get_xlim(), axes.get_ylim()
    return x_low <= float(basket[0]) <= x_high and y_low <= float(basket[1]) <= y_high


def _label_above(axes: Axes, text: str, xy, lift: float, size: float, color: str) -> None:
    """``text`` centred ``lift`` points above the data point ``xy``."""
    axes.annotate(text, xy, xytext=(0, lift), textcoords="offset points", ha="center",
                  va="bottom", fontsize=size, color=color, zorder=5)  # fmt: skip


def _band_label(axes: Axes, r: float, z: float, text: str, color: str, ha: str = "left") -> None:
    """``text`` at (r, z) [m] on a white box, in the side view's band of ground."""
    axes.text(r, z, text, ha=ha, va="center", fontsize=8, color=color, zorder=5,
              bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.5})  # fmt: skip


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


class SideView(MapView):
    """From the side, all azimuths folded: r = hypot(x, y), z; the ground, base and reach."""

    title = "side view, all azimuths folded onto one plane"
    xlabel = "r = horizontal distance from the base axis [m]"
    ylabel = "z [m]"
    reach_centre = (0.0, BASE_HEIGHT)
    reach_label = "reach {reach:.2f} m from the shoulder (+): no hit puts the ball farther"
    floor = 0.0  # the cells stop at the ground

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
        # the names in the band of ground, which no fly and no cell reaches
        _band_label(axes, 0.0, 0.5 * z_low, "base", ROBOT_EDGE, "center")
        _band_label(axes, WORLD.base_radius + MIN_PADDING, 0.5 * z_low, "ground", GROUND_COLOR)
        self.draw_reach(axes)
        axes.plot([0.0], [BASE_HEIGHT], marker="+", color=REACH_COLOR, markersize=7, zorder=5)


VIEWS: tuple[MapView, ...] = (TopView(), SideView())  # drawn into MAP_FILES, in order
