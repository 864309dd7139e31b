"""Success curves of flies planned from the sensor: in the basket over interceptable, by fly
speed and sensor noise.

    python bench/moving_fly_curves.py [--motion constant] [--speeds 0.1,0.3,1,2]
        [--noise-mm 1,3,10] [--n 10] [--seed 0] [--physics kinematic]
        [--out moving_fly_curves.csv] [--png moving_fly_curves.png]

Each cell of the grid (a fly speed [m/s] by a sensor noise sigma [mm]) flies ``--n``
flies of :func:`moving_flies.flies` of ``--motion`` (``constant``: the same starts and
headings in every cell, drawn from ``--seed``, at the cell's speed; ``levy``: the same
starts and flights' seeds, at the cell's speed), each seen by the default sensor with the
cell's noise (the i-th fly's sensor seeded by ``--seed`` + i) and planned from its
observations (:mod:`flyswatter.planning.precise.replanning`), then run against its true
path in ``--physics``. A fly counts as interceptable when the perfect-information
reference accepts it (``interceptable`` on the result), and as a success when it lands in
the basket; the cell's success rate is successes over interceptable flies (none when no
fly of the cell is interceptable). The table is printed, the cells are written to
``--out`` (CSV) and the curves -- success against speed, one per noise -- to ``--png``,
each file whole or not at all.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path
from typing import NoReturn

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flyswatter.atomic import atomic_write
from flyswatter.flight.sensor import Sensor
from flyswatter.simulation.system import System
from moving_flies import flies  # this folder's: the same constant flies

COLUMNS = ("speed", "noise_mm", "flies", "interceptable", "planned", "in_basket", "success")
FIGURE_DPI = 120


def _numbers(text: str, name: str, positive: bool) -> list[float]:
    """A comma-separated list of numbers (positive, or at least zero), else exit 2."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        _refuse(f"--{name} {text!r}: give numbers separated by commas")
    if not values or any(not (v > 0 if positive else v >= 0) for v in values):
        _refuse(f"--{name} {text!r}: every value must be {'> 0' if positive else '>= 0'}")
    return values


def _refuse(message: str) -> NoReturn:
    print(f"moving_fly_curves.py: {message}", file=sys.stderr)
    raise SystemExit(2)


def cell(
    planner, physics: str, speed: float, noise: float, n: int, seed: int, motion: str = "constant"
) -> dict:
    """One cell of the grid: its counts and success rate (see the module)."""
    counts = {"flies": 0, "interceptable": 0, "planned": 0, "in_basket": 0}
    sensor = Sensor(noise=noise)
    scenarios = (
        flies(n, 0, speed, seed) if motion == "constant" else flies(0, 0, speed, seed, levy=n,
                                                                     levy_speed=speed)
    )  # fmt: skip
    for i, scenario in enumerate(scenarios):
        system = System(physics=physics, planner=planner, sensor=sensor, sensor_seed=seed + i)
        planned = system.plan(scenario)
        counts["flies"] += 1
        if not planned.reference:
            continue
        counts["interceptable"] += 1
        if planned.plan is None:
            continue
        counts["planned"] += 1
        result = system.run(scenario, planned, record=False)
        counts["in_basket"] += int(result.in_basket)
    ok = counts["interceptable"]
    success = counts["in_basket"] / ok if ok else None
    return {"speed": speed, "noise_mm": 1e3 * noise, **counts, "success": success}


def write_csv(rows: list[dict], path: Path) -> None:
    """The cells as CSV, written whole or not at all (an empty ``success``: none interceptable)."""
    text = io.StringIO()
    writer = csv.DictWriter(text, COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        success = "" if row["success"] is None else f"{row['success']:.4f}"
        writer.writerow({**row, "success": success})
    with atomic_write(path, "w", encoding="utf-8", newline="") as stream:
        stream.write(text.getvalue())


def write_png(rows: list[dict], path: Path, physics: str, n: int, motion: str = "constant") -> None:
    """Success against fly speed, one curve per sensor noise, as a PNG (Agg, no pyplot)."""
    figure = Figure(figsize=(6.4, 4.2))
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for noise in sorted({row["noise_mm"] for row in rows}):
        cells = [row for row in rows if row["noise_mm"] == noise and row["success"] is not None]
        axes.plot([row["speed"] for row in cells], [100 * row["success"] for row in cells],
                  marker="o", label=f"noise {noise:g} mm")  # fmt: skip
    axes.set_xscale("log")
    axes.set_xlabel("fly speed [m/s]")
    axes.set_ylabel("in the basket / interceptable [%]")
    axes.set_ylim(-5, 105)
    axes.set_title(f"{motion} flies planned from the sensor ({physics}, {n} a cell)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend()
    figure.tight_layout()
    image = io.BytesIO()
    figure.savefig(image, format="png", dpi=FIGURE_DPI)
    with atomic_write(path, "wb") as stream:
        stream.write(image.getvalue())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--motion", default="constant", choices=("constant", "levy"))
    parser.add_argument("--speeds", default="0.1,0.3,1,2", help="fly speeds [m/s]")
    parser.add_argument("--noise-mm", default="1,3,10", help="sensor noise sigmas [mm]")
    parser.add_argument("--n", type=int, default=10, help="flies a cell")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--physics", default="kinematic", choices=("kinematic", "mujoco"))
    parser.add_argument("--out", default="moving_fly_curves.csv")
    parser.add_argument("--png", default="moving_fly_curves.png")
    args = parser.parse_args()
    speeds = _numbers(args.speeds, "speeds", positive=True)
    noises = [1e-3 * v for v in _numbers(args.noise_mm, "noise-mm", positive=False)]
    if args.n < 1:
        _refuse(f"--n {args.n}: at least one fly a cell")
    for option in ("out", "png"):
        folder = Path(getattr(args, option)).parent
        if not folder.is_dir():
            _refuse(f"--{option} {getattr(args, option)}: the folder {folder} does not exist")
    planner = System("precise", args.physics).planner
    rows = []
    print("| speed m/s | noise mm | flies | interceptable | planned from the sensor "
          "| in the basket | success |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for speed in speeds:
        for noise in noises:
            row = cell(planner, args.physics, speed, noise, args.n, args.seed, args.motion)
            rows.append(row)
            success = "-" if row["success"] is None else f"{100 * row['success']:.0f} %"
            print(f"| {speed:g} | {row['noise_mm']:g} | {row['flies']} | {row['interceptable']} "
                  f"| {row['planned']} | {row['in_basket']} | {success} |", flush=True)  # fmt: skip
    write_csv(rows, Path(args.out))
    write_png(rows, Path(args.png), args.physics, args.n, args.motion)
    print(f"cells -> {args.out}, curves -> {args.png}", file=sys.stderr)


if __name__ == "__main__":
    main()
