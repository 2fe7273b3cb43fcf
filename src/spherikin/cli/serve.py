"""`spherikin serve`: the live workbench (imports its web framework when it runs)."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.markup import escape

from ..errors import InputError
from ._app import MECH_HELP, app, console, err_console, load


@app.command("serve")
def serve_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)] = "four-bar",
    port: Annotated[int, typer.Option(help="The port to listen on (0: a free one).")] = 8000,
    host: Annotated[str, typer.Option(help=(
        "The address to listen on. The default, 127.0.0.1, answers this machine only; any other "
        "lets others on the network use the workbench."))] = "127.0.0.1",
) -> None:
    """A live workbench in the browser: sliders per input, poles, badge, map, editable
    dimensions, exports; and an HTTP API (docs/serve.md). Ctrl-C stops it."""
    from pathlib import Path

    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401

        from .. import serve as workbench
    except ImportError as exc:
        raise InputError(f"serve needs the serve extra ({exc.name}): pip install 'spherikin[serve]'") from None
    load(mech)  # the command line's errors for a bad file or name
    start = mech
    path = Path(mech)
    if path.is_file():
        start = path.read_text(encoding="utf-8-sig")
    if not workbench.is_loopback(host):
        err_console.print(f"warning: listening on {escape(host)}: anyone who can reach this machine on port {port} "
                          "can use the workbench (there is no authentication); the default 127.0.0.1 answers "
                          "this machine only", highlight=False, soft_wrap=True)
    sock = workbench.listen(host, port)
    workbench.warm(start)
    bound, actual = sock.getsockname()[:2]
    shown = f"[{bound}]" if ":" in bound else bound

    def ready() -> None:
        console.print(f"spherikin serve: http://{shown}:{actual}/ (Ctrl-C stops)", highlight=False, soft_wrap=True)

    workbench.serve(start, sock, ready)
