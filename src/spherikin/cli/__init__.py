"""The spherikin command line: parses, calls the library, formats.

Exit status: 0 on success, 2 on bad input (file, arguments), 3 where the mechanism
cannot reach the requested inputs.
"""

from __future__ import annotations

import sys

import click
import typer
from rich.markup import escape

from ..errors import AssemblyError, SpherikinError
from . import analyze as _analyze  # noqa: F401  (registers commands)
from . import plot as _plot  # noqa: F401  (registers plot, report, new)
from . import position as _position  # noqa: F401  (registers trace, modes)
from . import sweep as _sweep  # noqa: F401  (registers sweep, map, design)
from ._app import app, err_console, flag_message

__all__ = ["app", "main"]

EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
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
