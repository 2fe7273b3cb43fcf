"""Workspace grids of legs solved numerically: labels that follow one solution, type II
curves traced by continuing the legs' solutions, and the free tilt by continued rays.

Each is checked against the closed form of the same wrist (3-RRR legs are dyads, so
``method="numeric"`` solves the same legs another way): the working mode a numeric label
stands for is read from the closed-form grid's inputs; det A at the traced points is that
of the closed-form IK there; the free tilt is the closed form's, and the Agile Eye's is the
tilt arccos(-1/5) of its self-motion (Bonev, Chablat and Wenger).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("netCDF4")

import spherikin
from spherikin import families
from spherikin.spec import mechanism_from_dict
from spherikin.workspace import leg_matrices, leg_plan, run_workspace, workspace_spec
from spherikin.workspace.grid import Evaluator, compute_rows
from spherikin.workspace.ik import branch_label

EYE = mechanism_from_dict(families.agile_eye())
WRIST = mechanism_from_dict(families.three_rrr(*np.radians((50, 70, 40, 30, 60))))
GRID = {"tilt": (0, 30, 6), "azimuth": (-180, 180, 30), "torsion": 10}


def wrapped(x: np.ndarray) -> np.ndarray:
    return (x + 180.0) % 360.0 - 180.0


def grid_inputs(mech, spec, labelled: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (r, a, M, n) in degrees and reach (r, a, M), block by block (2 rows each)."""
    ev = Evaluator.of(mech, spec)
    lab = ev.labeller(spec) if labelled else None
    parts = []
    for lo in range(0, spec.shape[0], 2):
        values, _ = compute_rows(ev, spec, slice(lo, min(spec.shape[0], lo + 2)), lab)
        parts.append(values)
    inputs = np.concatenate([np.stack([p[f"input_{n}"] for n in mech.inputs], axis=-1) for p in parts])
    return inputs, np.concatenate([p["reachable"] for p in parts])


def closed_form_of(numeric: np.ndarray, n_reach: np.ndarray, closed: np.ndarray, c_reach: np.ndarray) -> list[set[int]]:
    """Per numeric mode, the closed-form modes whose inputs it has at some sample (to 1e-9 deg)."""
    out: list[set[int]] = [set() for _ in range(numeric.shape[2])]
    for i, j in np.ndindex(numeric.shape[:2]):
        for k in np.flatnonzero(n_reach[i, j]):
            gap = np.max(np.abs(wrapped(closed[i, j] - numeric[i, j, k])), axis=-1)
            gap[~c_reach[i, j]] = np.inf
            if gap.min() < 1e-9:
                out[k].add(int(np.argmin(gap)))
    return out


def test_a_numeric_label_is_one_working_mode_over_the_grid():
    spec_c = workspace_spec(WRIST, **GRID)
    spec_n = workspace_spec(WRIST, **GRID, method="numeric")
    closed, c_reach = grid_inputs(WRIST, spec_c)
    numeric, n_reach = grid_inputs(WRIST, spec_n)
    assert n_reach.sum() == c_reach.sum() > 0 and (~c_reach).any()
    maps = closed_form_of(numeric, n_reach, closed, c_reach)
    assert all(len(m) == 1 for m in maps)  # each label: one closed-form mode (a dyad's sign) everywhere
    assert len(set().union(*maps)) == len(spec_c.modes)  # and every closed-form mode is one label
    # the file's mode keeps its label: the closed form's file mode
    home = spec_n.modes.index(spec_n.home)
    assert maps[home] == {spec_c.modes.index(spec_c.home)}
    # inputs vary continuously along the grid within a mode where it reaches (no jump above
    # the closed form's own largest step between neighbours)
    for axis in (0, 1):
        step_n = np.abs(wrapped(np.diff(numeric, axis=axis)))
        step_c = np.abs(wrapped(np.diff(closed, axis=axis)))
        both = np.isfinite(step_n) & np.isfinite(step_c)
        assert np.nanmax(np.where(both, step_n, np.nan)) <= np.nanmax(np.where(both, step_c, np.nan)) + 1e-9
    # the numbering by angles at each output (no carrying) does swap on this grid: the check can fail
    plain, p_reach = grid_inputs(WRIST, spec_n, labelled=False)
    assert any(len(m) > 1 for m in closed_form_of(plain, p_reach, closed, c_reach))


@pytest.fixture(scope="module")
def traced(tmp_path_factory):
    """One numeric mode with type II curves, and the closed-form grid of every mode."""
    tmp = tmp_path_factory.mktemp("follow")
    spec_c = workspace_spec(WRIST, **GRID)
    closed = run_workspace(WRIST, spec_c, tmp / "c.nc")
    mode = "1,1,2"
    spec_n = workspace_spec(WRIST, **GRID, method="numeric", mode=mode)
    numeric = run_workspace(WRIST, spec_n, tmp / "n.nc")
    # which closed-form mode the label stands for: by the inputs at the grid's samples
    full = workspace_spec(WRIST, **GRID, method="numeric")
    maps = closed_form_of(*grid_inputs(WRIST, full), *grid_inputs(WRIST, spec_c))
    (k,) = maps[full.modes.index(spec_n.modes[0])]
    return closed, numeric, k, spec_c.modes[k]


def curve_points(ds, kind: str, mode: int | None = None) -> list[np.ndarray]:
    ids, types, modes = ds["curve_id"].values, ds["curve_type"].values, ds["curve_mode"].values
    pts = np.stack([ds["curve_tilt"].values, ds["curve_azimuth"].values], axis=-1)
    return [pts[ids == c] for c in np.unique(ids)
            if types[ids == c][0] == kind and (mode is None or modes[ids == c][0] == mode)]


def plane(p: np.ndarray) -> np.ndarray:
    t, a = np.radians(p[:, 0]), np.radians(p[:, 1])
    return np.stack([t * np.cos(a), t * np.sin(a)], axis=-1)


def to_polyline(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("pkd,kd->pk", p[:, None] - a[None], ab) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0, 1)
    return np.min(np.linalg.norm(p[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1), axis=1)


def test_traced_type_ii_points_of_numeric_legs_satisfy_det_a_zero(traced):
    _closed, numeric, _k, branch = traced
    assert json.loads(numeric.attrs["curves_traced"])["II"] == "continuation"
    curves = curve_points(numeric, "II")
    assert curves and sum(len(c) for c in curves) > 20
    plan = leg_plan(WRIST)
    for pts in curves:
        for tilt, az in pts:  # det A of the closed form's pose of that mode there
            result = spherikin.ik(WRIST, tt=(az, tilt, GRID["torsion"]), degrees=True)
            (mode,) = [m for m in result.working_modes if m.branch == branch]
            det_a, _ = leg_matrices(WRIST, plan, mode.axes)
            assert abs(float(det_a)) < 1e-9


def test_numeric_type_ii_curves_are_the_closed_form_ones(traced):
    closed, numeric, k, _branch = traced
    ours = [plane(c) for c in curve_points(numeric, "II")]
    theirs = [plane(c) for c in curve_points(closed, "II", k)]
    assert len(ours) == len(theirs) >= 1
    # both are polylines of points on one curve, at most half a grid step (3 deg) apart: a
    # point is off the other's chords by at most the chords' sagitta, h^2 / (8 rho), under
    # 2e-3 rad for curvature radii rho above 0.17 rad (h = 0.052 rad)
    for a_set, b_set in ((ours, theirs), (theirs, ours)):
        for p in a_set:
            assert min(float(np.max(to_polyline(p, q))) for q in b_set) < 2e-3


def test_the_free_tilt_by_continued_rays_is_the_closed_forms(traced):
    closed, numeric, k, _branch = traced
    assert numeric.attrs["free_method"] == "rays"
    assert float(numeric["largest_free_tilt"].values[0]) == pytest.approx(
        float(closed["largest_free_tilt"].values[k]), abs=1e-7)


def test_the_agile_eyes_free_tilt_with_numeric_legs(tmp_path):
    spec = workspace_spec(EYE, tilt=(0, 120, 10), azimuth=(-180, 180, 30), torsion=0, method="numeric")
    spec = workspace_spec(EYE, tilt=(0, 120, 10), azimuth=(-180, 180, 30), torsion=0, method="numeric",
                          mode=branch_label(spec.home, ["numeric"] * 3))
    ds = run_workspace(EYE, spec, tmp_path / "eye.nc")
    assert len(ds["point_leg"].values) == 3  # its self-motion points, found for legs solved numerically
    assert float(ds["largest_free_tilt"].values[0]) == pytest.approx(math.degrees(math.acos(-0.2)), abs=1e-9)


def test_curves_traced_says_what_a_leg_that_is_no_dyad_gets(tmp_path):
    watt = spherikin.load_mechanism("watt")
    plan = leg_plan(watt)
    spec = workspace_spec(watt, tilt=(0, 10, 5), azimuth=(-180, 180, 90), torsion=25, axis=watt.axes[plan.direct[0]])
    ds = run_workspace(watt, spec, tmp_path / "watt.nc")
    assert json.loads(ds.attrs["curves_traced"]) == {"II": "none", "I": {"1": "none"}}
