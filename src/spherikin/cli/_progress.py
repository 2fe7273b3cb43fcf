"""The progress bars of the long commands (`spherikin sweep`, `map`, `design`,
`optimize`): one bar per stage on standard error, with its count, a note and the time elapsed; and what a
run says where it is interrupted."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)

from ._app import err_console

#: Each stage's bar: its description and the note after its count (what it counts).
STAGES = {"poses": ("poses and analysis", "samples"), "locate": ("locating singular poses", "intervals"),
          "curves": ("tracing curves", "seed points"), "designs": ("design sweeps", "designs"),
          "generations": ("generations", "")}

#: ``update(stage, done, total, note=None)``: `done` of `total` of one stage (a bar is
#: added the first time a stage is named); `note` replaces the stage's note.
Update = Callable[..., None]


@contextmanager
def stage_bars(enabled: bool, stages: Mapping[str, tuple[str, str]] = STAGES) -> Iterator[Update | None]:
    """The bars, transient (gone when the block ends); yields None where not `enabled`."""
    if not enabled:
        yield None
        return
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[note]}"),
               TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=True) as bar:
        tasks: dict[str, tuple[TaskID, str]] = {}

        def update(stage: str, done: int, total: int, note: str | None = None) -> None:
            if stage not in tasks:
                description, unit = stages.get(stage, (stage, ""))
                tasks[stage] = (bar.add_task(description, total=max(total, 1), note=unit), unit)
            task, unit = tasks[stage]
            bar.update(task, completed=done, total=max(total, 1), note=unit if note is None else note)

        yield update


def interrupted(out: Path) -> None:
    """Say where the partial results are (where there is a file); the caller re-raises
    (exit status 130). A second Ctrl-C from now on ends the process at once."""
    from ..interrupts import exit_on_next_interrupt

    exit_on_next_interrupt(130)
    if out.is_file():
        err_console.print(f"the results computed so far are in {escape(str(out))}; "
                          "run the same command with --resume to complete it", highlight=False)
    else:
        err_console.print(f"interrupted before anything was written to {escape(str(out))}", highlight=False)


__all__ = ["STAGES", "interrupted", "stage_bars"]
