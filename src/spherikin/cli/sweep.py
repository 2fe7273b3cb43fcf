"""`spherikin sweep`, `map` and `design`: parse, call :mod:`spherikin.sweeps` and
:mod:`spherikin.designs`, show progress and a summary table."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from .. import designs as dz
from .. import sweeps as sw
from ..errors import InputError
from ..kinematics.angles import link_rotations
from ..model import Mechanism
from ._app import (
    MECH_HELP,
    TRACE_POINT_HELP,
    app,
    check_tol,
    console,
    err_console,
    load,
    parse_input_ranges,
    parse_input_values,
    parse_trace_points,
    print_json,
    with_absolute,
)

_STAGES = {"poses": "poses and analysis", "locate": "locating singular poses", "curves": "tracing curves",
           "designs": "designs"}


def _ranges(items: list[str] | None, mech: Mechanism, option: str = "--input") -> dict[str, tuple[float, float, float]]:
    """``NAME=START:STOP:STEP`` (degrees) for input joints, kept in degrees, ascending."""
    return parse_input_ranges(items, mech, option, in_degrees=True, ascending=True)


def _held(items: list[str] | None, mech: Mechanism) -> dict[str, float]:
    """``NAME=DEG`` for the held inputs, kept in degrees."""
    return parse_input_values(items, mech, "--hold", in_degrees=True)


@contextmanager
def _progress(enabled: bool) -> Iterator[Any]:
    if not enabled:
        yield None
        return
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=True) as bar:
        tasks: dict[str, Any] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(_STAGES.get(stage, stage), total=max(total, 1))
            bar.update(tasks[stage], completed=done, total=max(total, 1))

        yield update


def _interrupted(out: Path) -> None:
    """Say where the partial results are; the caller re-raises (exit status 130)."""
    err_console.print(f"the results computed so far are in {escape(str(out))}; "
                      "run the same command with --resume to complete it", highlight=False)


def _fmt(x: Any, digits: int = 6) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _print_summary(summary: dict[str, Any], title: str, names: list[str]) -> None:
    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for key in ("samples", "computed", "assembled", "type_none", "type_I", "type_II", "type_III",
                "ratio_min", "ratio_max"):
        table.add_row(key.replace("_", " "), _fmt(summary.get(key)))
    for key, value in summary.items():
        if key.startswith("measure_"):
            table.add_row(f"min {key}", _fmt(value, 3))
    for kind, count in sorted(summary.get("curves", {}).items()):
        table.add_row(f"type {kind} curves", str(count))
    console.print(table)
    if summary.get("singular"):
        sing = Table(title="singular poses (offsets from the file's pose)")
        for n in names:
            sing.add_column(f"{escape(n)} (deg)", justify="right")
        sing.add_column("type")
        sing.add_column("conditions")
        for s in summary["singular"]:
            sing.add_row(*(f"{s[n]:.10f}" for n in names), s["type"], escape(s["conditions"] or "—"))
        console.print(sing)
    if not summary.get("complete", True):
        console.print("[yellow]incomplete[/yellow]: run again with --resume to complete it")


def _grid_command(kind: str, mech: str, input: list[str] | None, hold: list[str] | None, out: Path, resume: bool,
                  tol: float, branch: int | None, chunk: int, curves: bool, json_out: bool, progress: bool,
                  absolute: list[str] | None = None, trace_point: list[str] | None = None) -> None:
    mechanism = load(mech)
    ranges = _ranges(with_absolute(input, absolute), mechanism)
    points = parse_trace_points(trace_point, mechanism)
    for link, _ in points:
        link_rotations(mechanism, mechanism.axes, link)  # refuse a link the pose does not fix, before the work
    want = 1 if kind == "sweep" else 2
    if len(ranges) != want:
        raise InputError(f"{kind}: expected {'one' if want == 1 else 'two'} --input NAME=START:STOP:STEP, "
                         f"got {len(ranges)}")
    check_tol(tol)
    if chunk < 1:
        raise InputError(f"expected a positive number of samples, got {chunk}", "chunk")
    held = _held(hold, mechanism)
    spec = sw.spec_from_ranges(ranges, held, tol, branch, points)
    with _progress(progress and not json_out) as update:
        try:
            ds = sw.run(mechanism, spec, out, resume=resume, chunk_points=chunk, progress=update, curves=curves)
        except KeyboardInterrupt:
            _interrupted(out)
            raise
    summary = sw.summarize(ds)
    summary["out"] = str(out)
    if json_out:
        print_json(summary)
        return
    _print_summary(summary, f"{kind} of {escape(mechanism.name or mech)} ({escape(str(ds.attrs['branch_method']))})",
                   list(mechanism.inputs))
    console.print(f"wrote {escape(str(out))}", highlight=False)


_INPUT_HELP = ("NAME=START:STOP:STEP in degrees (offsets from the file's pose; STOP included); "
               "NAME@START:STOP:STEP for absolute joint angles.")
_ABSOLUTE_HELP = "NAME=START:STOP:STEP as absolute joint angles (the same as --input NAME@START:STOP:STEP)."
_HOLD_HELP = "NAME=DEG: hold another input at DEG degrees from the file's pose (default 0)."


@app.command("sweep")
def sweep_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[list[str] | None, typer.Option("--input", "-i", help=_INPUT_HELP)] = None,
    input_absolute: Annotated[list[str] | None, typer.Option("--input-absolute", help=_ABSOLUTE_HELP)] = None,
    hold: Annotated[list[str] | None, typer.Option("--hold", help=_HOLD_HELP)] = None,
    trace_point: Annotated[list[str] | None, typer.Option("--trace-point", help=TRACE_POINT_HELP)] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="The NetCDF file to write.")] = Path("sweep.nc"),
    resume: Annotated[bool, typer.Option("--resume", help="Complete an interrupted run's file --out.")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    branch: Annotated[int | None, typer.Option(help="Closed-form assembly mode (default: the file's).")] = None,
    chunk: Annotated[int, typer.Option(help="Samples per chunk.")] = 65536,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Sweep one input: ratio, every measure and the type at each sample, and every singular pose crossed, located
    to 1e-12 rad. Unreachable samples are masked. Ctrl-C keeps what was computed; --resume completes it."""
    _grid_command("sweep", mech, input, hold, out, resume, tol, branch, chunk, False, json_out, progress,
                  input_absolute, trace_point)


@app.command("map")
def map_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[list[str] | None, typer.Option("--input", "-i", help=_INPUT_HELP + " Give two.")] = None,
    input_absolute: Annotated[list[str] | None, typer.Option("--input-absolute", help=_ABSOLUTE_HELP)] = None,
    hold: Annotated[list[str] | None, typer.Option("--hold", help=_HOLD_HELP)] = None,
    trace_point: Annotated[list[str] | None, typer.Option("--trace-point", help=TRACE_POINT_HELP)] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="The NetCDF file to write.")] = Path("map.nc"),
    resume: Annotated[bool, typer.Option("--resume", help="Complete an interrupted run's file --out.")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    branch: Annotated[int | None, typer.Option(help="Closed-form assembly mode (default: the file's).")] = None,
    chunk: Annotated[int, typer.Option(help="Samples per chunk.")] = 65536,
    curves: Annotated[bool, typer.Option(help="Trace the singularity curves.")] = True,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Map two inputs (the others held): ratio, every measure and the type over the grid, and the type I and II
    curves traced by continuation. Unreachable regions are masked. Ctrl-C keeps what was computed."""
    _grid_command("map", mech, input, hold, out, resume, tol, branch, chunk, curves, json_out, progress,
                  input_absolute, trace_point)


@app.command("design")
def design_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    param: Annotated[list[str] | None, typer.Option(
        "--param", "-p", help="JOINT.polar=START:STOP:STEP or JOINT.azimuth=... (degrees): a joint axis's "
        "spherical angles in the file's pose.")] = None,
    input: Annotated[list[str] | None, typer.Option(
        "--input", "-i", help="NAME=START:STOP:STEP: the range swept per design (default -180:180:2; must contain 0).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        help="dask.distributed scheduler address; default a LocalCluster on this machine; 'inline' runs here.")] = None,
    chunk: Annotated[int, typer.Option(help="Designs per task.")] = 8,
    out: Annotated[Path, typer.Option("--out", "-o", help="The NetCDF file to write.")] = Path("design.nc"),
    resume: Annotated[bool, typer.Option("--resume", help="Complete an interrupted run's file --out.")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Vary the geometry over a grid of designs and record, per design, the singularity-free range of each input."""
    mechanism = load(mech)
    params = tuple(dz.parse_parameter(p, mechanism) for p in (param or []))
    given = {n: sw.Axis(n, *r) for n, r in _ranges(input, mechanism).items()}
    if chunk < 1:
        raise InputError(f"expected a positive number of designs, got {chunk}", "chunk")
    check_tol(tol)
    spec = dz.DesignSpec(params, dz.default_inputs(mechanism, given), tol)
    with _progress(progress and not json_out) as update:
        try:
            ds = dz.run_design(mechanism, spec, out, scheduler=scheduler, chunk=chunk, resume=resume,
                               progress=None if update is None else (lambda d, t: update("designs", d, t)))
        except KeyboardInterrupt:
            _interrupted(out)
            raise
    summary = dz.summarize_design(ds)
    summary["out"] = str(out)
    if json_out:
        print_json(summary)
        return
    table = Table(title=f"design sweep of {escape(mechanism.name or mech)}")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for key in ("designs", "computed", "valid"):
        table.add_row(key, str(summary[key]))
    for n, best in summary["best"].items():
        where = escape(", ".join(f"{k} = {v:g}" for k, v in best["design"].items()))
        table.add_row(f"widest singularity-free {escape(n)}", f"{best['free_range']:.6g} deg at {where}")
        table.add_row(f"designs with a full turn of {escape(n)}", str(best["full_turns"]))
    console.print(table)
    if not summary["complete"]:
        console.print("[yellow]incomplete[/yellow]: run again with --resume to complete it")
    console.print(f"wrote {escape(str(out))}", highlight=False)
