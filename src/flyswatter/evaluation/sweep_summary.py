"""A sweep's rows as numbers: typed rows and the one-screen summary.

* :func:`sweep_row` -- one result row, typed (rows read back from CSV are strings);
* :func:`summary` -- the sweep's numbers as a one-screen text: accepted and
  refused, the in-basket rate, landing error percentiles, refusals by reason.

Plain Python and numpy: the sweep writes its summary with or without the maps
(:mod:`flyswatter.evaluation.maps`, which needs matplotlib).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping
from typing import NamedTuple

import numpy as np

from flyswatter.errors import InvalidScenarioError, Refusal
from flyswatter.evaluation.rows import EpisodeRow
from flyswatter.simulation.result import Status

MAP_FILES = ("top.png", "side.png")  # the maps a sweep writes (drawn by flyswatter.evaluation.maps)
_TRUE = ("true", "1")
_FALSE = ("false", "0", "")


class SweepRow(NamedTuple):
    """One scenario of a sweep, as the maps and the summary read it.

    Attributes:
        fly: the fly's position (x, y, z) in the world frame [m], or None if a
            coordinate is missing.
        status: how the episode ended (a :class:`~flyswatter.simulation.episode.Status` value).
        in_basket: whether the ball came down in the basket.
        error: the landing error, horizontal distance to the basket centre [m],
            or None (no landing).
        refusal: for an unreachable scenario, the reason's kind (a
            :class:`~flyswatter.errors.Refusal` value, or an unknown string); else None.
    """

    fly: tuple[float, float, float] | None
    status: str
    in_basket: bool
    error: float | None
    refusal: str | None


def _number(value: object, key: str) -> float | None:
    """A float from a row's value; None for a missing ('' or None) or non-finite value."""
    if value is None or value == "":
        return None
    try:
        number = float(value if isinstance(value, int | float | np.number) else str(value))
    except ValueError:
        raise InvalidScenarioError(f"{key} {value!r}: must be a number or empty") from None
    return number if math.isfinite(number) else None


def _flag(value: object, key: str) -> bool:
    """A bool from a row's value: a bool, or its string as CSV holds it ('True', 'False', '')."""
    if value is None or isinstance(value, bool | np.bool_):
        return bool(value)
    text = str(value).strip().lower()
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    raise InvalidScenarioError(f"{key} {value!r}: must be True, False or empty")


def sweep_row(row: EpisodeRow | Mapping[str, object]) -> SweepRow:
    """One result row (typed, or all strings as read back from CSV) as a :class:`SweepRow`.

    Args:
        row: an :class:`~flyswatter.evaluation.rows.EpisodeRow`, or a mapping
            with keys ``fly_x, fly_y, fly_z`` [m], ``status``, ``in_basket``,
            ``error`` [m] and ``refusal``; a missing key or '' reads as None.

    Returns:
        The row with floats, a bool and None for what is missing.

    Raises:
        InvalidScenarioError: a status that is not one of :class:`Status`, or a
            value that is not a number (coordinates, error) or a bool (in_basket).
    """
    if isinstance(row, EpisodeRow):
        row = row.columns()
    status = str(row.get("status") or "")
    if status not in set(Status):
        allowed = ", ".join(s.value for s in Status)
        raise InvalidScenarioError(f"status {status!r}: must be one of {allowed}")
    coordinates = [_number(row.get(key), key) for key in ("fly_x", "fly_y", "fly_z")]
    x, y, z = coordinates
    fly = None if x is None or y is None or z is None else (x, y, z)
    refusal = row.get("refusal")
    return SweepRow(
        fly=fly,
        status=status,
        in_basket=_flag(row.get("in_basket"), "in_basket"),
        error=_number(row.get("error"), "error"),
        refusal=str(refusal) if refusal not in (None, "") else None,
    )


def refusal_name(row: SweepRow) -> str:
    """The name an unreachable row is counted and drawn under."""
    return row.refusal or "no reason given"


def refusal_order(reason: str) -> tuple[int, str]:
    """Sort key: the known reasons in :class:`Refusal`'s order, then the others by name."""
    known = [kind.value for kind in Refusal]
    return (known.index(reason), "") if reason in known else (len(known), reason)


def _percent(count: int, total: int) -> str:
    """``count`` as a share of ``total`` [%], or "-" of nothing."""
    return f"{100.0 * count / total:.1f} %" if total else "-"


def _millimetres(value_m: float) -> str:
    """A length [m] in millimetres to three significant figures (at most 4 decimals)."""
    value = 1e3 * value_m
    if value == 0.0:
        return "0 mm"
    decimals = min(4, max(0, 2 - math.floor(math.log10(abs(value)))))
    return f"{value:.{decimals}f} mm"


def summary(rows: Iterable[EpisodeRow | Mapping[str, object]]) -> str:
    """The sweep's numbers, as plain text of a dozen lines.

    Scenarios, the accepted (landed or missed) and the refused (unreachable),
    the invalid if any; the in-basket count and rate, of all and of the
    accepted; the landing error's percentiles over the landed; the refusals by
    reason with their share of the refused, the most frequent first.

    Args:
        rows: result rows, typed or as strings (see :func:`sweep_row`).

    Returns:
        The text, without a final newline; the same for the same rows.
    """
    sweep = [sweep_row(row) for row in rows]
    statuses = Counter(row.status for row in sweep)
    landed, missed = statuses[Status.LANDED], statuses[Status.MISSED]
    accepted = landed + missed
    refused, invalid = statuses[Status.UNREACHABLE], statuses[Status.INVALID]
    head = (
        f"{len(sweep)} scenarios: {accepted} accepted ({landed} landed, {missed} missed), "
        f"{refused} refused"
    )
    if invalid:
        head += f", {invalid} invalid"
    n_in = sum(row.in_basket for row in sweep)
    lines = [
        head,
        f"{n_in} in the basket: {_percent(n_in, len(sweep))} of all, "
        f"{_percent(n_in, accepted)} of the accepted",
    ]
    errors = [row.error for row in sweep if row.status == Status.LANDED and row.error is not None]
    if errors:
        p50, p90, p99 = np.percentile(errors, [50, 90, 99])
        lines.append(
            f"landing error over the {len(errors)} landed: p50 {_millimetres(p50)}, "
            f"p90 {_millimetres(p90)}, p99 {_millimetres(p99)}, max {_millimetres(max(errors))}"
        )
    else:
        lines.append("landing error: nothing landed")
    reasons = Counter(refusal_name(row) for row in sweep if row.status == Status.UNREACHABLE)
    if reasons:
        lines.append("refused, by reason (share of the refused):")
        for reason, count in sorted(reasons.items(), key=lambda i: (-i[1], refusal_order(i[0]))):
            lines.append(f"  {count:6d}  {_percent(count, refused):>7}  {reason}")
    return "\n".join(lines)
