"""The workbench's web application (Starlette): the page, plotly.js and the HTTP API.

Routes (docs/serve.md):

* ``GET /``: the page; ``GET /plotly.min.js``: the installed plotly's plotly.js;
* ``GET /api/catalogue``: the built-ins and the families with their dimensions;
* ``POST /api/mechanism``: ``{"mechanism": NAME or TEXT}`` or ``{"family", "dimensions"}``
  → the mechanism's text, inputs and 3-D figure;
* ``POST /api/analyze``: ``{"mechanism", "inputs": {NAME: deg}}`` → the JSON of
  ``spherikin analyze --json``;
* ``POST /api/pose``: the same request → the analysis, the drawing, badge and pole table;
* ``POST /api/map``: ``{"mechanism"}`` (two inputs) → the map figure;
* ``POST /api/sweep``: ``{"mechanism", "input", "range": [start, stop, step]}`` → a sweep.

Bad input is answered ``400`` with ``{"error": MESSAGE}`` (the command line's message);
an input the mechanism cannot reach ``422``; a body over :data:`MAX_BODY` bytes ``413``;
anything unexpected ``500``, and the server goes on.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, Response
from starlette.routing import Route

from . import core
from .page import page_html

MAX_BODY = core.MAX_BODY


class BadRequest(Exception):
    """A request that is not JSON or too large: its status and message."""

    def __init__(self, status: int, text: str) -> None:
        super().__init__(text)
        self.status = status


def _json(data: Any, status: int = 200) -> Response:
    body = json.dumps(data, allow_nan=False, separators=(",", ":"))
    return Response(body, status_code=status, media_type="application/json")


def _error(status: int, text: str) -> Response:
    return _json({"error": text}, status)


#: Bytes of an oversized body read and discarded before the 413 (so that the client,
#: still sending, reads the answer); beyond it the connection is closed.
DRAIN = 64_000_000


async def _too_large(stream: AsyncIterator[bytes], seen: int) -> BadRequest:
    async for chunk in stream:
        seen += len(chunk)
        if seen > DRAIN:
            break
    return BadRequest(413, f"the request is larger than {MAX_BODY:,} bytes")


async def _body(request: Request) -> dict[str, Any]:
    stream = request.stream()
    length = request.headers.get("content-length")
    if length is not None and (not length.isdigit() or int(length) > MAX_BODY):
        raise await _too_large(stream, 0)
    chunks, size = [], 0
    async for chunk in stream:
        size += len(chunk)
        if size > MAX_BODY:
            raise await _too_large(stream, size)
        chunks.append(chunk)
    raw = b"".join(chunks)
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise BadRequest(400, f"invalid JSON: not UTF-8 (bad byte at offset {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise BadRequest(400, f"invalid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    except RecursionError:
        raise BadRequest(400, "invalid JSON: nested too deeply") from None
    except ValueError as exc:
        raise BadRequest(400, f"invalid JSON: {str(exc).split(';')[0]}") from None
    if not isinstance(data, dict):
        raise BadRequest(400, "expected a JSON object")
    return data


def _locked(fn: Callable[..., Any], *args: Any) -> Any:
    with core.LOCK:
        return fn(*args)


def endpoint(compute: Callable[[dict[str, Any]], Any]) -> Callable[[Request], Awaitable[Response]]:
    """A POST route: the JSON body → `compute` (in a thread, one at a time) → JSON; errors
    as their status and message."""

    @functools.wraps(compute)
    async def route(request: Request) -> Response:
        try:
            data = await _body(request)
            return _json(await run_in_threadpool(_locked, compute, data))
        except BadRequest as exc:
            return _error(exc.status, str(exc))
        except core.AssemblyError as exc:
            return _error(422, core.message(exc))
        except core.SpherikinError as exc:
            return _error(400, core.message(exc))
        except Exception as exc:  # noqa: BLE001  (the server stays up; the page shows it)
            return _error(500, f"internal error: {type(exc).__name__}: {exc}")

    return route


def _tol(data: dict[str, Any]) -> float:
    tol = data.get("tol", 1e-9)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not math.isfinite(tol):
        raise core.InputError("expected a positive number", "tol", value=tol)
    from ..analysis import check_tol

    return check_tol(float(tol))


def _analyze(data: dict[str, Any]) -> Any:
    mech = core.mechanism(data.get("mechanism"))
    values = core.input_values(mech, data.get("inputs"), data.get("absolute"))
    return core.analysis_json(mech, values, _tol(data))[1]


def _pose(data: dict[str, Any]) -> Any:
    return core.pose(core.mechanism(data.get("mechanism")), data.get("inputs"), data.get("absolute"), data.get("view"))


def _mechanism(data: dict[str, Any]) -> Any:
    if "family" in data:
        text = core.family_text(data.get("family"), data.get("dimensions", {}))
    else:
        text = core.mechanism_text(data.get("mechanism"))
    return core.describe(core.mechanism(text), text)


def _map(data: dict[str, Any]) -> Any:
    return core.input_map(core.mechanism(data.get("mechanism")))


def _sweep(data: dict[str, Any]) -> Any:
    return core.sweep(core.mechanism(data.get("mechanism")), data.get("input"), data.get("range"))


def _catalogue(_data: dict[str, Any]) -> Any:
    from ..spec import builtin_names

    return {"builtins": builtin_names(), "families": core.families()}


@functools.lru_cache(maxsize=1)
def _plotly_js() -> bytes:
    from plotly.offline import get_plotlyjs

    return get_plotlyjs().encode("utf-8")


def create_app(mech: str = "four-bar", trusted_hosts: list[str] | None = None) -> Starlette:
    """The application; the page opens on `mech` (a built-in's name or a file's text).

    Parameters
    ----------
    trusted_hosts : list of str, optional
        The ``Host`` headers answered (others get 400): a guard against DNS rebinding
        for a server on the loopback address. None answers any.
    """
    start = json.dumps(mech)

    async def index(_request: Request) -> Response:
        return HTMLResponse(page_html(start), headers={"Cache-Control": "no-store"})

    async def plotly(_request: Request) -> Response:
        return Response(_plotly_js(), media_type="application/javascript",
                        headers={"Cache-Control": "max-age=86400"})

    async def catalogue(_request: Request) -> Response:
        return _json(await run_in_threadpool(_locked, _catalogue, {}))

    routes = [
        Route("/", index), Route("/plotly.min.js", plotly), Route("/api/catalogue", catalogue),
        Route("/api/mechanism", endpoint(_mechanism), methods=["POST"]),
        Route("/api/analyze", endpoint(_analyze), methods=["POST"]),
        Route("/api/pose", endpoint(_pose), methods=["POST"]),
        Route("/api/map", endpoint(_map), methods=["POST"]),
        Route("/api/sweep", endpoint(_sweep), methods=["POST"]),
    ]
    middleware = [] if trusted_hosts is None else [Middleware(TrustedHostMiddleware, allowed_hosts=trusted_hosts)]
    return Starlette(routes=routes, middleware=middleware)


__all__ = ["MAX_BODY", "create_app", "endpoint"]
