"""``spherikin serve``: a live workbench in the browser, and an HTTP API under it.

The page shows the report's 3-D view of a mechanism with its instant poles, one slider per
input (each value solved on the file's assembly branch), the badge, the measures and the
pole table, the map of the input plane of a 2-dof mechanism, editable dimensions for a
family of ``spherikin new`` and exports; every change is one request to the server, which
analyses the pose as ``spherikin analyze`` does (docs/serve.md).

* :mod:`.core`: what is computed, without the web framework;
* :mod:`.app`: the Starlette application (routes, limits, errors);
* :mod:`.page`: the page and its script.

The web framework (``pip install 'spherikin[serve]'``) is imported only here.
"""

from __future__ import annotations

import socket
from typing import Any

from ..errors import InputError

#: Host names of the loopback interface (a server bound there is reachable from this
#: machine only).
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def is_loopback(host: str) -> bool:
    """Whether `host` is an address of the loopback interface only."""
    return host in LOOPBACK or host.startswith("127.")


def listen(host: str, port: int) -> socket.socket:
    """A socket bound to `host`:`port` and listening (port 0: a free one).

    Raises
    ------
    InputError
        Where it cannot be bound (the port in use, an unknown host).
    """
    if not 0 <= port <= 65535:
        raise InputError("expected a port between 0 and 65535", "port", value=port)
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise InputError(f"cannot resolve the host: {exc.strerror}", "host", value=host) from None
    family, _, _, _, address = infos[0]
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
    except OSError as exc:
        sock.close()
        raise InputError(f"cannot listen on {host}:{port}: {exc.strerror}", "port", value=port) from None
    sock.listen(64)
    sock.set_inheritable(True)
    return sock


def warm(mech: str) -> None:
    """Analyse the opening mechanism once, so that the first slider move finds the
    kernels loaded."""
    from ..errors import SpherikinError
    from . import core

    m = core.mechanism(mech)
    for turn in (1.0, 0.0):  # a pose at a dead centre or beyond one only warms less
        try:
            core.pose(m, {n: turn for n in m.inputs})
            return
        except SpherikinError:
            continue


def serve(mech: str, sock: socket.socket, ready: Any = None) -> None:
    """Serve the workbench on a listening socket (from :func:`listen`) until interrupted.

    Parameters
    ----------
    mech : str
        The mechanism the page opens on: a built-in's name or a file's text.
    ready : callable, optional
        Called once the server answers.
    """
    import uvicorn

    from .app import create_app

    host = sock.getsockname()[0]
    # on the loopback address, only requests that name it (no DNS rebinding); IPv6 hosts
    # are written [::1], which the middleware does not read: no guard there
    trusted = ["127.0.0.1", "localhost", host] if is_loopback(host) and ":" not in host else None
    app = create_app(mech, trusted_hosts=trusted)
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off")
    server = uvicorn.Server(config)
    if ready is not None:
        original = server.startup

        async def startup(sockets: Any = None) -> None:
            await original(sockets=sockets)
            ready()

        server.startup = startup  # type: ignore[method-assign]
    server.run(sockets=[sock])


__all__ = ["LOOPBACK", "is_loopback", "listen", "serve", "warm"]
