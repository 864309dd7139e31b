"""The package's layering, read from its source: no import cycle, no module over the
size a reader can hold, every package's docstring lists its modules, one way to
compose an episode (the System) that nothing else goes around, and tests laid out
like the code."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "flyswatter"
MAX_MODULE_LINES = 450

# The parts of a mode, built by the registry and composed by the System alone.
MODE_PACKAGES = ("flyswatter.planning.seed", "flyswatter.planning.precise")
MODE_MODULES = ("flyswatter.controllers.seed", "flyswatter.controllers.precise")
COMPOSERS = {"flyswatter.simulation.registry", "flyswatter.simulation.system"}
BUILDERS = {
    "PrecisePlanner", "SeedPlanner", "PreciseController", "SeedController",
    "make_planner", "make_controller",
    "make_physics", "run_episode",
}  # fmt: skip


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The flyswatter modules (of ``modules``) a module imports, where it is loaded or
    inside its functions (not under ``if TYPE_CHECKING``)."""
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("flyswatter"):
            # ``from package import module`` imports that module (and loads the package's
            # __init__ as every submodule import does); ``from module import name``, the
            # module
            for alias in node.names:
                submodule = f"{node.module}.{alias.name}"
                names.add(submodule if submodule in modules else node.module or "")
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.startswith("flyswatter"))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return names


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


FILES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def test_no_import_cycle_among_the_packages_modules():
    """The import graph has no cycle, counting the imports inside functions too (a
    lazy import that closes a cycle still ties the two modules into one)."""
    graph = {
        name: {m for m in _imports(path, set(FILES)) if m in FILES and m != name}
        for name, path in FILES.items()
    }
    for name in graph:  # every module's closure must not lead back to it
        seen, stack = set(), [(name, [name])]
        while stack:
            node, trail = stack.pop()
            for nxt in graph[node]:
                assert nxt != name, f"import cycle: {' -> '.join([*trail, nxt])}"
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, [*trail, nxt]))


def test_no_module_is_longer_than_a_reader_can_hold():
    long = {
        name: n
        for name, path in FILES.items()
        if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert not long, long


@pytest.mark.parametrize("package", sorted(p.parent for p in PACKAGE.rglob("__init__.py")))
def test_every_package_docstring_lists_its_modules(package):
    """One line per module (``* :mod:`~flyswatter.pkg.module` -- what it is``), none missing,
    none that does not exist."""
    docstring = ast.get_docstring(ast.parse((package / "__init__.py").read_text())) or ""
    listed = set(re.findall(r"^\* :mod:`~?([\w.]+)`", docstring, re.M))
    name = _module_name(package / "__init__.py")
    children = {
        f"{name}.{p.stem if p.is_file() else p.name}"
        for p in package.iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    if package == PACKAGE:  # the root's own modules and subpackages are on the docs' map
        return
    assert listed >= children, f"{name}'s docstring omits {sorted(children - listed)}"
    assert listed <= children | {name}, f"{name} lists {sorted(listed - children)}"


def _scripts() -> dict[str, Path]:
    """Every module of the package, bench script and example, by a readable name."""
    out = dict(FILES)
    for folder in ("bench", "examples"):
        out |= {f"{folder}/{p.name}": p for p in (ROOT / folder).glob("*.py")}
    return out


def _is_part_of_a_mode(name: str) -> bool:
    return name.startswith((*MODE_PACKAGES, *MODE_MODULES, "flyswatter.physics"))


def test_nothing_outside_the_modes_names_a_modes_modules():
    """Above the planners, controllers and backends, only the registry and the System
    import a mode's planner or controller package; the rest reach them through the
    System (a bench script may read a planner's internals, but never build one)."""
    modes = MODE_PACKAGES + MODE_MODULES
    offenders = {
        name: sorted(m for m in _imports(path, set(FILES)) if m.startswith(modes))
        for name, path in FILES.items()
        if not _is_part_of_a_mode(name) and name not in COMPOSERS
        and not name.startswith(("flyswatter.planning", "flyswatter.controllers"))
    }  # fmt: skip
    assert not {k: v for k, v in offenders.items() if v}


def test_nobody_builds_a_mode_or_backend_around_the_system():
    """No planner, controller or backend is constructed, and no episode loop called,
    outside the registry and the System: the CLI, the viewer, the executors' workers,
    the examples and the bench scripts compose through ``System``."""
    found = {}
    for name, path in _scripts().items():
        if name in COMPOSERS or _is_part_of_a_mode(name):
            continue
        calls = {
            node.func.id if isinstance(node.func, ast.Name) else node.func.attr
            for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name | ast.Attribute)
        }
        if calls & BUILDERS:
            found[name] = sorted(calls & BUILDERS)
    assert not found, found


def test_the_package_namespace_holds_its_api_and_no_typing_helpers():
    """``dir(flyswatter)`` lists ``__all__`` and none of the names a module's typing
    imports would leak (``TYPE_CHECKING``, ``annotations``)."""
    import flyswatter

    names = set(dir(flyswatter))
    assert set(flyswatter.__all__) <= names
    assert not names & {"TYPE_CHECKING", "annotations"}
    for name in flyswatter.__all__:
        assert getattr(flyswatter, name) is not None


TESTS = ROOT / "tests"
# the project's own checks, beside the code's: its docs, its layout, its packaging,
# its examples and bench scripts
PROJECT_TESTS = {"test_bench", "test_docs", "test_examples", "test_layout", "test_packaging",
                 "test_readme"}  # fmt: skip


def test_the_tests_are_laid_out_like_the_code():
    """Each test module sits in the folder of the package it tests, mirroring
    ``src/flyswatter``, and is named for one of that package's modules or subpackages
    (or the package itself); only the project's own checks sit beside ``conftest.py``."""
    misplaced = []
    for path in sorted(TESTS.rglob("test_*.py")):
        folder = path.parent.relative_to(TESTS)
        if folder == Path("."):
            if path.stem not in PROJECT_TESTS and not (PACKAGE / f"{path.stem[5:]}.py").is_file():
                misplaced.append(str(path.relative_to(TESTS)))
            continue
        package = PACKAGE / folder
        names = {p.stem for p in package.glob("*.py")} | {
            p.parent.name for p in package.glob("*/__init__.py")
        } | {package.name}  # fmt: skip
        subject = path.stem[len("test_") :]
        if not package.is_dir() or not any(
            subject == name or subject.startswith(f"{name}_") for name in names - {"__init__"}
        ):
            misplaced.append(str(path.relative_to(TESTS)))
    assert not misplaced, misplaced


def test_test_basenames_are_unique():
    """No two test modules share a name (pytest imports them by their basename)."""
    names = [path.name for path in TESTS.rglob("test_*.py")]
    assert len(names) == len(set(names))
