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


RECORD_TOLERANCE = 1e-9  # [SI] per sample: two steps equal to rounding, over an episode
# a result's number whose formula magnifies rounding: the tip normal's tracking error is an
# arccos near 1 (a rounding of 1e-16 in the cosine is 1e-8 rad in the angle)
FIELD_TOLERANCES = {"tracking_normal_error": 1e-5}


def _close(a: object, b: object, tolerance: float) -> bool:
    """Numbers (and lists and arrays of them, nested) within ``tolerance``; anything else
    (None, booleans, strings, enums, a breach's record) equal."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        return a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return bool(np.isclose(a, b, rtol=0.0, atol=tolerance, equal_nan=True))
    if isinstance(a, list | tuple | np.ndarray) and isinstance(b, list | tuple | np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        if x.dtype.kind in "fi" and y.dtype.kind in "fi":
            return x.shape == y.shape and bool(
                np.allclose(x, y, rtol=0.0, atol=tolerance, equal_nan=True)
            )
        return len(a) == len(b) and all(_close(u, v, tolerance) for u, v in zip(a, b, strict=True))
    return a == b


def assert_close_episodes(a: EpisodeResult, b: EpisodeResult) -> None:
    """Two episodes whose controllers' steps agree to rounding: the same touch indices and
    number of samples, every sample within RECORD_TOLERANCE, and every compared field of the
    result equal (numbers within the same tolerance, or the field's FIELD_TOLERANCES)."""
    assert a.record is not None and b.record is not None and len(a.record) > 1
    assert a.record.contact_index == b.record.contact_index
    assert a.record.release_index == b.record.release_index
    for name in SAMPLE_KEYS:
        x, y = getattr(a.record, name), getattr(b.record, name)
        assert np.shape(x) == np.shape(y), name
        np.testing.assert_allclose(x, y, rtol=0.0, atol=RECORD_TOLERANCE, err_msg=name)
    for field in dataclasses.fields(a):
        if field.name == "record" or not field.compare:
            continue
        left, right = getattr(a, field.name), getattr(b, field.name)
        tolerance = FIELD_TOLERANCES.get(field.name, RECORD_TOLERANCE)
        assert _close(left, right, tolerance), (field.name, left, right)
