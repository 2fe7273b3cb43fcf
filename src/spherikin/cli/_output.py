"""Output of the command line: tables that never cut a number, and ``--out -``.

:func:`print_table` prints a rich table with every cell in full: rich shrinks a table
that is wider than the console and cuts the cells it cannot wrap (``0.12…``), which
would lose digits. :func:`standard_output` writes a file format to standard output for
``--out -``, and :func:`refuse_standard_output` says why a format cannot go there.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console
from rich.measure import Measurement
from rich.table import Table
from rich.text import Text

from ..errors import InputError
from . import _app

#: The ``--out`` value that means standard output.
STDOUT = "-"


def natural_width(table: Table, console: Console) -> int:
    """The width at which `table` renders with no cell wrapped or cut."""
    return Measurement.get(console, console.options.update_width(1 << 20), table).maximum


def _plain(cell: object) -> str:
    """A cell as plain text (a string cell is rich markup)."""
    if isinstance(cell, Text):
        return cell.plain
    if isinstance(cell, str):
        return Text.from_markup(cell).plain
    return str(cell)


def plain_table(table: Table) -> str:
    """`table` as plain text: the title, then the header and one line per row, the
    cells separated by tabs, unstyled, then the caption."""
    columns = table.columns
    lines = [] if table.title is None else [_plain(table.title)]
    if table.show_header:
        lines.append("\t".join(_plain(c.header) for c in columns))
    cells = [[_plain(v) for v in c.cells] for c in columns]
    for row in zip(*cells):
        lines.append("\t".join(row))
    if table.caption is not None:
        lines.append(_plain(table.caption))
    return "\n".join(lines)


def print_table(table: Table, console: Console | None = None) -> None:
    """Print `table` with every number in full.

    * On a terminal where it fits: the rich table.
    * On a terminal too narrow for it: :func:`plain_table` (tab-separated; a long line
      wraps on the screen, no cell is cut).
    * Elsewhere (a pipe, a file): the rich table at its natural width, however wide
      (there is no screen to fit), unstyled.
    """
    out = _app.console if console is None else console
    width = natural_width(table, out)
    if not out.is_terminal:
        wide = Console(file=out.file, width=max(width, out.width), emoji=False, color_system=None,
                       force_terminal=False)
        wide.print(table)
    elif width <= out.width:
        out.print(table)
    else:  # written as is: printing would expand the tabs
        out.file.write(plain_table(table) + "\n\n")
        out.file.flush()


def is_stdout(out: Path | str | None) -> bool:
    """Whether an ``--out`` value is ``-``, standard output."""
    return out is not None and str(out) == STDOUT


def refuse_standard_output(out: Path | str | None, why: str) -> None:
    """Raise for ``--out -`` where the format cannot be written to standard output.

    Raises
    ------
    InputError
        Naming ``--out -`` and `why`.
    """
    if is_stdout(out):
        raise InputError(f"{why}; give a file name", "out", value=STDOUT)


@contextmanager
def standard_output(suffix: str) -> Iterator[Path]:
    """A temporary file (ending in `suffix`) whose bytes go to standard output at the end.

    For writers that need a path (figures, pages): they write the file, then its bytes
    are copied to standard output unchanged, and the file is removed.
    """
    handle, name = tempfile.mkstemp(suffix=suffix, prefix="spherikin-")
    os.close(handle)
    path = Path(name)
    try:
        yield path
        sys.stdout.flush()
        with path.open("rb") as src:
            shutil.copyfileobj(src, sys.stdout.buffer)
        sys.stdout.buffer.flush()
    finally:
        path.unlink(missing_ok=True)


__all__ = ["STDOUT", "is_stdout", "natural_width", "plain_table", "print_table", "refuse_standard_output",
           "standard_output"]
