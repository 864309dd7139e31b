"""Shared by the smoke tests of bench/ and examples/ and the fresh-interpreter tests: run a
script or a snippet, return its output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT_TIMEOUT = 600  # [s]


def run_script(path: str, *args: str) -> str:
    """stdout of ``python ROOT/path args``; fails the test if the script fails."""
    done = subprocess.run(
        [sys.executable, str(ROOT / path), *args],
        capture_output=True,
        text=True,
        timeout=SCRIPT_TIMEOUT,
        check=True,
    )
    return done.stdout


def run_code(code: str) -> str:
    """stdout of ``python -c code`` in a fresh interpreter; fails the test if it fails."""
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=SCRIPT_TIMEOUT,
        check=True,
    )
    return done.stdout
