"""`spherikin plot design.nc`: the figure of a design Dataset draws what the dataset holds.

The panels are read back from the figure (the heatmaps' arrays, the curves' data) and
compared with the dataset's variables; the dataset is made by `spherikin design`, and
variants drop the widest-interval variables or mark designs invalid or not computed.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("matplotlib")
xr = pytest.importorskip("xarray")
pytest.importorskip("dask")

import matplotlib.image as mpimg
from matplotlib.collections import QuadMesh

from spherikin.cli import main
from spherikin.plot import dataset_figure
from spherikin.plot.design_view import is_design, panels


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.fixture(scope="module")
def design_2d(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "d2.nc"
    assert main(["design", "four-bar", "--param", "B.polar=60:72:4", "--param", "B.azimuth=-20:0:10",
                 "--input", "A=-180:180:6", "--scheduler", "inline", "--out", str(out), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def design_1d(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "d1.nc"
    assert main(["design", "5r", "--param", "C.polar=70:90:10", "--input", "A1=-180:180:6",
                 "--input", "A2=-180:180:6", "--scheduler", "inline", "--out", str(out), "--no-progress"]) == 0
    return out


def test_plot_of_a_design_writes_a_figure(design_2d, design_1d, tmp_path, capsys):
    for nc in (design_2d, design_1d):
        out = tmp_path / f"{nc.stem}.png"
        assert main(["plot", str(nc), "--out", str(out)]) == 0
        img = mpimg.imread(out)
        assert img.shape[0] > 400 and float(img[..., :3].var()) > 0
    assert main(["plot", str(design_2d), "--measure", "8a", "--out", str(tmp_path / "x.png")]) == 2
    assert "--measure" in " ".join(capsys.readouterr().err.split())


def test_heatmaps_are_the_datasets_values(design_2d):
    ds = xr.load_dataset(design_2d)
    assert is_design(ds)
    fig = dataset_figure(ds)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    expected = ["widest singularity-free interval of A", "widest interval of A free of type II",
                "singularity-free range of A about the file's pose", "singular poses of A in the swept range"]
    if "widest_free" not in ds:  # a dataset of a spherikin without the widest intervals
        expected = expected[2:]
    assert [t.split("\n")[0] for t in titles] == expected
    values = {
        "widest singularity-free interval of A": ds["widest_free"].sel(input="A").values if "widest_free" in ds else None,
        "widest interval of A free of type II": ds["widest_free_ii"].sel(input="A").values
        if "widest_free_ii" in ds else None,
        "singularity-free range of A about the file's pose": ds["free_range_A"].values,
        "singular poses of A in the swept range": ds["singular_count_A"].values.astype(float),
    }
    for ax in fig.axes:
        title = ax.get_title().split("\n")[0]
        if title not in values:
            continue
        (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)][:1]
        drawn = np.ma.filled(mesh.get_array(), np.nan).reshape(len(ds["B.azimuth"]), len(ds["B.polar"]))
        np.testing.assert_allclose(drawn.T, values[title], equal_nan=True)
        if not title.startswith("singular poses"):  # the best design is starred, and named
            best = np.unravel_index(int(np.nanargmax(values[title])), values[title].shape)
            star = next(line for line in ax.lines if line.get_marker() == "*")
            assert (star.get_xdata()[0], star.get_ydata()[0]) == (ds["B.polar"].values[best[0]],
                                                                   ds["B.azimuth"].values[best[1]])
            assert f"{np.nanmax(values[title]):.4g}°" in ax.get_title()


def test_without_the_widest_intervals(design_2d):
    ds = xr.load_dataset(design_2d).drop_vars(["widest_free", "widest_free_ii"], errors="ignore")
    names = [p.var for p in panels(ds)]
    assert names == ["free_range_A", "singular_count_A"]
    fig = dataset_figure(ds)
    assert sum(1 for ax in fig.axes if ax.get_title()) == 2


def test_invalid_and_pending_designs_are_not_drawn_as_values(design_2d):
    ds = xr.load_dataset(design_2d)
    ds["valid"].values[0, 0] = False
    ds["free_range_A"].values[0, 0] = 123.0  # a value that must not be shown for an invalid design
    ds["computed"].values[-1, -1] = False
    fig = dataset_figure(ds)
    ax = next(a for a in fig.axes if a.get_title().startswith("singularity-free range"))
    mesh = next(c for c in ax.collections if isinstance(c, QuadMesh))
    drawn = np.ma.filled(mesh.get_array(), np.nan).reshape(len(ds["B.azimuth"]), len(ds["B.polar"])).T
    assert np.isnan(drawn[0, 0]) and np.isnan(drawn[-1, -1])
    assert np.isfinite(drawn[1, 0])
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "not a valid mechanism" in legend and "not computed" in legend


def test_one_parameter_one_curve_per_input(design_1d):
    ds = xr.load_dataset(design_1d)
    fig = dataset_figure(ds)
    x = ds["C.polar"].values
    ax = next(a for a in fig.axes if a.get_title().startswith("singularity-free range"))
    curves = [line for line in ax.lines if len(line.get_xdata()) == len(x)]
    assert len(curves) == 2  # A1 and A2
    for line, name in zip(curves, ("A1", "A2")):
        np.testing.assert_allclose(line.get_ydata(), ds[f"free_range_{name}"].values, equal_nan=True)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"A1", "A2"} <= set(legend)


def test_more_than_two_parameters_is_refused(tmp_path, capsys):
    ds = xr.Dataset({"computed": (("a.polar", "b.polar", "c.polar"), np.ones((2, 2, 2), bool)),
                     "free_range_A": (("a.polar", "b.polar", "c.polar"), np.ones((2, 2, 2)))},
                    attrs={"kind": "design", "parameters": "a.polar,b.polar,c.polar", "inputs": "A"})
    path = tmp_path / "d3.nc"
    ds.to_netcdf(path)
    assert main(["plot", str(path), "--out", str(tmp_path / "x.png")]) == 2
    assert "one or two design parameters" in " ".join(capsys.readouterr().err.split())


# ---------------------------------------------------------------------- a family's design
def _dominated(a: np.ndarray, b: np.ndarray, k: int) -> bool:
    """Some other point is at least as good in both and better in one (both maximised)."""
    others = np.arange(len(a)) != k
    ge = (a >= a[k]) & (b >= b[k]) & ((a > a[k]) | (b > b[k])) & others
    return bool(ge.any())


def test_the_pareto_front_is_the_undominated_points():
    from spherikin.plot.design_view import pareto_front

    rng = np.random.default_rng(4)
    a = rng.integers(0, 12, 300).astype(float)  # integers: ties in either objective
    b = rng.integers(0, 12, 300).astype(float)
    a[:5] = np.nan
    got = pareto_front(a, b)
    ok = np.isfinite(a)
    fa, fb = a[ok], b[ok]
    want = np.zeros(len(a), bool)
    want[ok] = [not _dominated(fa, fb, k) for k in range(len(fa))]
    # a duplicate of a front point is not dominated by it either: the front keeps one of each
    assert {(x, y) for x, y in zip(a[got], b[got])} == {(x, y) for x, y in zip(a[want], b[want])}
    assert got.sum() == len({(x, y) for x, y in zip(a[want], b[want])}) and not got[:5].any()


@pytest.fixture(scope="module")
def family_design(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "family.nc"
    assert main(["design", "four-bar", "--dim", "crank=10:40:10", "--dim", "rocker=30:70:20", "--input",
                 "A=-180:180:10", "--scheduler", "inline", "--out", str(out), "--no-progress"]) == 0
    return out


def test_the_grashof_borders_run_between_the_classes(family_design):
    from matplotlib.collections import LineCollection

    from test_design_dims import GROUND, independent_class

    ds = xr.load_dataset(family_design)
    crank, rocker = ds["crank"].values, ds["rocker"].values
    kinds = np.array([[independent_class((GROUND, c, 55.0, r))[0] for r in rocker] for c in crank])
    assert len(set(kinds.ravel())) >= 3
    # the edges between neighbouring cells of different classes, from the independent classes
    want = set()
    for i in range(len(crank)):
        for j in range(len(rocker)):
            if i + 1 < len(crank) and kinds[i, j] != kinds[i + 1, j]:
                want.add(("x", (crank[i] + crank[i + 1]) / 2, rocker[j]))
            if j + 1 < len(rocker) and kinds[i, j] != kinds[i, j + 1]:
                want.add(("y", crank[i], (rocker[j] + rocker[j + 1]) / 2))
    fig = dataset_figure(ds)
    ax = next(a for a in fig.axes if a.get_title().startswith("widest interval of A free of type II"))
    borders = [c for c in ax.collections if isinstance(c, LineCollection) and c.get_linewidths()[0] == 1.4]
    assert len(borders) == 1
    got = set()
    for seg in borders[0].get_segments():
        (x0, y0), (x1, y1) = seg
        got.add(("x", x0, (y0 + y1) / 2) if x0 == x1 else ("y", (x0 + x1) / 2, y0))
    assert got == want
    names = {t.get_text() for t in ax.texts}
    assert names <= set(kinds.ravel()) and names
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "Grashof class border" in legend and "a full turn" in legend
    # the full turns are ringed where the dataset records them
    rings = [ln for ln in ax.lines if ln.get_marker() == "o" and ln.get_markeredgecolor() == "white"]
    full = ds["full_turn"].sel(input="A").values
    i, j = np.nonzero(full)
    assert sorted(zip(rings[0].get_xdata(), rings[0].get_ydata())) == sorted(zip(crank[i], rocker[j]))


def test_the_pareto_panels_draw_the_front_of_the_recorded_objectives(family_design):
    ds = xr.load_dataset(family_design)
    fig = dataset_figure(ds)
    panels_ = [a for a in fig.axes if a.get_title().startswith("Pareto front")]
    assert [a.get_xlabel() for a in panels_] == ["widest type II-free interval of A (degrees)",
                                                 "widest singularity-free interval of A (degrees)"]
    b = ds["min_transmission"].values.ravel()
    for ax, field in zip(panels_, ("widest_free_ii", "widest_free")):
        a = ds[field].sel(input="A").values.ravel()
        ok = ds["valid"].values.ravel() & np.isfinite(a) & np.isfinite(b)
        want = {(x, y) for k, (x, y) in enumerate(zip(a, b)) if ok[k] and not _dominated(a[ok], b[ok],
                                                                                     int(np.sum(ok[:k])))}
        (front,) = [c for c in ax.collections if c.get_label().startswith("Pareto front")]
        got = {tuple(map(float, p)) for p in front.get_offsets()}
        assert got == want
        drawn = sum(len(c.get_offsets()) for c in ax.collections if not c.get_label().startswith("Pareto"))
        assert drawn == ok.sum()  # every valid design is a point
