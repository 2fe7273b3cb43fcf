"""`spherikin analyze`, `list` and `show`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from rich.table import Table

from ._app import (
    INPUT_ABSOLUTE_HELP,
    MECH_HELP,
    Lazy,
    app,
    check_tol,
    console,
    load,
    parse_input_values,
    print_json,
    with_absolute,
)
from ._output import print_table

if TYPE_CHECKING:
    from ..kinematics.grashof import GrashofClass

_analysis = Lazy("spherikin.analysis")
_spec = Lazy("spherikin.spec")
_singularity = Lazy("spherikin.kinematics.singularity")


def _fmt_vec(v: list[float] | None) -> str:
    return "—" if v is None else "(" + ", ".join(f"{c:+.4f}" for c in v) + ")"


@app.command("list")
def list_command() -> None:
    """List the built-in mechanisms."""
    table = Table(title="built-in mechanisms")
    table.add_column("name")
    table.add_column("title")
    table.add_column("links", justify="right")
    table.add_column("joints", justify="right")
    table.add_column("dof", justify="right")
    for name in _spec.builtin_names():
        m = _spec.load_mechanism(name)
        table.add_row(name, escape(m.name), str(len(m.links)), str(len(m.joints)), str(m.gruebler_dof))
    console.print(table)


@app.command("show")
def show_command(mech: Annotated[str, typer.Argument(help="Name of a built-in mechanism.")]) -> None:
    """Print the file of a built-in mechanism."""
    typer.echo(_spec.builtin_text(mech), nl=False)


@app.command("analyze")
def analyze_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[
        list[str] | None, typer.Option("--input", "-i", help=(
            "NAME=DEG: turn input joint NAME by DEG degrees from the file's pose; NAME@DEG: set its absolute angle."))
    ] = None,
    input_absolute: Annotated[list[str] | None, typer.Option("--input-absolute", help=INPUT_ABSOLUTE_HELP)] = None,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of tables.")] = False,
    engine: Annotated[str, typer.Option(help=(
        "numpy: the NumPy reference (one pose: faster than loading the compiled kernels); "
        "compiled: the compiled kernels, as spherikin.analyze. The results agree to rounding."))] = "numpy",
) -> None:
    """Instant poles, input-output relation and singularity of a mechanism at a pose."""
    mechanism = load(mech)
    values = parse_input_values(with_absolute(input, input_absolute), mechanism)
    check_tol(tol)
    result = _analysis.analyze(mechanism, values, tol=tol, engine=engine)
    data = result.as_dict()
    if json_out:
        print_json(data)
        return
    _print_tables(data, result)


def grashof_line(g: GrashofClass) -> str:
    """One line: the spherical Grashof class and the links that turn fully."""
    turns = ", ".join(g.full_turn) if g.full_turn else "none"
    return f"spherical Grashof class: {g.kind} ({g.code}); turns fully: {escape(turns)}"


def _print_tables(data: dict, result) -> None:  # type: ignore[no-untyped-def]
    mech = result.mechanism
    console.print(f"[bold]{escape(data['name'] or 'mechanism')}[/bold]: {len(mech.links)} links, {len(mech.joints)} joints, "
                  f"dof {data['dof']} (instantaneous {data['instantaneous_dof']})")
    if result.grashof is not None:
        console.print(grashof_line(result.grashof), highlight=False)
    pose = Table(title="pose (unit joint axes, frame coordinates)")
    for col in ("joint", "type", "links", "axis"):
        pose.add_column(col, no_wrap=True)
    for j in mech.joints:
        pose.add_row(escape(j.name), j.type, escape(" – ".join(j.links)), _fmt_vec(data["pose"][j.name]))
    print_table(pose)
    print_angles(data, result)
    poles = Table(title="instant poles (positive shell; P_ab with the links' indices in the file)")
    for col in ("pole", "links", "point", "determined", "source"):
        poles.add_column(col, no_wrap=True)
    for p in data["poles"]:
        a, b = (mech.link_index[n] for n in p["links"])
        poles.add_row(
            f"P{a}{b}" if max(a, b) < 10 else f"P{a},{b}",
            escape("–".join(p["links"])),
            _fmt_vec(p["point"]),
            "yes" if p["determined"] else "[red]no[/red]",
            p.get("source", ""),
        )
    print_table(poles)
    if "ratio" in data:
        ratio = data["ratio"]
        console.print(f"ratio (output rate about P_ok / input rate): {'undefined' if ratio is None else f'{ratio:.9g}'}")
    sing = data.get("singularity")
    if sing:
        _print_singularity("singularity", sing)
    for sub in data.get("submechanisms", []):
        ratio = sub.get("ratio")
        console.print(
            f"\n[bold]sub-mechanism {escape(sub['input'])}[/bold] (locked: {escape(', '.join(sub['locked'])) or '—'}): "
            f"P_i = {_fmt_vec(sub['pole'])}, H_i = {_fmt_vec(sub['H'])}, "
            f"ratio {'undefined' if ratio is None else f'{ratio:.6g}'}"
        )
        _print_singularity(f"sub-mechanism {escape(sub['input'])}", sub)


def print_angles(data: dict, result) -> None:  # type: ignore[no-untyped-def]
    """The joint angles (absolute and offset from the file's pose), ψ and the transmission angles."""
    angles = data.get("angles")
    if not angles:
        return
    mech = result.mechanism
    inputs = set(mech.inputs)
    trans = data.get("transmission", {})
    table = Table(title="joint angles (degrees)",
                  caption="absolute: the angle between the joint's arcs; offset: turned from the file's pose")
    for col in ("joint", "absolute", "offset", "transmission"):
        table.add_column(col, justify="left" if col == "joint" else "right", no_wrap=True)

    def fmt(x: float | None) -> str:
        return "—" if x is None else f"{x:.4f}"

    for name, a in angles.items():
        label = escape(name) + (" (input)" if name in inputs else "")
        table.add_row(label, fmt(a["absolute"]), fmt(a["offset"]), fmt(trans[name]) if name in trans else "")
    console.print(table)
    if data.get("output_angle") is not None:
        out = mech.output
        console.print(f"output angle ψ ({escape(out.link)} relative to {escape(out.reference)}): "
                      f"{data['output_angle']:.6f} degrees", highlight=False)
    if trans:
        worst = min(trans, key=lambda k: min(trans[k], 180.0 - trans[k]) if trans[k] is not None else 1e9)
        if trans[worst] is not None:
            console.print(f"transmission angles: nearest a dead centre at {escape(worst)}, {trans[worst]:.4f} degrees "
                          "(0 or 180: dead centre; 90: best)", highlight=False)


def _print_singularity(title: str, sing: dict) -> None:
    console.print(f"{title}: {escape(_singularity.type_summary(sing['type'], sing.get('paper_type')))}", highlight=False)
    table = Table()
    table.add_column("condition")
    table.add_column("measure", justify="right")
    table.add_column("holds")
    for name, value in sing["measures"].items():
        table.add_row(name, f"{value:.3e}", "yes" if name in sing["conditions"] else "")
    print_table(table)
    if sing.get("note"):
        console.print(f"note: {escape(sing['note'])}")
