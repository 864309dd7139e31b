"""How long a levy fly flies straight: the share of instants it keeps its line for a while.

    python bench/levy_straight.py [--flies 200] [--instants 50] [--speeds 0.3,1,2]
        [--windows 0.2,0.3,0.5]

A plan made on a straight-line prediction meets the fly only if it still flies that line
at contact. For each speed, ``--flies`` levy flies (:class:`~flyswatter.flight.levy.
LevyFlight`, seeds 0, 1, ..., starting at the centre of the default volume) are drawn,
and at ``--instants`` random instants of each (0.5-4 s into its flight) it is asked
whether the fly is on a straight segment that lasts at least the window from then: the
share over all instants, per speed and window. A window is the time from the last plan
to contact: the arm's motion, at least, when it cannot be replanned once it moves.
"""

from __future__ import annotations

import argparse

import numpy as np

from flyswatter.flight.base import DEFAULT_VOLUME
from flyswatter.flight.levy import LevyFlight

FLIGHT = 6.0  # [s]: the drawn span of each flight, past the last instant and window


def straight_share(speed: float, window: float, flies: int, instants: int) -> float:
    """The share of instants from which a levy fly at ``speed`` flies straight ``window`` s."""
    centre = (np.asarray(DEFAULT_VOLUME.low) + np.asarray(DEFAULT_VOLUME.high)) / 2
    kept = 0
    for seed in range(flies):
        history = LevyFlight(centre, speed, seed=seed).history(FLIGHT)
        ends = history.segment_start + history.length / speed
        for t in np.random.default_rng(seed).uniform(0.5, 4.0, instants):
            kept += bool(np.any((history.segment_start <= t) & (t + window <= ends)))
    return kept / (flies * instants)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flies", type=int, default=200)
    parser.add_argument("--instants", type=int, default=50)
    parser.add_argument("--speeds", default="0.3,1,2")
    parser.add_argument("--windows", default="0.2,0.3,0.5")
    args = parser.parse_args()
    windows = [float(w) for w in args.windows.split(",")]
    print("| speed [m/s] | " + " | ".join(f"straight for {w:g} s" for w in windows) + " |")
    print("| --- |" + " --- |" * len(windows))
    for speed in (float(v) for v in args.speeds.split(",")):
        shares = [straight_share(speed, w, args.flies, args.instants) for w in windows]
        print(f"| {speed:g} | " + " | ".join(f"{100 * s:.1f} %" for s in shares) + " |")


if __name__ == "__main__":
    main()
