"""Stream a swing to a UR10 with ur-rtde's servoJ, from `flyswatter swat ... --urscript`'s CSV.

    python examples/rtde_replay.py SWING.csv --robot 192.168.1.10 [--speed-scale 0.2]
    python examples/rtde_replay.py SWING.csv --dry-run

The CSV holds (t, q1..q6, qd1..qd6) at a controller's rate (500 Hz e-Series,
125 Hz CB3). The script connects at that rate (ur-rtde's waitPeriod sleeps one
period of the interface's frequency), moves the arm slowly to the first pose
(moveJ), then sends one servoJ a period, paced by initPeriod / waitPeriod, and
stops the servo. ``--speed-scale`` below 1 stretches time: the same path,
resampled at the same rate along the slower clock, the way to try a swing on
a real arm first. ``--dry-run`` checks the file (rate, joint limits, speeds
between targets) without a robot or ur-rtde.

Not tested against a robot here: see the documentation's "Exports" page.
"""

from __future__ import annotations

import argparse
import csv
import sys

import numpy as np

LOOKAHEAD_TIME = 0.03  # [s], as the URScript program (flyswatter.export.urscript)
SERVO_GAIN = 1000
UR10_SPEED = np.radians([120.0, 120.0, 180.0, 180.0, 180.0, 180.0])  # [rad/s]
UR10_POSITION = np.array([2, 2, 1, 2, 2, 2]) * np.pi  # [rad], +-: the elbow's range is +-pi


def read(path: str) -> tuple[np.ndarray, np.ndarray]:
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    t = np.array([float(r["t"]) for r in rows])
    q = np.array([[float(r[f"q{i}"]) for i in range(1, 7)] for r in rows])
    return t, q


def check(t: np.ndarray, q: np.ndarray, scale: float) -> str:
    if len(t) < 2:
        raise SystemExit("rtde_replay: the file holds fewer than two targets")
    period = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), period, atol=1e-6):
        raise SystemExit(f"rtde_replay: the targets are not evenly spaced ({period * 1e3:g} ms)")
    if np.any(np.abs(q) > UR10_POSITION):
        raise SystemExit("rtde_replay: a target is outside a joint's range")
    speed = (np.abs(np.diff(q, axis=0)) / (period / scale) / UR10_SPEED).max()
    if speed > 1.0:
        raise SystemExit(f"rtde_replay: the targets need {speed:.0%} of a joint's speed limit")
    return (
        f"{len(t)} targets every {period * 1e3:g} ms ({1 / period:.0f} Hz), "
        f"{t[-1] / scale:.3f} s at speed scale {scale:g}, peak {speed:.0%} of a joint's limit"
    )


def slowed(t: np.ndarray, q: np.ndarray, scale: float) -> np.ndarray:
    """The targets at the same period along a clock ``scale`` times slower (linear)."""
    if scale == 1.0:
        return q
    period = float(np.median(np.diff(t)))
    times = np.arange(0.0, t[-1] / scale + 0.5 * period, period) * scale
    return np.stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])], axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("--robot", help="the robot's IP address")
    parser.add_argument("--speed-scale", type=float, default=1.0)
    parser.add_argument("--dry-run", action="store_true")
    args = parser.parse_args()
    if not 0.0 < args.speed_scale <= 1.0:
        raise SystemExit("rtde_replay: --speed-scale must be in (0, 1]")
    t, q = read(args.csv)
    print(check(t, q, args.speed_scale))
    if args.dry_run:
        return
    if args.robot is None:
        raise SystemExit("rtde_replay: give --robot IP (or --dry-run)")
    import rtde_control  # the ur-rtde package

    period = float(np.median(np.diff(t)))
    slow = slowed(t, q, args.speed_scale)
    robot = rtde_control.RTDEControlInterface(args.robot, 1.0 / period)  # the CSV's rate
    try:
        robot.moveJ(q[0].tolist(), 0.5, 0.5)
        for target in slow:
            start = robot.initPeriod()
            robot.servoJ(target.tolist(), 0.0, 0.0, period, LOOKAHEAD_TIME, SERVO_GAIN)
            robot.waitPeriod(start)
        robot.servoStop()
    finally:
        robot.stopScript()


if __name__ == "__main__":
    sys.exit(main())
