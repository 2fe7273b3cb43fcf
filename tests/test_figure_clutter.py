"""Figures without clutter: labels clear of each other and of the pole markers, the legend
clear of the drawing, the badge in the words of ``analyze``, sweep measures one curve each.

The boxes are read from the drawn figure: every non-empty text of every axes (the pole,
joint and link labels, C, the arrows' labels) after the figure is saved, by
``get_window_extent`` with the canvas's renderer (a text's frame included), and the pole
markers from the drawn artists in the pole colour (their offsets on the canvas and their
size in points). The checks fail on figures drawn without the label placement
(:data:`spherikin.plot.labels.PLACE` False), which ``test_the_check_fails_without_placement``
shows.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

pytest.importorskip("matplotlib")
xr = pytest.importorskip("xarray")

from matplotlib.colors import to_rgb
from matplotlib.transforms import Bbox

from spherikin import families, geometry
from spherikin.analysis import analyze_pose
from spherikin.cli import main
from spherikin.plot import dataset_figure, labels, plane_figure, sphere_figure
from spherikin.plot._mpl import save
from spherikin.plot.style import MEASURE_STYLES, POLE_COLOR, TYPE_COLORS
from spherikin.spec import builtin_names, load_mechanism, mechanism_from_dict

VIEWS = {"sphere": sphere_figure, "plane": plane_figure}


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def agile_eye():
    return mechanism_from_dict(families.agile_eye())


def mechanisms():
    return [(name, lambda name=name: load_mechanism(name)) for name in builtin_names()] + [("agile-eye", agile_eye)]


# ---------------------------------------------------------------------- reading the drawn figure
def label_boxes(fig) -> list[tuple[str, Bbox]]:
    renderer = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        for t in ax.texts:
            if not (t.get_visible() and t.get_text().strip()):
                continue
            box = t.get_window_extent(renderer)
            patch = t.get_bbox_patch()
            if patch is not None:  # the link numbers' circles
                box = Bbox.union([box, patch.get_window_extent(renderer)])
            out.append((t.get_text(), box))
    return out


def _is_pole_color(colors) -> bool:
    colors = np.atleast_2d(colors)
    return colors.size > 0 and np.allclose(colors[0, :3], to_rgb(POLE_COLOR), atol=1e-3)


def pole_marker_boxes(fig) -> list[Bbox]:
    """The boxes of the drawn pole markers: 3-D scatters (sphere) and marker lines (plane)."""
    px = fig.dpi / 72.0
    out = []
    for ax in fig.axes:
        for c in ax.collections:
            if len(c.get_offsets()) and (_is_pole_color(c.get_facecolor()) or _is_pole_color(c.get_edgecolor())):
                d = (math.sqrt(c.get_sizes()[0]) + c.get_linewidths()[0]) * px
                for x, y in c.get_offset_transform().transform(c.get_offsets()):
                    out.append(Bbox.from_extents(x - d / 2, y - d / 2, x + d / 2, y + d / 2))
        for line in ax.lines:
            if line.get_marker() == "o" and (_is_pole_color(to_rgb(line.get_markeredgecolor()))
                                             or _is_pole_color(to_rgb(line.get_markerfacecolor()))):
                d = (line.get_markersize() + line.get_markeredgewidth()) * px
                for x, y in ax.transData.transform(line.get_xydata()):
                    out.append(Bbox.from_extents(x - d / 2, y - d / 2, x + d / 2, y + d / 2))
    return out


def intersect(a: Bbox, b: Bbox) -> bool:
    return min(a.x1, b.x1) > max(a.x0, b.x0) and min(a.y1, b.y1) > max(a.y0, b.y0)


def clutter(fig) -> list[str]:
    """Every pair of intersecting label boxes and every label box over a pole marker."""
    boxes = label_boxes(fig)
    poles = pole_marker_boxes(fig)
    found = []
    for i, (ti, a) in enumerate(boxes):
        found += [f"{ti!r} and {tj!r}" for tj, b in boxes[i + 1:] if intersect(a, b)]
        found += [f"{ti!r} over pole marker {k}" for k, m in enumerate(poles) if intersect(a, m)]
    return found


def drawn(name, make, view, tmp_path, **kw):
    fig = VIEWS[view](make(), kennedy=True, **kw)
    save(fig, tmp_path / f"{name}-{view}.png")  # measured as saved
    return fig


# ---------------------------------------------------------------------- labels
@pytest.mark.parametrize("view", sorted(VIEWS))
@pytest.mark.parametrize("name, make", mechanisms(), ids=[n for n, _ in mechanisms()])
def test_labels_cover_no_label_and_no_pole(tmp_path, name, make, view):
    fig = drawn(name, make, view, tmp_path)
    mech = make()
    determined = [p for p in analyze_pose(mech).poles.poles if p.determined and p.point is not None]
    poles = pole_marker_boxes(fig)
    texts = [t for t, _ in label_boxes(fig)]
    # the check sees what is drawn: every determined pole on the sphere, those near C on the plane
    if view == "sphere":
        assert len(poles) == len(determined)
    else:
        assert 1 <= len(poles) <= len(determined)
    assert len(texts) >= len(mech.links) - 1 and any(t.startswith("P") for t in texts)
    assert clutter(fig) == []


def test_the_check_fails_without_placement(tmp_path, monkeypatch):
    """Labels left beside their points (no adjustText, no check): the same test finds overlaps."""
    monkeypatch.setattr(labels, "PLACE", False)
    for name in ("shaper", "four-bar", "3-rrp"):
        for view in VIEWS:
            assert clutter(drawn(name, lambda name=name: load_mechanism(name), view, tmp_path)), (name, view)


def test_labels_stay_near_their_points(tmp_path):
    """Placement moves a pole label off its marker, not across the figure: each pole label's
    box is within 60 pixels of its pole (the pole's central projection on the plane, on the
    canvas), or a leader line runs from the pole to the box."""
    mech = load_mechanism("shaper")
    fig = drawn("shaper", lambda: mech, "plane", tmp_path)
    ax, overlay = fig.axes[0], fig.axes[-1]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    index = mech.link_index
    where = {}
    for pole in analyze_pose(mech).poles.poles:
        yz, inf = geometry.to_reference_plane(pole.point)
        if pole.determined and not inf and x0 <= yz[0] <= x1 and y0 <= yz[1] <= y1:
            where[f"P{index[pole.links[0]]}{index[pole.links[1]]}"] = ax.transData.transform(yz)
    leaders = [np.asarray(line.get_xydata()) for line in overlay.lines]
    checked = 0
    for text, box in label_boxes(fig):
        names = re.findall(r"P\d+", text)
        if not names or names[0] not in where:
            continue
        px, py = where[names[0]]
        dist = math.hypot(max(box.x0 - px, px - box.x1, 0), max(box.y0 - py, py - box.y1, 0))
        led = any(math.hypot(*(xy[0] - (px, py))) < 5 and box.x0 - 1 <= xy[-1][0] <= box.x1 + 1
                  and box.y0 - 1 <= xy[-1][1] <= box.y1 + 1 for xy in leaders)
        assert dist < 60 or led, (text, dist)
        checked += 1
    assert checked >= 10


def test_coincident_poles_share_a_wrapped_label(tmp_path):
    """The Agile Eye at home: four poles on each of three axes. One label per axis names them
    all ("P10 = P42 = P63 = P75", as the poles coincide within half a degree) on two lines."""
    mech = agile_eye()
    poles = [p for p in analyze_pose(mech).poles.poles if p.determined]
    index = mech.link_index
    groups: list[list] = []
    for p in poles:
        for g in groups:
            if geometry.axis_angle(g[0].point, p.point) < math.radians(0.5):
                g.append(p)
                break
        else:
            groups.append([p])
    merged = [g for g in groups if len(g) > 2]
    assert len(merged) == 3
    fig = drawn("agile-eye", lambda: mech, "sphere", tmp_path)
    texts = [t for t, _ in label_boxes(fig)]
    for g in merged:
        names = {f"P{index[p.links[0]]}{index[p.links[1]]}" for p in g}
        label = next(t for t in texts if names & set(re.findall(r"P\d+", t)))
        assert set(re.findall(r"P\d+", label)) == names
        lines = label.split("\n")
        assert len(lines) >= 2 and all(len(line) <= labels.WRAP + 2 for line in lines)
        assert " ".join(lines).replace("= ", "=").replace(" =", "=") == "=".join(
            re.findall(r"P\d+", label))


def test_wrap_joined_keeps_the_names_in_order():
    text = " = ".join(f"P{k}{k + 1}" for k in range(7))
    wrapped = labels.wrap_joined(text, " = ", 12)
    assert wrapped.count("\n") >= 2
    assert all(len(line) <= 12 for line in wrapped.split("\n"))
    assert re.findall(r"P\d+", wrapped) == re.findall(r"P\d+", text)
    assert labels.wrap_joined("P10 = P31", " = ", 12) == "P10 = P31"


@pytest.mark.parametrize("view", sorted(VIEWS))
@pytest.mark.parametrize("name", ["shaper", "3-rrp", "watt"])
def test_legend_is_clear_of_the_drawing(tmp_path, name, view):
    fig = drawn(name, lambda: load_mechanism(name), view, tmp_path)
    renderer = fig.canvas.get_renderer()
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    width, height = fig.canvas.get_width_height()
    assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height
    drawing = fig.axes[0].get_window_extent(renderer)  # the sphere's 3-D axes or the plane's axes
    assert not intersect(box, drawing)
    assert not any(intersect(box, b) for _, b in label_boxes(fig))
    texts = [t.get_text() for t in legend.get_texts()]
    assert sum("IGC" in t for t in texts) <= 1
    if view == "sphere" or any("IGC" in t for t in texts):
        assert any("IGC (infinity great circle)" in t for t in texts)


# ---------------------------------------------------------------------- the badge
def _analyze_summary(capsys, argv) -> str:
    assert main(["analyze", *argv]) == 0
    out = " ".join(capsys.readouterr().out.split())
    found = re.search(r"singularity: (.*?)(?: ┏| note:|$)", out)
    assert found, out
    return found.group(1).strip()


def _badge_lines(fig) -> str:
    return " ".join(" ".join(t.get_text().split()) for t in fig.texts)


@pytest.mark.parametrize("name", builtin_names())
def test_badge_words_the_type_as_analyze_does(capsys, name):
    summary = _analyze_summary(capsys, [name])
    assert summary.startswith("type ")
    assert summary in _badge_lines(sphere_figure(load_mechanism(name)))


def test_badge_says_which_decides_where_they_differ(tmp_path, capsys):
    """The Agile Eye at home: no singularity by the rank truth, type III by the paper's conditions."""
    path = tmp_path / "agile-eye.yaml"
    assert main(["new", "3-rrr", "--agile-eye", "--out", str(path)]) == 0
    capsys.readouterr()
    summary = _analyze_summary(capsys, [str(path)])
    assert summary == "type none by the rank truth; the paper's conditions give III"
    for view in VIEWS.values():
        assert summary in _badge_lines(view(load_mechanism(str(path))))


def test_badge_of_a_singular_pose(capsys):
    """The tutorial's four-bar at its rocker's dead centre: type I by both."""
    mech = mechanism_from_dict(families.four_bar(*(math.radians(v) for v in (50, 20, 60, 45, 60))))
    turn = -22.1244516645
    from spherikin.position import solve_inputs

    axes = solve_inputs(mech, {"A": math.radians(turn)})
    sing = analyze_pose(mech, axes).singularity
    assert sing.type == "I" == sing.paper_type
    badge = _badge_lines(plane_figure(mech, axes, inputs={"A": turn}))
    assert "type I (paper's conditions: I)" in badge and "8b" in badge


# ---------------------------------------------------------------------- sweep figures
def sweep_with_twins() -> xr.Dataset:
    a = np.linspace(-180, 180, 361)
    s = np.abs(np.sin(np.radians(a))) + 1e-3
    c = np.abs(np.cos(np.radians(a))) + 1e-3
    return xr.Dataset(
        {
            "ratio": ("A", np.sin(np.radians(a))),
            "type": ("A", np.zeros(a.shape, dtype=np.int8)),
            "assembled": ("A", np.ones(a.shape, dtype=bool)),
            "measure_8a": ("A", s),
            "measure_8b": ("A", c),
            "measure_9a": ("A", s.copy()),              # 8a's twin: one curve
            "measure_9b": ("A", c * (1 + 1e-7)),        # 8b's twin to plotting precision
            "measure_rank_I": ("A", s * 1.02),          # 2 % off: its own curve
            "measure_rank_II": ("A", np.full(a.shape, 0.5)),
            "singular_A": ("singular", np.array([0.0, 90.0])),
            "singular_type": ("singular", np.array(["I", "II"])),
            "singular_conditions": ("singular", np.array(["8a", "9b"])),
        },
        coords={"A": a},
    )


def test_sweep_draws_twin_measures_once_with_their_own_styles():
    ds = sweep_with_twins()
    fig = dataset_figure(ds)
    bottom = fig.axes[1]
    curves = [line for line in bottom.lines if len(line.get_xdata()) == ds.sizes["A"]]
    labels_drawn = sorted(line.get_label() for line in curves)
    assert labels_drawn == ["measure 8a = 9a", "measure 8b = 9b", "measure rank_I", "measure rank_II"]
    # what is drawn is the data: each curve is its first measure's values
    for line in curves:
        first = line.get_label().split()[1]
        np.testing.assert_array_equal(line.get_ydata(), ds[f"measure_{first}"].values)
    # each curve its own colour (and style: the table's styles differ pairwise), none a type's
    # colour (the singular poses' marks)
    assert len({to_rgb(line.get_color()) for line in curves}) == len(curves)
    assert len({str(ls) for _, ls in MEASURE_STYLES}) == len(MEASURE_STYLES)
    type_rgb = {to_rgb(c) for c in TYPE_COLORS.values()}
    assert not any(to_rgb(line.get_color()) in type_rgb for line in curves)
    marks = [line for line in bottom.lines if len(line.get_xdata()) == 2]
    assert {to_rgb(line.get_color()) for line in marks} <= type_rgb and marks
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "measure 8a = 9a" in legend and "measure 9a" not in legend


def test_sweep_of_a_real_four_bar_merges_8a_and_9a(tmp_path):
    """f = k: (8a) and (9a) are one condition (P_of = P_if), one curve."""
    nc = tmp_path / "s.nc"
    assert main(["sweep", "four-bar", "--input", "A=-180:180:4", "--out", str(nc), "--no-progress"]) == 0
    ds = xr.load_dataset(nc)
    assert np.array_equal(ds["measure_8a"].values, ds["measure_9a"].values, equal_nan=True)
    names = [line.get_label() for line in dataset_figure(ds).axes[1].lines if line.get_label().startswith("measure")]
    assert "measure 8a = 9a" in names and not {"measure 8a", "measure 9a"} & set(names)
