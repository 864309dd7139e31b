"""Order statistics: numpy's percentiles over the values given, None skipped."""

from __future__ import annotations

import numpy as np

from flyswatter.evaluation.statistics import counts, spread


def test_spread_is_numpys_over_the_values_that_are_there():
    """Median, p95, min and max are numpy's of the sample without its None entries."""
    values = [3.0, None, 1.0, 7.5, 2.0, None, 4.0]
    got = spread(values)
    sample = np.array([3.0, 1.0, 7.5, 2.0, 4.0])
    assert got is not None and got.count == 5
    assert got.median == np.median(sample) and got.p95 == np.percentile(sample, 95)
    assert (got.min, got.max) == (1.0, 7.5)
    assert got.percentile(90) == np.percentile(sample, 90)


def test_spread_of_nothing_is_none():
    """No values (or only None) give no statistics, not NaN and a warning."""
    assert spread([]) is None
    assert spread([None, None]) is None


def test_counts_most_frequent_first():
    assert counts(["a", "b", "b", "c", "b", "a"]) == [("b", 3), ("a", 2), ("c", 1)]
