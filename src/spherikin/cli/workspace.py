"""`spherikin ik` and `workspace`: the inverse kinematics with every working mode, and the
orientation workspace in output coordinates (:mod:`spherikin.workspace`)."""

from __future__ import annotations

import math
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import InputError
from ..workspace import inverse_kinematics
from ._app import MECH_HELP, app, check_tol, console, load, print_json
from ._output import print_table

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
    result = inverse_kinematics(mechanism, degrees=True, axis=_numbers(axis, "--axis", 3),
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


__all__ = ["ik_command"]
