"""The viewer in a real browser: Debian's headless Chromium, driven by Playwright.

The browser is the system's (``/usr/bin/chromium``, or ``$CHROMIUM``), never
one that Playwright downloads. Set ``FLYSWATTER_SCREENSHOTS=DIR`` to keep the
screenshots (``docs/`` holds the ones the README shows).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer extra (viser) is not installed")
pytest.importorskip("playwright", reason="the test extra (playwright) is not installed")

from playwright.sync_api import Browser, Page, sync_playwright

from flyswatter.model.scenario import Scenario
from flyswatter.simulation.registry import make_planner
from flyswatter.simulation.system import simulate
from flyswatter.viewer import replay, scene
from flyswatter.viewer.app import DEFAULT_BASKET, PANEL_SHIFT, VIEW_ASPECT
from helpers.viewer_process import start_viewer, stop_viewer, wait_for_url

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"]
VIEWPORT = {"width": 1400, "height": 850}
SCREENSHOT_DIR_VARIABLE = "FLYSWATTER_SCREENSHOTS"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        not Path(CHROMIUM).exists(),
        reason=f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium; or set CHROMIUM)",
    ),
]

FLY = (0.5, 0.5, 0.5)  # [m]: set in the panel, differs from the default
BASKET = (*DEFAULT_BASKET, 0.0)  # [m]
SLOW_PLAYBACK = "0.25"  # episode seconds per wall second, to catch the swat mid-air
SERVE_TIMEOUT = 120.0  # [s]
LOAD_TIMEOUT = 60_000  # [ms]
# every action's and screenshot's timeout [ms]: the page renders its WebGL scene in software
# (no GPU), and on a loaded 2-core machine one frame can hold its main thread for seconds
ACTION_TIMEOUT = 120_000
OUTCOME_TIMEOUT = 120_000  # [ms]
DRAWN_TIMEOUT = 60.0  # [s]: the replay decodes its recording and draws the robot
DRAWN_POLL = 500  # [ms] between two screenshots while waiting for the robot
HIDE_NOTIFICATIONS = ".mantine-Notification-root { display: none !important; }"

# Screenshot checks: near the robot's base, most pixels differ from the ground.
ROBOT_PROBE = (0.0, 0.0, 0.1)  # [m]: the base link, drawn in every arm pose
PROBE_HALF_SIZE = 30  # [px]
PIXEL_DIFFERENCE = 40  # [0-255] max channel difference that counts as drawn
MIN_ROBOT_PIXELS = 0.25  # share of the probe patch
MIN_DRAWN_PIXELS = 0.02  # share of the whole screenshot


def _mode() -> str:
    """Precise mode when it is installed, else seed."""
    try:
        make_planner("precise")
    except ImportError:
        return "seed"
    return "precise"


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    """Headless system Chromium."""
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser: Browser) -> Iterator[Page]:
    """A fresh page of the viewport's size."""
    context = browser.new_context(viewport=VIEWPORT)
    context.set_default_timeout(ACTION_TIMEOUT)
    yield context.new_page()
    context.close()


@pytest.fixture(scope="module")
def viewer_url() -> Iterator[str]:
    """`flyswatter view` on a free port, in its own process; its URL."""
    process = start_viewer()
    try:
        yield wait_for_url(process, SERVE_TIMEOUT)
    finally:
        stop_viewer(process, timeout=30)


def _keep(path: Path) -> None:
    """Copy a screenshot to $FLYSWATTER_SCREENSHOTS, when set."""
    folder = os.environ.get(SCREENSHOT_DIR_VARIABLE)
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(folder) / path.name)


def _project(
    point, camera: tuple[np.ndarray, np.ndarray], width: int, height: int
) -> tuple[int, int]:
    """Pixel of a world point [m] seen by a (position, look-at) camera, up +z."""
    position, look_at = camera
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offset = np.asarray(point, float) - position
    focal = 0.5 * height / math.tan(0.5 * scene.CAMERA_FOV)  # [px]
    depth = offset @ forward
    x = 0.5 * width + focal * (offset @ right) / depth
    y = 0.5 * height - focal * (offset @ up) / depth
    return round(x), round(y)


def _assert_robot_drawn(path: Path, camera: tuple[np.ndarray, np.ndarray]) -> None:
    """The screenshot is not blank, and the robot's base is drawn where the camera puts it."""
    import matplotlib.image

    image = (matplotlib.image.imread(path)[..., :3] * 255).astype(int)
    height, width = image.shape[:2]
    ground = np.median(image.reshape(-1, 3), axis=0)
    drawn = np.abs(image - ground).max(axis=2) > PIXEL_DIFFERENCE
    assert drawn.mean() > MIN_DRAWN_PIXELS, f"{path.name} is blank"
    x, y = _project(ROBOT_PROBE, camera, width, height)
    patch = drawn[
        max(0, y - PROBE_HALF_SIZE) : y + PROBE_HALF_SIZE,
        max(0, x - PROBE_HALF_SIZE) : x + PROBE_HALF_SIZE,
    ]
    assert patch.size > 0, f"the robot's base projects off {path.name} at {(x, y)}"
    assert patch.mean() > MIN_ROBOT_PIXELS, f"no robot drawn around {(x, y)} in {path.name}"


def _screenshot_when_drawn(page: Page, path: Path, camera) -> None:
    """Screenshot ``page`` into ``path`` once the robot is drawn (or at the timeout)."""
    deadline = time.monotonic() + DRAWN_TIMEOUT
    while True:
        page.screenshot(path=path)
        try:
            _assert_robot_drawn(path, camera)
            return
        except AssertionError:
            if time.monotonic() > deadline:
                raise
        page.wait_for_timeout(DRAWN_POLL)


def _row_inputs(page: Page, label: str):
    """The number inputs of the panel row labelled ``label``."""
    row = page.locator("label", has_text=label).locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]"
    )
    return row.locator("input.mantine-NumberInput-input")


def test_live_viewer_swats_and_shows_the_outcome(page: Page, viewer_url: str, tmp_path: Path):
    """Set a fly, pick a mode, Swat: the panel shows the simulator's outcome; the robot is drawn."""
    mode = _mode()
    expected = simulate(Scenario(FLY, BASKET), mode=mode)

    page.goto(viewer_url)
    swat = page.get_by_role("button", name="Swat")
    swat.wait_for(timeout=LOAD_TIMEOUT)
    page.get_by_text("Ready").wait_for(timeout=LOAD_TIMEOUT)  # the panel takes input
    page.add_style_tag(content=HIDE_NOTIFICATIONS)
    fly_inputs = _row_inputs(page, "Fly [m]")
    assert fly_inputs.count() == 3
    for box, value in zip(fly_inputs.all(), FLY, strict=True):
        box.fill(str(value))
        box.press("Tab")
    page.get_by_role("combobox", name="Mode", exact=True).click()
    page.get_by_role("option", name=mode, exact=True).click()
    speed = _row_inputs(page, "Playback speed").first
    speed.fill(SLOW_PLAYBACK)
    speed.press("Tab")
    page.get_by_text("Ready").wait_for(timeout=LOAD_TIMEOUT)

    swat.click()
    page.get_by_text("Swatting").wait_for(timeout=OUTCOME_TIMEOUT)
    # the playback is past the hit, the ball in flight (the progress line names the phase;
    # on a loaded machine one displayed frame can outlast the return, hence "done" too)
    page.get_by_text(re.compile(r"phase\s*(return|done)\b")).wait_for(timeout=OUTCOME_TIMEOUT)
    mid_swat = tmp_path / "viewer.png"
    page.screenshot(path=mid_swat)

    outcome = page.get_by_text(f"Status: {expected.status}")
    outcome.wait_for(timeout=OUTCOME_TIMEOUT)
    panel = page.locator("body").inner_text()
    assert f"In basket: {'yes' if expected.in_basket else 'no'}" in panel
    assert "Planning time:" in panel
    if expected.landing is not None:
        assert "Landing: (" + ", ".join(f"{v:.2f}" for v in expected.landing) in panel
    done = tmp_path / "viewer_outcome.png"
    page.screenshot(path=done)

    camera = scene.camera_view(
        (0.63, 0.63, 0.63), BASKET, shift_right=PANEL_SHIFT, aspect=VIEW_ASPECT
    )  # the app's default camera, set for its default fly
    for path in (mid_swat, done):
        _keep(path)
        _assert_robot_drawn(path, camera)


def test_replay_html_plays_from_file_with_no_network(page: Page, tmp_path: Path):
    """The replay HTML opens from file://, requests nothing else, and draws the robot."""
    result = simulate(Scenario(FLY, BASKET), mode=_mode())
    html = tmp_path / "replay.html"
    replay.write_html(result, html)

    requested: list[str] = []
    page.on("request", lambda request: requested.append(request.url))
    page.route(re.compile(r"^(?!file:|data:|blob:).*"), lambda route: route.abort())
    page.goto(html.as_uri())
    page.add_style_tag(content=HIDE_NOTIFICATIONS)
    shot = tmp_path / "replay.png"
    camera = scene.camera_view(result.record.fly, result.record.basket)
    _screenshot_when_drawn(page, shot, camera)

    remote = [url for url in requested if not url.startswith(("file:", "data:", "blob:"))]
    assert remote == []
    _keep(shot)
    _assert_robot_drawn(shot, camera)
