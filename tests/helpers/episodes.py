"""Two episodes compared: the same records, bit for bit, and the same results."""

from __future__ import annotations

import dataclasses

import numpy as np

from flyswatter.simulation.record import SAMPLE_KEYS, EpisodeRecord
from flyswatter.simulation.result import EpisodeResult


def assert_same_records(a: EpisodeRecord | None, b: EpisodeRecord | None) -> None:
    """Every sample of both records equal to the last bit, and their touch indices."""
    assert a is not None and b is not None
    assert a.contact_index == b.contact_index and a.release_index == b.release_index
    for name in SAMPLE_KEYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def assert_same_episodes(a: EpisodeResult, b: EpisodeResult) -> None:
    """The same record (:func:`assert_same_records`, more than one sample) and every
    other field of the result equal."""
    assert_same_records(a.record, b.record)
    assert a.record is not None and len(a.record) > 1
    assert dataclasses.replace(a, record=None) == dataclasses.replace(b, record=None)
