"""`spherikin plot` and `report`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import InputError
from ._app import MECH_HELP, app, console, load, parse_input_values
from ._output import is_stdout, refuse_standard_output, standard_output


def _plot_package():  # type: ignore[no-untyped-def]
    try:
        from spherikin import plot
    except ImportError as exc:
        raise InputError(f"{exc}; figures need the plotting extra: pip install 'spherikin[plot]'") from None
    return plot




@app.command("plot")
def plot_command(
    mech: Annotated[str, typer.Argument(help=MECH_HELP + " Or a dataset (.nc) of `spherikin sweep`, `map`, `design`, `workspace` or `optimize --history` (its convergence and Pareto fronts).")],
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
    map_file: Annotated[Path | None, typer.Option(
        "--map", help="With a certificate (the JSON of `spherikin certify`): a map (.nc of `spherikin map` over "
        "the same two inputs, holding the same others) whose traced singularity curves are drawn over the "
        "paving.")] = None,
) -> None:
    """Draw a mechanism at a pose (links as great-circle arcs, labelled poles, singularity badge),
    or the map / sweep / design figure of a dataset, or a workspace file's polar tilt-and-torsion maps and sphere
    view (`spherikin workspace`)."""
    if is_stdout(out):  # --out -: the figure as PNG bytes on standard output, nothing else there
        with standard_output(".png") as tmp:
            _plot(mech, tmp, input, view, kennedy, measure, submechanism, map_file)
        return
    path = _plot(mech, out, input, view, kennedy, measure, submechanism, map_file)
    console.print(f"wrote {path}", highlight=False)


def _plot(mech: str, out: Path, input: list[str] | None, view: str, kennedy: bool, measure: str | None,
          submechanism: str | None, map_file: Path | None = None) -> Path:
    """Write the figure of ``plot`` to `out`; returns the path written."""
    if mech.lower().endswith(".json"):  # the JSON of `spherikin certify`: its paving
        from ..plot.paving import read_certificate, write_paving_figure

        if read_certificate(mech) is not None:
            if map_file is not None and not map_file.is_file():
                raise InputError(f"--map {str(map_file)!r}: no such file")
            return write_paving_figure(mech, out, map_file)
    if map_file is not None:
        raise InputError("--map draws a map's curves over the paving of a certificate (the JSON of "
                         "`spherikin certify`); give one as the first argument")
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
    from ..position import solve_inputs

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
    where = "plotly.js inline" if plotly == "inline" else "plotly.js beside it, in plotly.min.js"
    console.print(f"wrote {path} ({where})", highlight=False)

