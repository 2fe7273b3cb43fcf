"""`spherikin plot`, `report` and `new`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import InputError
from ..kinematics.grashof import four_bar_grashof
from ..position import solve_inputs
from ..spec import mechanism_from_dict
from ._app import MECH_HELP, app, console, load, parse_input_values
from ._output import is_stdout, refuse_standard_output, standard_output
from .analyze import grashof_line


def _plot_package():  # type: ignore[no-untyped-def]
    try:
        from spherikin import plot
    except ImportError as exc:
        raise InputError(f"{exc}; figures need the plotting extra: pip install 'spherikin[plot]'") from None
    return plot




@app.command("plot")
def plot_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP + " Or a dataset (.nc) of `spherikin sweep`, `map` or `design`.")],
    out: Annotated[Path, typer.Option(
        "--out", "-o", help="Output file; the format is its suffix: .png, .svg, .pdf; - writes PNG to standard output.")],
    input: Annotated[
        list[str] | None, typer.Option("--input", "-i", help="NAME=DEG: turn input joint NAME by DEG degrees.")
    ] = None,
    view: Annotated[str, typer.Option(help=(
        "sphere (the reference sphere) or plane (the reference plane x = 1); for a sweep dataset that followed "
        "points (--trace-point), coupler draws their curves on both."))] = "sphere",
    kennedy: Annotated[bool, typer.Option("--kennedy", help="Draw the Kennedy great circles through the poles.")] = False,
    measure: Annotated[
        str | None, typer.Option(help="Map of a dataset: the condition whose measure shades it (default: the smallest).")
    ] = None,
    submechanism: Annotated[
        str | None,
        typer.Option("--submechanism", "-s",
                     help="n-dof: draw the single-dof sub-mechanism driven by this input, the others locked."),
    ] = None,
) -> None:
    """Draw a mechanism at a pose (links as great-circle arcs, labelled poles, singularity badge),
    or the map / sweep / design figure of a dataset."""
    if is_stdout(out):  # --out -: the figure as PNG bytes on standard output, nothing else there
        with standard_output(".png") as tmp:
            _plot(mech, tmp, input, view, kennedy, measure, submechanism)
        return
    path = _plot(mech, out, input, view, kennedy, measure, submechanism)
    console.print(f"wrote {path}", highlight=False)


def _plot(mech: str, out: Path, input: list[str] | None, view: str, kennedy: bool, measure: str | None,
          submechanism: str | None) -> Path:
    """Write the figure of ``plot`` to `out`; returns the path written."""
    if mech.lower().endswith(".nc"):
        if input or submechanism:
            raise InputError("--input and --submechanism are for a mechanism, not for a dataset (.nc)")
        plot = _plot_package()
        try:
            if view not in ("sphere", "coupler"):
                raise InputError(f"--view {view!r}: a dataset (.nc) is drawn as its sweep, map or design figure, or with "
                                 "--view coupler as the coupler curves of its --trace-point points")
            path = plot.write_dataset_figure(mech, out, measure=measure, view=view if view == "coupler" else None)
        except InputError as exc:
            if exc.argument != "data":
                raise
            # the dataset is the MECH argument here, not the report's --data
            raise InputError(exc.reason, value=exc.value) from None
        return Path(path)
    if measure is not None:
        raise InputError("--measure is for the map of a dataset (.nc)")
    mechanism = load(mech)
    values = parse_input_values(input, mechanism)
    plot = _plot_package()
    plot.check_view(view)  # before solving the pose
    axes = solve_inputs(mechanism, values) if values else None
    degrees = {k: math.degrees(v) for k, v in values.items()}
    path = plot.write_figure(mechanism, out, view=view, axes=axes, kennedy=kennedy, inputs=degrees,
                             submechanism=submechanism)
    return Path(path)


_REPORT_STAGES = {"poses": "poses and analysis", "locate": "locating singular poses", "curves": "tracing curves",
                  "page": "writing the page"}


@app.command("report")
def report_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP)],
    out: Annotated[Path, typer.Option("--out", "-o", help="The HTML file to write.")],
    data: Annotated[
        Path | None, typer.Option("--data", help="A dataset written by `spherikin sweep` or `map` (netCDF) to include.")
    ] = None,
    step: Annotated[float, typer.Option(help="Degrees between the poses of each input (the sliders' step).")] = 1.0,
    frames: Annotated[
        int | None, typer.Option(help="Instead of --step: this many evenly spaced poses of each input.")
    ] = None,
    span: Annotated[
        str | None, typer.Option("--range", help="START:STOP in degrees of each input's turn (default: a full turn).")
    ] = None,
    sweep: Annotated[
        bool, typer.Option("--sweep/--no-sweep",
                           help="Locate the singular poses along the paths and trace the curves of a two-input map.")
    ] = True,
    plotly: Annotated[
        str, typer.Option("--plotly", help="inline: plotly.js inside the page (self-contained, works offline); "
                          "directory: one shared plotly.min.js beside the page, loaded by a relative path.")
    ] = "inline",
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """Write one HTML page that opens without a network: the mechanism in 3-D, a slider per input
    (1-degree steps), play / pause, a map of the input plane for two inputs, the status of each pose
    (type, conditions, ratio), its poles, the singular poses."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ._app import err_console

    refuse_standard_output(out, "the report is an HTML page written as a file, not to standard output")
    mechanism = load(mech)
    start, stop = -180.0, 180.0
    if span is not None:
        parts = span.split(":")
        try:
            start, stop = (float(p) for p in parts)
        except ValueError:
            raise InputError(f"--range {span!r}: expected START:STOP in degrees, e.g. -90:90") from None
        if not (math.isfinite(start) and math.isfinite(stop)) or start == stop:
            raise InputError(f"--range {span!r}: START and STOP must be finite and differ")
    if not (math.isfinite(step) and step > 0):
        raise InputError(f"--step {step!r}: expected a positive number of degrees")
    plot = _plot_package()
    notes: list[str] = []
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=True, disable=not progress) as bar:
        tasks: dict[str, Any] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(_REPORT_STAGES.get(stage, stage), total=max(total, 1))
            bar.update(tasks[stage], completed=done, total=max(total, 1))

        path = plot.write_report(mechanism, out, data=data, frames=frames, step=math.radians(step),
                                 span=(math.radians(start), math.radians(stop)), source=mech, sweep=sweep,
                                 plotly=plotly, progress=update, notify=notes.append)
    for line in notes:
        console.print(line, highlight=False)
    size = path.stat().st_size / 1e6
    console.print(f"wrote {path} ({size:.1f} MB" + (", plotly.js inline)" if plotly == "inline" else ")"),
                  highlight=False)


# ---------------------------------------------------------------------- new
_NEW_HELP = {
    "four-bar": "--ground --crank --coupler --rocker --input-angle [--branch]",
    "slider-crank": "--ground --crank --coupler --input-angle [--rocker (guide radius, default 90)] [--branch]",
    "5r": "--ground --proximal1 --distal1 --distal2 --proximal2 --input-angle1 --input-angle2 [--branch]",
    "3-rrr": "--proximal --distal --base-cone --platform-cone [--platform-twist] [--branch], or --agile-eye",
}


@app.command("new")
def new_command(
    family: Annotated[str, typer.Argument(help="four-bar, slider-crank, 5r or 3-rrr.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The mechanism file to write (.yaml, .yml or .json).")],
    ground: Annotated[float | None, typer.Option(help="Ground arc, degrees (four-bar A-D; 5R A1-A2).")] = None,
    crank: Annotated[float | None, typer.Option(help="Crank arc A-B, degrees.")] = None,
    coupler: Annotated[float | None, typer.Option(help="Coupler arc B-C, degrees.")] = None,
    rocker: Annotated[float | None, typer.Option(help="Rocker arc C-D, degrees (slider-crank: guide radius).")] = None,
    input_angle: Annotated[
        float | None, typer.Option(help="Input angle at A from arc A-D to arc A-B, degrees (right-handed about A).")
    ] = None,
    proximal1: Annotated[float | None, typer.Option(help="5R arc A1-B1, degrees.")] = None,
    distal1: Annotated[float | None, typer.Option(help="5R arc B1-C, degrees.")] = None,
    distal2: Annotated[float | None, typer.Option(help="5R arc C-B2, degrees.")] = None,
    proximal2: Annotated[float | None, typer.Option(help="5R arc B2-A2, degrees.")] = None,
    input_angle1: Annotated[float | None, typer.Option(help="5R input angle at A1, degrees.")] = None,
    input_angle2: Annotated[float | None, typer.Option(help="5R input angle at A2 (mirrored), degrees.")] = None,
    proximal: Annotated[float | None, typer.Option(help="3-RRR arc A_i-B_i, degrees.")] = None,
    distal: Annotated[float | None, typer.Option(help="3-RRR arc B_i-C_i, degrees.")] = None,
    base_cone: Annotated[float | None, typer.Option(help="3-RRR half-angle of the base axes' cone, degrees.")] = None,
    platform_cone: Annotated[
        float | None, typer.Option(help="3-RRR half-angle of the platform axes' cone, degrees.")
    ] = None,
    platform_twist: Annotated[
        float | None, typer.Option(help="3-RRR turn of the platform axes from the base axes, degrees (default 60).")
    ] = None,
    agile_eye: Annotated[bool, typer.Option("--agile-eye", help="3-RRR: the Agile Eye (all arcs 90, orthogonal axes).")] = False,
    branch: Annotated[int, typer.Option(help="Assembly branch: +1 (open) or -1 (crossed).")] = 1,
    name: Annotated[str | None, typer.Option(help="The mechanism's name in the file.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite the file if it exists.")] = False,
) -> None:
    """Write a mechanism file from a family and its dimensions (arcs and angles in degrees)."""
    from spherikin import families

    from ..spec import load_file

    options = {
        "ground": ground, "crank": crank, "coupler": coupler, "rocker": rocker, "input_angle": input_angle,
        "proximal1": proximal1, "distal1": distal1, "distal2": distal2, "proximal2": proximal2,
        "input_angle1": input_angle1, "input_angle2": input_angle2, "proximal": proximal, "distal": distal,
        "base_cone": base_cone, "platform_cone": platform_cone, "platform_twist": platform_twist,
    }
    given = {k: v for k, v in options.items() if v is not None}
    family = family.lower()
    if family not in families.FAMILIES:
        raise InputError(f"unknown family {family!r}; families are {', '.join(families.FAMILIES)}")
    suffix = out.suffix.lower()
    if suffix not in (".yaml", ".yml", ".json"):
        raise InputError(f"--out {str(out)!r}: expected a .yaml, .yml or .json file")
    if out.exists() and not force:
        raise InputError(f"--out {str(out)!r}: the file exists; give --force to overwrite it")
    if out.parent and not out.parent.exists():
        raise InputError(f"--out {str(out)!r}: the directory {str(out.parent)!r} does not exist")
    rad = {k: math.radians(v) for k, v in given.items()}

    def need(*names: str, optional: tuple[str, ...] = ()) -> list[float]:
        extra = sorted(set(given) - set(names) - set(optional))
        if extra:
            raise InputError(f"{family}: unexpected option(s) {', '.join('--' + e.replace('_', '-') for e in extra)}; "
                             f"{family} takes {_NEW_HELP[family]}")
        missing = [n for n in names if n not in given]
        if missing:
            raise InputError(f"{family}: missing {', '.join('--' + m.replace('_', '-') for m in missing)}; "
                             f"{family} takes {_NEW_HELP[family]}")
        return [rad[n] for n in names]

    data: dict[str, Any]
    if agile_eye and family != "3-rrr":
        raise InputError(f"--agile-eye is a 3-rrr preset, not for {family}")
    if family == "four-bar":
        g, c, k, r, a = need("ground", "crank", "coupler", "rocker", "input_angle")
        data = families.four_bar(g, c, k, r, a, branch=branch, name=name)
    elif family == "slider-crank":
        g, c, k, a = need("ground", "crank", "coupler", "input_angle", optional=("rocker",))
        data = families.slider_crank(g, c, k, a, rocker=rad.get("rocker", math.pi / 2), branch=branch, name=name)
    elif family == "5r":
        g, p1, d1, d2, p2, a1, a2 = need("ground", "proximal1", "distal1", "distal2", "proximal2", "input_angle1",
                                         "input_angle2")
        data = families.five_r(g, p1, d1, d2, p2, a1, a2, branch=branch, name=name)
    elif agile_eye:
        need()
        data = families.agile_eye(name=name)
    else:
        p, d, b, c = need("proximal", "distal", "base_cone", "platform_cone", optional=("platform_twist",))
        data = families.three_rrr(p, d, b, c, rad.get("platform_twist", math.pi / 3), branch=branch, name=name)

    mechanism_from_dict(data, source=f"{family} family")  # validate before writing
    text = families.dump_text(data, suffix)
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {str(out)!r}: cannot write: {exc.strerror}") from None
    written = load_file(out)  # the written file validates
    console.print(f"wrote {out}", highlight=False)
    grashof = four_bar_grashof(written)
    if grashof is not None:
        console.print(grashof_line(grashof), highlight=False)
