"""The README's Python example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    """The ```python block of the README executes and prints a landed episode."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(tmp_path)  # it saves run.npz in the working directory
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    assert "landed" in capsys.readouterr().out
    assert (tmp_path / "run.npz").exists()
