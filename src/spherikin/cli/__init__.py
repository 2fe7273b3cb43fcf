"""The spherikin command line: parses, calls the library, formats.

Exit status: 0 on success, 2 on bad input (file, arguments), 3 where the mechanism
cannot reach the requested inputs.
"""

from __future__ import annotations

import sys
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

__all__ = ["app", "main"]

EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Warnings (a :class:`~spherikin.errors.SpecWarning` for a nearly degenerate file, see
    :mod:`spherikin.checks`) go to stderr as ``warning: ...``, each text once per run.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("always", SpecWarning)  # every one reaches the printer, which says it once
        warnings.showwarning = _warning_printer()
        return _main(argv)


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
            err_console.print(f"warning: {escape(text)}", highlight=False, soft_wrap=True)

    return show


def _main(argv: list[str] | None) -> int:
    try:
        status = app(args=argv, prog_name="spherikin", standalone_mode=False)
        if isinstance(status, int) and status:  # e.g. 130: typer turns Ctrl-C into an exit status
            return status
    except click.exceptions.UsageError as exc:
        exc.show()
        return EXIT_BAD_INPUT
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except click.exceptions.Abort:
        err_console.print("interrupted")
        return 130
    except click.ClickException as exc:
        exc.show()
        return EXIT_BAD_INPUT
    # typer >= 0.2x carries its own copy of click: its usage errors are not click's classes
    except typer.Exit as exc:
        return int(exc.exit_code)
    except typer.Abort:
        err_console.print("interrupted")
        return 130
    except typer.TyperException as exc:
        show = getattr(exc, "show", None)
        if callable(show):
            show()
        else:
            err_console.print(f"error: {escape(str(exc))}", highlight=False, soft_wrap=True)
        return EXIT_BAD_INPUT
    # messages quote file contents (names, paths): escape them so that rich never reads
    # them as markup, and never wrap them (a wrapped path cannot be copied)
    except AssemblyError as exc:
        err_console.print(f"[red]error:[/red] {escape(flag_message(exc))}", highlight=False, soft_wrap=True)
        return EXIT_UNREACHABLE
    except SpherikinError as exc:
        err_console.print(f"[red]error:[/red] {escape(flag_message(exc))}", highlight=False, soft_wrap=True)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        err_console.print("interrupted")
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
