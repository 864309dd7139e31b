"""Packaging: the wheel and the sdist, the core install without extras, the extras' errors."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DEMO = ["--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
# the extras' own packages (matplotlib is not one: toppra, in the core, needs it)
EXTRA_PACKAGES = {
    "viewer": ["viser", "pycollada"],
    "mujoco": ["mujoco"],
    "ray": ["ray"],
    "ros": ["rosbags", "mcap", "ruamel.yaml"],
    "test": ["pytest", "hypothesis", "playwright", "ruff", "mypy", "build"],
}
BUILD_TIMEOUT = 900  # [s] each step: it may download setuptools and the core's wheels
# The wheel's compiler runs at a lower priority than the other tests (the suite's other
# worker drives a browser whose page must answer within its timeouts): it takes the CPU
# they leave, so the suite's wall time stays about the same.
BUILD_NICENESS = 10

# Runs each command line with the extras' packages hidden (``sys.modules[name] = None``
# makes both ``import name`` and ``importlib.util.find_spec(name)`` fail), after importing
# every module outside the viewer and the MuJoCo backend; prints [exit status, stderr].
WITHOUT_EXTRAS = """
import contextlib, io, json, pkgutil, sys
for name in ("viser", "trimesh", "collada", "mujoco", "ray", "rosbags", "mcap", "ruamel"):
    sys.modules[name] = None
import flyswatter
for module in pkgutil.walk_packages(flyswatter.__path__, "flyswatter."):
    if not module.name.startswith(("flyswatter.viewer", "flyswatter.physics.mujoco")) and (
        not module.name.endswith("__main__")  # it runs the command line
    ):
        __import__(module.name)
from flyswatter.cli import main
outcomes = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        outcomes.append([main(argv), err.getvalue()])
print(json.dumps(outcomes))
"""


def test_missing_extras_are_one_line_and_exit_2_naming_the_extra(tmp_path):
    """Without the extras, the core imports, and each extra's feature exits 2 with one
    line that names the extra and how to install it."""
    cases = {
        "mujoco": ["swat", *DEMO, "--mode", "seed", "--physics", "mujoco"],
        "viewer": ["view"],
        "ray": ["batch", str(tmp_path / "in.csv"), "-o", str(tmp_path / "o.csv"),
                "--executor", "ray"],
        "ros": ["swat", *DEMO, "--mode", "seed", "--record", str(tmp_path / "run.mcap")],
    }  # fmt: skip
    (tmp_path / "in.csv").write_text("fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n")
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_EXTRAS, json.dumps(list(cases.values()))],
        capture_output=True, text=True, timeout=BUILD_TIMEOUT, check=True,
    )  # fmt: skip
    outcomes = dict(zip(cases, json.loads(done.stdout), strict=True))
    for extra, (status, err) in outcomes.items():
        assert status == 2, (extra, err)
        assert len(err.strip().splitlines()) == 1, err
        assert f"pip install 'flyswatter[{extra}]'" in err, err
    assert outcomes["mujoco"][1] == (
        "flyswatter: error: --physics mujoco needs the mujoco extra: "
        "pip install 'flyswatter[mujoco]'\n"
    )


def _normal(name: str) -> str:
    """A distribution's name as PEP 503 compares them."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _build(tmp_path: Path) -> tuple[Path, Path]:
    """(wheel, sdist) built by ``python -m build`` from a copy of the sources (the wheel
    from the sdist, compiling the C++ core)."""
    source = tmp_path / "source"  # a copy: nothing of the build lands beside the sources
    shutil.copytree(
        ROOT / "src",
        source / "src",
        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "*.so"),  # no in-place build
    )
    for name in ("pyproject.toml", "README.md", "LICENSE", "CMakeLists.txt"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "cpp", source / "cpp")  # the compiled core's sources
    dist = tmp_path / "dist"
    nice = shutil.which("nice")
    lower = [nice, "-n", str(BUILD_NICENESS)] if nice else []
    subprocess.run(
        [*lower, sys.executable, "-m", "build", "--outdir", str(dist), str(source)],
        capture_output=True, text=True, timeout=BUILD_TIMEOUT, check=True,
    )  # fmt: skip
    (wheel,) = dist.glob("*.whl")
    (sdist,) = dist.glob("*.tar.gz")
    return wheel, sdist


def _clean_venv(path: Path) -> Path:
    """A new virtual environment, without the system's packages; its bin folder."""
    subprocess.run(
        [sys.executable, "-m", "venv", str(path)], check=True, capture_output=True, timeout=120
    )
    return path / "bin"


@pytest.mark.slow
@pytest.mark.timeout(2 * BUILD_TIMEOUT)
def test_wheel_installs_alone_and_swats_in_a_clean_venv(tmp_path):
    """`python -m build` makes a wheel and an sdist that carry the package data and the
    LICENSE; the wheel installs into a clean venv with the core dependencies only, and
    `flyswatter swat --json` lands the demo swat there (precise mode: through the
    compiled core the wheel carries)."""
    wheel, sdist = _build(tmp_path)
    data = sorted(p.name for p in (ROOT / "src" / "flyswatter" / "data").glob("*.csv"))
    assert data
    with tarfile.open(sdist) as archive:
        names = {Path(*Path(name).parts[1:]).as_posix() for name in archive.getnames()}
    assert {"LICENSE", "pyproject.toml", "CMakeLists.txt", "cpp/dynamics.cpp"} <= names
    assert {f"src/flyswatter/data/{name}" for name in data} <= names
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    assert {f"flyswatter/data/{name}" for name in data} <= names
    assert any(name.endswith(".dist-info/licenses/LICENSE") for name in names)
    assert any(re.fullmatch(r"_flyswatter_core\..*\.so", name) for name in names), names

    bin_ = _clean_venv(tmp_path / "venv")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    subprocess.run(
        [bin_ / "python", "-m", "pip", "install", "--quiet", str(wheel)],
        env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT, check=True,
    )  # fmt: skip
    listed = subprocess.run(
        [bin_ / "python", "-m", "pip", "list", "--format", "json"],
        env=env, capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    installed = {_normal(row["name"]) for row in json.loads(listed.stdout)}
    assert "flyswatter" in installed
    extras = {_normal(p) for packages in EXTRA_PACKAGES.values() for p in packages}
    assert not installed & extras, installed & extras

    # the module imported first, before Pinocchio has loaded coal's library: its own run
    # path finds libcoal in the wheel's environment
    first = subprocess.run(
        [bin_ / "python", "-c", "import _flyswatter_core; print(_flyswatter_core.coal_version)"],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert first.returncode == 0, first.stderr
    done = subprocess.run(
        [bin_ / "flyswatter", "swat", *DEMO, "--json"],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=BUILD_TIMEOUT,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert (result["mode"], result["physics"]) == ("precise", "kinematic")
    assert result["status"] == "landed" and result["in_basket"] is True
    assert result["landing"][:2] == pytest.approx([2.0, -2.0], abs=1e-3)
