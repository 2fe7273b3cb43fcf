"""Pareto fronts of two recorded objectives: in an optimisation history's figure
(``spherikin plot hist.nc``) and in a wrist's design figure, and the wrist panels
(``free_tilt``, ``gci``) of ``spherikin plot design.nc``.

Every front drawn is read back from the figure and compared with an independent
brute-force filter (a design is on the front where no other is at least as good in both
and better in one), over the designs the dataset says assemble (and, for a history, meet
the constraints); the wrist measures of a history are checked against
``spherikin.workspace_map`` run on the design's own mechanism.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("matplotlib")
xr = pytest.importorskip("xarray")
pytest.importorskip("distributed")

from matplotlib.collections import QuadMesh

import spherikin
from spherikin import design_dims as dd
from spherikin import design_opt as do
from spherikin.plot import dataset_figure
from spherikin.workspace import summarize_workspace

WRIST = (60.0, 5.0, 20.0)
NO_SWEEP = {"A1": (0, 0, 1), "A2": (0, 0, 1), "A3": (0, 0, 1)}


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def brute_front(a: np.ndarray, b: np.ndarray) -> set[tuple[float, float]]:
    """The non-dominated (a, b) pairs of the finite points, by comparing every pair."""
    pts = [(float(x), float(y)) for x, y in zip(a, b) if math.isfinite(x) and math.isfinite(y)]
    return {p for p in pts if not any(q[0] >= p[0] and q[1] >= p[1] and q != p for q in pts)}


def front_panels(fig) -> list:
    return [ax for ax in fig.axes if ax.get_title().startswith("Pareto front")]


def drawn(ax, label: str) -> set[tuple[float, float]]:
    (c,) = [c for c in ax.collections if c.get_label().startswith(label)]
    return {tuple(map(float, p)) for p in c.get_offsets()}


def smallest(ds, name: str) -> np.ndarray:
    v = ds[name]
    return np.asarray((v.min("input", skipna=False) if "input" in v.dims else v).values, float)


@pytest.fixture(scope="module")
def four_bar_history():
    prob = do.problem("four-bar", ["crank=10:80", "coupler=20:120", "rocker=20:120"], None, "min_transmission",
                      ["full_turn"], {"A": (-180.0, 180.0, 10.0)})
    return do.history_dataset(prob, do.optimize(prob, seed=5, maxiter=4, popsize=4, scheduler="inline"))


def test_a_history_draws_the_front_of_its_feasible_designs(four_bar_history):
    ds = four_bar_history
    fig = dataset_figure(ds)
    panels = front_panels(fig)
    # min_transmission is in both pairs: against each widest interval
    assert [ax.get_xlabel() for ax in panels] == ["widest type II-free interval of A (degrees)",
                                                  "widest singularity-free interval of A (degrees)"]
    valid, feasible = ds["valid"].values, ds["feasible"].values
    assert (valid & ~feasible).any() and (valid & feasible).any()  # both kinds are in the history
    b = ds["min_transmission"].values
    best = int(np.argmin(ds["score"].values))
    for ax, name in zip(panels, ("widest_free_ii", "widest_free")):
        a = smallest(ds, name)
        ok = valid & feasible
        assert drawn(ax, "Pareto front") == brute_front(np.where(ok, a, np.nan), np.where(ok, b, np.nan))
        missed = valid & ~feasible & np.isfinite(a) & np.isfinite(b)
        assert drawn(ax, "misses a constraint") == {(float(x), float(y)) for x, y in zip(a[missed], b[missed])}
        (star,) = [ln for ln in ax.get_lines() if ln.get_label() == "the optimum"]
        assert (float(star.get_xdata()[0]), float(star.get_ydata()[0])) == (a[best], b[best])
    # the optimum (largest min_transmission; every feasible design turns fully) is on the first front
    assert (smallest(ds, "widest_free_ii")[best], b[best]) in drawn(panels[0], "Pareto front")
    assert b[best] == np.nanmax(np.where(valid & feasible, b, np.nan))


def test_a_wrist_history_records_both_measures_and_draws_their_front():
    prob = do.problem("3-rrr", ["platform_twist=-180:180"], ["branch=-1"], "free_tilt", wrist_grid=WRIST)
    result = do.optimize(prob, seed=2, maxiter=1, popsize=5, scheduler="inline")
    ds = do.history_dataset(prob, result)
    # the second measure (gci) is that of the design's own workspace map
    for k in (0, len(result.points) - 1):
        mech, _ = dd.build("3-rrr", {"branch": -1, "platform_twist": result.points[k][0]})
        own = spherikin.workspace_map(mech, tilt=(0.0, WRIST[0], WRIST[1]), azimuth=(-180.0, 180.0, WRIST[2]),
                                      torsion=0.0, degrees=True)
        (home,) = [m for m in summarize_workspace(own)["modes"] if m["home"]]
        assert float(ds["gci"].values[k]) == pytest.approx(home["gci"], rel=1e-12)
        assert float(ds["free_tilt"].values[k]) == pytest.approx(home["largest_free_tilt"], rel=1e-12)
    fig = dataset_figure(ds)
    (ax,) = front_panels(fig)
    assert ax.get_xlabel().replace("\n", " ") == "largest singularity-free tilt about home (degrees)"
    ok = ds["valid"].values & ds["feasible"].values
    a, b = ds["free_tilt"].values, ds["gci"].values
    assert drawn(ax, "Pareto front") == brute_front(np.where(ok, a, np.nan), np.where(ok, b, np.nan))
    # no widest interval is drawn: this history sweeps no input
    assert ds.sizes["input"] == 0 and len(front_panels(fig)) == 1


def test_a_history_without_a_second_objective_has_no_front():
    prob = do.problem("3-rrr", ["proximal=80:100"], ["branch=-1", "platform_twist=-120"], "conditioning")
    ds = do.history_dataset(prob, do.optimize(prob, seed=0, maxiter=1, popsize=3, scheduler="inline"))
    fig = dataset_figure(ds)
    assert not front_panels(fig) and fig.axes[0].get_ylabel() == "conditioning"


@pytest.fixture(scope="module")
def wrist_design():
    return spherikin.design("3-rrr", dims={"proximal": (60, 90, 15), "platform_twist": (-130, -110, 10)},
                            fixed={"branch": -1}, inputs=NO_SWEEP, degrees=True, wrist=True, wrist_grid=WRIST)


def test_the_wrist_panels_are_the_recorded_measures(wrist_design):
    ds = wrist_design
    fig = dataset_figure(ds)
    titles = [ax.get_title().split("\n")[0] for ax in fig.axes]
    # the inputs are swept over no width: no widest-interval panel, no front of one
    assert not any(t.startswith("widest") for t in titles)
    for var, title in (("free_tilt", "largest singularity-free tilt about home (a wrist)"),
                       ("gci", "global conditioning index (a wrist)")):
        ax = fig.axes[titles.index(title)]
        mesh = next(c for c in ax.collections if isinstance(c, QuadMesh))
        want = ds[var].transpose("proximal", "platform_twist").values.T
        assert np.allclose(np.asarray(mesh.get_array()).reshape(want.shape), want)
        i, j = np.unravel_index(int(np.nanargmax(ds[var].values)), ds[var].shape)
        assert f"largest {float(ds[var].values[i, j]):.4g}" in ax.get_title()
    ax = fig.axes[titles.index("largest singularity-free tilt about home (a wrist)")]
    lb = ds["free_tilt_lower_bound"].transpose("proximal", "platform_twist").values
    marks = [ln for ln in ax.get_lines() if ln.get_label() == "lower bound"]
    got = set(zip(*(marks[0].get_data()))) if marks else set()
    i, j = np.nonzero(lb)
    assert got == {(float(ds["proximal"].values[a]), float(ds["platform_twist"].values[b])) for a, b in zip(i, j)}
    assert lb.any() and not lb.all()
    (front,) = front_panels(fig)
    a, b = ds["free_tilt"].values.ravel(), ds["gci"].values.ravel()
    assert drawn(front, "Pareto front") == brute_front(a, b)
