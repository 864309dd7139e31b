"""A figure of a saved episode record (``flyswatter plot``), drawn with matplotlib.

Five panels over time, the hit phase shaded and the contact marked in each:
the joint positions, speeds and torques against the UR10's limits, the
swatter tip's speed, and the ball's height (for a fly planned from the sensor, with
the observations' heights, every proven planning call's aim at its planned contact and
the committed one's bound). The torques are the inverse
dynamics of the recorded motion at each control period
(:meth:`flyswatter.model.robot.SwatterRobot.command_torques`, as the episode
measures them without motors); a MuJoCo record does not keep its motors' torques.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flyswatter.atomic import atomic_write
from flyswatter.config import UR10
from flyswatter.errors import RecordError
from flyswatter.flight.sightings import Sightings
from flyswatter.model.robot import SwatterRobot
from flyswatter.simulation.record import EpisodeRecord
from flyswatter.viewer.plots import CONTACT_COLOR, LIMIT_STYLE, SHORT_NAMES, mark_phases

FIGURE_SIZE = (8.0, 12.0)  # [in]
FIGURE_DPI = 100
BALL_COLOR = "#2e86ab"
OBSERVED_COLOR = "#7a7a7a"
AIM_COLOR = "#d1495b"
HEADROOM = 1.15  # the axis ends this far beyond the largest limit: room for its name


def record_figure(
    record: EpisodeRecord, robot: SwatterRobot | None = None, sightings: Sightings | None = None
) -> Figure:
    """The figure of ``record`` on its own Agg canvas (no pyplot, no global backend).

    Args:
        record: the episode.
        robot: the arm and swatter model the torques are computed with (default: a new one).
        sightings: what the sensor-driven planning saw and aimed at, drawn on the ball's
            height (None: nothing).
    """
    figure = Figure(figsize=FIGURE_SIZE, dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    positions, speeds, torques, tip, ball = figure.subplots(5, 1, sharex=True)
    _joints(positions, record.t, record.q, "joint position [rad]", "Joint positions")
    end = float(record.t[-1])
    _limits(positions, end, UR10.position_upper, "±{0:.2f} rad", symmetric=True)
    _joints(speeds, record.t, np.abs(record.qd), "|joint speed| [rad/s]", "Joint speeds")
    _limits(speeds, end, UR10.joint_speed, "{0:.2f} rad/s ({1:.0f}°/s)", scale=180.0 / math.pi)
    starts = record.period_starts()
    tau = (robot or SwatterRobot()).command_torques(
        record.q[starts], record.qd[starts], record.t[starts]
    )
    title = "Joint torques (inverse dynamics of the recorded motion)"
    _joints(torques, record.t[starts][1:], np.abs(tau), "|joint torque| [N m]", title)
    _limits(torques, end, UR10.joint_torque, "{0:.0f} N m")
    _tip_speed(tip, record)
    _ball_height(ball, record)
    if sightings is not None:
        touched = record.contact_index >= 0
        _sightings(ball, sightings, float(record.t[record.contact_index if touched else -1]))
    for axes in (positions, speeds, torques, tip, ball):
        mark_phases(axes, record)
        axes.set_xlim(record.t[0], max(record.t[-1], record.t[0] + record.dt))
        axes.tick_params(labelsize=8)
    ball.set_xlabel("time [s]", fontsize=9)
    if record.contact_index >= 0:
        positions.plot([], [], color=CONTACT_COLOR, linewidth=1.0, label="contact")
    figure.legend(
        *positions.get_legend_handles_labels(), loc="outside lower center", ncol=8, fontsize=8,
        frameon=False,
    )  # fmt: skip
    outcome = f"fly {_vector(record.fly)} -> basket {_vector(record.basket)}"
    figure.suptitle(f"flyswatter episode: {outcome}", fontsize=11)
    return figure


def write_figure(
    record: EpisodeRecord,
    path: str | Path,
    robot: SwatterRobot | None = None,
    sightings: Sightings | None = None,
) -> None:
    """Draw ``record`` (and its ``sightings``) and write the figure to ``path`` whole or not at all.

    The format is the suffix's (``.png``, ``.pdf``, ``.svg``, ...).

    Raises:
        RecordError: a suffix matplotlib cannot write, or a path that cannot be written.
    """
    path = Path(path)
    kind = path.suffix.lower().removeprefix(".")
    formats = FigureCanvasAgg.get_supported_filetypes()
    if kind not in formats:
        raise RecordError(
            f"cannot write a figure to {path}: its suffix is none of {', '.join(sorted(formats))}"
        )
    figure = record_figure(record, robot, sightings)
    image = io.BytesIO()
    figure.savefig(image, format=kind)
    try:
        with atomic_write(path, "wb") as stream:
            stream.write(image.getvalue())
    except OSError as exc:
        raise RecordError(f"cannot write the figure to {path}: {exc.strerror}") from exc


def _joints(axes: Axes, t: np.ndarray, values: np.ndarray, ylabel: str, title: str) -> None:
    for joint, name in enumerate(SHORT_NAMES):
        axes.plot(t, values[:, joint], linewidth=1.1, label=name)
    axes.set_ylabel(ylabel, fontsize=9)
    axes.set_title(title, fontsize=10)


def _limits(
    axes: Axes,
    end: float,
    limits: Sequence[float],
    text: str,
    scale: float = 1.0,
    symmetric: bool = False,
) -> None:
    """Dashed lines at each distinct limit (and its negative), named at ``end`` [s].

    ``text`` formats the limit (``{0}``) and the limit times ``scale`` (``{1}``:
    another unit). The axis ends a little beyond the largest limit or value, so
    that the names show.
    """
    for limit in sorted(set(limits)):
        joints = [n for n, v in zip(SHORT_NAMES, limits, strict=True) if v == limit]
        label = f"limit {text.format(limit, limit * scale)}: {', '.join(joints)}"
        for value in (limit, -limit) if symmetric else (limit,):
            axes.axhline(value, **LIMIT_STYLE)
        axes.annotate(
            label, (end, limit), xytext=(-2, 2), textcoords="offset points", ha="right", fontsize=7
        )
    low, high = axes.get_ylim()
    top = HEADROOM * max(high, max(limits))
    axes.set_ylim(-top if symmetric else min(low, 0.0), top)


def _tip_speed(axes: Axes, record: EpisodeRecord) -> None:
    axes.plot(record.t, np.linalg.norm(record.tip_vel, axis=1), color="#6a4c93", label="tip")
    if record.contact_index >= 0:
        i = record.contact_index
        launch = float(np.linalg.norm(record.ball_vel[i]))
        axes.plot(record.t[i], launch, "o", color=CONTACT_COLOR, label="ball launch speed")
    axes.set_ylabel("speed [m/s]", fontsize=9)
    axes.set_title("Swatter tip speed", fontsize=10)
    axes.legend(fontsize=7, loc="upper right", frameon=False)


def _ball_height(axes: Axes, record: EpisodeRecord) -> None:
    axes.plot(record.t, record.ball_pos[:, 2], color=BALL_COLOR, label="ball centre")
    axes.axhline(record.ball_radius, **LIMIT_STYLE, label="landed (z = ball radius)")
    axes.set_ylim(bottom=0.0)
    axes.set_ylabel("height [m]", fontsize=9)
    axes.set_title("Ball height", fontsize=10)
    axes.legend(fontsize=7, loc="upper right", frameon=False)


def _sightings(axes: Axes, sightings: Sightings, until: float) -> None:
    """The observations, each proven call's aim and the committed one's bound: heights.

    The observations measured by ``until`` [s] (the first touch, or the record's end).
    """
    seen = sightings.observations
    seen = seen._replace(**{name: getattr(seen, name)[seen.measured_at <= until]
                            for name in seen._fields})  # fmt: skip
    axes.plot(seen.measured_at, seen.position[:, 2], ".", markersize=2.0, color=OBSERVED_COLOR,
              label="observed (when measured)")  # fmt: skip
    aims = [(call.contact_time, call.aim[2]) for call in sightings.calls
            if call.aim is not None and call.contact_time is not None]  # fmt: skip
    if aims:
        times, heights = zip(*aims, strict=True)
        axes.plot(times, heights, "x", markersize=4.0, color=AIM_COLOR, label="aims")
    last = sightings.committed
    if last is not None and last.aim is not None and last.contact_time is not None:
        axes.errorbar(last.contact_time, last.aim[2], yerr=last.bound, fmt="o", markersize=4.0,
                      color=AIM_COLOR, capsize=3.0, label="committed aim ± bound")  # fmt: skip
    axes.legend(fontsize=7, loc="upper right", frameon=False)


def _vector(values) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in values) + ")"
