"""`spherikin certify`: parse, call :mod:`spherikin.certify`, print the paving or the radius."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from ..errors import InputError
from ._app import (
    MECH_HELP,
    app,
    check_input_angle,
    console,
    load,
    parse_input_values,
    print_json,
    split_input,
)

_TYPES_HELP = "Which singularities to certify against: II, I or I,II."


def _box(items: list[str] | None, inputs: tuple[str, ...]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` (degrees, offsets from the file's pose)."""
    out: dict[str, tuple[float, float]] = {}
    for item in items or []:
        name, sep, value, absolute = split_input(item)
        parts = value.split(":")
        if not sep or not name or absolute or len(parts) != 2:
            raise InputError(f"--input {item!r}: expected NAME=LO:HI in degrees (offsets from the file's pose), "
                             f"e.g. {inputs[0]}=-180:180")
        if name not in inputs:
            raise InputError(f"--input {item!r}: {name!r} is not an input joint; inputs are {', '.join(inputs)}")
        try:
            lo, hi = (float(p) for p in parts)
        except ValueError:
            raise InputError(f"--input {item!r}: LO and HI must be numbers of degrees") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            raise InputError(f"--input {item!r}: expected finite LO < HI")
        check_input_angle(item, max(abs(lo), abs(hi)))
        if name in out:
            raise InputError(f"--input {item!r}: input {name!r} given twice")
        out[name] = (lo, hi)
    return out


def _fmt(point: dict[str, float] | None) -> str:
    if point is None:
        return "none found"
    return ", ".join(f"{k}={v:.4f}" for k, v in point.items())


#: The bars of the paving (percent of the box's volume decided) and of the witness search.
_STAGES = {"paving": ("paving the box", "% of its volume decided"),
           "witnesses": ("searching witnesses", "% of the open boxes")}


@app.command("certify")
def certify_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    input: Annotated[list[str] | None, typer.Option(
        "--input", "-i", help="NAME=LO:HI (degrees, offsets from the file's pose): the box to certify; "
        "one to three inputs.")] = None,
    around: Annotated[str | None, typer.Option(
        "--around", help="NAME=DEG[,NAME=DEG...]: find the largest certified free box (max-norm radius, "
        "degrees) about this pose instead.")] = None,
    around_orientation: Annotated[float | None, typer.Option(
        "--around-orientation", help="TORSION (degrees): a wrist (legs of RRR dyads from the frame to the output "
        "link): the largest certified free tilt (degrees, any azimuth) about home, tilt 0 at this torsion.")] = None,
    mode: Annotated[str | None, typer.Option(
        "--mode", help="With --around-orientation: the working mode, one sign per leg (+-+ or +1,-1,+1; "
        "default the file's).")] = None,
    hold: Annotated[list[str] | None, typer.Option(
        "--hold", help="NAME=DEG: hold another input at this offset (default 0).")] = None,
    types: Annotated[str, typer.Option("--types", help=_TYPES_HELP)] = "II",
    min_width: Annotated[float | None, typer.Option(
        "--min-width", help="Degrees: boxes are split until no wider (default 0.5; 0.01 with --around).")] = None,
    branch: Annotated[int | None, typer.Option(
        "--branch", help="Closed-form assembly mode (default: the file's, as `spherikin sweep`).")] = None,
    jobs: Annotated[int, typer.Option(
        "--jobs", "-j", help="Processes that share the box queue of --input (0: one per core; the paving does "
        "not depend on it).")] = 1,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Also write the JSON to this file.")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Also draw the paving (.png, .svg, .pdf): free green, singular red with the witnesses, "
        "undecided grey, unassembled hatched.")] = None,
    curves: Annotated[Path | None, typer.Option(
        "--curves", help="With --plot: a map (.nc of `spherikin map` over the same two inputs) whose traced "
        "singularity curves are drawn over the paving.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help=(
        "Print one JSON object: verdict, inputs, types, min_width_deg, free, singular (box, witness), undecided, "
        "unassembled, free_fraction, seconds; with --around: around, radius, witness, limit, bound, seconds; "
        "with --around-orientation: around_orientation, mode, radius, witness, limit, bound, seconds "
        "(docs/json.md)."))] = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars (the paving of --input).")] = True,
) -> None:
    """Prove a box of inputs free of type II (or type I) singularities on the file's
    assembly branch, by interval arithmetic (Arb): over the closed-form dyads where the
    mechanism closes one RRR dyad at a time, else (the 3-RRR, the Agile Eye, the 3-RRP) on the
    loop closure by a Krawczyk test, the branch continued from the file's pose box to box.
    The box is split into free (proved), singular (with a witness pose the rank truth
    confirms), undecided and unassembled boxes. A wrist whose legs are RRR dyads is also
    certified in output coordinates with --around-orientation."""
    from ..certify.pave import certify as pave
    from ..certify.pave import certify_around

    mechanism = load(mech)
    kinds = [t for t in types.split(",") if t.strip()]
    held = parse_input_values(hold, mechanism, "--hold", in_degrees=True)
    if sum(x is not None for x in (input, around, around_orientation)) != 1:
        raise InputError("give one of --input NAME=LO:HI (a box), --around NAME=DEG (a pose) or "
                         "--around-orientation TORSION (a wrist's tilt)")
    if mode is not None and around_orientation is None:
        raise InputError("--mode is the working mode of --around-orientation")
    if around_orientation is not None:
        if hold or plot is not None or curves is not None:
            raise InputError("--hold, --plot and --curves are for --input and --around, not --around-orientation")
        _orientation(mechanism, around_orientation, mode, kinds, min_width, out, json_out)
        return
    if curves is not None and plot is None:
        raise InputError("--curves draws a map's curves over the paving of --plot; give --plot too")
    if plot is not None:
        if around is not None:
            raise InputError("--plot draws the paving of a box (--input), not the radius of --around")
        from ..plot._mpl import check_format

        try:
            check_format(plot)
        except InputError as exc:
            raise InputError(f"--plot {str(plot)!r}: {exc.reason}") from None
        if curves is not None and not curves.is_file():
            raise InputError(f"--curves {str(curves)!r}: no such file")
    traced: list[tuple[list[float], list[float], str]] = []
    if around is not None:
        centre = parse_input_values([s.strip() for s in around.split(",") if s.strip()], mechanism, "--around",
                                    in_degrees=True)
        both = set(centre) & set(held)
        if both:
            raise InputError(f"--hold {min(both)!r}: input given in --around too")
        result = certify_around(mechanism, centre, types=kinds, min_width=0.01 if min_width is None else min_width,
                                   held=held, branch=branch)
        data = result.as_dict()
        if out is not None:
            out.write_text(_json_text(data))
        if json_out:
            print_json(data)
            return
        console.print(f"certified free radius about {escape(_fmt(result.centre))}: {result.radius:.4f} deg "
                      f"(max-norm; bounded by {result.limit})", highlight=False)
        console.print(f"nearest singular witness: {escape(_fmt(result.witness))}", highlight=False)
        console.print(f"{result.seconds:.2f} s", highlight=False)
        return
    box = _box(input, mechanism.inputs)
    both = set(box) & set(held)
    if both:
        raise InputError(f"--hold {min(both)!r}: input given in --input too")
    if curves is not None:  # read before the certification: a wrong map fails at once
        from ..plot.paving import map_curves
        from ..spec import mechanism_as_dict
        from ..sweeps.poser import Poser

        expect = {"mechanism": mechanism_as_dict(mechanism), "branch": Poser(mechanism, branch).branch,
                  "held": held}
        traced = map_curves(curves, list(box), expect)
    from ._progress import stage_bars

    with stage_bars(progress and not json_out, _STAGES) as update:
        said = None if update is None else (lambda stage, share: update(stage, round(100 * share), 100))
        cert = pave(mechanism, box, types=kinds, min_width=0.5 if min_width is None else min_width, held=held,
                    branch=branch, jobs=jobs, progress=said)
    data = cert.as_dict()
    if out is not None:
        out.write_text(_json_text(data))
    if plot is not None:
        from ..plot.paving import paving_figure_of

        written = paving_figure_of(data, plot, traced)
    if json_out:
        print_json(data)
        return
    span = ", ".join(f"{n}={lo:g}:{hi:g}" for n, (lo, hi) in zip(cert.names, cert.box))
    console.print(f"{escape(span)} against type {'+'.join(cert.types)}: {cert.verdict}", highlight=False)
    console.print(f"free {len(cert.free)} boxes ({100 * cert.free_fraction:.1f} % of the box), singular "
                  f"{len(cert.singular)}, undecided {len(cert.undecided)}, unassembled {len(cert.unassembled)}",
                  highlight=False)
    for b, w in cert.singular[:10]:
        console.print(f"  singular witness {escape(_fmt(w))}", highlight=False)
    if len(cert.singular) > 10:
        console.print(f"  ... and {len(cert.singular) - 10} more (--json lists them)", highlight=False)
    console.print(f"{cert.seconds:.2f} s", highlight=False)
    if plot is not None:
        console.print(f"wrote {written}", highlight=False)


def _orientation(mechanism: object, torsion: float, mode: str | None, kinds: list[str], min_width: float | None,
                 out: Path | None, json_out: bool) -> None:
    from ..certify.orient import certify_orientation, orientation_plan
    from ..workspace.ik import branch_label, parse_branch

    plan = orientation_plan(mechanism)  # type: ignore[arg-type]
    branch = None if mode is None else parse_branch(mode, len(plan.legs))
    res = certify_orientation(mechanism, torsion=torsion, mode=branch, types=kinds,  # type: ignore[arg-type]
                              min_width=0.05 if min_width is None else min_width)
    data = res.as_dict()
    if out is not None:
        out.write_text(_json_text(data))
    if json_out:
        print_json(data)
        return
    where = "none found" if res.witness is None else \
        f"tilt={res.witness['tilt']:.4f}, azimuth={res.witness['azimuth']:.4f}"
    console.print(f"certified free tilt at torsion {res.torsion:g}, mode {branch_label(res.mode)}: "
                  f"{res.radius:.4f} deg (any azimuth; bounded by {res.limit})", highlight=False)
    console.print(f"nearest singular witness: {where}", highlight=False)
    console.print(f"{res.seconds:.2f} s", highlight=False)


def _json_text(data: dict[str, object]) -> str:
    import json

    from ._app import _clean

    return json.dumps(_clean(data), indent=2, allow_nan=False) + "\n"
