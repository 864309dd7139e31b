"""Where in the workspace does it work? Flies drawn or gridded over the arm's reach.

:func:`sweep_scenarios` places flies in the cylinder around the base axis
that holds everything the swatter can reach -- the sphere of radius
:data:`REACH` about the shoulder (no point of the plate is farther from it,
:data:`flyswatter.model.geometry.SWATTER_LENGTH`, and the ball's centre sits
:data:`~flyswatter.model.geometry.CONTACT_OFFSET` in front of the plate) -- and a
margin beyond, so that the maps show where the reach ends. Baskets: one for
every fly (the report's (2, -2, 0) by default) or drawn on a ring.

:func:`run_sweep` runs them on an executor into a folder: ``sweep.csv`` (the
batch columns, :data:`flyswatter.evaluation.runs.ROW_COLUMNS`), the maps of
:mod:`flyswatter.evaluation.maps` and ``summary.txt``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flyswatter.atomic import atomic_write
from flyswatter.config import WORLD
from flyswatter.errors import InvalidScenarioError
from flyswatter.evaluation.executors import Executor
from flyswatter.evaluation.runs import RowWriter, run_rows
from flyswatter.evaluation.sweep_summary import MAP_FILES, summary
from flyswatter.model.geometry import BALL_REACH, SHOULDER
from flyswatter.model.scenario import (
    MIN_BASKET_DISTANCE,
    ImpactModel,
    Scenario,
    basket_clear_of_base,
)
from flyswatter.simulation.registry import DEFAULT_PHYSICS

SHOULDER_HEIGHT = float(SHOULDER[2])  # [m], the shoulder_lift axis above the base
REACH = BALL_REACH  # [m] about the shoulder: the farthest ball centre
DEFAULT_BASKET = (2.0, -2.0, 0.0)  # the report's
REACH_MARGIN = 1.08  # flies are placed out to this times the reach


@dataclass(frozen=True)
class Workspace:
    """The cylinder the flies are placed in.

    Attributes:
        radius: largest horizontal distance from the base axis [m].
        bottom, top: heights [m] (the lowest a ball's centre can rest, and
            above the reach).
    """

    radius: float = REACH_MARGIN * REACH
    bottom: float = WORLD.ball_radius
    top: float = SHOULDER_HEIGHT + REACH_MARGIN * REACH

    def contains(self, fly: Sequence[float]) -> bool:
        """Whether ``fly`` is inside and a valid fly (outside the base sphere)."""
        return (
            math.hypot(fly[0], fly[1]) <= self.radius
            and self.bottom <= fly[2] <= self.top
            and math.dist(fly, (0.0, 0.0, 0.0)) >= WORLD.base_radius + WORLD.ball_radius
        )


def sweep_scenarios(
    n: int,
    seed: int = 0,
    *,
    grid: bool = False,
    basket: Sequence[float] | None = DEFAULT_BASKET,
    basket_ring: tuple[float, float] | None = None,
    gravity: float = WORLD.default_gravity,
    impact: ImpactModel | None = None,
    workspace: Workspace | None = None,
) -> list[dict]:
    """Scenario specs over the workspace: ``n`` drawn flies, or a grid of about ``n``.

    Drawn: uniform in the cylinder's volume (radius as sqrt of a uniform),
    each from its own generator (``seed``, index), so a scenario does not
    depend on how many are drawn. Grid: a cubic lattice whose spacing gives
    about ``n`` points inside (the count is the lattice's, not exactly n).

    Args:
        n: the number of flies (>= 1).
        seed: the draws' seed.
        grid: a lattice instead of draws.
        basket: the basket of every scenario (ignored with ``basket_ring``).
        basket_ring: (min, max) [m]: a basket for each fly, on the ground at a
            uniform distance from the base axis and any azimuth (clipped to
            where a basket clears the base).
        gravity: every scenario's [m/s^2].
        impact: every scenario's impact model (default transfer).
        workspace: the cylinder (default :class:`Workspace`).

    Raises:
        InvalidScenarioError: n < 1, a bad basket or ring.
    """
    if n < 1:
        raise InvalidScenarioError(f"--n {n}: must be >= 1")
    space = workspace or Workspace()
    impact = impact or ImpactModel()
    if basket_ring is not None:
        low, high = basket_ring
        if not 0.0 <= low <= high or high <= MIN_BASKET_DISTANCE:
            raise InvalidScenarioError(
                f"basket ring {low:g}..{high:g} m: need 0 <= min <= max and max beyond "
                f"{MIN_BASKET_DISTANCE:g} m (the base and the basket's radius)"
            )
        basket_ring = (max(low, MIN_BASKET_DISTANCE), high)  # clear of the base
        x, y, z = high, 0.0, 0.0
    else:
        x, y, z = (float(v) for v in (basket or DEFAULT_BASKET))
    Scenario((space.radius, 0.0, 1.0), (x, y, z), gravity, impact)  # the rules, once
    flies = _lattice(n, space) if grid else [_drawn_fly(seed, i, space) for i in range(n)]
    specs = []
    for index, fly in enumerate(flies):
        if basket_ring is None:
            where = tuple(float(v) for v in (basket or DEFAULT_BASKET))
        else:
            where = _drawn_basket(seed, index, basket_ring)
        specs.append({"fly": fly, "basket": where, "gravity": gravity, "impact": impact})
    return specs


def _drawn_fly(seed: int, index: int, space: Workspace) -> tuple[float, float, float]:
    rng = np.random.default_rng([seed, index, 0])
    while True:
        r = space.radius * math.sqrt(rng.uniform())
        a = rng.uniform(-math.pi, math.pi)
        fly = (r * math.cos(a), r * math.sin(a), float(rng.uniform(space.bottom, space.top)))
        if space.contains(fly):
            return fly


def _drawn_basket(seed: int, index: int, ring: tuple[float, float]) -> tuple[float, float, float]:
    rng = np.random.default_rng([seed, index, 1])
    while True:
        d = rng.uniform(*ring)
        a = rng.uniform(-math.pi, math.pi)
        basket = (d * math.cos(a), d * math.sin(a), 0.0)
        if basket_clear_of_base(basket):
            return basket


def _lattice(n: int, space: Workspace) -> list[tuple[float, float, float]]:
    """A cubic lattice in the cylinder with about n points (the spacing from its volume)."""
    height = space.top - space.bottom
    volume = math.pi * space.radius**2 * height
    step = (volume / n) ** (1.0 / 3.0)
    axis = np.arange(-space.radius + step / 2, space.radius, step)
    heights = np.arange(space.bottom + step / 2, space.top, step)
    if len(heights) == 0:
        heights = np.array([space.bottom + height / 2])
    points = [
        (float(x), float(y), float(z))
        for z in heights
        for y in axis
        for x in axis
        if space.contains((x, y, z))
    ]
    return points or [(space.radius / 2, 0.0, space.bottom + height / 2)]


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` wrote and measured.

    Attributes:
        rows: every scenario's row, in input order.
        csv: the rows' CSV; maps: the PNG maps; summary: the text summary's file.
        wall_s: the run's wall time [s] (episodes only, not the maps).
        executor, jobs: where it ran.
    """

    rows: list[dict]
    csv: Path
    maps: list[Path]
    summary: Path
    wall_s: float
    executor: str
    jobs: int


def run_sweep(
    specs: Sequence[dict],
    out: str | Path,
    mode: str,
    physics: str = DEFAULT_PHYSICS,
    executor: Executor | None = None,
    progress: bool = False,
    title: str = "",
    basket: Sequence[float] | None = None,
    maps: bool = True,
) -> SweepResult:
    """Run a sweep into the folder ``out``: sweep.csv, top.png, side.png, summary.txt.

    The CSV grows a row at a time as episodes finish (an interrupted sweep
    keeps them) and is put in input order at the end.
    """
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidScenarioError(f"cannot create {out}: {exc.strerror}") from exc
    writer = RowWriter(folder / "sweep.csv")
    started = time.perf_counter()
    finished = False
    try:
        rows = run_rows(specs, mode, physics, executor, writer, progress)
        finished = True
    finally:
        writer.close(in_order=finished)
    wall = time.perf_counter() - started
    written: list[Path] = []
    if maps:
        from flyswatter.evaluation.maps import write_maps  # matplotlib: the viewer extra

        written = write_maps(rows, folder, basket=basket, title=title)
    else:  # no maps of an earlier sweep beside these rows
        for name in MAP_FILES:
            (folder / name).unlink(missing_ok=True)
    summary_path = folder / "summary.txt"
    with atomic_write(summary_path, "w", encoding="utf-8") as stream:
        stream.write(summary(rows) + "\n")
    jobs = executor.jobs if executor is not None else 1
    name = executor.name if executor is not None else "local"
    return SweepResult(rows, folder / "sweep.csv", written, summary_path, wall, name, jobs)
