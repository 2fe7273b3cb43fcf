"""The interactive report: one HTML page (plotly) that opens without a network.

The page shows the mechanism on the reference sphere in 3-D and moves it through poses
precomputed on the file's assembly branch (:mod:`spherikin.plot.frames`), in steps of
1 degree by default: a slider per input, play / pause, and for a mechanism of two inputs
the map of the input plane (the smallest measure, the unassembled region, the type I and
II curves) where a click sets both. A status line gives each pose's type, the conditions
that hold and, for one input, the ratio, in the words of ``spherikin analyze``; below
are the pole table of the pose, the singular poses located along the paths (each a
button), the measures along the path, and the figure of a dataset of ``spherikin sweep``
or ``map`` where one is given.

The poses are stored compactly (:mod:`spherikin.plot.report_data`) and drawn by the
page's script (:mod:`spherikin.plot.report_script`), so a page of every built-in is well
under 2 MB besides plotly.js, which is inlined (``plotly="inline"``) or written once
beside the page and shared (``plotly="directory"``).
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

try:
    from plotly.offline import get_plotlyjs, get_plotlyjs_version
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the report needs plotly: install the plotting extra, pip install 'spherikin[plot]'") from exc

from ..errors import InputError
from ..model import Mechanism
from ..tolerances import TOL
from ._io import check_directory, load_data, write_text
from .frames import FrameSet, Progress, report_frames, singular_turns
from .report_data import set_data, structure
from .report_figures import map_figure, sphere_figure, sweep_figure
from .report_script import SCRIPT
from .scene import build_scene

#: Where the page finds plotly.js: in the page, or in ``plotly.min.js`` beside it.
PLOTLY_MODES = ("inline", "directory")
PLOTLY_FILE = "plotly.min.js"
#: Most bytes of pose data in a page; the input plane's grid is thinned to stay below.
DATA_BUDGET = 1_500_000


def _dataset_parts(ds: Any) -> tuple[str, list[list[str]]]:
    """The map/sweep figure of a dataset as an inline PNG, and its located singular poses."""
    if ds is None:
        return "", []
    from ._mpl import DPI
    from .maps import dataset_figure, singular_rows

    fig = dataset_figure(ds)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, facecolor="white")
    img = (f'<img alt="map or sweep of the dataset" src="data:image/png;base64,'
           f'{base64.b64encode(buf.getvalue()).decode()}">')
    return img, singular_rows(ds)


# ---------------------------------------------------------------------- plotly.js
def plotly_script(out: Path, mode: str, notify: Callable[[str], None] | None = None) -> str:
    """The ``<script>`` that loads plotly.js: inlined, or ``plotly.min.js`` beside `out`.

    In ``"directory"`` mode the file is written where missing and reused where it holds
    this plotly.js version (another version is replaced, and `notify` says so).

    Raises
    ------
    InputError
        ``argument`` "plotly", for another mode; "out", where the file cannot be written.
    """
    if mode not in PLOTLY_MODES:
        raise InputError(f"expected one of {', '.join(PLOTLY_MODES)}", "plotly", value=mode)
    if mode == "inline":
        return f'<script type="text/javascript">{get_plotlyjs()}</script>'
    target = out.parent / PLOTLY_FILE
    version = get_plotlyjs_version()
    have = None
    if target.is_file():
        with target.open("r", encoding="utf-8", errors="replace") as fh:
            found = re.search(r"plotly\.js v([0-9][\w.\-]*)", fh.read(400))
        have = found.group(1) if found else "unknown"
    if have == version:
        if notify:
            notify(f"reused {target} (plotly.js {version})")
    else:
        write_text(target, get_plotlyjs())
        if notify:
            notify(f"wrote {target} (plotly.js {version}" + (f", replacing version {have})" if have else ")"))
    return f'<script type="text/javascript" src="{PLOTLY_FILE}"></script>'


# ---------------------------------------------------------------------- the page
_CSS = """
* { box-sizing: border-box; }
body { font-family: system-ui, sans-serif; margin: 0 auto; padding: 0 12px 2em; max-width: 1400px; color: #222; }
h1 { font-size: 1.45em; margin: 0.6em 0 0.2em; } h2 { font-size: 1.12em; margin: 1.4em 0 0.5em; }
.muted { color: #666; font-size: 0.9em; }
#controls { position: sticky; top: 0; z-index: 10; background: rgba(255,255,255,0.96); padding: 8px 0 6px;
  border-bottom: 1px solid #ddd; }
.inputs { display: flex; flex-wrap: wrap; gap: 6px 18px; align-items: center; }
.input-row { display: flex; align-items: center; gap: 8px; flex: 1 1 300px; min-width: 0; }
.input-row label { font-weight: bold; min-width: 2.5em; }
.input-row input[type=range] { flex: 1 1 auto; min-width: 80px; width: 100%; }
.input-row output { font-variant-numeric: tabular-nums; min-width: 6.5em; text-align: right; }
.input-row:not(.moving) output { color: #888; }
.buttons { display: flex; gap: 8px; align-items: center; }
button { font: inherit; padding: 3px 10px; border: 1px solid #999; border-radius: 5px; background: #f6f6f6;
  cursor: pointer; }
button:hover { background: #e9eef5; }
#play { min-width: 7.5em; }
.status-line { margin: 6px 0 0; display: flex; flex-wrap: wrap; gap: 4px 12px; align-items: center; }
#angle { font-weight: bold; }
#absolute { color: #555; margin: 0 0.6em; }
#status { padding: 0.25em 0.7em; border-radius: 6px; color: white; }
.views { display: grid; grid-template-columns: minmax(0, 1fr); gap: 12px; margin-top: 8px; }
.plot { width: 100%; min-width: 0; }
#sphere-view { height: min(640px, 88vw); }
#map-view { height: min(560px, 92vw); }
#sweep-view { height: 480px; }
.panels { display: grid; grid-template-columns: minmax(0, 1fr); gap: 0 24px; }
.table-wrap { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: 0.86em; } td, th { border-bottom: 1px solid #ddd; padding: 3px 6px; }
th { text-align: left; background: #f4f4f4; } td { font-variant-numeric: tabular-nums; white-space: nowrap; }
ul.singular { padding-left: 1.2em; } ul.singular li { margin: 3px 0; }
pre { background: #f7f7f7; padding: 0.6em; font-size: 0.85em; white-space: pre-wrap; }
img { max-width: 100%; height: auto; }
@media (min-width: 1200px) {
  .views.two { grid-template-columns: minmax(0, 1fr) minmax(0, 1fr); }
  .panels { grid-template-columns: minmax(0, 1fr) minmax(0, 1fr); }
  .views .panels { grid-template-columns: minmax(0, 1fr); align-content: start; }
  .views .panels h2 { margin-top: 0.4em; }
}
"""


def _json_script(element_id: str, text: str) -> str:
    safe = text.replace("</", "<\\/")
    return f'<script type="application/json" id="{element_id}">{safe}</script>'


def _controls(mech: Mechanism, sets: list[FrameSet]) -> str:
    rows = []
    for name in mech.inputs:
        fs = next(f for f in sets if name in f.moving)
        d = fs.moving.index(name)
        n = fs.shape[d]
        rows.append(f'<div class="input-row"><label for="in-{html.escape(name)}">{html.escape(name)}</label>'
                    f'<input type="range" id="in-{html.escape(name)}" min="0" max="{n - 1}" step="1" '
                    f'value="{fs.home()[d]}" aria-label="turn of input {html.escape(name)}">'
                    f'<output id="val-{html.escape(name)}"></output></div>')
    speeds = "".join(f'<option value="{k}">{k}×</option>' for k in (1, 2, 5, 10))
    return (
        '<div id="controls"><div class="inputs">' + "".join(rows)
        + '<div class="buttons"><button id="play" type="button" aria-pressed="false">▶ play</button>'
        + f'<label class="muted">speed <select id="speed">{speeds}</select></label></div></div>'
        + '<p class="status-line"><span id="angle"></span><span id="absolute"></span><span id="status"></span></p></div>'
    )


def _how(mech: Mechanism, sets: list[FrameSet]) -> str:
    steps = ", ".join(f"{math.degrees(fs.step):g}°" for fs in sets[:1])
    if len(mech.inputs) == 1:
        what = f"The slider turns the input {html.escape(mech.inputs[0])}"
    elif len(sets) == 1:
        a, b = sets[0].moving
        what = (f"The two sliders turn {html.escape(a)} and {html.escape(b)}; a click on the map of the input plane "
                "sets both")
    else:
        what = ("Each slider turns its input with the others held at the file's pose (one input moves at a "
                "time; the status line says which)")
    notes = " ".join(html.escape(n[0].upper() + n[1:]) + "." for n in dict.fromkeys(fs.note for fs in sets if fs.note))
    return (f"<p class='muted'>{what}, in steps of {steps} (arrow keys: one step); play turns the last input "
            "moved. Every pose is solved on the file's assembly branch; the located singular poses are poses "
            "of their own. Poles are drawn at the end of their axis facing the first view; the legend toggles "
            f"the Kennedy great circles. {notes}</p>")


def _singular_list(sets: list[FrameSet]) -> str:
    items = []
    for s, fs in enumerate(sets):
        for k, sp in fs.marks():
            deg = math.degrees(float(fs.values[0][k]))
            conds = sp.conditions.replace(",", ", ")
            label = f"{fs.moving[0]} = {deg:+.4f}° · type {sp.type}" + (f" ({conds})" if conds else "")
            items.append(f'<li><button class="goto" type="button" data-set="{s}" data-index="{k}">'
                         f'{html.escape(label)}</button></li>')
    return "<ul class='singular'>" + "".join(items) + "</ul>" if items else ""


def _panels(sets: list[FrameSet], singular: list[list[str]], dataset_note: str) -> str:
    """The pole table of the pose and the singular poses."""
    parts = [("<div class='panels'><section><h2>Instant poles of this pose</h2><div class='table-wrap'><table>"
              "<thead><tr><th>pole</th><th>links</th><th>point (positive shell)</th><th>primary</th>"
              "<th>determined</th></tr></thead><tbody id='pole-rows'></tbody></table></div></section>"
              "<section><h2>Singular poses</h2>")]
    located = _singular_list(sets)
    curves = any(fs.curves for fs in sets)
    if located:
        parts.append("<p>Located along the paths (Brent's method on the signed measures), typed as "
                     "<code>spherikin sweep</code> types them; a click shows the pose, whose status line gives the "
                     "analysis at the pose:</p>" + located)
    if curves:
        parts.append("<p>Those of the input plane are the type I and II curves of the map, traced by "
                     "continuation.</p>")
    if singular:
        parts.append("<p>Located by the dataset's sweep:</p><div class='table-wrap'><table><thead><tr><th>pose</th>"
                     "<th>type</th><th>conditions</th></tr></thead><tbody>")
        parts.extend("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in singular)
        parts.append("</tbody></table></div>")
    if not located and not singular and not curves:
        parts.append("<p>None located along the paths.</p>")
    if dataset_note:
        parts.append(f"<p class='muted'>{html.escape(dataset_note)}</p>")
    parts.append("</section></div>")
    return "".join(parts)


def report_html(mech: Mechanism, sets: list[FrameSet], dataset: Any = None, source: str = "",
                plotly_tag: str = "", dataset_note: str = "", payloads: list[dict[str, Any]] | None = None) -> str:
    """The text of the report page (see :func:`write_report`); `payloads` are the sets'
    :func:`~spherikin.plot.report_data.set_data` where already computed."""
    view = build_scene(mech, analysed=False).view
    sphere, dynamic = sphere_figure(mech, view)
    figures = [f'"sphere": {sphere.to_json()}']
    plane = next((k for k, fs in enumerate(sets) if len(fs.shape) == 2), None)
    if plane is not None:
        fig, marker = map_figure(sets[plane])
        figures += [f'"map": {fig.to_json()}', f'"mapSet": {plane}', f'"mapMarker": {marker}']
    paths = [fs for fs in sets if len(fs.shape) == 1]
    if paths and len(paths) == len(sets):
        fig, trace_sets, shape_sets = sweep_figure(mech, paths)
        figures += [f'"sweep": {fig.to_json()}', f'"sweepSets": {json.dumps(trace_sets)}',
                    f'"sweepShapes": {json.dumps(shape_sets)}']
    if payloads is None:
        payloads = [set_data(mech, fs) for fs in sets]
    data = {"structure": structure(mech, view), "sets": payloads,
            "traces": {"dynamic": dynamic}}
    map_img, singular = _dataset_parts(dataset)
    legend = ", ".join(f"{k} {n}" for k, n in enumerate(mech.links))
    title = html.escape(mech.name or source or "mechanism")
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>spherikin report: {title}</title><style>{_CSS}</style>",
        plotly_tag, "</head><body>",
        f"<h1>{html.escape(mech.name or 'mechanism')}</h1>",
        (f"<p class='muted'>{html.escape(source)} · {len(mech.links)} links, {len(mech.joints)} joints, "
         f"{len(mech.inputs)} input(s) ({html.escape(', '.join(mech.inputs))}), output "
         f"{html.escape(mech.output.link)} relative to {html.escape(mech.output.reference)}. "
         f"Link numbers (the paper's): {html.escape(legend)}.</p>"),
        (f"<details><summary>description</summary><pre>{html.escape(mech.description.strip())}</pre></details>"
         if mech.description.strip() else ""),
        _controls(mech, sets),
        "<div class='views two'>",
        '<div id="sphere-view" class="plot"></div>',
        '<div id="map-view" class="plot"></div>' if plane is not None else _panels(sets, singular, dataset_note),
        "</div>",
        _how(mech, sets),
        _panels(sets, singular, dataset_note) if plane is not None else "",
    ]
    if any(f.startswith('"sweep"') for f in figures):
        parts += ["<h2>Along the path</h2>", '<div id="sweep-view" class="plot"></div>']
    if map_img:
        ds_title = html.escape(str(dataset.attrs.get("title", "dataset")))
        parts += [f"<h2>The dataset ({ds_title})</h2>", map_img]
    parts.append(f"<p class='muted'>spherikin {html.escape(_version())}, plotly.js {get_plotlyjs_version()}.</p>")
    parts.append(_json_script("spherikin-data", json.dumps(data, separators=(",", ":"))))
    parts.append(_json_script("spherikin-figures", "{" + ",".join(figures) + "}"))
    parts.append(f"<script>{SCRIPT}</script>")
    parts.append("</body></html>")
    return "\n".join(p for p in parts if p)


def _version() -> str:
    try:
        from ..version import version

        return version()
    except Exception:  # noqa: BLE001
        return ""


def _fit(mech: Mechanism, sets: list[FrameSet]) -> tuple[list[FrameSet], list[dict[str, Any]]]:
    """The sets and their page data, the input plane thinned (every 2nd, 3rd ... sample of
    each input) until its data and its map fit :data:`DATA_BUDGET`."""
    out, payloads = [], []
    for fs in sets:
        factor = 1
        while True:
            thin = fs.every(factor)
            payload = set_data(mech, thin)
            if len(thin.shape) != 2 or min(thin.shape) <= 8:
                break
            size = len(json.dumps(payload)) + thin.assembled.size * 4 // 3  # and the map's bytes
            if size <= DATA_BUDGET:
                break
            factor += 1
        out.append(thin)
        payloads.append(payload)
    return out, payloads


def _data_difference(stored: dict[str, Any], mine: dict[str, Any]) -> str | None:
    """What differs between two mechanisms in file form (the name and description aside), or None."""
    for key in ("frame", "links", "inputs", "output"):
        if stored.get(key) != mine.get(key):
            return f"its {key} {stored.get(key)!r}, this mechanism's {mine.get(key)!r}"
    theirs, ours = stored.get("joints", []), mine["joints"]
    if [(j.get("name"), j.get("type"), j.get("links")) for j in theirs] != [(j["name"], j["type"], j["links"]) for j in ours]:
        return f"its joints {[j.get('name') for j in theirs]}, this mechanism's {[j['name'] for j in ours]}"
    for a, b in zip(theirs, ours):
        axis = a.get("axis") if isinstance(a.get("axis"), list) else []
        if len(axis) != 3 or max(abs(float(x) - y) for x, y in zip(axis, b["axis"])) > 1e-9:
            return f"the axis of joint {b['name']!r}: the dimensions differ"
    return None


def check_data_mechanism(dataset: Any, mech: Mechanism, data: str | Path) -> None:
    """Refuse a dataset computed for another mechanism than `mech`.

    The dataset's ``spec`` attribute holds its mechanism (file form); where it has none,
    its ``inputs`` attribute and its swept dimensions are compared with `mech`'s inputs.

    Raises
    ------
    InputError
        ``argument`` "data", saying what differs.
    """
    from ..spec import mechanism_as_dict

    reason: str | None = None
    try:
        stored = json.loads(str(dataset.attrs["spec"]))["mechanism"]
    except (KeyError, TypeError, ValueError):
        stored = None
    if isinstance(stored, dict):
        reason = _data_difference(stored, mechanism_as_dict(mech))
    else:
        from .maps import input_dims

        inputs = str(dataset.attrs.get("inputs", ",".join(mech.inputs))).split(",")
        swept = [d for d in input_dims(dataset) if d not in mech.inputs]
        if inputs != list(mech.inputs) or swept:
            reason = f"its inputs {inputs if not swept else swept}, this mechanism's {list(mech.inputs)}"
    if reason is not None:
        raise InputError(f"the dataset is of another mechanism ({reason}); give a sweep or map of this one", "data",
                         value=str(data))


def write_report(mech: Mechanism, out: str | Path, data: str | Path | None = None, frames: int | None = None,
                 span: tuple[float, float] = (-math.pi, math.pi), source: str = "", sweep: bool = True, *,
                 step: float | None = None, plotly: str = "inline", tol: float = TOL,
                 progress: Progress | None = None, notify: Callable[[str], None] | None = None) -> Path:
    """Write the interactive HTML report of a mechanism.

    Parameters
    ----------
    mech : Mechanism
    out : str or Path
        The HTML file.
    data : str or Path, optional
        A NetCDF dataset of ``spherikin sweep`` / ``map`` whose figure and located
        singular poses are included (the latter become poses of the first input's path).
    frames : int, optional
        Instead of `step`: this many evenly spaced poses of each input over `span`
        (2 to :data:`~spherikin.plot.frames.MAX_PATH_POSES`).
    span : (float, float)
        Range of each input's turn from the file's pose, radians.
    source : str
        What the mechanism was loaded from (shown on the page).
    sweep : bool
        Locate the singular poses along the paths and trace the curves of the input plane.
    step : float, optional
        Spacing of the poses, radians (default 1 degree).
    plotly : {"inline", "directory"}
        ``"inline"``: plotly.js inside the page (it opens anywhere, offline);
        ``"directory"``: one shared ``plotly.min.js`` beside the page (written where
        missing, reused where it holds this version), loaded by a relative path.
    tol : float
        Tolerance of the singularity conditions.
    progress : callable (stage, done, total), optional
        Stages "poses", "locate", "curves", "page".
    notify : callable (str), optional
        Told of the files written besides `out`.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For a number of frames or a step out of range (``argument`` "frames", "step"),
        an unknown plotly mode ("plotly"), an unwritable path ("out") or an unreadable
        dataset ("data").
    """
    if plotly not in PLOTLY_MODES:
        raise InputError(f"expected one of {', '.join(PLOTLY_MODES)}", "plotly", value=plotly)
    check_directory(out)
    out = Path(out)
    note = ""
    dataset = None
    if data is not None:
        dataset = load_data(data)
        from .maps import input_dims

        input_dims(dataset)  # a dataset of sweep or map, or a clear error
        check_data_mechanism(dataset, mech, data)
    sets = report_frames(mech, span, step, frames, tol=tol, locate=sweep, extra=singular_turns(dataset, mech),
                         progress=progress)
    sets, payloads = _fit(mech, sets)
    for fs in sets:
        if len(fs.shape) == 2 and fs.step > (step or math.radians(1.0)) * 1.0001 and not fs.note and frames is None:
            note = (f"the input plane's grid is {math.degrees(fs.step):g}° so that the page stays small "
                    f"({fs.shape[0]} × {fs.shape[1]} poses)")
    if progress is not None:
        progress("page", 0, 1)
    tag = plotly_script(out, plotly, notify)
    text = report_html(mech, sets, dataset, source, tag, dataset_note=note, payloads=payloads)
    path = write_text(out, text)
    if progress is not None:
        progress("page", 1, 1)
    return path


__all__ = [
    "DATA_BUDGET",
    "PLOTLY_FILE",
    "PLOTLY_MODES",
    "plotly_script",
    "report_html",
    "write_report",
]
