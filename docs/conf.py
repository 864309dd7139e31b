"""Sphinx configuration of flyswatter's documentation (``make docs``)."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # the API reference documents this tree's code

project = "flyswatter"
author = "flyswatter's authors"
copyright = "flyswatter's authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build"]

# Markdown pages: headings get anchors, so that pages can link to a section
myst_heading_anchors = 3

# The API reference: one page per module, found by walking the package, so that a new
# module appears without an edit here.
autosummary_generate = True
autosummary_imported_members = False
# a module documents what it defines; what a package re-exports is documented where defined
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # "Attributes:" as fields: the attributes are documented once

# The optional extras' engines: mocked only where they are not installed, so that the
# reference builds in an environment without them.
_OPTIONAL = ["viser", "mujoco", "ray", "matplotlib", "rosbags", "mcap", "toppra"]
autodoc_mock_imports = [name for name in _OPTIONAL if importlib.util.find_spec(name) is None]

html_theme = "furo"
html_title = "flyswatter"


def _escape_bars(line: str) -> str:
    """``line`` with every ``|`` outside inline literals escaped.

    The docstrings write norms and absolute values as plain text (``|qd_i|``,
    ``||v0||``), which reStructuredText would read as substitution references.
    """
    parts = line.split("``")
    for i in range(0, len(parts), 2):  # the even parts are outside ``...``
        parts[i] = parts[i].replace("|", "\\|")
    return "``".join(parts)


def _plain_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Escape the plain-text bars of a docstring, leaving its literal blocks alone."""
    literal_indent: int | None = None  # the indent of the ``::`` line, inside a literal block
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if not line.strip() or indent > literal_indent:
                continue
            literal_indent = None
        lines[i] = _escape_bars(line)
        if line.rstrip().endswith("::"):
            literal_indent = indent


# a Google section that lists names, and one of its entries naming several: "q, qd: ..."
_SECTION = re.compile(r"^(\s*)(Args|Arguments|Attributes|Parameters|Keyword Args|Raises):\s*$")
_SEVERAL = re.compile(r"^(\s+)(\w+(?:, \w+)+)(:| \()")


def _joined_names(app, what, name, obj, options, lines: list[str]) -> None:
    """Keep an entry that names several fields (``q, qd: ...``) one name.

    Sphinx reads the first word of a field's name as its type (``qd (q,)``);
    joined without a space (``q,qd``) the names stay together.
    """
    section_indent: int | None = None
    for i, line in enumerate(lines):
        header = _SECTION.match(line)
        if header:
            section_indent = len(header.group(1))
            continue
        indent = len(line) - len(line.lstrip())
        if line.strip() and section_indent is not None and indent <= section_indent:
            section_indent = None
        several = _SEVERAL.match(line)
        if section_indent is not None and several:
            names = several.group(2).replace(", ", ",")
            lines[i] = several.group(1) + names + line[several.end(2) :]


def setup(app) -> None:
    """Connect the docstring hooks, before napoleon reads the sections."""
    app.connect("autodoc-process-docstring", _plain_bars, priority=400)
    app.connect("autodoc-process-docstring", _joined_names, priority=400)
