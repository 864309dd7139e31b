"""Shared by the viewer tests: reading the URL that `flyswatter view` prints."""

from __future__ import annotations

import re
import subprocess
import time

SERVE_TIMEOUT = 120.0  # [s] for the viewer process to print its URL


def wait_for_url(process: subprocess.Popen, timeout: float = SERVE_TIMEOUT) -> str:
    """The URL the viewer prints, read from its output."""
    deadline = time.monotonic() + timeout
    assert process.stdout is not None
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        match = re.search(r"open (http://\S+)", line)
        if match:
            return match.group(1)
    raise AssertionError("`flyswatter view` did not print its URL")
