"""The panel's plots, rendered with matplotlib's Agg canvas into RGB images.

* joint speeds |qd_i| over time against the UR10's joint speed limits;
* the swatter tip's speed over time against the planned launch speed.

Both shade the hit phase and mark the impact.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flyswatter.config import JOINT_NAMES, UR10
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.trajectories.trajectory import Phase

FIGURE_SIZE = (4.8, 2.7)  # [in]
FIGURE_DPI = 110  # -> 528 x 297 pixels
LEGEND_HEADROOM = 1.35  # the y axis ends this far above the data: room for the legend
HIT_SHADE = "#fde7c8"
CONTACT_COLOR = "#d1495b"
LIMIT_STYLE: dict[str, Any] = {"linestyle": "--", "linewidth": 1.2, "color": "0.25"}
SHORT_NAMES = tuple(name.removesuffix("_joint").replace("_", " ") for name in JOINT_NAMES)


def _figure() -> tuple[Figure, Axes]:
    """A figure on its own Agg canvas (no pyplot, no global backend)."""
    figure = Figure(figsize=FIGURE_SIZE, dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure, figure.add_subplot()


def _finish(figure: Figure, axes: Axes, ylabel: str, title: str, legend_columns: int) -> np.ndarray:
    """Labels, title and legend of a time plot, then its pixels."""
    axes.set_xlabel("time [s]", fontsize=8)
    axes.set_ylabel(ylabel, fontsize=8)
    axes.set_title(title, fontsize=9)
    axes.tick_params(labelsize=7)
    axes.legend(fontsize=6, ncol=legend_columns, loc="upper left", frameon=False)
    return _pixels(figure)


def _pixels(figure: Figure) -> np.ndarray:
    """The figure as an (H, W, 3) uint8 image."""
    canvas = figure.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # as _figure() attaches it
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def mark_phases(axes: Axes, record: EpisodeRecord) -> None:
    """Shade the hit phase and draw the impact time."""
    hit = np.flatnonzero(record.phase == int(Phase.HIT))
    if hit.size:
        axes.axvspan(record.t[hit[0]], record.t[hit[-1]], color=HIT_SHADE, zorder=0, label="hit")
    if record.contact_index >= 0:
        axes.axvline(record.t[record.contact_index], color=CONTACT_COLOR, linewidth=1.0)


def joint_speed_image(record: EpisodeRecord) -> np.ndarray:
    """Joint speeds |qd_i| [rad/s] over time, with the UR10 limits dashed.

    Returns:
        (H, W, 3) uint8 RGB image.
    """
    figure, axes = _figure()
    mark_phases(axes, record)
    for joint, name in enumerate(SHORT_NAMES):
        axes.plot(record.t, np.abs(record.qd[:, joint]), linewidth=1.1, label=name)
    for limit in sorted(set(UR10.joint_speed)):
        joints = [n for n, v in zip(SHORT_NAMES, UR10.joint_speed, strict=True) if v == limit]
        axes.axhline(limit, **LIMIT_STYLE)
        axes.annotate(
            f"limit {math.degrees(limit):.0f}°/s: {', '.join(joints)}",
            (record.t[-1], limit),
            xytext=(-2, 2),
            textcoords="offset points",
            ha="right",
            fontsize=7,
        )
    top = max(float(np.max(np.abs(record.qd))), max(UR10.joint_speed))
    axes.set_ylim(0.0, LEGEND_HEADROOM * top)
    axes.set_xlim(record.t[0], record.t[-1])
    return _finish(figure, axes, "|joint speed| [rad/s]", "Joint speeds vs UR10 limits", 4)


def tip_speed_image(record: EpisodeRecord, planned_launch_speed: float | None) -> np.ndarray:
    """The tip's speed [m/s] over time, with the planned launch speed dashed.

    Args:
        record: the episode.
        planned_launch_speed: |v0| of the ballistic plan [m/s], None if there
            is no plan.

    Returns:
        (H, W, 3) uint8 RGB image.
    """
    figure, axes = _figure()
    mark_phases(axes, record)
    tip_speed = np.linalg.norm(record.tip_vel, axis=1)
    axes.plot(record.t, tip_speed, linewidth=1.3, color="#2e86ab", label="tip speed")
    top = float(np.max(tip_speed)) if len(record) else 0.0
    if planned_launch_speed is not None:
        axes.axhline(planned_launch_speed, **LIMIT_STYLE, label="planned launch speed")
        top = max(top, planned_launch_speed)
    if record.contact_index >= 0:
        i = record.contact_index
        launch_speed = float(np.linalg.norm(record.ball_vel[i]))
        axes.plot(record.t[i], launch_speed, "o", color=CONTACT_COLOR, label="ball launch")
        top = max(top, launch_speed)
    axes.set_ylim(0.0, LEGEND_HEADROOM * top if top > 0.0 else 1.0)
    axes.set_xlim(record.t[0], max(record.t[-1], record.t[0] + record.dt))
    return _finish(figure, axes, "speed [m/s]", "Tip speed vs planned launch speed", 2)
