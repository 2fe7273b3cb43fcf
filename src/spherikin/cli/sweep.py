"""`spherikin sweep`, `map` and `design`: parse, call :mod:`spherikin.sweeps` and
:mod:`spherikin.designs`, show progress and a summary table."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import InputError
from ._app import (
    MAX_RANGE_STEPS,
    MECH_HELP,
    TRACE_POINT_HELP,
    Lazy,
    app,
    check_tol,
    console,
    load,
    parse_input_ranges,
    parse_input_values,
    parse_trace_points,
    print_json,
    with_absolute,
)
from ._output import print_table
from ._progress import interrupted, stage_bars

if TYPE_CHECKING:
    from ..model import Mechanism

dz = Lazy("spherikin.designs")
sw = Lazy("spherikin.sweeps")
_compute = Lazy("spherikin.sweeps.compute")
_angles = Lazy("spherikin.kinematics.angles")

def _ranges(items: list[str] | None, mech: Mechanism, option: str = "--input") -> dict[str, tuple[float, float, float]]:
    """``NAME=START:STOP:STEP`` (degrees) for input joints, kept in degrees, ascending."""
    return parse_input_ranges(items, mech, option, in_degrees=True, ascending=True, max_steps=MAX_RANGE_STEPS)


def _held(items: list[str] | None, mech: Mechanism) -> dict[str, float]:
    """``NAME=DEG`` for the held inputs, kept in degrees."""
    return parse_input_values(items, mech, "--hold", in_degrees=True)


def _fmt(x: Any, digits: int = 6) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _print_summary(summary: dict[str, Any], title: str, names: list[str], located: bool = True) -> None:
    """The summary table, then (`located`: a sweep) the singular poses located between samples.

    Two counts are apart and labelled so: how many *samples* are of each type (a sample
    rarely lands exactly on a singular pose, so these are mostly 0) and how many
    singular *poses* were located between the samples (a sweep's crossings).
    """
    n = summary.get("samples")
    of = "" if n is None else f" (of {n})"
    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("samples", _fmt(n))
    table.add_row("samples computed", _fmt(summary.get("computed")))
    table.add_row("samples assembled", _fmt(summary.get("assembled")))
    table.add_row("samples with no singularity", _fmt(summary.get("type_none")) + of)
    for kind in ("I", "II", "III"):
        table.add_row(f"samples of type {kind}", _fmt(summary.get(f"type_{kind}")) + of)
    if located:
        found = summary.get("singular") or []
        for kind in ("I", "II", "III"):
            table.add_row(f"located type {kind} poses (between samples)", str(sum(s["type"] == kind for s in found)))
    for key in ("ratio_min", "ratio_max"):
        table.add_row(key.replace("_", " "), _fmt(summary.get(key)))
    for key, value in summary.items():
        if key.startswith("measure_"):
            table.add_row(f"min {key}", _fmt(value, 3))
    if "output_angle_min" in summary:
        table.add_row("output angle ψ (deg)", f"{_fmt(summary['output_angle_min'])} to {_fmt(summary['output_angle_max'])}")
    for key, value in summary.items():
        if key.startswith("transmission_") and key.endswith("_min"):
            joint = key[len("transmission_"):-len("_min")]
            table.add_row(f"transmission angle at {escape(joint)} (deg; 0 or 180: dead centre)",
                          f"{_fmt(value)} to {_fmt(summary.get(f'transmission_{joint}_max'))}")
    for kind, count in sorted(summary.get("curves", {}).items()):
        table.add_row(f"traced type {kind} curves", str(count))
    print_table(table)
    if located and summary.get("singular"):
        sing = Table(title="located singular poses (between samples)",
                     caption="offset: from the file's pose; absolute: the joint angle between the joint's arcs")
        for name in names:
            sing.add_column(f"{escape(name)} offset (deg)", justify="right")
            sing.add_column(f"{escape(name)} absolute (deg)", justify="right")
        sing.add_column("type")
        sing.add_column("conditions")
        for s in summary["singular"]:
            cells = []
            for name in names:
                absolute = s.get("absolute", {}).get(name)
                cells += [f"{s[name]:.10f}", "—" if absolute is None else f"{absolute:.10f}"]
            sing.add_row(*cells, s["type"], escape(s["conditions"] or "—"))
        print_table(sing)
    if not summary.get("complete", True):
        console.print("[yellow]incomplete[/yellow]: run again with --resume to complete it")


def _grid_command(kind: str, mech: str, input: list[str] | None, hold: list[str] | None, out: Path, resume: bool,
                  tol: float, branch: int | None, chunk: int | None, curves: bool, json_out: bool, progress: bool,
                  absolute: list[str] | None = None, trace_point: list[str] | None = None,
                  scheduler: str | None = None, checkpoint_seconds: float = 10.0) -> None:
    mechanism = load(mech)
    ranges = _ranges(with_absolute(input, absolute), mechanism)
    points = parse_trace_points(trace_point, mechanism)
    for link, _ in points:
        _angles.link_rotations(mechanism, mechanism.axes, link)  # refuse a link the pose does not fix, before the work
    want = 1 if kind == "sweep" else 2
    if len(ranges) != want:
        raise InputError(f"{kind}: expected {'one' if want == 1 else 'two'} --input NAME=START:STOP:STEP, "
                         f"got {len(ranges)}")
    check_tol(tol)
    if chunk is not None and chunk < 1:
        raise InputError(f"expected a positive number of samples, got {chunk}", "chunk")
    if not checkpoint_seconds >= 0 or checkpoint_seconds == float("inf"):
        raise InputError(f"expected a finite number of seconds, 0 or more, got {checkpoint_seconds}",
                         "checkpoint-seconds")
    held = _held(hold, mechanism)
    spec = sw.spec_from_ranges(ranges, held, tol, branch, points)
    with stage_bars(progress and not json_out) as update:
        try:
            summary = _compute.run_file(mechanism, spec, out, resume=resume, chunk_points=chunk, progress=update,
                                        curves=curves, scheduler=scheduler, checkpoint_seconds=checkpoint_seconds)
        except KeyboardInterrupt:
            interrupted(out)
            raise
    method = summary.pop("branch_method")
    summary["out"] = str(out)
    if json_out:
        print_json(summary)
        return
    _print_summary(summary, f"{kind} of {escape(mechanism.name or mech)} ({escape(str(method))})",
                   list(mechanism.inputs), located=kind == "sweep")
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
    chunk: Annotated[int | None, typer.Option(
        help="Samples per chunk, each written to the file as it is done (default 65536 for a sweep, "
        "262144 for a map, 1024 where the poses need the numeric position analysis).")] = None,
    checkpoint_seconds: Annotated[float, typer.Option(
        "--checkpoint-seconds", help="Least seconds between checkpoints: --out is replaced by a copy of what is "
        "computed, so that even a killed run keeps it.")] = 10.0,
    scheduler: Annotated[str | None, typer.Option(help=(
        "Compute the chunks on a dask.distributed cluster: a scheduler address, or 'local' for a LocalCluster "
        "on this machine; default: in this process."))] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Sweep one input: ratio, every measure and the type at each sample, and every singular pose crossed, located
    to 1e-12 rad. Unreachable samples are masked. Ctrl-C keeps what was computed; --resume completes it."""
    _grid_command("sweep", mech, input, hold, out, resume, tol, branch, chunk, False, json_out, progress,
                  input_absolute, trace_point, scheduler, checkpoint_seconds)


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
    chunk: Annotated[int | None, typer.Option(
        help="Samples per chunk, each written to the file as it is done (default 65536 for a sweep, "
        "262144 for a map, 1024 where the poses need the numeric position analysis).")] = None,
    checkpoint_seconds: Annotated[float, typer.Option(
        "--checkpoint-seconds", help="Least seconds between checkpoints: --out is replaced by a copy of what is "
        "computed, so that even a killed run keeps it.")] = 10.0,
    scheduler: Annotated[str | None, typer.Option(help=(
        "Compute the chunks on a dask.distributed cluster: a scheduler address, or 'local' for a LocalCluster "
        "on this machine; default: in this process."))] = None,
    curves: Annotated[bool, typer.Option(help="Trace the singularity curves.")] = True,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Map two inputs (the others held): ratio, every measure and the type over the grid, and the type I and II
    curves traced by continuation. Unreachable regions are masked. Ctrl-C keeps what was computed."""
    _grid_command("map", mech, input, hold, out, resume, tol, branch, chunk, curves, json_out, progress,
                  input_absolute, trace_point, scheduler, checkpoint_seconds)


@app.command("design")
def design_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    param: Annotated[list[str] | None, typer.Option(
        "--param", "-p", help="JOINT.polar=START:STOP:STEP or JOINT.azimuth=... (degrees): a joint axis's "
        "spherical angles in the file's pose.")] = None,
    dim: Annotated[list[str] | None, typer.Option(
        "--dim", "-d", help="NAME=START:STOP:STEP (degrees): with MECH a family of `spherikin new`, a dimension of "
        "it (an option of `spherikin new FAMILY`).")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="NAME=DEG: with --dim, hold a dimension of the family at a value (default: the family's).")] = None,
    input: Annotated[list[str] | None, typer.Option(
        "--input", "-i", help="NAME=START:STOP:STEP: the range swept per design (default -180:180:2; must contain 0).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        help="dask.distributed scheduler address; default a LocalCluster on this machine; 'inline' runs here.")] = None,
    chunk: Annotated[int, typer.Option(help="Designs per task.")] = 8,
    out: Annotated[Path, typer.Option("--out", "-o", help="The NetCDF file to write.")] = Path("design.nc"),
    resume: Annotated[bool, typer.Option("--resume", help="Complete an interrupted run's file --out.")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    certify: Annotated[bool, typer.Option("--certify", help=(
        "Also prove each design's widest type II-free interval (spherikin certify over each swept range): "
        "certified_widest_free_ii, certified_full_turn."))] = False,
    min_width: Annotated[float, typer.Option(
        "--min-width", help="With --certify: degrees, the smallest box of the proof.")] = 0.5,
    wrist: Annotated[bool, typer.Option("--wrist", help=(
        "With --dim, a wrist family (three inputs, a link's rotation the output): also record each design's "
        "free_tilt and gci in the file's working mode on --wrist-grid (about a second a design)."))] = False,
    wrist_grid: Annotated[str | None, typer.Option(
        "--wrist-grid", help="With --wrist: TILT_STOP:TILT_STEP:AZIMUTH_STEP, degrees (tilt from 0, azimuth -180 "
        "to 180, torsion 0; default 90:3:10).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Vary the geometry over a grid of designs and record, per design and input, the singularity-free range around the file's pose and the widest type II-free and singularity-free intervals of the swept range."""
    if dim or set_:  # a family's dimensions: spherikin design FAMILY --dim NAME=START:STOP:STEP
        from .design_opt import family_design

        if param:
            raise InputError("give either --dim (a family's dimensions) or --param (a joint axis), not both")
        if wrist_grid is not None and not wrist:
            raise InputError("--wrist-grid is the grid of --wrist", "wrist_grid")
        return family_design(mech, dim or [], set_, input, scheduler, chunk, out, resume, tol, json_out, progress,
                             min_width if certify else None, (wrist_grid or "") if wrist else None)
    if wrist:
        raise InputError("--wrist needs a family's dimensions (--dim)", "wrist")
    mechanism = load(mech)
    params = tuple(dz.parse_parameter(p, mechanism) for p in (param or []))
    given = {n: sw.Axis(n, *r) for n, r in _ranges(input, mechanism).items()}
    if chunk < 1:
        raise InputError(f"expected a positive number of designs, got {chunk}", "chunk")
    check_tol(tol)
    spec = dz.DesignSpec(params, dz.default_inputs(mechanism, given), tol, min_width if certify else None)
    if scheduler != "inline":  # compile here, once, with the notice: the workers then load the kernels
        from ._warm import warm_all

        warm_all()
    with stage_bars(progress and not json_out) as update:
        try:
            ds = dz.run_design(mechanism, spec, out, scheduler=scheduler, chunk=chunk, resume=resume,
                               progress=None if update is None else (lambda d, t: update("designs", d, t)))
        except KeyboardInterrupt:
            interrupted(out)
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
    def at(design: dict[str, float]) -> str:
        return escape(", ".join(f"{k} = {v:g}" for k, v in design.items()))

    for n, best in summary["best"].items():
        name = escape(n)
        table.add_row(f"widest singularity-free range of {name} around the file's pose",
                      f"{best['free_range']:.6g} deg at {at(best['design'])}")
        for field, what in (("widest_free_ii", "type II-free"), ("widest_free", "singularity-free")):
            if best.get(field) is not None:
                table.add_row(f"widest {what} interval of {name} ({field})",
                              f"{best[field]['value']:.6g} deg at {at(best[field]['design'])}")
        if best.get("certified_widest_free_ii") is not None:
            c = best["certified_widest_free_ii"]
            table.add_row(f"widest type II-free interval of {name}, proved", f"{c['value']:.6g} deg at {at(c['design'])}")
        table.add_row(f"designs with a full turn of {name}", str(best["full_turns"]))
    print_table(table)
    if not summary["complete"]:
        console.print("[yellow]incomplete[/yellow]: run again with --resume to complete it")
    console.print(f"wrote {escape(str(out))}", highlight=False)
