"""Serving the live viewer: bind a viser server, build the app in it, block until Ctrl-C.

The address is tried before viser is started (viser tries a thousand ports on
an address it cannot bind and then waits for ever), and before viser and the
robot model are loaded, so that a bad ``--host`` is refused at once.
"""

from __future__ import annotations

import socket
import sys
import time
from typing import TYPE_CHECKING

from flyswatter.errors import FlyswatterError

if TYPE_CHECKING:
    import viser

    from flyswatter.viewer.app import ViewerApp

DEFAULT_HOST = "127.0.0.1"  # loopback only unless --host says otherwise
DEFAULT_PORT = 8080
IDLE_SLEEP = 3600.0  # [s] between wake-ups of serve()'s main thread


def viewer_url(server: viser.ViserServer) -> str:
    """The address to open in a browser."""
    host = server.get_host()
    shown = "localhost" if host in ("0.0.0.0", "::") else host
    return f"http://{shown}:{server.get_port()}"


def check_host(host: str) -> None:
    """Refuse a host this machine cannot listen on.

    Raises:
        FlyswatterError: ``host`` is neither an address nor a name that resolves,
            or it is not an address of this machine.
    """
    try:
        family, kind, protocol, _, address = socket.getaddrinfo(
            host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )[0]
    except (socket.gaierror, UnicodeError):
        raise FlyswatterError(
            f"cannot serve on {host!r}: it is not an IP address or a known host name"
        ) from None
    with socket.socket(family, kind, protocol) as probe:
        try:
            probe.bind(address)  # port 0: any free port, so only the address is tried
        except OSError as exc:
            raise FlyswatterError(
                f"cannot serve on {host!r}: it is not an address of this machine ({exc.strerror})"
            ) from None


def start(
    host: str = DEFAULT_HOST, port: int = DEFAULT_PORT
) -> tuple[viser.ViserServer, ViewerApp]:
    """Start the viewer without blocking: (server, app). Stop it with ``server.stop()``.

    Args:
        host: the address to bind; 127.0.0.1 (this machine only) by default.
        port: the port; if it is taken, viser takes the next free one.

    Raises:
        FlyswatterError: for a host this machine cannot listen on (:func:`check_host`).
    """
    check_host(host)
    import viser

    from flyswatter.viewer.app import PANEL_TITLE, ViewerApp

    server = viser.ViserServer(host=host, port=port, label=PANEL_TITLE)
    return server, ViewerApp(server)


def serve(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
    """Serve the live viewer, print the URL to open, and block until Ctrl-C.

    Args:
        host: the address to bind; 127.0.0.1 (this machine only) by default;
            give 0.0.0.0 to reach it from other machines.
        port: the port; if it is taken, viser takes the next free one, and a
            line on stderr says which.
    """
    server, _ = start(host, port)
    if port != 0 and server.get_port() != port:
        print(
            f"flyswatter viewer: port {port} is in use; serving on {server.get_port()} instead",
            file=sys.stderr,
            flush=True,
        )
    print(f"flyswatter viewer: open {viewer_url(server)} (Ctrl-C stops it)", flush=True)
    try:
        while True:
            time.sleep(IDLE_SLEEP)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
