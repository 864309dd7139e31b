"""The episode record (flyswatter.simulation.record): npz without pickles, written whole."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.errors import RecordError
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.record import SAMPLE_KEYS, load_record
from flyswatter.simulation.system import simulate


@pytest.fixture(scope="module")
def episode():
    """One seed-mode episode (the quickest to plan)."""
    return simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)), mode="seed")


def test_record_round_trips_through_npz(episode, tmp_path):
    """save/load keeps every array and the SPEC keys, without pickles."""
    path = tmp_path / "r.npz"
    episode.record.save(path)
    with np.load(path, allow_pickle=False) as npz:
        keys = set(npz.files)
    spec_keys = {
        "t", "q", "qd", "tip_pos", "tip_vel", "tip_rot", "ball_pos", "ball_vel", "phase",
        "contact_index", "fly", "basket", "gravity", "ball_radius", "dt", "joint_names",
    }  # fmt: skip
    assert spec_keys <= keys
    loaded = load_record(path)
    assert np.array_equal(loaded.q, episode.record.q)
    assert loaded.contact_index == episode.record.contact_index
    assert loaded.joint_names[0] == "shoulder_pan_joint"


def test_record_is_written_at_exactly_the_path_given(episode, tmp_path):
    """A path without the .npz suffix gets none appended: the file is where it was asked."""
    path = tmp_path / "episode.rec"
    episode.record.save(path)
    assert path.exists() and not (tmp_path / "episode.rec.npz").exists()
    assert np.array_equal(load_record(path).t, episode.record.t)


def test_a_file_that_is_no_record_is_refused_in_one_line(tmp_path):
    """Not npz, or npz without the record's keys: a RecordError naming the file."""
    text = tmp_path / "notes.npz"
    text.write_text("not a record")
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    for path in (text, other, tmp_path / "missing.npz"):
        with pytest.raises(RecordError, match="is not a flyswatter record"):
            load_record(path)


def test_a_sensor_planned_fly_saves_its_sightings_beside_the_samples(tmp_path, capsys):
    """swat --record PATH.npz of a fly planned from the sensor: the record as ever, and the
    sightings load_sightings reads back; a hovering fly's record has none."""
    from flyswatter.cli import main
    from flyswatter.simulation.record import load_sightings

    path = tmp_path / "moving.npz"
    argv = ["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0", "--fly-motion",
            "constant", "--fly-velocity", "0.1", "0", "0", "--record", str(path)]  # fmt: skip
    assert main(argv) == 0
    record, sightings = load_record(path), load_sightings(path)
    assert record.contact_index >= 0
    assert sightings is not None and sightings.committed is not None
    assert len(sightings.observations.measured_at) > len(sightings.calls) > 0
    still = tmp_path / "still.npz"
    assert main(["swat", "--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0",
                 "--record", str(still)]) == 0  # fmt: skip
    assert load_sightings(still) is None
    capsys.readouterr()


def test_incomplete_sightings_are_refused_in_one_line(episode, tmp_path):
    from flyswatter.simulation.record import load_sightings

    path = tmp_path / "broken.npz"
    episode.record.save(path)
    with np.load(path) as npz:
        arrays = dict(npz)
    np.savez(path, **arrays, sightings_sigmas=np.array(3.0))
    with pytest.raises(RecordError, match="has incomplete sightings"):
        load_sightings(path)


def _saved_with(episode, path, **changes):
    """The episode's record saved at ``path`` with some arrays replaced."""
    episode.record.save(path)
    with np.load(path) as npz:
        arrays = dict(npz)
    np.savez(path, **{**arrays, **changes})
    return path


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda r: {"q": r.q[:-5]}, "q has the shape ({n5}, 6), not ({n}, 6)"),
        (lambda r: {"q": r.q[:, :3]}, "q has the shape ({n}, 3), not ({n}, 6)"),
        (lambda r: {key: getattr(r, key)[:0] for key in SAMPLE_KEYS}, "it has no sample"),
        (lambda r: {"contact_index": np.int64(10**9)}, "contact_index 1000000000 is neither"),
        (lambda r: {"release_index": np.int64(-2)}, "release_index -2 is neither a sample"),
        (lambda r: {"dt": np.float64(0.0)}, "dt 0.0 is not a positive control period"),
        (lambda r: {"fly": np.zeros(2)}, "fly has the shape (2,), not (3,)"),
        (lambda r: {"tip_rot": r.tip_rot.astype(str)}, "tip_rot holds <U32 values"),
    ],
)
def test_arrays_of_the_wrong_shape_or_index_are_refused_in_one_line(
    episode, tmp_path, change, needle
):
    """Arrays that disagree with len(t), an index beyond the samples, dt 0: a RecordError."""
    path = _saved_with(episode, tmp_path / "bad.npz", **change(episode.record))
    n = len(episode.record)
    with pytest.raises(RecordError, match="is not a flyswatter record") as refused:
        load_record(path)
    assert needle.format(n=n, n5=n - 5) in str(refused.value)
    assert "\n" not in str(refused.value)


def test_a_record_off_the_period_grid_has_no_period_starts(episode):
    """Times that fall on no multiple of dt give no period start (rather than an IndexError)."""
    import dataclasses

    shifted = dataclasses.replace(episode.record, t=episode.record.t + 0.4 * episode.record.dt)
    assert shifted.period_starts().size == 0
