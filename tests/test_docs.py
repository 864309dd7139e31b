"""The documentation: the site builds warning-free, the README is one page, results hold figures."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
RESULTS = DOCS / "results.md"

# figures of the README's former "Numbers (measured)" section and report table, as measured
MEASURED = [
    "precise: 19 in the basket, median error 0.01 mm over 19 landings",
    "seed: 8 in the basket, median error 455.95 mm over 19 landings",
    "197 / 200 (98.5 %)",
    "median 0.008 mm, p95 0.025 mm, max 0.040 mm",
    "6.6 / 12.1 / 58.8 mm",
    "| real time / wall time | 7.3x | 8.0x |",
    "45.0 / 2316 ms",
    "| precise | random (200) | 20.6 ms | 68 ms | 348 ms |",
    "| 15 on every joint (the planning limits) | 0.795 s |",
    "| kinematic | 19 | 0.833 s | 0.743 s | 19 / 19 both | 0.981 both |",
    "-209 mm (torque 1.27)",
    "`make test` runs 721 tests",
]


def _sections(text: str) -> list[str]:
    return re.split(r"^## ", text, flags=re.M)[1:]


def test_site_builds_without_warnings(tmp_path):
    """``sphinx-build -W`` builds the site, the API reference included, with no warning."""
    for module in ("sphinx", "furo", "myst_parser"):
        pytest.importorskip(module)
    built = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert built.returncode == 0, built.stderr
    assert (tmp_path / "html" / "results.html").is_file()
    assert (tmp_path / "html" / "_api" / "flyswatter.simulation.system.html").is_file()


def test_readme_is_one_page():
    """The README is at most 200 lines."""
    assert len(README.read_text().splitlines()) <= 200


def test_readme_links_into_docs_exist():
    """Every link of the README into docs/ names a file that exists."""
    links = re.findall(r"\]\((docs/[^)#\s]+)", README.read_text())
    assert links, "the README links into the documentation"
    missing = [link for link in links if not (ROOT / link).is_file()]
    assert not missing, missing


def test_results_page_holds_the_measured_figures():
    """The results page quotes the README's former "Numbers" figures as measured."""
    text = RESULTS.read_text()
    missing = [figure for figure in MEASURED if figure not in text]
    assert not missing, missing


def test_every_results_section_names_its_command_and_commit():
    """Each section of the results page names a command and a commit for its figures."""
    for section in _sections(RESULTS.read_text()):
        title = section.splitlines()[0]
        assert re.search(r"`(flyswatter|python|bash|make) [^`]*`", section), title
        assert re.search(r"`[0-9a-f]{7}`", section), title


def test_architecture_page_names_every_module():
    """The architecture page's module map names every module of the package."""
    text = (DOCS / "architecture.md").read_text()
    package = ROOT / "src" / "flyswatter"
    modules = sorted(
        path.stem for path in package.rglob("*.py") if path.stem not in ("__init__", "__main__")
    )
    packages = sorted(
        path.parent.name for path in package.rglob("__init__.py") if path.parent != package
    )
    named = set(re.findall(r"`(?:flyswatter\.)?(\w+)`", text))
    missing = [name for name in modules + packages if name not in named]
    assert not missing, missing
