"""Output files are written whole or not at all."""

from __future__ import annotations

import pytest

from flyswatter.atomic import atomic_write


def test_interrupted_write_keeps_the_old_file_and_leaves_no_part(tmp_path):
    """An exception while writing leaves the previous file as it was, and no temporary."""
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_write(path) as stream:
        stream.write("half a ro")
        raise RuntimeError("interrupted")
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_complete_write_replaces_the_file(tmp_path):
    """A finished write replaces the file at exactly the path."""
    path = tmp_path / "record.bin"
    with atomic_write(path, "wb") as stream:
        stream.write(b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert [p.name for p in tmp_path.iterdir()] == ["record.bin"]


def test_written_files_have_an_ordinary_mode(tmp_path):
    """Readable as any file the user creates is (the umask's mode), not mkstemp's 0600."""
    import os
    import stat

    from flyswatter.atomic import atomic_write

    path = tmp_path / "out.txt"
    with atomic_write(path) as stream:
        stream.write("x")
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask


def test_a_missing_folder_is_reported_by_the_users_path(tmp_path):
    """The error names the file asked for, never the temporary ``.part`` beside it."""
    path = tmp_path / "missing" / "x.urdf"
    with pytest.raises(FileNotFoundError) as caught, atomic_write(path) as stream:
        stream.write("never")
    assert caught.value.filename == str(path)
    assert ".part" not in str(caught.value)


def test_a_path_that_cannot_be_replaced_is_reported_by_the_users_path(tmp_path):
    """Renaming onto a folder fails naming that folder, and leaves no temporary behind."""
    path = tmp_path / "taken"
    path.mkdir()
    with pytest.raises(IsADirectoryError) as caught, atomic_write(path) as stream:
        stream.write("x")
    assert caught.value.filename == str(path) and ".part" not in str(caught.value)
    assert [p.name for p in tmp_path.iterdir()] == ["taken"]
