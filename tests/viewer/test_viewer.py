"""The viewer without a browser: playback maths, plots, panel logic, replays, serving."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

from flyswatter.config import WORLD
from flyswatter.model.ballistics import min_norm_flight
from flyswatter.model.scenario import Scenario
from flyswatter.simulation.result import EpisodeResult
from flyswatter.simulation.system import simulate
from helpers.viewer_process import start_viewer, stop_viewer, wait_for_url

pytest.importorskip("viser", reason="the viewer extra (viser) is not installed")

from flyswatter.viewer import playback, plots, replay, scene
from flyswatter.viewer.app import DEFAULT_BASKET, DEFAULT_FLY, ViewerApp
from flyswatter.viewer.server import DEFAULT_HOST, serve, start
from helpers.scripts import run_code

FLY = (0.63, 0.63, 0.63)  # [m]: a report case that seed mode lands
BASKET = (3.0, -2.0, 0.0)  # [m]
SERVE_TIMEOUT = 120.0  # [s] for the viewer process to print its URL
EPISODE_TIMEOUT = 60.0  # [s] for a swat in the app to finish
FAR_FLY = (2.0, 0.0, 0.5)  # [m]: 2 m from the shoulder, beyond the UR10's reach
FAST_PLAYBACK = 3.0  # episode seconds per wall second in the app tests
LOOPBACK_HEX = "0100007F"  # 127.0.0.1 as /proc/net/tcp writes it
TCP_LISTEN = "0A"  # socket state LISTEN in /proc/net/tcp


@pytest.fixture(scope="module")
def seed_result() -> EpisodeResult:
    """One seed-mode episode that hits and lands."""
    return simulate(Scenario(FLY, BASKET), mode="seed")


@pytest.fixture(scope="module")
def app():
    """A live viewer app on a free loopback port (no browser attached)."""
    server, viewer = start(port=0)
    yield viewer
    server.stop()


@pytest.fixture
def fresh_app(app: ViewerApp) -> ViewerApp:
    """The module's app, reset to its defaults."""
    app.reset()
    return app


# -- playback -----------------------------------------------------------------


def test_frame_times_span_the_episode_at_the_playback_speed():
    """Frames start at 0, end exactly at the duration, and step speed / rate."""
    times = playback.frame_times(2.0, speed=0.5, rate=30.0)
    assert times[0] == 0.0
    assert times[-1] == pytest.approx(2.0)
    assert np.allclose(np.diff(times[:-1]), 0.5 / 30.0)
    assert np.all(np.diff(times) > 0.0)


def test_frame_times_of_an_empty_episode_is_one_frame():
    """A zero-length episode (an unreachable fly) shows one frame."""
    assert playback.frame_times(0.0).tolist() == [0.0]


def test_frame_indices_never_skip_the_impact(seed_result: EpisodeResult):
    """Whatever the playback speed, some frame shows the contact sample."""
    record = seed_result.record
    for speed in (0.25, 1.0, 3.0):
        _, indices = playback.frame_indices(record, speed=speed)
        assert record.contact_index in indices
        assert np.all(np.diff(indices) >= 0)


def test_predicted_path_runs_from_the_fly_to_the_basket():
    """The predicted path starts at the fly and ends at the ballistic target."""
    fly, basket = np.array(FLY), np.array(BASKET)
    ballistic = min_norm_flight(fly, basket, WORLD.default_gravity)
    path = playback.predicted_path(fly, ballistic, WORLD.default_gravity)
    assert path.shape == (playback.PREDICTED_PATH_POINTS, 3)
    assert np.allclose(path[0], fly)
    assert np.allclose(path[-1], basket, atol=1e-9)


def test_ball_trace_starts_at_contact_and_is_thinned(seed_result: EpisodeResult):
    """The trace is empty before the impact, then starts at the fly and ends at the frame."""
    record = seed_result.record
    assert playback.ball_trace(record, record.contact_index).shape == (0, 3)
    last = len(record) - 1
    trace = playback.ball_trace(record, last, max_points=50)
    assert len(trace) <= 51
    assert np.allclose(trace[0], record.fly)
    assert np.allclose(trace[-1], record.ball_pos[last])


def test_outcome_text_states_status_landing_error_basket_and_planning(
    seed_result: EpisodeResult,
):
    """The outcome names the status, landing, error, basket verdict and planning time."""
    text = playback.outcome_markdown(seed_result)
    assert text.startswith(f"**Status: {seed_result.status}**")
    for field in ("Landing:", "Error:", "In basket:", "Planning time:"):
        assert field in text


def test_outcome_text_of_an_unreachable_fly_gives_the_reason():
    """An unreachable result shows the planner's reason."""
    result = EpisodeResult(
        mode="precise",
        physics="kinematic",
        fly=list(FLY),
        basket=list(BASKET),
        gravity=-1.0,
        status="unreachable",
        hit=False,
        contact_time=None,
        landing=None,
        error=None,
        in_basket=False,
        plan_time_ms=3.0,
        reason="the fly is out of the arm's reach",
    )
    text = playback.outcome_markdown(result)
    assert "Status: unreachable" in text
    assert "out of the arm's reach" in text


# -- plots --------------------------------------------------------------------


def test_plots_render_as_nonblank_images(seed_result: EpisodeResult):
    """Both plots are RGB images with drawn content."""
    planned = float(np.linalg.norm(seed_result.planned_launch_velocity))
    for image in (
        plots.joint_speed_image(seed_result.record),
        plots.tip_speed_image(seed_result.record, planned),
    ):
        assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
        assert np.mean(np.any(image < 200, axis=2)) > 0.02  # lines and text on white


def test_plots_do_not_load_pyplot():
    """The plots use matplotlib's Agg canvas directly, never pyplot's global state."""
    code = "import flyswatter.viewer.plots, sys; print('matplotlib.pyplot' in sys.modules)"
    out = run_code(code)
    assert out.strip() == "False"


# -- scene --------------------------------------------------------------------


def test_default_camera_sees_robot_fly_and_basket_in_front():
    """The default camera looks at the scene: robot, fly and basket are ahead of it."""
    position, look_at = scene.camera_view(FLY, BASKET)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    for point in (np.zeros(3), np.array(FLY), np.array(BASKET)):
        ahead = (point - position) @ forward
        assert ahead > 0.0
        off_axis = np.linalg.norm((point - position) - ahead * forward) / ahead
        assert off_axis < math.tan(0.5 * scene.CAMERA_FOV) * scene.CAMERA_ASPECT


def test_default_camera_shows_robot_left_of_basket():
    """The robot is on the left of the screen, the basket on its right."""
    position, look_at = scene.camera_view(FLY, BASKET)
    forward = look_at - position
    right = np.cross(forward, (0.0, 0.0, 1.0))
    assert (np.array(BASKET) - np.zeros(3)) @ right > 0.0


def test_basket_mesh_has_the_contract_radius():
    """The drawn basket is as wide as SPEC.md's basket and stands on the ground."""
    mesh = scene.basket_mesh()
    radial = np.linalg.norm(mesh.vertices[:, :2], axis=1)
    assert radial.max() == pytest.approx(WORLD.basket_radius, rel=1e-6)
    assert mesh.vertices[:, 2].min() == pytest.approx(0.0, abs=1e-12)


# -- the live app, driven from Python -----------------------------------------


def test_app_draws_the_simulators_own_robot_model(fresh_app: ViewerApp):
    """Every visual geometry object of SwatterRobot, swatter included, is in the scene."""
    names = [g.name for g in fresh_app.robot.visual_model.geometryObjects]
    assert "swatter_plate" in names and "swatter_handle" in names
    drawn = fresh_app.scene.visualizer.frames
    for name in names:
        assert f"{scene.ROBOT_ROOT}/visual/{name}" in drawn


def test_inputs_move_the_gizmos(fresh_app: ViewerApp):
    """Typing a fly or basket position moves its gizmo there."""
    fresh_app.fly_input.value = (0.7, -0.4, 0.5)
    fresh_app.basket_input.value = (2.5, 1.5)
    assert np.allclose(fresh_app.fly_gizmo.position, (0.7, -0.4, 0.5))
    assert np.allclose(fresh_app.basket_gizmo.position, (2.5, 1.5, 0.0))


def test_gizmos_move_the_inputs(fresh_app: ViewerApp):
    """Dragging a gizmo writes its (rounded) position into the number inputs."""
    fresh_app.fly_gizmo.position = (0.81234, 0.1, 0.45678)
    fresh_app.basket_gizmo.position = (2.2, -1.3, 0.0)
    fresh_app._gizmo_moved()  # what the gizmos' drag callback runs
    assert np.allclose(fresh_app.fly_input.value, (0.812, 0.1, 0.457))
    assert np.allclose(fresh_app.basket_input.value, (2.2, -1.3))


def test_invalid_fly_is_explained_in_the_panel(fresh_app: ViewerApp):
    """A fly inside the base sphere is refused in the panel, with the reason."""
    fresh_app.fly_input.value = (0.1, 0.0, 0.1)
    assert "Cannot swat" in fresh_app.status.content
    assert "base sphere" in fresh_app.status.content
    fresh_app.swat()
    assert fresh_app.wait(EPISODE_TIMEOUT)
    assert "base sphere" in fresh_app.status.content


def test_swat_reaches_an_outcome_in_the_panel(fresh_app: ViewerApp):
    """Swat plans, animates and ends with the outcome, plots shown."""
    fresh_app.mode_input.value = "seed"
    fresh_app.speed_input.value = FAST_PLAYBACK
    fresh_app.swat()
    assert fresh_app.wait(EPISODE_TIMEOUT)
    assert fresh_app.status.content.startswith("**Status: landed**")
    assert "In basket:" in fresh_app.status.content
    assert fresh_app.joint_plot.visible and fresh_app.tip_plot.visible
    assert fresh_app.last_result is not None and fresh_app.last_result.hit


def test_swat_in_mujoco_replays_the_mujoco_episode(fresh_app: ViewerApp):
    """With the MuJoCo backend chosen, the episode shown is MuJoCo's, and it lands."""
    fresh_app.mode_input.value = "precise"
    fresh_app.physics_input.value = "mujoco"
    fresh_app.speed_input.value = FAST_PLAYBACK
    fresh_app.swat()
    assert fresh_app.wait(EPISODE_TIMEOUT)
    result = fresh_app.last_result
    assert result is not None and result.physics == "mujoco" and result.in_basket
    assert fresh_app.status.content.startswith("**Status: landed**")
    fresh_app.reset()
    assert fresh_app.physics_input.value == "kinematic"


def test_unreachable_fly_is_explained_in_the_panel(fresh_app: ViewerApp):
    """A fly beyond the arm's reach ends with the planner's reason in the panel."""
    fresh_app.mode_input.value = "precise"
    fresh_app.fly_input.value = FAR_FLY
    fresh_app.swat()
    assert fresh_app.wait(EPISODE_TIMEOUT)
    assert fresh_app.last_result is not None
    assert fresh_app.last_result.status == "unreachable"
    assert "Status: unreachable" in fresh_app.status.content
    assert fresh_app.last_result.reason in fresh_app.status.content


def test_reset_restores_the_defaults(fresh_app: ViewerApp):
    """Reset puts the fly, the basket and the gizmos back where they started."""
    fresh_app.fly_input.value = (0.9, 0.2, 0.3)
    fresh_app.reset()
    assert np.allclose(fresh_app.fly_input.value, DEFAULT_FLY)
    assert np.allclose(fresh_app.basket_input.value, DEFAULT_BASKET)
    assert np.allclose(fresh_app.fly_gizmo.position, DEFAULT_FLY)
    assert "Ready" in fresh_app.status.content


def test_a_mode_that_is_not_installed_is_explained(monkeypatch: pytest.MonkeyPatch):
    """A mode whose planner cannot be imported is reported in the panel, not raised."""
    import flyswatter.simulation.system as system_module

    real = system_module.make_planner

    def without_precise(mode, robot=None, config=None):
        if mode == "precise":
            raise ImportError("No module named 'flyswatter.planning.precise'")
        return real(mode, robot, config)

    monkeypatch.setattr(system_module, "make_planner", without_precise)
    server, viewer = start(port=0)
    try:
        assert viewer.mode_input.value == "seed"  # the default falls back to what exists
        viewer.mode_input.value = "precise"
        assert "precise mode is not available" in viewer.status.content
        viewer.swat()
        assert viewer.wait(EPISODE_TIMEOUT)
        assert "precise mode is not available" in viewer.status.content
    finally:
        server.stop()


# -- serving ------------------------------------------------------------------


def test_serve_binds_loopback_by_default():
    """serve() and `flyswatter view` default to 127.0.0.1."""
    import inspect

    from flyswatter.cli import build_parser

    assert DEFAULT_HOST == "127.0.0.1"
    assert inspect.signature(serve).parameters["host"].default == "127.0.0.1"
    assert build_parser().parse_args(["view"]).host == "127.0.0.1"


def _listening_addresses(port: int, table: str = "/proc/net/tcp") -> list[str]:
    """Local addresses (hex, as ``table`` writes them) of the sockets listening on ``port``."""
    if not Path(table).exists():
        return []
    addresses = []
    for line in Path(table).read_text().splitlines()[1:]:
        fields = line.split()
        address, port_hex = fields[1].split(":")
        if int(port_hex, 16) == port and fields[3] == TCP_LISTEN:
            addresses.append(address)
    return addresses


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_flyswatter_view_prints_its_url_listens_on_loopback_and_stops_on_ctrl_c():
    """`flyswatter view` prints the URL, listens on 127.0.0.1 only, and exits 0 on Ctrl-C."""
    process = start_viewer()
    try:
        url = wait_for_url(process, SERVE_TIMEOUT)
        assert url.startswith("http://127.0.0.1:")
        port = int(url.rsplit(":", 1)[1])
        assert _listening_addresses(port) == [LOOPBACK_HEX]
        assert _listening_addresses(port, "/proc/net/tcp6") == []  # no IPv6 "any" either
        import urllib.request

        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200
            assert b"<html" in response.read(2000).lower()
        # drain the rest of its output meanwhile: a full pipe would block its exit
        assert process.stdout is not None
        rest: list[str] = []
        reader = threading.Thread(target=lambda: rest.extend(process.stdout), daemon=True)
        reader.start()
        process.send_signal(signal.SIGINT)
        try:
            status = process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            process.kill()
            reader.join(5)
            raise AssertionError(
                f"no exit 60 s after Ctrl-C; it printed {''.join(rest)!r}"
            ) from None
        assert status == 0, "".join(rest)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_flyswatter_view_on_a_busy_port_says_which_port_it_serves_on():
    """A taken --port: viser moves on to a free one, and one line says which."""
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        busy = taken.getsockname()[1]
        process = start_viewer(busy)
        try:
            before: list[str] = []
            url = wait_for_url(process, SERVE_TIMEOUT, before)
            port = int(url.rsplit(":", 1)[1])
            assert port != busy
            notes = [line for line in before if "in use" in line]
            assert notes == [f"flyswatter viewer: port {busy} is in use; serving on {port} instead"]
        finally:
            stop_viewer(process)


def test_check_host_refuses_an_address_this_machine_does_not_have():
    """Unroutable or invalid hosts are refused before viser is started."""
    from flyswatter.errors import FlyswatterError
    from flyswatter.viewer.server import check_host

    check_host("127.0.0.1")
    check_host("localhost")
    with pytest.raises(FlyswatterError, match="not an address of this machine"):
        check_host("10.255.255.1")
    with pytest.raises(FlyswatterError, match="not an IP address or a known host name"):
        check_host("999.1.1.1")


# -- replays ------------------------------------------------------------------

REMOTE_REFERENCE = re.compile(
    r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//|url\(\s*["']?(?:https?:)?//|@import\s+["']?(?:https?:)?//""",
    re.IGNORECASE,
)


def test_write_html_is_one_self_contained_file(seed_result: EpisodeResult, tmp_path: Path):
    """The HTML replay embeds the client and the recording, and loads nothing remote."""
    path = tmp_path / "replay.html"
    replay.write_html(seed_result, path)
    html = path.read_text(encoding="utf-8")
    assert "window.__VISER_EMBED_DATA__=" in html
    assert REMOTE_REFERENCE.search(html) is None
    assert "<script src=" not in html.replace(" ", "")


def _decode_recording(data: bytes) -> dict:
    """viser's recording: 8-byte size, zstd of (8-byte msgpack length, msgpack, buffers)."""
    import msgspec
    import zstandard

    size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=size)
    length = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + length])


def test_write_viser_records_the_whole_episode(seed_result: EpisodeResult, tmp_path: Path):
    """The .viser file lasts the episode (plus the end hold) and holds many frames."""
    path = tmp_path / "replay.viser"
    replay.write_viser(seed_result, path)
    recording = _decode_recording(path.read_bytes())
    expected = seed_result.record.t[-1] + replay.END_HOLD
    assert recording["durationSeconds"] == pytest.approx(expected, abs=2.0 / playback.DISPLAY_RATE)
    frames = len(playback.frame_indices(seed_result.record)[1])
    assert len(recording["messages"]) > frames


@pytest.mark.parametrize("write", ["write_html", "write_viser"])
def test_an_interrupted_replay_keeps_the_earlier_file(
    seed_result: EpisodeResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, write: str
):
    """Interrupted before its bytes are safely on disk, a replay leaves an earlier file of
    its name as it was, and no temporary beside it."""
    import os

    path = tmp_path / "replay.out"
    path.write_text("earlier")

    def interrupted(fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        getattr(replay, write)(seed_result, path)
    assert path.read_text() == "earlier"
    assert [p.name for p in tmp_path.iterdir()] == ["replay.out"]


def test_swat_json_stays_one_object_with_html_and_viser(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    """`flyswatter swat --json --html --viser` writes both files, prints only the JSON on
    stdout, and one line naming each file on stderr."""
    from flyswatter import cli

    html, viser_file = tmp_path / "r.html", tmp_path / "r.viser"
    argv = ["swat", "--fly", *map(str, FLY), "--basket", *map(str, BASKET), "--mode", "seed"]
    status = cli.main([*argv, "--json", "--html", str(html), "--viser", str(viser_file)])
    assert status == cli.EXIT_OK
    out, err = capsys.readouterr()
    assert json.loads(out)["status"] == "landed"
    assert html.stat().st_size > 0 and viser_file.stat().st_size > 0
    lines = err.strip().splitlines()
    assert len(lines) == 2
    assert lines[0].endswith(f"-> {html}") and lines[1].endswith(f"-> {viser_file}")


def test_replay_refuses_an_unwritable_path(seed_result: EpisodeResult, tmp_path: Path):
    """Writing into a missing folder raises the package's error with the path."""
    from flyswatter.errors import FlyswatterError

    with pytest.raises(FlyswatterError, match="cannot write the replay"):
        replay.write_viser(seed_result, tmp_path / "missing" / "r.viser")


# -- the core stays free of the viewer ----------------------------------------


def test_core_and_viewer_package_import_neither_viser_nor_matplotlib():
    """The core modules and `import flyswatter.viewer` load neither viser nor matplotlib."""
    code = (
        "import sys, flyswatter.cli, flyswatter.simulation.episode, "
        "flyswatter.simulation.registry, "
        "flyswatter.planning.precise, flyswatter.controllers.precise, "
        "flyswatter.physics.kinematic, "
        "flyswatter.viewer; print(sorted(m for m in ('viser', 'matplotlib') if m in sys.modules))"
    )
    out = run_code(code)
    assert out.strip() == "[]"


def test_robot_meshes_load_without_pycollada(monkeypatch: pytest.MonkeyPatch):
    """Without pycollada, the UR10's .dae meshes are drawn from Pinocchio's own triangles."""
    import viser

    from flyswatter.model.robot import SwatterRobot

    monkeypatch.setattr(scene, "COLLADA_AVAILABLE", False)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        world = scene.SwatScene(server, SwatterRobot())
        for geometry in world.robot.visual_model.geometryObjects:
            assert f"{scene.ROBOT_ROOT}/visual/{geometry.name}" in world.visualizer.frames
    finally:
        server.stop()
