"""`spherikin design FAMILY --dim ...` (called by the design command) and `spherikin optimize`:
designs in a family's dimensions (:mod:`spherikin.design_dims`, :mod:`spherikin.design_opt`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..errors import InputError
from ._app import Lazy, app, check_tol, console, print_json
from ._output import print_table
from ._progress import interrupted, stage_bars

dd = Lazy("spherikin.design_dims")
do = Lazy("spherikin.design_opt")
dr = Lazy("spherikin.design_range")


def _input_ranges(items: list[str] | None) -> dict[str, tuple[float, float, float]]:
    """``NAME=START:STOP:STEP`` (degrees) per input; checked against the family's inputs later."""
    out: dict[str, tuple[float, float, float]] = {}
    for text in items or ():
        name, sep, rng = text.partition("=")
        parts = rng.split(":")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise InputError("expected NAME=START:STOP:STEP in degrees", "inputs", value=text) from None
        if not sep or not start <= stop or step <= 0:
            raise InputError("expected NAME=START:STOP:STEP with START <= STOP and STEP > 0", "inputs", value=text)
        out[name.strip()] = (start, stop, step)
    return out


def family_design(family: str, dims: list[str], fixed: list[str] | None, inputs: list[str] | None,
                  scheduler: str | None, chunk: int, out: Path, resume: bool, tol: float, json_out: bool,
                  progress: bool, certify: float | None = None, wrist: str | None = None) -> None:
    """The family way of `spherikin design`: a grid over the family's dimensions (`certify`:
    the smallest box, degrees, where each range is also certified)."""
    if chunk < 1:
        raise InputError(f"expected a positive number of designs, got {chunk}", "chunk")
    check_tol(tol)
    grid = None if wrist is None else dr.wrist_grid(wrist or None)
    spec, mech = dd.family_spec(family, dims, fixed, _input_ranges(inputs), tol, certify=certify, wrist=grid)
    if scheduler != "inline":
        from ._warm import warm_all

        warm_all()
    with stage_bars(progress and not json_out) as update:
        try:
            ds = dd.run_family_design(spec, mech, out, scheduler=scheduler, chunk=chunk, resume=resume,
                                      progress=None if update is None else (lambda d, t: update("designs", d, t)))
        except KeyboardInterrupt:
            interrupted(out)
            raise
    summary = dd.summarize(ds)
    summary["out"] = str(out)
    if json_out:
        print_json(summary)
        return

    def at(design: dict[str, float]) -> str:
        return escape(", ".join(f"{k} = {v:g}" for k, v in design.items()))

    table = Table(title=f"design of the {escape(spec.family)} family")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for key in ("designs", "computed", "valid"):
        table.add_row(key, str(summary[key]))
    for c, k in summary["classes"].items():
        table.add_row(f"{escape(c)} designs", str(k))
    for n, best in summary["best"].items():
        table.add_row(f"designs with a full turn of {escape(n)}", str(best["full_turns"]))
        if "widest_free_ii" in best:
            table.add_row(f"widest type II-free interval of {escape(n)}",
                          f"{best['widest_free_ii']['value']:.6g} deg at {at(best['widest_free_ii']['design'])}")
        if "certified_widest_free_ii" in best:
            c = best["certified_widest_free_ii"]
            table.add_row(f"widest type II-free interval of {escape(n)}, proved",
                          f"{c['value']:.6g} deg at {at(c['design'])}")
            table.add_row(f"designs with a proved full turn of {escape(n)}", str(best["certified_full_turns"]))
    if "min_transmission" in summary:
        m = summary["min_transmission"]
        table.add_row("best min_transmission", f"{m['value']:.6g} deg at {at(m['design'])}")
    for f, unit in (("free_tilt", " deg"), ("gci", "")):
        if f in summary:
            table.add_row(f"best {f}", f"{summary[f]['value']:.6g}{unit} at {at(summary[f]['design'])}")
    print_table(table)
    if not summary["complete"]:
        console.print("[yellow]incomplete[/yellow]: run again with --resume to complete it")
    console.print(f"wrote {escape(str(out))}", highlight=False)


@app.command("optimize")
def optimize_command(
    family: Annotated[str, typer.Argument(help="A family of `spherikin new` (four-bar, 5r, 3-rrr, ...).")],
    dim: Annotated[list[str] | None, typer.Option(
        "--dim", "-d", help="NAME=LO:HI: a dimension of the family (an option of `spherikin new FAMILY`) and its "
        "bounds, degrees.")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="NAME=DEG: hold a dimension at a value (signs such as branch: +1 or -1).")] = None,
    objective: Annotated[str, typer.Option(
        help="What to maximise: widest_free_ii, widest_free, min_transmission, conditioning (1 / the condition number of the output Jacobian at the file pose), or for a wrist free_tilt (the largest singularity-free tilt about home, degrees) or gci (the global conditioning index), in the file's working mode on --wrist-grid.")] = "widest_free_ii",
    constraint: Annotated[list[str] | None, typer.Option(
        help="A constraint the design must meet: full_turn (every input turns 360 degrees without type II).")] = None,
    input: Annotated[list[str] | None, typer.Option(
        "--input", "-i", help="NAME=START:STOP:STEP: the range swept per design (default -180:180:2).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the optimiser (the same seed, the same result).")] = 0,
    maxiter: Annotated[int, typer.Option(help="Generations of differential evolution.")] = 30,
    popsize: Annotated[int, typer.Option(help="Population size per dimension.")] = 8,
    scheduler: Annotated[str | None, typer.Option(
        help="dask.distributed scheduler address; default a LocalCluster on this machine; 'inline' runs here.")] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="The mechanism file of the best design (.yaml or .json).")
                   ] = Path("best.yaml"),
    history: Annotated[Path | None, typer.Option(help="A NetCDF file of every design evaluated.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite --out if it exists.")] = False,
    tol: Annotated[float, typer.Option(help="Tolerance of the singularity conditions.")] = 1e-9,
    certify: Annotated[bool, typer.Option("--certify", help=(
        "Prove the best design's widest type II-free interval of each input (spherikin certify over the swept "
        "range): certified in the summary."))] = False,
    min_width: Annotated[float, typer.Option(
        "--min-width", help="With --certify: degrees, the smallest box of the proof.")] = 0.5,
    wrist_grid_: Annotated[str | None, typer.Option(
        "--wrist-grid", help="With --objective free_tilt or gci: TILT_STOP:TILT_STEP:AZIMUTH_STEP, degrees, the "
        "workspace grid of each design (tilt from 0, azimuth -180 to 180, torsion 0; default 90:3:10).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the result as one JSON object.")] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Optimise a family's dimensions by differential evolution (each generation evaluated on dask.distributed) and write the best design as a mechanism file."""
    if out.suffix.lower() not in (".yaml", ".yml", ".json"):
        raise InputError(f"--out {str(out)!r}: expected a .yaml, .yml or .json file")
    if out.exists() and not force:
        raise InputError(f"--out {str(out)!r}: the file exists; give --force to overwrite it")
    check_tol(tol)
    problem = do.problem(family, dim or [], set_, objective, constraint or [], _input_ranges(input), tol,
                         wrist_grid_)
    if scheduler != "inline":
        from ._warm import warm_all

        warm_all()
    with stage_bars(progress and not json_out) as bar:

        def update(gen: int, best: float) -> None:
            if bar is not None:
                bar("generations", gen, maxiter + 1, f"best {objective} {best:.6g}")

        result = do.optimize(problem, seed=seed, maxiter=maxiter, popsize=popsize, scheduler=scheduler,
                             progress=update, certify=min_width if certify else None)
    text = do.best_file(problem, result, out.suffix)
    out.write_text(text, encoding="utf-8")
    if history is not None:
        do.history_dataset(problem, result).to_netcdf(history)
    summary: dict[str, Any] = {**result.summary(), "out": str(out)}
    if history is not None:
        summary["history"] = str(history)
    if json_out:
        print_json(summary)
        return
    table = Table(title=f"optimum of the {escape(problem.family)} family ({escape(objective)})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in summary["best"].items():
        table.add_row(escape(k), f"{v:.6g}")
    table.add_row(escape(objective), "—" if summary["objective"] is None else f"{summary['objective']:.6g}")
    if summary["tie_break"] is not None:
        table.add_row("tie break: min_transmission", f"{summary['tie_break']:.6g}")
    for n, c in (summary.get("certified") or {}).items():
        table.add_row(f"widest type II-free interval of {escape(n)}, proved",
                      f"{c['certified_widest_free_ii']:.6g} deg" + (" (a full turn)" if c["certified_full_turn"] else ""))
    table.add_row("feasible", str(summary["feasible"]).lower())
    if summary.get("grashof_class"):
        table.add_row("Grashof class", escape(summary["grashof_class"]))
    table.add_row("designs evaluated", str(summary["evaluations"]))
    table.add_row("generations", str(summary["generations"]))
    print_table(table)
    console.print(f"wrote {escape(str(out))}", highlight=False)
    if history is not None:
        console.print(f"wrote {escape(str(history))}", highlight=False)
