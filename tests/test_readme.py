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


def test_readme_links_and_scripts_exist():
    """Every relative link of the README, and every bench/ or examples/ script it names,
    is a file of the repository."""
    text = README.read_text()
    root = README.parent
    links = [t for t in re.findall(r"\]\(([^)#]+)\)", text) if "://" not in t]
    scripts = re.findall(r"\b((?:bench|examples)/[\w/]+\.py)\b", text)
    assert links and scripts
    missing = [path for path in [*links, *scripts] if not (root / path).is_file()]
    assert not missing, missing
