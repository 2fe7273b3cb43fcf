"""The spherikin command line: parses, calls the library, formats.

Exit status: 0 on success, 2 on bad input (file, arguments), 3 where the mechanism
cannot reach the requested inputs.
"""

from __future__ import annotations

import os
import signal
import sys
import threading


def _interrupted_at_start(signum: int, frame: object) -> None:  # pragma: no cover - timing
    """Ctrl-C while the command line's modules are imported: one line, status 130."""
    sys.stderr.write("interrupted\n")
    sys.stderr.flush()
    os._exit(130)


# Ctrl-C during the imports below (typer, rich, the commands) would print a traceback of
# the import machinery; until they are done it prints one line instead. Only where Python's
# own handler is in place (not under a caller that installed its own).
_AT_START = threading.current_thread() is threading.main_thread() and \
    signal.getsignal(signal.SIGINT) is signal.default_int_handler
if _AT_START:
    signal.signal(signal.SIGINT, _interrupted_at_start)

try:  # (the handler is put back even where an import fails)
    import re
    import warnings
    from collections.abc import Callable
    from typing import Any

    import click
    import typer
    from rich.markup import escape

    from ..errors import AssemblyError, SpecWarning, SpherikinError
    from . import analyze as _analyze  # noqa: F401  (registers commands)
    from . import certify as _certify  # noqa: F401  (registers certify)
    from . import design_opt as _design_opt  # noqa: F401  (registers optimize)
    from . import new as _new  # noqa: F401  (registers new and its families)
    from . import plot as _plot  # noqa: F401  (registers plot, report)
    from . import position as _position  # noqa: F401  (registers trace, modes)
    from . import serve as _serve  # noqa: F401  (registers serve)
    from . import sweep as _sweep  # noqa: F401  (registers sweep, map, design)
    from . import workspace as _workspace  # noqa: F401  (registers ik, workspace)
    from ._app import app, err_console, flag_message
finally:
    if _AT_START:
        signal.signal(signal.SIGINT, signal.default_int_handler)

__all__ = ["app", "main", "printable", "run"]

EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Warnings (a :class:`~spherikin.errors.SpecWarning` for a nearly degenerate file, see
    :mod:`spherikin.checks`) go to stderr as ``warning: ...``, each text once per run.
    """
    main_thread = threading.current_thread() is threading.main_thread()
    handler = signal.getsignal(signal.SIGINT) if main_thread else None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", SpecWarning)  # every one reaches the printer, which says it once
            warnings.showwarning = _warning_printer()
            return _main(argv)
    except KeyboardInterrupt:  # outside the command (its start, its printing): one line too
        _ignore_interrupts()  # a second Ctrl-C now would interrupt the exit itself
        err_console.print("interrupted")
        return 130
    finally:  # (called in a process that goes on: the caller's Ctrl-C handler back)
        if main_thread and handler is not None and signal.getsignal(signal.SIGINT) is not handler:
            signal.signal(signal.SIGINT, handler)


def _ignore_interrupts() -> None:
    """A further Ctrl-C ends the process at once (the run has stopped, its files are
    written; it exits now)."""
    from ..interrupts import exit_on_next_interrupt

    exit_on_next_interrupt(130)


#: Longest message printed; the rest is counted (a file's error can quote much of it).
MAX_MESSAGE = 2000
_UNPRINTABLE = re.compile(r"[^\S ]|[\x00-\x1f\x7f-\x9f\u2028\u2029\ud800-\udfff]")


def printable(text: str) -> str:
    """`text` safe for a terminal: control characters (escape sequences, carriage
    returns, lone surrogates) as ``\\xNN`` / ``\\uNNNN`` escapes, and at most
    :data:`MAX_MESSAGE` characters, the rest counted."""
    out = _UNPRINTABLE.sub(lambda m: m.group(0).encode("unicode_escape", "backslashreplace").decode("ascii")
                           if m.group(0) not in "\n\t" else m.group(0), text)
    if len(out) > MAX_MESSAGE:
        out = f"{out[:MAX_MESSAGE]} ... ({len(out) - MAX_MESSAGE:,} more characters)"
    return out


def _say(exc: BaseException) -> None:
    """``error: MESSAGE`` on stderr: printable, escaped from rich markup, never wrapped
    (a wrapped path cannot be copied)."""
    text = flag_message(exc) if isinstance(exc, Exception) else str(exc)
    err_console.print(f"[red]error:[/red] {escape(printable(text))}", highlight=False, soft_wrap=True)


def _warning_printer() -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints ``warning: TEXT`` on stderr, each text once
    (not Python's ``file:line: Category: text`` with the source line)."""
    seen: set[str] = set()

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        text = str(message)
        if not issubclass(category, SpecWarning):
            text = f"{category.__name__}: {text}"
        if text not in seen:
            seen.add(text)
            err_console.print(f"warning: {escape(printable(text))}", highlight=False, soft_wrap=True)

    return show


def _main(argv: list[str] | None) -> int:
    try:
        status = app(args=argv, prog_name="spherikin", standalone_mode=False)
        if isinstance(status, int) and status:  # e.g. 130: typer turns Ctrl-C into an exit status
            if status == 130:
                _ignore_interrupts()
            return status
    except click.exceptions.UsageError as exc:
        exc.message = printable(exc.message)  # type: ignore[misc]  # it may quote an argument
        exc.show()
        return EXIT_BAD_INPUT
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except click.exceptions.Abort:
        _ignore_interrupts()
        err_console.print("interrupted")
        return 130
    except click.ClickException as exc:
        exc.message = printable(exc.message)  # type: ignore[misc]
        exc.show()
        return EXIT_BAD_INPUT
    # typer >= 0.2x carries its own copy of click: its usage errors are not click's classes
    except typer.Exit as exc:
        return int(exc.exit_code)
    except typer.Abort:
        _ignore_interrupts()
        err_console.print("interrupted")
        return 130
    except typer.TyperException as exc:
        show = getattr(exc, "show", None)
        if isinstance(getattr(exc, "message", None), str):
            exc.message = printable(exc.message)  # type: ignore[attr-defined]
        if callable(show):
            show()
        else:
            err_console.print(f"error: {escape(printable(str(exc)))}", highlight=False, soft_wrap=True)
        return EXIT_BAD_INPUT
    # messages quote file contents (names, paths): escape them so that rich never reads
    # them as markup, and never wrap them (a wrapped path cannot be copied)
    except AssemblyError as exc:
        _say(exc)
        return EXIT_UNREACHABLE
    except SpherikinError as exc:
        _say(exc)
        return EXIT_BAD_INPUT
    except MemoryError:
        _say(MemoryError("out of memory: the request is too large for this machine (a smaller grid, fewer "
                         "samples or a smaller mechanism)"))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _ignore_interrupts()
        err_console.print("interrupted")
        return 130
    return 0


def run() -> None:  # pragma: no cover - the console script; exits
    """The ``spherikin`` console script: :func:`main`, then exit at once.

    The files of a command are written and closed before :func:`main` returns; what is
    left is the interpreter's tear-down (collecting the compiled kernels' objects, which
    takes seconds), during which a Ctrl-C would kill the process with no word. The
    output streams are flushed and the process ends with :func:`os._exit`.
    """
    status = main()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(status)


if __name__ == "__main__":  # pragma: no cover
    run()
