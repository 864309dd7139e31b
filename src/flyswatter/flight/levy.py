"""A fly's own flight: straight segments broken by saccades, inside a volume.

Flies do not wander smoothly. A fruit fly in free flight flies straight and changes
its heading in brief, stereotyped body saccades: turns of about 90 deg that take about
a tenth of a second (Bender and Dickinson 2006, J. Exp. Biol. 209: 3170-3182), and the
lengths of its straight segments follow an inverse-square, Levy-like law (Reynolds and
Frye 2007, PLoS ONE 2: e354). Larger flies fly faster: blowflies cruise at 1.2-2.3 m/s
(Bomphrey et al. 2009, J. Exp. Biol. 212: 3481-3489). :class:`LevyFlight` is that
flight, as a path an interception can be tested on:

* a **segment** is straight at the fly's constant speed; its length is drawn from the
  inverse-square law p(l) ~ l^-2, truncated to [``SEGMENT_RANGE``] (a fly in a room
  cannot fly a kilometre straight);
* a **saccade** turns the heading by an angle drawn uniformly from 90 +- 30 deg, in
  a time drawn uniformly from 70-130 ms, at the same speed: an arc of a circle at a
  constant turn rate (the direction of the turn, its plane about the heading, is drawn
  too);
* the fly keeps to a **volume** (:class:`~flyswatter.flight.base.Volume`). Every
  segment ends inside the volume shrunk by ``margin``, the longest saccade's path
  (cut where it would leave it; lengthened to where it enters it if it starts
  outside), and no point of a saccade is farther from its start than its path's
  length, so a saccade from there stays inside the volume whatever its plane. The
  plane is drawn among those whose new heading leads back into the shrunk volume;
  if none does (a fly heading straight at a wall, after turns of little more than
  60 deg), the turn whose heading points most towards the shrunk volume's centre is
  taken and followed at once by the next saccade. Every arc is also checked exactly
  (the circle's extremes per axis) to lie inside the volume, and segments are
  straight between points of the volume, which is convex: the whole flight is
  inside it, and so above the ground.

So a drawn segment length is the law's; a flown one is that length, or another where
the volume's walls decide it (:meth:`LevyFlight.history` gives both); and near the
walls the turns are those that lead back in, which favours the sharper ones for a fast
fly in a small volume. The flight is built piece by piece, as far as it is asked for,
from one seeded generator: the same seed gives the same flight whatever times are asked
in whatever order.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from flyswatter.errors import FlyswatterError, InvalidScenarioError
from flyswatter.flight.base import (
    DEFAULT_VOLUME,
    FlyMotion,
    Volume,
    check_positive,
    check_start,
    check_times,
)

SPEED_TIERS = (0.3, 1.0, 2.0)  # [m/s]: a slow fly, a fruit fly's pace, a blowfly's cruise
DEFAULT_LEVY_SPEED = 1.0  # [m/s]
TURN_RANGE = (math.radians(60.0), math.radians(120.0))  # [rad]: 90 deg +- 30 deg
TURN_DURATION_RANGE = (0.07, 0.13)  # [s]: a saccade's 70-130 ms
SEGMENT_RANGE = (0.1, 2.0)  # [m]: the inverse-square law's truncation
PLANES_PER_TURN = 12  # the turn planes tried about the heading, at a random phase
TURN_DRAWS = 8  # the draws of (angle, duration) tried before a saccade is given up
CHORD_TOLERANCE = 1e-3  # [m]: a saccade's chords keep the fly within this of them
# [m]: added to each chord's bound, for the rounding of the arc's and the chord's points
CHORD_ROUNDING = 1e-9


class PathPiece(NamedTuple):
    """A straight piece of a flight, flown at constant velocity, and how far the fly is from it.

    Attributes:
        start: the piece's first instant [s].
        end: its last instant [s].
        position: where the piece is at ``start`` [m, world].
        velocity: its constant velocity [m/s, world].
        bound: the fly's largest distance from the piece's point at the same instant,
            over [start, end] [m]: 0 on a segment (the piece is the fly's own path).
    """

    start: float
    end: float
    position: np.ndarray
    velocity: np.ndarray
    bound: float


class LevyHistory(NamedTuple):
    """The pieces of a levy flight up to some time.

    Attributes:
        drawn_length: each segment's length as drawn from the law [m].
        length: each segment's flown length [m]: the drawn one, unless the shrunk
            volume's walls cut it short or (from a start outside it) lengthen it.
        segment_start: each segment's start time [s].
        turn_angle: each saccade's turn [rad].
        turn_duration: each saccade's duration [s].
        turn_start: each saccade's start time [s].
    """

    drawn_length: np.ndarray
    length: np.ndarray
    segment_start: np.ndarray
    turn_angle: np.ndarray
    turn_duration: np.ndarray
    turn_start: np.ndarray


def segment_length_cdf(length: np.ndarray) -> np.ndarray:
    """The inverse-square law's CDF on ``SEGMENT_RANGE``: (1/a - 1/l) / (1/a - 1/b)."""
    a, b = SEGMENT_RANGE
    l = np.clip(np.asarray(length, dtype=float), a, b)  # noqa: E741 (the law's l)
    return (1.0 / a - 1.0 / l) / (1.0 / a - 1.0 / b)


def _arc_bounds(p: np.ndarray, d: np.ndarray, e: np.ndarray, r: float, angle: float):
    """(lowest, highest) point of the arc p + r (sin f d + (1 - cos f) e), f in [0, angle].

    Per coordinate the arc is c + A cos(f - f0), with c = p + r e: its extremes are
    c +- A where f0 (or f0 + pi) falls inside the arc, else at the arc's ends.
    """
    centre = p + r * e
    amplitude = r * np.hypot(d, e)
    phase = np.arctan2(d, -e)  # r (d sin f - e cos f) = A cos(f - phase)
    ends = np.stack([p, p + r * (math.sin(angle) * d + (1.0 - math.cos(angle)) * e)])
    top_inside = np.mod(phase, 2 * math.pi) <= angle
    bottom_inside = np.mod(phase + math.pi, 2 * math.pi) <= angle
    high = np.where(top_inside, centre + amplitude, ends.max(axis=0))
    low = np.where(bottom_inside, centre - amplitude, ends.min(axis=0))
    return low, high


def _span(
    q: np.ndarray, direction: np.ndarray, low: np.ndarray, high: np.ndarray
) -> tuple[float, float] | None:
    """(enter, leave) [m]: where the ray q + s direction (s >= 0) is inside a box.

    The box is [low, high]; ``None`` if the ray never is inside it.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (low - q) / direction
        b = (high - q) / direction
    parallel = direction == 0.0
    if np.any(parallel & ((q < low) | (q > high))):
        return None
    enter = max(0.0, float(np.where(parallel, -math.inf, np.minimum(a, b)).max()))
    leave = float(np.where(parallel, math.inf, np.maximum(a, b)).min())
    return (enter, leave) if leave >= enter else None


class LevyFlight(FlyMotion):
    """A fly's flight: segments of inverse-square lengths and saccades, inside a volume.

    Args:
        start: the fly's position at t = 0 [m, world], inside ``volume``.
        speed: its speed [m/s], the same on segments and saccades (a tier of
            :data:`SPEED_TIERS`, or any positive speed the volume has room for).
        seed: the flight's seed.
        volume: the box the fly keeps to; each side must be longer than four times
            the longest saccade's path (``speed`` times the longest duration), so that
            the shrunk volume where segments end is at least two of them across.

    Raises:
        InvalidScenarioError: a speed that is not positive and finite, a start outside
            the volume, or a volume too small for the speed.
    """

    kind = "levy"

    def __init__(
        self, start: np.ndarray, speed: float, *, seed: int = 0, volume: Volume = DEFAULT_VOLUME
    ) -> None:
        self.start = check_start(start)
        self.speed = check_positive("levy fly speed", speed, unit="m/s")
        self.volume = volume
        if not volume.contains(self.start):
            raise InvalidScenarioError(
                f"levy fly starts at {self.start.tolist()}, outside its volume "
                f"{list(volume.low)} to {list(volume.high)} [m]"
            )
        # [m]: the longest saccade's path, so no point of any saccade is farther from its
        # start: one that starts in the shrunk volume stays in the volume
        self.margin = self.speed * TURN_DURATION_RANGE[1]
        if np.any(volume.sides <= 4.0 * self.margin):
            raise InvalidScenarioError(
                f"a levy fly at {self.speed:g} m/s needs a volume with sides over "
                f"{4.0 * self.margin:.3g} m (four of its longest saccades); got "
                f"{volume.sides.tolist()}"
            )
        self._low, self._high = np.asarray(volume.low), np.asarray(volume.high)
        self._inner = (self._low + self.margin, self._high - self.margin)
        self._rng = np.random.default_rng(seed)
        self._position, self._heading = self.start, self._first_heading()
        self._end = 0.0  # [s]: the time the pieces built so far reach
        # each piece: start time, start point, heading, turn direction, turn rate
        # [rad/s] (0 on a segment), radius [m] (0 on a segment)
        self._pieces: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, float, float]] = []
        self._segments: list[tuple[float, float, float]] = []  # (start, drawn, flown)
        self._turns: list[tuple[float, float, float]] = []  # (start, angle, duration)
        self._arrays: tuple[np.ndarray, ...] | None = None
        self._segment(self._heading)

    def _first_heading(self) -> np.ndarray:
        """A random heading (uniform on the sphere) that leads into the shrunk volume.

        From a start inside the shrunk volume any heading does; from one near a wall,
        headings are drawn until one leads in, or else the one to the shrunk volume's
        centre is taken.
        """
        for _ in range(TURN_DRAWS * PLANES_PER_TURN):
            heading = self._rng.normal(size=3)
            heading /= np.linalg.norm(heading)
            if _span(self.start, heading, *self._inner) is not None:
                return heading
        towards = 0.5 * (self._inner[0] + self._inner[1]) - self.start
        return towards / np.linalg.norm(towards)

    def _segment(self, heading: np.ndarray) -> None:
        """A straight segment from the current point: the law's length, within the room.

        It ends inside the shrunk volume: no later than where it would leave it, and, if
        it starts outside (at the start, or after a saccade near a wall), no sooner
        than where it enters it.
        """
        a, b = SEGMENT_RANGE
        drawn = 1.0 / (1.0 / a - self._rng.uniform() * (1.0 / a - 1.0 / b))
        span = _span(self._position, heading, *self._inner)
        length = 0.0 if span is None else min(max(drawn, span[0]), span[1])
        self._segments.append((self._end, drawn, length))
        zero = np.zeros(3)
        self._pieces.append((self._end, self._position, heading, zero, 0.0, 0.0))
        self._position = self._position + length * heading
        self._end += length / self.speed

    def _saccade(self) -> np.ndarray:
        """A saccade from the current point and heading; returns the new heading.

        Raises:
            FlyswatterError: no turn of the stated angles and durations fits in the
                volume from here (every turn does from a segment's end, by the
                margin; only a turn that follows a turn at once is at risk).
        """
        p, d = self._position, self._heading
        helper = np.eye(3)[int(np.argmin(np.abs(d)))]
        u = np.cross(d, helper)
        u /= np.linalg.norm(u)
        w = np.cross(d, u)
        centre = 0.5 * (self._inner[0] + self._inner[1])
        fallback: tuple[float, tuple] | None = None  # the most inward-heading turn that fits
        for _ in range(TURN_DRAWS):
            angle = self._rng.uniform(*TURN_RANGE)
            duration = self._rng.uniform(*TURN_DURATION_RANGE)
            phase = self._rng.uniform(0.0, 2.0 * math.pi)
            order = self._rng.permutation(PLANES_PER_TURN)
            rate = angle / duration
            r = self.speed / rate
            for j in order:
                psi = phase + 2.0 * math.pi * j / PLANES_PER_TURN
                e = math.cos(psi) * u + math.sin(psi) * w
                low, high = _arc_bounds(p, d, e, r, angle)
                if np.any(low < self._low) or np.any(high > self._high):
                    continue
                heading = math.cos(angle) * d + math.sin(angle) * e
                q = p + r * (math.sin(angle) * d + (1.0 - math.cos(angle)) * e)
                turn = (angle, duration, e, rate, r, q, heading)
                if _span(q, heading, *self._inner) is not None:
                    return self._commit(turn)
                inward = float(heading @ (centre - q))
                if fallback is None or inward > fallback[0]:
                    fallback = (inward, turn)
        if fallback is None:
            raise FlyswatterError(
                f"levy fly at {p.tolist()} m has no saccade that stays in its volume"
            )
        return self._commit(fallback[1])

    def _commit(self, turn: tuple) -> np.ndarray:
        angle, duration, e, rate, r, q, heading = turn
        self._turns.append((self._end, angle, duration))
        self._pieces.append((self._end, self._position, self._heading, e, rate, r))
        self._position, self._heading = q, heading / np.linalg.norm(heading)
        self._end += duration
        return self._heading

    def _extend(self, until: float) -> None:
        """Build saccades and segments until the flight reaches time ``until`` [s]."""
        while self._end <= until:
            self._segment(self._saccade())
            self._arrays = None

    def _table(self) -> tuple[np.ndarray, ...]:
        if self._arrays is None:
            start, point, heading, e, rate, radius = zip(*self._pieces, strict=True)
            self._arrays = (
                np.array(start), np.stack(point), np.stack(heading), np.stack(e),
                np.array(rate), np.array(radius),
            )  # fmt: skip
        return self._arrays

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], velocity [m/s]) at time(s) ``t``.

        Along a segment, or on a saccade's arc p + r (sin f d + (1 - cos f) e) at
        f = rate (t - start).
        """
        times = check_times(t)
        if times.size:
            self._extend(float(times.max()))
        start, point, heading, e, rate, radius = self._table()
        index = np.searchsorted(start, times, side="right") - 1
        tau = (times - start[index])[..., None]
        f = rate[index][..., None] * tau
        turning = radius[index][..., None] > 0.0
        r = radius[index][..., None]
        d, n = heading[index], e[index]
        arc = point[index] + r * (np.sin(f) * d + (1.0 - np.cos(f)) * n)
        position = np.where(turning, arc, point[index] + self.speed * tau * d)
        velocity = self.speed * np.where(turning, np.cos(f) * d + np.sin(f) * n, d)
        return position, velocity

    def speed_bound(self, t: float, dt: float) -> float:
        """The fly's speed: the same on its segments and its saccades."""
        return self.speed

    def on_segment(self, t: float, lead: float = 0.0) -> float:
        """The earliest instant from ``t`` [s] on when the fly has flown straight for ``lead`` [s].

        ``t`` itself if the fly has been on one segment over [t - lead, t]; otherwise
        ``lead`` after the start of the next segment long enough for it (a saccade can be
        followed by a segment the volume's walls cut to nothing, and then by another).
        """
        t, lead = float(t), float(lead)
        index = None
        while True:
            self._extend(t + lead)
            start, _, _, _, _, radius = self._table()
            ends = np.append(start[1:], self._end)
            if index is None:
                index = int(np.searchsorted(start, t, side="right")) - 1
            while index < len(start):
                if radius[index] == 0.0:
                    at = max(t, float(start[index]) + lead)
                    if at < ends[index]:
                        return at
                index += 1
            t = max(t, self._end)  # build on, from where the flight reaches

    def pieces(self, until: float, tolerance: float = CHORD_TOLERANCE) -> list[PathPiece]:
        """The flight over [0, ``until``] [s] as straight pieces at constant velocity.

        A segment is one piece, the fly's own path (bound 0). A saccade's arc is cut into
        k chords of equal duration h, each flown at constant velocity between the arc's
        points at its ends, with k the fewest that keep the fly within ``tolerance`` [m]
        of them: on the arc x(t) at speed v and turn rate w, |x''| = v w, and the linear
        interpolation of x between two instants h apart is off it by at most
        v w h^2 / 8 (the interpolation's error bound, which holds for the norm of a
        vector function), each chord's bound. A moving-ball proof against the pieces,
        each with its margin widened by its bound, proves the arm as far from the fly.
        Pieces of no duration (a segment the volume's walls cut to nothing) are left out.
        """
        until = float(check_times(until))
        self._extend(until)
        start, point, heading, _, rate, radius = self._table()
        ends = np.append(start[1:], self._end)
        pieces = []
        for i in range(int(np.searchsorted(start, until, side="right"))):
            t0, t1 = float(start[i]), float(min(ends[i], until))
            if not t1 > t0:
                continue
            if radius[i] == 0.0:
                pieces.append(PathPiece(t0, t1, point[i], self.speed * heading[i], 0.0))
                continue
            duration = float(ends[i] - start[i])  # the whole saccade's, cut at `until` below
            w = float(rate[i])
            k = max(1, math.ceil(duration * math.sqrt(self.speed * w / (8.0 * tolerance))))
            h = duration / k
            bound = self.speed * w * h * h / 8.0 + CHORD_ROUNDING
            for j in range(k):
                a, b = t0 + j * h, t0 + (j + 1) * h if j + 1 < k else float(ends[i])
                if a >= t1:
                    break
                (pa, pb), _ = self.state(np.array([a, b]))
                pieces.append(PathPiece(a, min(b, t1), pa, (pb - pa) / (b - a), bound))
        return pieces

    def history(self, until: float) -> LevyHistory:
        """The segments and saccades that start before ``until`` [s]."""
        self._extend(float(check_times(until)))
        segments = np.array([s for s in self._segments if s[0] < until]).reshape(-1, 3)
        turns = np.array([s for s in self._turns if s[0] < until]).reshape(-1, 3)
        return LevyHistory(
            drawn_length=segments[:, 1], length=segments[:, 2], segment_start=segments[:, 0],
            turn_angle=turns[:, 1], turn_duration=turns[:, 2], turn_start=turns[:, 0],
        )  # fmt: skip
