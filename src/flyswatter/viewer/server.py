"""Serving the live viewer: bind a viser server, build the app in it, block until Ctrl-C."""

from __future__ import annotations

import time

import viser

from flyswatter.viewer.app import PANEL_TITLE, ViewerApp

DEFAULT_HOST = "127.0.0.1"  # loopback only unless --host says otherwise
DEFAULT_PORT = 8080
IDLE_SLEEP = 3600.0  # [s] between wake-ups of serve()'s main thread


def viewer_url(server: viser.ViserServer) -> str:
    """The address to open in a browser."""
    host = server.get_host()
    shown = "localhost" if host in ("0.0.0.0", "::") else host
    return f"http://{shown}:{server.get_port()}"


def start(
    host: str = DEFAULT_HOST, port: int = DEFAULT_PORT
) -> tuple[viser.ViserServer, ViewerApp]:
    """Start the viewer without blocking: (server, app). Stop it with ``server.stop()``.

    Args:
        host: the address to bind; 127.0.0.1 (this machine only) by default.
        port: the port; if it is taken, viser takes the next free one.
    """
    server = viser.ViserServer(host=host, port=port, label=PANEL_TITLE)
    return server, ViewerApp(server)


def serve(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
    """Serve the live viewer, print the URL to open, and block until Ctrl-C.

    Args:
        host: the address to bind; 127.0.0.1 (this machine only) by default;
            give 0.0.0.0 to reach it from other machines.
        port: the port; if it is taken, viser takes the next free one.
    """
    server, _ = start(host, port)
    print(f"flyswatter viewer: open {viewer_url(server)} (Ctrl-C stops it)", flush=True)
    try:
        while True:
            time.sleep(IDLE_SLEEP)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
