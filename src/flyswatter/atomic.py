"""Output files written whole or not at all.

Every file the package writes (episode records, replays, maps, batch and table
CSVs) goes through :func:`atomic_write`: the content is written to a temporary
file in the same folder and renamed onto the path only once it is complete, so an
interrupted run never leaves a truncated file that looks whole (a rename within
one file system is atomic on POSIX and Windows).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", **open_args) -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success it replaces ``path``.

    Args:
        path: the file to write.
        mode: "w" (text; ``open_args`` such as newline= and encoding= apply) or "wb".
        **open_args: passed on to :func:`os.fdopen` when the temporary file is opened.

    Raises:
        OSError: the folder cannot be written, or ``path`` cannot be replaced
            (nothing is left behind); it names ``path``, never the temporary file.
    """
    path = Path(path)
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        raise _about(path, exc) from None
    try:
        with os.fdopen(fd, mode, **open_args) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, 0o666 & ~_umask())  # an ordinary file's mode, not mkstemp's 0600
        os.replace(temporary, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        if isinstance(exc, OSError) and temporary in (exc.filename, exc.filename2):
            raise _about(path, exc) from None
        raise


def _about(path: Path, exc: OSError) -> OSError:
    """The same error about the user's ``path`` (the temporary file is ours, not theirs)."""
    return type(exc)(exc.errno, exc.strerror, str(path))


def _umask() -> int:
    """The process's file-creation mask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
