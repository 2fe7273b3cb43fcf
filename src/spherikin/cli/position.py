"""`spherikin trace` and `spherikin modes`: position analysis on the command line.

Degrees on the command line, radians in the library; the commands only parse, call
:mod:`spherikin.position` and :func:`spherikin.analysis.analyze_path`, and format.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ..errors import InputError, SpherikinError
from ._app import (
    MECH_HELP,
    TRACE_POINT_HELP,
    Lazy,
    app,
    check_tol,
    console,
    err_console,
    load,
    parse_input_ranges,
    parse_input_values,
    parse_trace_points,
    print_json,
    split_input,
    with_absolute,
)
from ._output import is_stdout, print_table

if TYPE_CHECKING:
    import numpy as np

    from ..analysis import PathAnalysis
    from ..model import Mechanism
    from ..position import AssemblyModes, PathResult
else:
    np = Lazy("numpy")
_analysis = Lazy("spherikin.analysis")
_families = Lazy("spherikin.families")
_angles = Lazy("spherikin.kinematics.angles")
_position = Lazy("spherikin.position")
_modes = Lazy("spherikin.position.modes")
_spec = Lazy("spherikin.spec")

#: Paths with at least this many steps show a progress bar.
PROGRESS_MIN_STEPS = 50


def _fmt_vec(v: Any) -> str:
    return "—" if v is None else "[" + ", ".join(f"{c:+.6f}" for c in v) + "]"


def _fmt_deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


def range_steps(start: float, stop: float, step: float) -> np.ndarray:
    """The values START, START + STEP, ... up to STOP (included where a step lands on it).

    Returns
    -------
    ndarray, shape (n,)
    """
    n = math.floor((stop - start) / step + 1e-9) + 1
    return start + step * np.arange(n)


def build_path(items: list[str] | None, mech: Mechanism) -> dict[str, np.ndarray]:
    """Parse ``--input`` items of ``trace`` into a path: radians per step for each input.

    ``NAME=START:STOP:STEP`` (degrees) sweeps an input; ``NAME=DEG`` holds one at a
    value. Several ranges move together, step by step, and need the same number of steps.

    Raises
    ------
    InputError
    """
    items = items or []
    ranges = [i for i in items if ":" in split_input(i)[2]]
    held = [i for i in items if ":" not in split_input(i)[2]]
    if not ranges:
        raise InputError(
            f"--input: trace needs at least one NAME=START:STOP:STEP in degrees, e.g. --input {mech.inputs[0]}=0:360:5"
        )
    swept = parse_input_ranges(ranges, mech)
    fixed = parse_input_values(held, mech)
    both = set(swept) & set(fixed)
    if both:
        name = min(both)
        raise InputError(f"--input: input {name!r} given twice")
    path = {name: range_steps(*r) for name, r in swept.items()}
    counts = {name: len(v) for name, v in path.items()}
    if len(set(counts.values())) > 1:
        listing = ", ".join(f"{name} has {c}" for name, c in counts.items())
        raise InputError(f"--input: the ranges move together and need the same number of steps; {listing}")
    n = next(iter(counts.values()))
    for name, value in fixed.items():
        path[name] = np.full(n, value)
    return path


def _progress(total: int) -> Progress:
    """The bars of ``trace``: they count the path's poses (its steps)."""
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("poses"),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
        disable=total < PROGRESS_MIN_STEPS,
    )


def _runs(indices: list[int]) -> str:
    """Compress step indices to ``3-7, 9``."""
    out: list[str] = []
    start = prev = None
    for i in indices:
        if start is None:
            start = prev = i
        elif i == prev + 1:  # type: ignore[operator]
            prev = i
        else:
            out.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = prev = i
    if start is not None:
        out.append(f"{start}" if start == prev else f"{start}-{prev}")
    return ", ".join(out)


@app.command("trace")
def trace_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[
        list[str] | None,
        typer.Option(
            "--input",
            "-i",
            help="NAME=START:STOP:STEP (degrees): sweep input NAME from the file's pose; NAME=DEG holds it; "
            "NAME@... gives absolute joint angles instead of offsets. "
            "Several ranges move together and need the same number of steps.",
        ),
    ] = None,
    input_absolute: Annotated[list[str] | None, typer.Option(
        "--input-absolute", help="NAME=START:STOP:STEP or NAME=DEG as absolute joint angles (as --input NAME@...).")
    ] = None,
    trace_point: Annotated[list[str] | None, typer.Option("--trace-point", help=TRACE_POINT_HELP)] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="Write the path as CSV to this file; - writes the CSV to standard output.")] = None,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    json_out: Annotated[bool, typer.Option("--json", help=(
        "Print one JSON object instead of the table: name, inputs, count, assembled (how many "
        "steps), steps (per step: step, inputs_deg (offsets from the file's pose), assembled, "
        "ratio, type (singularity type), error (why the analysis failed), angles (absolute, offset), "
        "output_angle, transmission, points), dead_centres (kind, "
        "inputs_deg, sigma_min, first_step) and failures (the steps not assembled, grouped: "
        "cause, steps)."))] = False,
) -> None:
    """Follow a path of inputs on the branch of the file's pose: assembled or not, ratio and
    singularity type per step; stops at input dead centres instead of changing branch."""
    mechanism = load(mech)
    if json_out and is_stdout(out):
        raise InputError("--out -: --json prints to standard output already; give --out a file name for the CSV")
    path = build_path(with_absolute(input, input_absolute), mechanism)
    points = parse_trace_points(trace_point, mechanism)
    for link, _ in points:
        _angles.link_rotations(mechanism, mechanism.axes, link)  # refuse a link the pose does not fix, before the work
    check_tol(tol)
    n = len(next(iter(path.values())))
    with _progress(n) as progress:
        tracing = progress.add_task("tracing", total=n)
        result = _position.trace_path(mechanism, path, progress=lambda done, total: progress.update(tracing, completed=done))
        analysing = progress.add_task("analysing", total=n)
        steps = _analysis.analyze_path(mechanism, result, tol=tol,
                             progress=lambda done, total: progress.update(analysing, completed=done), points=points)
    if json_out:
        if out is not None:
            _write_csv(out, mechanism, steps)
        print_json(trace_json(mechanism, steps))
        return
    if is_stdout(out):  # the CSV alone on standard output; the notes on standard error
        _write_csv(out, mechanism, steps)  # type: ignore[arg-type]
        _print_summary(steps, err_console)
        return
    if out is not None:
        _write_csv(out, mechanism, steps)
        console.print(f"wrote {n} steps to {escape(str(out))} ({int(result.reached.sum())} assembled)")
    else:
        _print_table(mechanism, steps)
    _print_summary(steps)


def _failures(result: PathResult) -> dict[str, list[int]]:
    """The steps not assembled, grouped by cause in the order met."""
    by_cause: dict[str, list[int]] = {}
    for k in range(len(result)):
        if not result.reached[k]:  # the steps stopped by one dead centre share its cause
            by_cause.setdefault(result.causes[k] or result.reasons[k], []).append(k)
    return by_cause


def trace_json(mech: Mechanism, steps: PathAnalysis) -> dict[str, Any]:
    """The object ``trace --json`` prints (degrees; inputs as offsets from the file's pose)."""
    result = steps.path
    return {
        "name": mech.name,
        "inputs": list(mech.inputs),
        "count": len(result),
        "assembled": int(result.reached.sum()),
        "steps": [
            {"step": k,
             "inputs_deg": {name: math.degrees(float(result.values[name][k])) for name in mech.inputs},
             "assembled": bool(result.reached[k]),
             "ratio": steps.ratio[k],
             "type": steps.type[k],
             "error": steps.error[k],
             **_step_angles(mech, steps, k)}
            for k in range(len(result))
        ],
        "dead_centres": [
            {"kind": dc.kind,
             "inputs_deg": {name: math.degrees(v) for name, v in dc.values.items()},
             "sigma_min": float(dc.sigma_min),
             "first_step": int(step)}
            for dc, step in zip(result.dead_centres, result.dead_centre_steps)
        ],
        "failures": [{"cause": cause, "steps": ks} for cause, ks in _failures(result).items()],
    }


def _step_angles(mech: Mechanism, steps: PathAnalysis, k: int) -> dict[str, Any]:
    """Step k's ``angles``, ``output_angle`` (one input), ``transmission`` and ``points``."""
    out: dict[str, Any] = {}
    a = steps.angles
    if a is not None:
        one = _angles.PoseAngles(a.joints, a.absolute[k], a.offset[k], None if a.output_angle is None else a.output_angle[k],
                         {name: v[k] for name, v in a.transmission.items()}).as_dict()
        out["angles"] = one["angles"]
        if len(mech.inputs) == 1 and mech.output.point is None:
            out["output_angle"] = one["output_angle"]
        out["transmission"] = one["transmission"]
    if steps.points:
        out["points"] = [None if not np.all(np.isfinite(p[k])) else [float(c) for c in p[k]] for p in steps.points]
    return out


def _absolute_deg(steps: PathAnalysis, mech: Mechanism, name: str, k: int) -> str:
    """The absolute angle of input `name` at step k, degrees, or a dash."""
    a = steps.angles
    if a is None:
        return "—"
    v = float(a.absolute[k, mech.joint_index[name]])
    return f"{math.degrees(v) + 0.0:.4f}".replace("-0.0000", "0.0000") if math.isfinite(v) else "—"


def _print_table(mech: Mechanism, steps: PathAnalysis) -> None:
    result = steps.path
    table = Table(title=f"{escape(mech.name or 'mechanism')}: path from the file's pose")
    table.add_column("step", justify="right")
    for name in mech.inputs:
        table.add_column(f"{escape(name)} offset (deg)", justify="right")
        table.add_column(f"{escape(name)} absolute (deg)", justify="right")
    table.add_column("assembled")
    table.add_column("ratio", justify="right")
    psi = steps.angles.output_angle if steps.angles is not None and len(mech.inputs) == 1 else None
    if psi is not None:
        table.add_column("ψ (deg)", justify="right")
    table.add_column("singularity")
    for k in range(len(result)):
        ratio = steps.ratio[k]
        cells = [str(k)]
        for name in mech.inputs:
            cells += [_fmt_deg(float(result.values[name][k])), _absolute_deg(steps, mech, name, k)]
        cells += ["yes" if result.reached[k] else "[red]no[/red]", "—" if ratio is None else f"{ratio:.9g}"]
        if psi is not None:
            cells.append(f"{math.degrees(float(psi[k])):.6g}" if math.isfinite(float(psi[k])) else "—")
        cells.append(steps.type[k] or ("[red]error[/red]" if steps.error[k] else "—"))
        table.add_row(*cells)
    print_table(table)


def _print_summary(steps: PathAnalysis, where: Any = None) -> None:
    result = steps.path
    where = console if where is None else where
    for dc, step in zip(result.dead_centres, result.dead_centre_steps):
        label = "dead centre" if dc.kind == "fold" else "branch point (branches cross; the path stops)"
        where.print(f"{label} at {escape(_describe(dc.values))} (first met by step {step})")
    for cause, ks in _failures(result).items():
        where.print(f"[yellow]not assembled[/yellow] at steps {_runs(ks)}: {escape(cause)}", highlight=False)
    errors = [(k, e) for k, e in enumerate(steps.error) if e]
    for k, message in errors[:5]:
        err_console.print(f"warning: step {k}: analysis failed: {escape(message)}", highlight=False, soft_wrap=True)


def _describe(values: dict[str, float]) -> str:
    return ", ".join(f"{k} = {math.degrees(v):.9g} deg" for k, v in values.items())


def _write_csv(out: Path, mech: Mechanism, steps: PathAnalysis) -> None:
    header = ["step", *(f"{name}_deg" for name in mech.inputs), "assembled", "ratio", "singularity", "residual"]
    for j in mech.joints:
        header += [f"{j.name}_x", f"{j.name}_y", f"{j.name}_z"]
    angles = steps.angles
    extra: list[tuple[str, np.ndarray]] = []
    if angles is not None:
        extra += [(f"{name}_absolute_deg", angles.absolute[:, j]) for j, name in enumerate(angles.joints)]
        extra += [(f"{name}_offset_deg", angles.offset[:, j]) for j, name in enumerate(angles.joints)]
        if angles.output_angle is not None and len(mech.inputs) == 1:
            extra.append(("output_angle_deg", angles.output_angle))
        extra += [(f"transmission_{name}_deg", v) for name, v in angles.transmission.items()]
    header += [name for name, _ in extra]
    for i, p in enumerate(steps.points, start=1):
        header += [f"point_{i}_x", f"point_{i}_y", f"point_{i}_z"]
    header.append("reason")
    if is_stdout(out):
        _csv_rows(sys.stdout, mech, steps, header, extra)
        return
    from ..plot._io import write_atomically  # whole or nothing: a full disk leaves no partial CSV

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="", encoding="utf-8") as stream:
            _csv_rows(stream, mech, steps, header, extra)

    write_atomically(out, write)


def _csv_rows(stream: Any, mech: Mechanism, steps: PathAnalysis, header: list[str],
              extra: list[tuple[str, np.ndarray]]) -> None:
    result = steps.path
    writer = csv.writer(stream)
    writer.writerow(header)
    for k in range(len(result)):
        reached = bool(result.reached[k])
        ratio = steps.ratio[k]
        line: list[Any] = [k, *(f"{math.degrees(float(result.values[name][k])):.12g}" for name in mech.inputs)]
        line += ["yes" if reached else "no", "" if ratio is None else f"{ratio:.12g}",
                 steps.type[k] or "", f"{result.residual[k]:.3g}" if reached else ""]
        for jk in range(len(mech.joints)):
            line += [f"{c:.15g}" for c in result.axes[k, jk]] if reached else ["", "", ""]
        line += [f"{math.degrees(float(v[k])):.12g}" if reached and math.isfinite(float(v[k])) else ""
                 for _, v in extra]
        for p in steps.points:
            line += [f"{c:.15g}" for c in p[k]] if reached else ["", "", ""]
        line.append(result.reasons[k])
        writer.writerow(line)


@app.command("modes")
def modes_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[
        list[str] | None, typer.Option("--input", "-i", help="NAME=DEG: input joint NAME turned by DEG degrees.")
    ] = None,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    write: Annotated[tuple[int, Path] | None, typer.Option(
        "--write", metavar="N FILE",
        help="Write assembly mode N (1-based: the number in the table, the `mode` field of --json) as a "
        "mechanism file FILE (.yaml, .yml or .json) whose pose is that mode.")] = None,
    force: Annotated[bool, typer.Option("--force", help="With --write: overwrite FILE if it exists.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help=(
        "Print one JSON object instead of tables: name, inputs_deg, inputs_absolute_deg, method, count, branch, "
        "branch_note and "
        "modes (per mode: mode (1-based), index (0-based), branch, residual, type (singularity type), "
        "error, pose)."))] = False,
) -> None:
    """Every assembly mode (distinct pose) of a mechanism for given inputs, with the
    singularity type of each (as `spherikin analyze` gives it); --write saves one as a file."""
    mechanism = load(mech)
    values = parse_input_values(input, mechanism)
    check_tol(tol)
    if write is not None:
        _check_write_target(*write, force)
    result = _position.find_assembly_modes(mechanism, values)
    degrees = {name: math.degrees(v) for name, v in result.values.items()}
    error = result.unreachable(mechanism.name)
    if error is not None:
        raise error
    kinds, errors = _mode_types(mechanism, result, tol)
    if write is not None:
        _write_mode(mechanism, result, *write, kinds)
    names = [j.name for j in mechanism.joints]
    absolute = {name: math.degrees(float(_angles.wrap(math.radians(v) + _angles.absolute_at_file(mechanism, name))))
                for name, v in degrees.items()}
    if json_out:
        print_json({
            "name": mechanism.name,
            "inputs_deg": degrees,
            "inputs_absolute_deg": absolute,
            "method": result.method,
            "count": len(result),
            "branch": result.branch,
            "branch_note": result.branch_reason or None,
            "modes": [
                {"mode": k + 1, "index": k, "branch": k == result.branch, "residual": float(result.residual[k]),
                 "type": kinds[k], "error": errors[k],
                 "pose": {name: [float(c) for c in result.axes[k, j]] for j, name in enumerate(names)}}
                for k in range(len(result))
            ],
        })
        return
    where = ", ".join(f"{k} = {v:.9g} deg" + ("" if not math.isfinite(absolute[k]) else f" (absolute {absolute[k]:.9g})")
                      for k, v in degrees.items())
    console.print(f"[bold]{escape(mechanism.name or 'mechanism')}[/bold] at {escape(where)}: {len(result)} assembly mode(s) "
                  f"({result.method})")
    summary = Table(title="assembly modes (N of --write N FILE)")
    summary.add_column("mode", justify="right")
    summary.add_column("singularity")
    summary.add_column("closure residual", justify="right")
    summary.add_column("branch of the file's pose")
    for k in range(len(result)):
        summary.add_row(str(k + 1), kinds[k] or "[red]error[/red]", f"{result.residual[k]:.2e}",
                        "yes" if k == result.branch else "")
    console.print(summary)
    for k in range(len(result)):
        mark = " — the branch of the file's pose" if k == result.branch else ""
        table = Table(title=f"mode {k + 1}: singularity {kinds[k] or 'error'}{mark}")
        table.add_column("joint")
        table.add_column("links")
        table.add_column("axis")
        for j, joint in enumerate(mechanism.joints):
            table.add_row(escape(joint.name), escape(" – ".join(joint.links)), _fmt_vec(result.axes[k, j]))
        console.print(table)
    if result.branch is None and result.branch_reason:
        console.print(f"note: no mode is the branch of the file's pose: {escape(result.branch_reason)}", highlight=False)
    if write is not None:
        n, out = write
        console.print(f"wrote mode {n} (singularity {kinds[n - 1] or 'error'}) to {escape(str(out))}", highlight=False)


def _mode_types(mech: Mechanism, result: AssemblyModes, tol: float) -> tuple[list[str | None], list[str | None]]:
    """Each mode's singularity type by the rank truth (as `analyze` gives it), or why its
    analysis failed (the type is then None, and a warning goes to stderr)."""
    kinds: list[str | None] = []
    errors: list[str | None] = []
    for k in range(len(result)):
        try:
            kinds.append(_analysis.analyze_pose(mech, result.axes[k], tol=tol).singularity.type)
            errors.append(None)
        except SpherikinError as exc:
            kinds.append(None)
            errors.append(str(exc))
            err_console.print(f"warning: mode {k + 1}: analysis failed: {escape(str(exc))}", highlight=False,
                              soft_wrap=True)
    return kinds, errors


_MODE_SUFFIXES = (".yaml", ".yml", ".json")


def _check_write_target(n: int, out: Path, force: bool) -> None:
    """What --write N FILE can be told before the modes are found."""
    where = f"--write {n} {str(out)!r}"
    if n < 1:
        raise InputError(f"{where}: modes are numbered from 1, as in the table")
    if out.suffix.lower() not in _MODE_SUFFIXES:
        raise InputError(f"{where}: expected a .yaml, .yml or .json file, got {out.suffix or 'no suffix'!r}")
    parent = out.parent
    if not parent.exists():
        raise InputError(f"{where}: the directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise InputError(f"{where}: {str(parent)!r} is not a directory")
    if out.is_dir():
        raise InputError(f"{where}: {str(out)!r} is a directory")
    if out.exists() and not force:
        raise InputError(f"{where}: the file exists; give --force to overwrite it")


def _write_mode(mech: Mechanism, result: AssemblyModes, n: int, out: Path, kinds: list[str | None]) -> None:
    """Write mode N (1-based) as a mechanism file and check that it reads back as that pose."""
    count = len(result)
    if not 1 <= n <= count:
        raise InputError(f"--write {n}: expected a mode from 1 to {count} (there are {count} at these inputs)")
    data = _spec.mechanism_as_dict(_modes.mode_mechanism(mech, result, n - 1))
    where = ", ".join(f"{k} = {math.degrees(v):.9g} deg" for k, v in result.values.items())
    note = (f"This file's pose is assembly mode {n} of {count} ({result.method}) of {mech.name or 'the mechanism'} "
            f"with {where} from the pose of the file it was found from.")
    data["description"] = f"{mech.description.rstrip()}\n\n{note}" if mech.description else note
    text = _families.dump_text(data, out.suffix)
    from ..plot._io import write_text

    try:
        write_text(out, text)
    except InputError as exc:
        raise InputError(f"--write {n} {str(out)!r}: {exc.reason}") from None
    written = _spec.load_file(out)
    if np.max(np.abs(written.axes - result.axes[n - 1])) > 1e-12:  # pragma: no cover (repr round-trips)
        raise InputError(f"--write {n} {str(out)!r}: the file written does not read back as mode {n}")
