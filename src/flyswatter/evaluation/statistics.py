"""Order statistics of measured values: what the summaries and the bench scripts print.

* :func:`spread` -- a sample's count, median, p95, min and max (numpy's
  percentiles, linear interpolation), or None for no values;
* :func:`counts` -- how often each value occurs, the most frequent first.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Hashable, Iterable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

T = TypeVar("T", bound=Hashable)


@dataclass(frozen=True)
class Spread:
    """The order statistics of a non-empty sample.

    Attributes:
        values: the sample, sorted.
    """

    values: np.ndarray = field(repr=False)

    @property
    def count(self) -> int:
        """The number of values."""
        return len(self.values)

    @property
    def median(self) -> float:
        """The 50th percentile."""
        return float(np.median(self.values))

    @property
    def p95(self) -> float:
        """The 95th percentile."""
        return self.percentile(95)

    @property
    def min(self) -> float:
        """The smallest value."""
        return float(self.values[0])

    @property
    def max(self) -> float:
        """The largest value."""
        return float(self.values[-1])

    def percentile(self, q: float) -> float:
        """The ``q``-th percentile (0..100)."""
        return float(np.percentile(self.values, q))


def spread(values: Iterable[float | None]) -> Spread | None:
    """The order statistics of ``values`` without its None entries; None if none is left."""
    sample = np.sort(np.array([v for v in values if v is not None], dtype=float))
    return Spread(sample) if len(sample) else None


def counts(items: Iterable[T]) -> list[tuple[T, int]]:
    """(value, count) for each distinct value of ``items``, the most frequent first."""
    return Counter(items).most_common()
