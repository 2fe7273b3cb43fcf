"""`spherikin ik` and `workspace`: the inverse kinematics with every working mode, and the
orientation workspace in output coordinates (:mod:`spherikin.workspace`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import InputError
from ._app import MECH_HELP, Lazy, app, check_tol, console, load, print_json
from ._output import print_table

_workspace = Lazy("spherikin.workspace")

_AXIS_HELP = ("X,Y,Z: the tilt axis z' of the tilt-and-torsion angles (default: the sum of the output link's "
              "joint axes at the file's pose); for a point output, the pole of its azimuth and elevation.")


def _numbers(text: str | None, option: str, count: int) -> tuple[float, ...] | None:
    """``A,B,C`` as `count` finite floats (None where not given)."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} {text!r}: expected {count} finite numbers separated by commas"
                         + (", e.g. 10,20,0" if count == 3 else ", e.g. 10,5"))
    return values


def _fmt(x: float, digits: int = 10) -> str:
    return "inf" if not math.isfinite(x) else f"{x:.{digits}g}"


@app.command("ik")
def ik_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    tt: Annotated[str | None, typer.Option(
        "--tt", help="PHI,THETA,SIGMA: the output's tilt-and-torsion angles in degrees (azimuth, tilt, torsion; "
        "Bonev-Gosselin: R = Rz(PHI) Ry(THETA) Rz(SIGMA - PHI) in the output frame).")] = None,
    rotvec: Annotated[str | None, typer.Option(
        "--rotvec", help="X,Y,Z: the output's rotation from the file's pose as a rotation vector in degrees "
        "(frame coordinates; its length is the angle).")] = None,
    direction: Annotated[str | None, typer.Option(
        "--direction", help="AZ,EL: a point output's direction, azimuth and elevation in degrees from its "
        "position in the file.")] = None,
    axis: Annotated[str | None, typer.Option("--axis", help=_AXIS_HELP)] = None,
    numeric: Annotated[bool, typer.Option(
        "--numeric", help="Solve every leg numerically, also the dyads (a check of the closed form).")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity type.")] = 1e-9,
    json_out: Annotated[bool, typer.Option("--json", help=(
        "Print one JSON object: orientation {frame, matrix, tt, rotvec} (or point, direction), legs and "
        "working_modes (per mode: branch, label, home, inputs {NAME: deg}, type, condition_number, measures)."))] = False,
) -> None:
    """Inverse kinematics: every working mode (one branch per leg) that puts the output at an orientation, with
    each mode's inputs (--input offsets, degrees), its singularity type and the condition number of its output
    Jacobian. An orientation no working mode reaches exits with status 3, naming the leg that cannot close."""
    mechanism = load(mech)
    check_tol(tol)
    forms = {"tt": _numbers(tt, "--tt", 3), "rotvec": _numbers(rotvec, "--rotvec", 3),
             "direction": _numbers(direction, "--direction", 2)}
    given = [k for k, v in forms.items() if v is not None]
    if len(given) != 1:
        raise InputError("ik: expected exactly one of --tt, --rotvec (an output link) or --direction (a point "
                         f"output), got {', '.join('--' + g for g in given) or 'none'}")
    result = _workspace.inverse_kinematics(mechanism, degrees=True, axis=_numbers(axis, "--axis", 3),
                                method="numeric" if numeric else "auto", tol=tol, **forms)  # type: ignore[arg-type]
    if json_out:
        print_json(result.as_dict())
        return
    _print_ik(mechanism.name or mech, result)


def _print_ik(name: str, result: Any) -> None:
    o = result.orientation.as_dict()
    if "tt" in o:
        tt, rv = o["tt"], o["rotvec"]
        console.print(f"[bold]{escape(name)}[/bold]: output at tilt-and-torsion phi {tt['phi']:.10g}, theta "
                      f"{tt['theta']:.10g}, sigma {tt['sigma']:.10g} deg (rotation vector "
                      f"{', '.join(f'{c:.10g}' for c in rv)} deg)", highlight=False)
    else:
        d = o["direction"]
        console.print(f"[bold]{escape(name)}[/bold]: point at azimuth {d['azimuth']:.10g}, elevation "
                      f"{d['elevation']:.10g} deg (direction {', '.join(f'{c:.10g}' for c in o['point'])})",
                      highlight=False)
    mech = result.mechanism
    legs = ", ".join(f"{leg.number}: {'/'.join(leg.links)} ({leg.kind})" for leg in result.legs)
    console.print(f"legs {escape(legs)}; {len(result.working_modes)} working modes", highlight=False)
    table = Table(title="working modes (--input offsets from the file's pose, degrees)",
                  caption="branch: per leg, the side of its middle axis (+/-), the file's marked *")
    table.add_column("branch")
    for n in mech.inputs:
        table.add_column(escape(n), justify="right")
    table.add_column("type")
    table.add_column("condition number", justify="right")
    for mode in result.working_modes:
        table.add_row(mode.label + (" *" if mode.home else ""),
                      *(f"{math.degrees(mode.inputs[n]):.10f}" for n in mech.inputs), mode.type,
                      _fmt(mode.condition_number))
    print_table(table)


def _range(text: str | None, option: str) -> tuple[float, float, float] | None:
    """``START:STOP:STEP`` in degrees (None where not given)."""
    if text is None:
        return None
    parts = text.split(":")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} {text!r}: expected START:STOP:STEP in degrees, e.g. 0:90:1")
    return values  # type: ignore[return-value]


@app.command("workspace")
def workspace_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    tilt: Annotated[str | None, typer.Option(
        "--tilt", help="START:STOP:STEP: the tilt theta, degrees, within 0 to 180 (default 0:90:1).")] = None,
    azimuth: Annotated[str | None, typer.Option(
        "--azimuth", help="START:STOP:STEP: the azimuth phi (a point output: its azimuth), degrees "
        "(default -180:180:2).")] = None,
    torsion: Annotated[float | None, typer.Option(
        "--torsion", help="The torsion sigma of every orientation of the grid, degrees (default 0).")] = None,
    elevation: Annotated[str | None, typer.Option(
        "--elevation", help="START:STOP:STEP: a point output's elevation, degrees, within -90 to 90 "
        "(default -90:90:1).")] = None,
    mode: Annotated[str | None, typer.Option(
        "--mode", help="One working mode, by its branch (+-+ or +1,-1,+1: one sign per leg); default every one.")] = None,
    axis: Annotated[str | None, typer.Option("--axis", help=_AXIS_HELP)] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="The NetCDF file to write.")] = Path("workspace.nc"),
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity type.")] = 1e-9,
    numeric: Annotated[bool, typer.Option(
        "--numeric", help="Solve every leg numerically, also the dyads (as ik --numeric; legs that are not dyads "
        "are always solved so). Without closed forms no curves are traced.")] = False,
    condition_limit: Annotated[float, typer.Option(
        "--condition-limit", help="The condition number above which an output counts as ill-conditioned (the "
        "summary's ill-conditioned fraction).")] = 10.0,
    resume: Annotated[bool, typer.Option("--resume", help="Complete an interrupted run's file --out.")] = False,
    curves: Annotated[bool, typer.Option(help="Trace the singularity curves.")] = True,
    chunk: Annotated[int | None, typer.Option(
        help="Rows of the grid (tilts or elevations) per chunk, each written to the file as it is done "
        "(default: about 4096 orientations).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """The orientation workspace: a grid of tilt and azimuth at one torsion (a point output: azimuth and
    elevation), per working mode whether it is reachable, its singularity type, condition number and measures,
    and the type I and II curves traced by continuation; the summary gives each mode's reachable and
    ill-conditioned fractions, its largest singularity-free tilt about home (flagged where the grid's edge bounds
    it) and its global conditioning index. Ctrl-C keeps what was computed; --resume completes it."""
    from ..workspace import run_workspace, summarize_workspace, workspace_spec
    from ._progress import interrupted, stage_bars

    mechanism = load(mech)
    check_tol(tol)
    if chunk is not None and chunk < 1:
        raise InputError(f"expected a positive number of rows, got {chunk}", "chunk")
    spec = workspace_spec(mechanism, tilt=_range(tilt, "--tilt"), azimuth=_range(azimuth, "--azimuth"),
                          torsion=torsion, elevation=_range(elevation, "--elevation"), mode=mode, tol=tol,
                          axis=_numbers(axis, "--axis", 3), method="numeric" if numeric else "auto",
                          condition_limit=condition_limit)
    with stage_bars(progress and not json_out) as update:
        try:
            ds = run_workspace(mechanism, spec, out, curves=curves, rows_per_block=chunk, resume=resume,
                               progress=update)
        except KeyboardInterrupt:
            interrupted(out)
            raise
    summary = summarize_workspace(ds)
    summary["out"] = str(out)
    if json_out:
        print_json(summary)
        return
    _print_summary(mechanism.name or mech, summary)
    console.print(f"wrote {escape(str(out))}", highlight=False)


def _clean(x: float) -> float:
    """Rounding noise below 1e-9 degrees shown as 0."""
    return 0.0 if abs(x) < 1e-9 else x


def _print_summary(name: str, summary: dict[str, Any]) -> None:
    orientation = summary["output"] == "orientation"
    where = f"at torsion {summary['torsion']:g} deg" if orientation else "of the output point"
    free = "largest_free_tilt" if orientation else "largest_free_radius"
    table = Table(title=f"workspace of {escape(name)} {where}: {summary['samples']} outputs",
                  caption=("reachable: of the grid's outputs; ill-conditioned: of the mode's reachable area, condition "
                           f"number above {summary['condition_limit']:g}; free " + ("tilt" if orientation else "radius")
                           + ": about home, reachable and non-singular (>= : the grid's edge, a lower bound); GCI: "
                           "area-weighted mean of 1/condition number over the reachable outputs; * the file's mode"))
    for column, justify in (("mode", "left"), ("reachable", "right"), ("ill-conditioned", "right"),
                            ("free tilt (deg)" if orientation else "free radius (deg)", "right"), ("GCI", "right"),
                            ("min condition", "right"), ("curves I / II", "right")):
        table.add_column(column, justify=justify)  # type: ignore[arg-type]

    def fmt(x: float | None, digits: int = 6) -> str:
        return "—" if x is None else f"{x:.{digits}g}"

    for m in summary["modes"]:
        table.add_row(m["label"] + (" *" if m["home"] else ""), fmt(m["reachable_fraction"], 4),
                      fmt(m["ill_conditioned_fraction"], 4),
                      (">= " if m.get(f"{free}_lower_bound") else "") + fmt(m[free], 8), fmt(m["gci"], 6),
                      fmt(m["condition_min"], 6),
                      f"{m['curves']['I']} / {m['curves']['II']}")
    print_table(table)
    points = summary["singular_points"]
    if points:
        radial = "tilt" if orientation else "elevation"
        console.print(f"{len(points)} self-motion point(s) (a leg's tip axis on its base axis): "
                      + "; ".join(f"leg {p['leg']} at {radial} {_clean(p[radial]):.8g}, azimuth {_clean(p['azimuth']):.8g} "
                                  f"(type {p['type']})" for p in points), highlight=False)
    if not summary["complete"]:
        console.print("[yellow]incomplete[/yellow]: an interrupted run; run it again")


__all__ = ["ik_command", "workspace_command"]
