"""Shared by the viewer tests: starting `flyswatter view`, reading the URL it prints, and
stopping it."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time

SERVE_TIMEOUT = 120.0  # [s] for the viewer process to print its URL


def _clean_signals() -> None:
    """In the child: Ctrl-C as a shell would deliver it, whatever the test process did
    with its own (an ignored or blocked SIGINT is inherited across exec)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_viewer(port: int = 0) -> subprocess.Popen:
    """`flyswatter view` on ``port`` (0: a free one), in its own process (its output,
    stderr's too, on stdout)."""
    return subprocess.Popen(
        [sys.executable, "-m", "flyswatter.cli", "view", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=_clean_signals,
    )


def wait_for_url(
    process: subprocess.Popen, timeout: float = SERVE_TIMEOUT, before: list[str] | None = None
) -> str:
    """The URL the viewer prints, read from its output; the lines before it go to ``before``."""
    deadline = time.monotonic() + timeout
    assert process.stdout is not None
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        match = re.search(r"open (http://\S+)", line)
        if match:
            return match.group(1)
        if before is not None:
            before.append(line.rstrip("\n"))
    raise AssertionError("`flyswatter view` did not print its URL")


def stop_viewer(process: subprocess.Popen, timeout: float = 60.0) -> None:
    """Ctrl-C the viewer process, draining its output meanwhile; kill it if it hangs."""
    assert process.stdout is not None
    reader = threading.Thread(target=process.stdout.read, daemon=True)
    reader.start()
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
