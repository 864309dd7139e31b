"""The episode record (flyswatter.simulation.record): npz without pickles, written whole."""

from __future__ import annotations

import numpy as np
import pytest

from flyswatter.errors import RecordError
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.record import load_record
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
