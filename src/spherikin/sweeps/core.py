"""Batched sweeps and singularity maps over the input space, exact singular poses.

Three layers:

* :func:`analyze_poses`: the whole singularity analysis (ratio, every measure, types)
  over arrays of poses ``(..., J, 3)``, in chunks, NaN poses marked not assembled.
* :func:`sweep` (one swept input) and :func:`singularity_map` (two): poses from the
  position analysis on one assembly branch, the analysis of every sample, the exact
  location of every singularity crossed and, in 2-D, the singularity curves, as an
  :class:`xarray.Dataset`. Both run in chunks, report progress, can be interrupted
  (what was computed is kept, see :func:`run`) and resumed.
* :func:`signed_measures`: the signed quantities whose sign changes bracket the
  singularities, for Brent's method.

Signed measures
---------------
For a mechanism with the spherical Gruebler count, the loop equations C (J - n rows)
and the n input rows E make a square matrix; ``f_II = det([C; E])`` changes sign where
the inputs locked let the output move (type II). For type I, let x_i be the motion of
the i-th single-input mechanism (all other inputs locked), the cofactor vector of
[C; E without row i] (a polynomial in the pose: continuous, with no sign ambiguity),
and W = Omega [x_1 .. x_n] (3 x n) the output velocities of these motions. Type I is
where W loses rank; between two poses p, q the sign of ``det(W_p^T W_q)`` tells
whether it was crossed, and ``g(q) = det(W_p^T W(q))`` is the signed function that
Brent's method zeroes (``W_p`` held fixed). At a dead centre of the position analysis
(a fold of a dyad: the boundary of the assembled region, type II) the signed function
is the dyad's discriminant.

Branches
--------
Where the closed form applies (:func:`spherikin.position.dyad_plan`), the poses are
those of one closed-form assembly mode (``branch``: its index, default the mode of the
file's pose): a mode is a sign pattern of the dyads, and a fold of a dyad is where it
meets another mode, so a branch never changes within the data. Otherwise the poses are
those that :func:`spherikin.position.solve_inputs_batch` reaches from the file's pose
(``branch`` 0).

Input values are offsets from the file's pose (radians in the API, degrees in the
Dataset's coordinates), as in ``spherikin analyze --input``.

The Dataset (read by the figure code; keep these names)
-------------------------------------------------------
* dims: the swept inputs (``A`` or ``A1``, ``A2``), coordinates in degrees (units "deg");
* ``ratio`` (NaN where undefined), ``type`` (int8: 0 none, 1 I, 2 II, 3 III, -1 not
  assembled), ``assembled`` (bool), ``branch`` (int), ``measure_<cond>`` per condition
  (1-dof 8a, 8b, 9a, 9b; n-dof 1a, 1b, 2, 3; and rank_I, rank_II), n-dof also
  ``ratio_<input>``, ``paper_type`` and ``computed`` (false: not computed yet);
* dim ``singular`` (sweeps): ``singular_<input>`` (deg, every input), ``singular_type``
  (str), ``singular_conditions`` (str, comma-separated, the conditions whose measure is
  below 1e-6 at the located pose);
* dim ``curve_point`` (maps): ``curve_id`` (int), ``curve_<input>`` (deg, the swept
  inputs), ``curve_type`` (str): the traced curves as polylines;
* attributes: ``kind``, ``spec`` (the mechanism and arguments, checked by ``--resume``),
  ``complete`` (0 while interrupted), ``branch_method``, ``curve_method``.

Where [C; E] is not square (a mechanism without the spherical Gruebler count) the signed
measures do not exist: the samples are analysed, nothing is located or traced.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..backends import NOT_ASSEMBLED, analyze_poses, measure_names
from ..backends import pose_velocities as _pose_velocities
from ..errors import InputError
from ..kinematics.singularity import (
    TOL,
    TYPE_NAMES,
)
from ..kinematics.velocity import _det, is_square, output_velocities, submotions, type_ii_measure
from ..model import Mechanism
from ..spec import mechanism_as_dict

FloatArray = NDArray[np.float64]

#: Located singular poses: Brent's absolute tolerance on the input angle (radians).
LOCATE_XTOL = 1e-14
#: Conditions listed at a located pose: those whose measure is below this.
CONDITION_TOL = 1e-6


class ResumeError(InputError):
    """A file given to ``--resume`` was made by another sweep (other arguments)."""


# ====================================================================== batched analysis
# ====================================================================== signed measures
def type_i_crossing(w_p: FloatArray, w_q: FloatArray) -> FloatArray:
    """g = det(W_p^T W_q): negative where type I lies between poses p and q.

    Parameters
    ----------
    w_p, w_q : ndarray, shape (..., 3, n)
        :func:`output_velocities` at the two poses.

    Returns
    -------
    ndarray, shape (...)
        Positive at q = p (a Gram determinant), zero where W_q loses rank.
    """
    w_p, w_q = np.asarray(w_p, dtype=float), np.asarray(w_q, dtype=float)
    n = w_p.shape[-1]
    if n == 1:
        return np.sum(w_p[..., 0] * w_q[..., 0], axis=-1)
    if n == 2:
        # (w1p . w1q)(w2p . w2q) - (w1p . w2q)(w2p . w1q) = (w1p x w2p) . (w1q x w2q)
        a, b, c, d = w_p[..., 0], w_p[..., 1], w_q[..., 0], w_q[..., 1]
        return ((a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]) * (c[..., 1] * d[..., 2] - c[..., 2] * d[..., 1])
                + (a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]) * (c[..., 2] * d[..., 0] - c[..., 0] * d[..., 2])
                + (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) * (c[..., 0] * d[..., 1] - c[..., 1] * d[..., 0]))
    if n == 3:
        return np.linalg.det(w_p) * np.linalg.det(w_q)
    return _det(np.einsum("...ak,...al->...kl", w_p, w_q))


def signed_measures(mech: Mechanism, axes: FloatArray, reference: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """The signed type I and type II measures of poses.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)
    reference : ndarray, shape (..., 3, n), optional
        W_p of a reference pose; by default each pose's own (then f_I >= 0).

    Returns
    -------
    f_i, f_ii : ndarray, shape (...)
        ``det(W_p^T W)`` and ``det([C; E])``.
    """
    w = output_velocities(mech, axes)
    ref = w if reference is None else reference
    return type_i_crossing(ref, w), type_ii_measure(mech, axes)


# ====================================================================== poses on a branch
class Poser:
    """Poses of a mechanism on one assembly branch, for batches and single inputs.

    Parameters
    ----------
    mech : Mechanism
    branch : int, optional
        Closed-form mode index (default: the mode of the file's pose). Ignored (0) where
        the closed form does not apply.

    Attributes
    ----------
    closed : bool
        Whether poses come from the closed form.
    branch : int
    """

    def __init__(self, mech: Mechanism, branch: int | None = None) -> None:
        from ..backends import compiled

        self.mech = mech
        signs = compiled.mode_signs(mech)
        self.closed = signs is not None
        if self.closed:
            assert signs is not None
            if branch is None:
                fm = compiled.file_mode(mech)
                branch = 0 if fm is None else fm
            if not 0 <= branch < len(signs):
                raise InputError(f"--branch: expected a mode from 0 to {len(signs) - 1}, got {branch}")
            self.signs = signs[branch]
        else:
            if branch not in (None, 0):
                raise InputError("--branch: this mechanism has no closed form; only branch 0 (the file's) exists")
            branch = 0
            self.signs = ()
        self.branch = int(branch)

    def describe(self) -> str:
        """Words for the Dataset's attributes."""
        if self.closed:
            return f"closed-form assembly mode {self.branch} (dyad signs {list(self.signs)})"
        return "reached by continuation from the file's pose"

    def poses(self, values: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Poses for inputs (..., n_in); NaN where not assembled; and the dyad
        discriminants (..., n_dyads) where the closed form applies."""
        from ..backends import compiled
        from ..position import solve_inputs_batch

        values = np.asarray(values, dtype=float)
        if self.closed:
            return compiled.closed_form_poses(self.mech, values, self.branch)
        sol = solve_inputs_batch(self.mech, {n: values[..., i] for i, n in enumerate(self.mech.inputs)})
        axes = np.where(sol.success[..., None, None], sol.axes, np.nan)
        return axes, None

    def pose(self, values: FloatArray) -> FloatArray | None:
        """The pose (J, 3) for one input vector, or None where not assembled."""
        from ..position import solve_pose

        values = np.asarray(values, dtype=float)
        if self.closed:
            axes = self.poses(values)[0]
            return None if not np.all(np.isfinite(axes)) else axes
        sol = solve_pose(self.mech, {n: float(values[i]) for i, n in enumerate(self.mech.inputs)})
        return sol.axes if sol.success else None

    def discriminants(self, values: FloatArray) -> FloatArray:
        """Dyad discriminants (n_dyads,) for one input vector (closed form only)."""
        disc = self.poses(np.asarray(values, dtype=float))[1]
        assert disc is not None
        return disc


# ====================================================================== grids
@dataclass(frozen=True)
class Axis:
    """One swept input: its name and start, stop, step in degrees (stop included)."""

    name: str
    start: float
    stop: float
    step: float

    @property
    def degrees(self) -> FloatArray:
        n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        return np.asarray(self.start + self.step * np.arange(max(n, 1)), dtype=float)

    @property
    def radians(self) -> FloatArray:
        return np.asarray(np.radians(self.degrees), dtype=float)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep or map computes (stored in the file, checked by ``--resume``).

    Attributes
    ----------
    axes : tuple of Axis
        One (sweep) or two (map) swept inputs.
    held : dict[str, float]
        The other inputs' offsets, degrees (0 where not given).
    tol : float
    branch : int or None
    """

    axes: tuple[Axis, ...]
    held: dict[str, float] = field(default_factory=dict)
    tol: float = TOL
    branch: int | None = None

    def as_json(self, mech: Mechanism) -> str:
        return json.dumps({
            "mechanism": mechanism_as_dict(mech),
            "axes": [[a.name, a.start, a.stop, a.step] for a in self.axes],
            "held": {k: float(v) for k, v in sorted(self.held.items())},
            "tol": self.tol,
            "branch": self.branch,
        }, sort_keys=True)


def _check_spec(mech: Mechanism, spec: SweepSpec) -> None:
    names = [a.name for a in spec.axes]
    if not 1 <= len(names) <= 2:
        raise InputError(f"expected one or two swept inputs, got {len(names)}")
    for n in [*names, *spec.held]:
        if n not in mech.inputs:
            raise InputError(f"{n!r} is not an input joint; inputs are {', '.join(mech.inputs)}")
    if len(set(names)) != len(names):
        raise InputError("an input is swept twice")
    if set(names) & set(spec.held):
        raise InputError(f"input {min(set(names) & set(spec.held))!r} is both swept and held")
    for a in spec.axes:
        if not (math.isfinite(a.start) and math.isfinite(a.stop) and math.isfinite(a.step)) or a.step <= 0 \
                or a.stop < a.start:
            raise InputError(f"--input {a.name}: expected START <= STOP and STEP > 0, got {a.start}:{a.stop}:{a.step}")


def _input_vectors(mech: Mechanism, spec: SweepSpec, rows: slice | None = None) -> FloatArray:
    """Inputs (..., n_in) radians over the grid (rows of the first axis)."""
    grids = [a.radians for a in spec.axes]
    if rows is not None:
        grids[0] = grids[0][rows]
    mesh = np.meshgrid(*grids, indexing="ij")
    shape = mesh[0].shape
    out = np.zeros((*shape, len(mech.inputs)))
    for i, name in enumerate(mech.inputs):
        if name in spec.held:
            out[..., i] = math.radians(spec.held[name])
    for a, m in zip(spec.axes, mesh):
        out[..., mech.inputs.index(a.name)] = m
    return out


# ====================================================================== the Dataset
def empty_dataset(mech: Mechanism, spec: SweepSpec, poser: Poser) -> Any:
    """A Dataset with the layout of a sweep or map and nothing computed yet."""
    import xarray as xr

    dims = tuple(a.name for a in spec.axes)
    coords = {a.name: (a.name, a.degrees, {"units": "deg", "long_name": f"input {a.name} (offset from the file's pose)"})
              for a in spec.axes}
    shape = tuple(len(a.degrees) for a in spec.axes)
    data: dict[str, Any] = {
        "ratio": (dims, np.full(shape, np.nan), {"long_name": "output rate / input rate (NaN where undefined)"}),
        "type": (dims, np.full(shape, NOT_ASSEMBLED, np.int8),
                 {"long_name": "singularity type", "flag_values": [-1, 0, 1, 2, 3],
                  "flag_meanings": "not_assembled none I II III"}),
        "paper_type": (dims, np.full(shape, NOT_ASSEMBLED, np.int8),
                       {"long_name": "type from the paper's pole conditions (-1: not assembled or not applicable)"}),
        "assembled": (dims, np.zeros(shape, bool)),
        "branch": (dims, np.full(shape, -1, np.int32), {"long_name": "assembly branch (-1: not assembled)"}),
        "computed": (dims, np.zeros(shape, bool), {"long_name": "sample computed (false: an interrupted run)"}),
    }
    if len(mech.inputs) > 1 and mech.output.point is None:
        for n in mech.inputs:
            data[f"ratio_{n}"] = (dims, np.full(shape, np.nan), {"long_name": f"ratio of the sub-mechanism driven by {n}"})
    for m in measure_names(mech):
        data[f"measure_{m}"] = (dims, np.full(shape, np.nan), {"long_name": f"measure of condition {m} (0 where it holds)"})
    ds = xr.Dataset(data, coords=coords)
    ds = ds.assign(_singular_vars(mech, []))
    ds = ds.assign(_curve_vars(spec, []))
    ds.attrs.update({
        "title": f"spherikin {'map' if len(dims) == 2 else 'sweep'} of {mech.name or 'a mechanism'}",
        "kind": "map" if len(dims) == 2 else "sweep",
        "mechanism": mech.name,
        "inputs": ",".join(mech.inputs),
        "swept": ",".join(dims),
        "held": json.dumps({k: float(v) for k, v in spec.held.items()}),
        "tol": spec.tol,
        "branch": poser.branch,
        "branch_method": poser.describe(),
        "spec": spec.as_json(mech),
        "complete": 0,
        "input_convention": "offsets from the file's pose, degrees",
    })
    return ds


@dataclass(frozen=True)
class SingularPose:
    """A located singular pose: every input's value (radians), its type and conditions."""

    values: tuple[float, ...]
    type: str
    conditions: str
    kind: str


def _singular_vars(mech: Mechanism, found: Sequence[SingularPose]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for i, n in enumerate(mech.inputs):
        out[f"singular_{n}"] = ("singular", np.array([math.degrees(s.values[i]) for s in found], dtype=float),
                                {"units": "deg"})
    out["singular_type"] = ("singular", np.array([s.type for s in found], dtype=object).astype(str))
    out["singular_conditions"] = ("singular", np.array([s.conditions for s in found], dtype=object).astype(str))
    return out


def _curve_vars(spec: SweepSpec, curves: Sequence[tuple[str, FloatArray]]) -> dict[str, Any]:
    ids, types, pts = [], [], []
    for k, (kind, points) in enumerate(curves):
        ids.extend([k] * len(points))
        types.extend([kind] * len(points))
        pts.append(points)
    allp = np.concatenate(pts, axis=0) if pts else np.zeros((0, len(spec.axes)))
    out: dict[str, Any] = {"curve_id": ("curve_point", np.array(ids, dtype=np.int32))}
    for i, a in enumerate(spec.axes):
        out[f"curve_{a.name}"] = ("curve_point", np.degrees(allp[:, i]) if len(allp) else np.zeros(0), {"units": "deg"})
    out["curve_type"] = ("curve_point", np.array(types, dtype=object).astype(str))
    return out


def write_dataset(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write a Dataset to NetCDF atomically (a temporary file, then a rename), so that
    the file on disk is always a complete, valid NetCDF file."""
    path = os.fspath(path)
    tmp = f"{path}.part-{os.getpid()}"
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def open_dataset(path: str | os.PathLike[str]) -> Any:
    """Read a sweep, map or design file fully into memory (the file is closed)."""
    import xarray as xr

    try:
        with xr.open_dataset(os.fspath(path), engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"{os.fspath(path)}: not a readable NetCDF file ({exc})") from None


# ====================================================================== location (1-D)
def _brent(fun: Callable[[float], float], a: float, b: float, fa: float, fb: float) -> float | None:
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if not (np.isfinite(fa) and np.isfinite(fb)) or np.sign(fa) == np.sign(fb):
        return None
    try:
        return float(brentq(fun, a, b, xtol=LOCATE_XTOL, rtol=4 * np.finfo(float).eps, maxiter=200))
    except (ValueError, RuntimeError, _Unassembled):
        return None


class _Unassembled(Exception):
    """A Brent evaluation left the assembled region."""


def _along(vec: FloatArray, index: int, value: float) -> FloatArray:
    v = np.array(vec, dtype=float)
    v[index] = value
    return v


def locate_1d(
    mech: Mechanism, poser: Poser, base: FloatArray, index: int, theta: FloatArray, axes: FloatArray,
    tol: float = TOL, w: FloatArray | None = None, f2: FloatArray | None = None,
) -> list[SingularPose]:
    """Every singularity crossed between consecutive samples of a 1-D sweep, to 1e-12 rad.

    Parameters
    ----------
    mech, poser
    base : ndarray, shape (n_inputs,)
        The inputs held (radians); entry `index` is swept.
    index : int
        Position of the swept input in ``mech.inputs``.
    theta : ndarray, shape (n,)
        The swept input's samples, radians, increasing.
    axes : ndarray, shape (n, J, 3)
        The poses of the samples (NaN where not assembled).
    tol : float
    w, f2 : ndarray, optional
        :func:`output_velocities` (n, 3, n_in) and :func:`type_ii_measure` (n,) of the
        samples, where already computed.

    Returns
    -------
    list of SingularPose
        In increasing input order; type I from sign changes of det(W_p^T W), type II
        from sign changes of det([C; E]) and, at the ends of assembled intervals, from
        the dyad discriminant (closed form) or the dead centre the position analysis
        locates.
    """
    n = len(theta)
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    found: list[tuple[float, str]] = []
    square = is_square(mech)
    if square and n:
        if w is None or f2 is None:
            w = np.full((n, 3, len(mech.inputs)), np.nan)
            f2 = np.full(n, np.nan)
            if ok.any():
                w[ok] = output_velocities(mech, axes[ok])
                f2[ok] = type_ii_measure(mech, axes[ok])
        pair = ok[:-1] & ok[1:]
        g_right = np.full(n - 1, np.nan)
        if pair.any():
            g_right[pair] = type_i_crossing(w[:-1][pair], w[1:][pair])
        g_left = np.full(n - 1, np.nan)
        if pair.any():
            g_left[pair] = type_i_crossing(w[:-1][pair], w[:-1][pair])
        for k in np.nonzero(pair)[0]:
            wp = w[k]

            def g1(t: float, wp: FloatArray = wp) -> float:
                ax = poser.pose(_along(base, index, t))
                if ax is None:
                    raise _Unassembled
                return float(type_i_crossing(wp, output_velocities(mech, ax)))

            if g_right[k] <= 0.0 and g_left[k] != 0.0:
                r = _brent(g1, theta[k], theta[k + 1], g_left[k], g_right[k])
                if r is not None:
                    found.append((r, "I"))

            def g2(t: float) -> float:
                ax = poser.pose(_along(base, index, t))
                if ax is None:
                    raise _Unassembled
                return float(type_ii_measure(mech, ax))

            if np.sign(f2[k]) != np.sign(f2[k + 1]):
                r = _brent(g2, theta[k], theta[k + 1], f2[k], f2[k + 1])
                if r is not None:
                    found.append((r, "II"))
        # the ends of assembled intervals: dead centres (folds)
        for e in range(n - 1):
            if ok[e] != ok[e + 1]:
                r = _fold_between(mech, poser, base, index, theta[e], theta[e + 1], bool(ok[e]))
                if r is not None:
                    found.append((r, "II"))
    found.sort()
    merged: list[tuple[float, set[str]]] = []
    for value, kind in found:
        if merged and abs(value - merged[-1][0]) <= 1e-9:
            merged[-1][1].add(kind)
        else:
            merged.append((value, {kind}))
    return [_describe_singular(mech, poser, _along(base, index, v), kinds, tol) for v, kinds in merged]


def _fold_between(mech: Mechanism, poser: Poser, base: FloatArray, index: int, a: float, b: float,
                  a_assembled: bool) -> float | None:
    """The input dead centre between an assembled and an unassembled sample."""
    if poser.closed:
        da, db = poser.discriminants(_along(base, index, a)), poser.discriminants(_along(base, index, b))
        inside, outside = (da, db) if a_assembled else (db, da)
        for d in range(len(inside)):
            if np.isfinite(outside[d]) and outside[d] < -1e-12 and inside[d] >= -1e-12:

                def disc(t: float, d: int = d) -> float:
                    return _raise_nan(float(poser.discriminants(_along(base, index, t))[d]))

                return _brent(disc, a, b, float(da[d]), float(db[d]))
        return None
    from ..position import solve_pose

    target = b if a_assembled else a
    sol = solve_pose(mech, {n: float(_along(base, index, target)[i]) for i, n in enumerate(mech.inputs)})
    if sol.dead_centre is None:
        return None
    v = sol.dead_centre.values[mech.inputs[index]]
    return float(v) if min(a, b) - 1e-9 <= v <= max(a, b) + 1e-9 else None


def _describe_singular(mech: Mechanism, poser: Poser, values: FloatArray, kinds: set[str], tol: float) -> SingularPose:
    ax = poser.pose(values)
    conditions = ""
    kind = "III" if kinds == {"I", "II"} else next(iter(kinds))
    truth = kind
    if ax is None and poser.closed:
        # a fold located from the discriminant side just outside: the closed form clips it
        ax = poser.poses(values)[0]
        ax = None if not np.all(np.isfinite(ax)) else ax
    if ax is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            k = analyze_poses(mech, ax[None], tol, engine="numpy")
        held = [m for m in measure_names(mech) if not m.startswith("rank") and float(k[f"measure_{m}"][0]) <= CONDITION_TOL]
        conditions = ",".join(held)
        code = int(k["type"][0])
        if code > 0 and TYPE_NAMES[code] != kind:
            truth = "III" if {TYPE_NAMES[code], kind} >= {"I", "II"} or TYPE_NAMES[code] == "III" else kind
    return SingularPose(tuple(float(v) for v in values), truth, conditions, kind)


# ====================================================================== curves (2-D)
def _normal_root(g: Callable[[FloatArray], float], p: FloatArray, n: FloatArray, reach: float) -> FloatArray | None:
    """The zero of g on the line p + s n, |s| <= reach, nearest to p."""
    g0 = g(p)
    if not np.isfinite(g0):
        return None
    if g0 == 0.0:
        return p
    for scale in (0.25, 0.5, 1.0):
        for sgn in (1.0, -1.0):
            s1 = sgn * scale * reach
            try:
                g1 = g(p + s1 * n)
            except _Unassembled:
                continue
            if np.isfinite(g1) and np.sign(g1) != np.sign(g0):
                try:
                    s = brentq(lambda s: _raise_nan(g(p + s * n)), 0.0, s1, xtol=LOCATE_XTOL, maxiter=200)
                except (ValueError, RuntimeError, _Unassembled):
                    return None
                return p + s * n
    return None


def _raise_nan(v: float) -> float:
    if not np.isfinite(v):
        raise _Unassembled
    return v


def trace_curve(
    g: Callable[[FloatArray], float], seed: FloatArray, lower: FloatArray, upper: FloatArray, step: float,
    max_points: int = 4000, refresh: Callable[[FloatArray], None] | None = None,
) -> FloatArray:
    """Trace a zero curve of g over a rectangle by predictor-corrector continuation.

    Parameters
    ----------
    g : callable (2,) -> float
        Signed, smooth across the curve; may raise or return NaN outside its domain.
    seed : ndarray, shape (2,)
        A point on the curve.
    lower, upper : ndarray, shape (2,)
        The rectangle (radians).
    step : float
        Largest step along the curve, in units of the rectangle's larger side.
    refresh : callable, optional
        Called with each new curve point before the next step (to update references).

    Returns
    -------
    ndarray, shape (m, 2)
        Points of the curve in order, each on the curve to Brent's tolerance.
    """
    span = upper - lower
    size = float(np.max(span))
    h_max = step * size
    h_min = 1e-6 * size

    def grad(p: FloatArray) -> FloatArray | None:
        eps = 1e-7 * size
        out = np.zeros(2)
        for i in range(2):
            e = np.zeros(2)
            e[i] = eps
            try:
                out[i] = (g(p + e) - g(p - e)) / (2 * eps)
            except _Unassembled:
                try:
                    out[i] = (g(p + e) - g(p)) / eps
                except _Unassembled:
                    try:
                        out[i] = (g(p) - g(p - e)) / eps
                    except _Unassembled:
                        return None
        if not np.all(np.isfinite(out)) or np.linalg.norm(out) == 0:
            return None
        return out / np.linalg.norm(out)

    def inside(p: FloatArray) -> bool:
        return bool(np.all(p >= lower - 1e-12) and np.all(p <= upper + 1e-12))

    branches = []
    closed = False
    for direction in (1.0, -1.0):
        pts = [seed]
        p = seed.copy()
        n0 = grad(p)
        if n0 is None:
            break
        t_prev = direction * np.array([-n0[1], n0[0]])
        h = h_max / 4
        while len(pts) < max_points:
            nrm = grad(p)
            if nrm is None:
                break
            t = np.array([-nrm[1], nrm[0]])
            if np.dot(t, t_prev) < 0:
                t = -t
            q = p + h * t
            new = None
            if inside(q):
                try:
                    nq = grad(q)
                    new = None if nq is None else _normal_root(g, q, nq, h)
                except _Unassembled:
                    new = None
            if new is not None and np.linalg.norm(new - p) > 1.5 * h:
                new = None
            if new is None:
                if not inside(q):
                    # end on the boundary: the largest inside step
                    lo, hi = 0.0, h
                    for _ in range(50):
                        mid = 0.5 * (lo + hi)
                        (lo, hi) = (mid, hi) if inside(p + mid * t) else (lo, mid)
                    if lo * 2 < h_min:
                        break
                    h = lo
                    continue
                h *= 0.5
                if h < h_min:
                    break
                continue
            d_new = new - p
            turn = abs(math.atan2(t_prev[0] * d_new[1] - t_prev[1] * d_new[0], float(np.dot(t_prev, d_new))))
            if turn > math.radians(12) and h > h_min * 4:
                h *= 0.5
                continue
            t_prev = (new - p) / np.linalg.norm(new - p)
            p = new
            pts.append(p)
            if refresh is not None:
                refresh(p)
            if len(pts) > 4 and np.linalg.norm(p - seed) < 0.75 * h:
                pts.append(seed)
                closed = True
                break
            h = min(h * 1.5, h_max)
        branches.append(pts)
        if closed:
            break
    if not branches:
        return np.zeros((0, 2))
    if closed or len(branches) == 1:
        return np.array(branches[0])
    return np.array(branches[1][::-1] + branches[0][1:])


def _segment_distance(points: FloatArray, curve: FloatArray) -> FloatArray:
    """Distance of each point (m, 2) to a polyline (k, 2)."""
    if len(curve) == 1:
        return np.linalg.norm(points - curve[0], axis=-1)
    a, b = curve[:-1], curve[1:]
    ab = b - a
    ap = points[:, None, :] - a[None]
    t = np.clip(np.sum(ap * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0, 1)
    d = np.linalg.norm(ap - t[..., None] * ab, axis=-1)
    return d.min(axis=1)


def trace_curves(
    mech: Mechanism, poser: Poser, spec: SweepSpec, axes: FloatArray, tol: float = TOL,
    step: float = 0.02, progress: Callable[[int, int], None] | None = None,
    w: FloatArray | None = None, f2: FloatArray | None = None,
) -> list[tuple[str, FloatArray]]:
    """The type I and type II curves of a 2-D map, as polylines in input space (radians).

    Seeds are the grid edges where a signed measure changes sign (type I, type II) or
    the assembled region ends (a dyad's fold, type II); from each seed not already on a
    traced curve, the curve is followed by continuation: a tangent predictor and a
    corrector by Brent's method along the normal, on the closed form's poses. Where the
    closed form does not apply, each crossing is located on its grid edge by Brent's
    method on the position analysis's poses and the crossings are joined cell by cell.

    Returns
    -------
    list of (type, points (m, 2))
    """
    a0, a1 = spec.axes
    ia, ib = mech.inputs.index(a0.name), mech.inputs.index(a1.name)
    base = _input_vectors(mech, spec)[0, 0].copy()
    ga, gb = a0.radians, a1.radians
    lower, upper = np.array([ga[0], gb[0]]), np.array([ga[-1], gb[-1]])
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    if not is_square(mech) or ok.sum() == 0 or len(ga) < 2 or len(gb) < 2:
        return []
    if w is None or f2 is None:
        w = np.full((*ok.shape, 3, len(mech.inputs)), np.nan)
        f2 = np.full(ok.shape, np.nan)
        w[ok] = output_velocities(mech, axes[ok])
        f2[ok] = type_ii_measure(mech, axes[ok])

    def vec(p: FloatArray) -> FloatArray:
        v = base.copy()
        v[ia], v[ib] = p[0], p[1]
        return v

    # seeds on edges, per kind: (point estimate, reference W, data)
    seeds: dict[str, list[tuple[FloatArray, Any]]] = {"I": [], "II": [], "fold": []}
    for axis in (0, 1):
        sl_p = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        sl_q = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        both = ok[sl_p] & ok[sl_q]
        with np.errstate(invalid="ignore"):
            gq = type_i_crossing(w[sl_p], w[sl_q])  # NaN where a pose is not assembled
            ii, jj = np.nonzero(both & (gq < 0))
        for i, j in zip(ii, jj):
            wp = w[sl_p][i, j]
            gp = float(type_i_crossing(wp, wp))
            t = gp / (gp - gq[i, j])
            seeds["I"].append((_edge_point(ga, gb, int(i), int(j), axis, t), w[sl_p][i, j]))
        fp, fq = f2[sl_p], f2[sl_q]
        ii, jj = np.nonzero(both & (np.sign(fp) != np.sign(fq)))
        for i, j in zip(ii, jj):
            t = fp[i, j] / (fp[i, j] - fq[i, j])
            seeds["II"].append((_edge_point(ga, gb, int(i), int(j), axis, t), None))
        ii, jj = np.nonzero(ok[sl_p] != ok[sl_q])
        for i, j in zip(ii, jj):
            seeds["fold"].append((_edge_point(ga, gb, int(i), int(j), axis, 0.5),
                                  (int(i), int(j), axis, bool(ok[sl_p][i, j]))))
    total = sum(len(v) for v in seeds.values())
    done = 0
    curves: list[tuple[str, FloatArray]] = []
    h_cell = max(abs(ga[1] - ga[0]), abs(gb[1] - gb[0]))
    for kind in ("I", "II", "fold"):
        pending = seeds[kind]
        label = "I" if kind == "I" else "II"
        while pending:
            point, data = pending.pop(0)
            done += 1
            ref: dict[str, Any] = {}

            if kind == "I":
                ref["w"] = data

                def g(p: FloatArray, ref: dict[str, Any] = ref) -> float:
                    ax = poser.pose(vec(p))
                    if ax is None:
                        raise _Unassembled
                    return float(type_i_crossing(ref["w"], _pose_velocities(mech, ax)))

                def refresh(p: FloatArray, ref: dict[str, Any] = ref) -> None:
                    # a new reference W near the curve point, on the side where g > 0, so
                    # that g keeps its sign on each side while the curve turns
                    off = 0.25 * h_cell
                    for sgn in (1.0, -1.0):
                        for e in (np.array([off, 0.0]), np.array([0.0, off])):
                            q = p + sgn * e
                            ax = poser.pose(vec(q))
                            if ax is None:
                                continue
                            wq = _pose_velocities(mech, ax)
                            if float(type_i_crossing(ref["w"], wq)) > 0 and \
                                    abs(float(type_i_crossing(wq, wq))) > 0:
                                ref["w"] = wq
                                return

            elif kind == "II":
                def g_ii(p: FloatArray) -> float:
                    ax = poser.pose(vec(p))
                    if ax is None:
                        raise _Unassembled
                    return float(type_ii_measure(mech, ax))

                g = g_ii  # type: ignore[assignment]
                refresh = None  # type: ignore[assignment]
            else:
                if not poser.closed:
                    continue
                i, j, axis, p_ok = data
                pa = np.array([ga[i], gb[j]])
                pb = pa + (np.array([ga[i + 1] - ga[i], 0.0]) if axis == 0 else np.array([0.0, gb[j + 1] - gb[j]]))
                din, dout = (poser.discriminants(vec(pa)), poser.discriminants(vec(pb))) if p_ok else \
                    (poser.discriminants(vec(pb)), poser.discriminants(vec(pa)))
                bad = [d for d in range(len(din)) if np.isfinite(outv := dout[d]) and outv < -1e-12]
                if not bad:
                    continue
                d_idx = bad[0]

                def g_fold(p: FloatArray, d_idx: int = d_idx) -> float:
                    return _raise_nan(float(poser.discriminants(vec(p))[d_idx]))

                g = g_fold  # type: ignore[assignment]
                refresh = None  # type: ignore[assignment]
            if poser.closed:
                start = _refine_edge(g, point, ga, gb, h_cell)
                if start is None:
                    continue
                pts = trace_curve(g, start, lower, upper, step, refresh=refresh)
            else:
                start = _refine_edge(g, point, ga, gb, h_cell)
                pts = np.array([start]) if start is not None else np.zeros((0, 2))
            if len(pts) == 0:
                continue
            curves.append((label, pts))
            if pending:
                rest = np.array([s[0] for s in pending])
                near = _segment_distance(rest, pts) <= 1.5 * h_cell + 0.02 * step * float(np.max(upper - lower))
                done += int(near.sum())
                pending = [s for s, n in zip(pending, near) if not n]
            if progress is not None:
                progress(done, total)
    if not poser.closed:
        curves = _join_points(curves, h_cell)
    return curves


def _join_points(curves: list[tuple[str, FloatArray]], h: float) -> list[tuple[str, FloatArray]]:
    """Join single crossing points of one type into polylines (nearest neighbours within
    a cell diagonal), for maps without the closed form."""
    out: list[tuple[str, FloatArray]] = []
    for kind in ("I", "II"):
        pts = [c[1][0] for c in curves if c[0] == kind]
        remaining = list(range(len(pts)))
        while remaining:
            chain = [remaining.pop(0)]
            for end in (1, 0):
                while True:
                    tip = pts[chain[-1] if end else chain[0]]
                    if not remaining:
                        break
                    d = [float(np.linalg.norm(pts[r] - tip)) for r in remaining]
                    k = int(np.argmin(d))
                    if d[k] > 1.5 * h:
                        break
                    nxt = remaining.pop(k)
                    if end:
                        chain.append(nxt)
                    else:
                        chain.insert(0, nxt)
            out.append((kind, np.array([pts[c] for c in chain])))
    return out


def _edge_point(ga: FloatArray, gb: FloatArray, i: int, j: int, axis: int, t: float) -> FloatArray:
    if axis == 0:
        return np.array([ga[i] + t * (ga[i + 1] - ga[i]), gb[j]])
    return np.array([ga[i], gb[j] + t * (gb[j + 1] - gb[j])])


def _refine_edge(g: Callable[[FloatArray], float], point: FloatArray, ga: FloatArray, gb: FloatArray,
                 h: float) -> FloatArray | None:
    """Put a seed exactly on the curve: Brent along the grid edge through it (or along
    the other direction), within one cell."""
    for direction in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        try:
            r = _normal_root(g, point, direction, h)
        except _Unassembled:
            r = None
        if r is not None:
            return r
    return None


# ====================================================================== runs
def _chunks(spec: SweepSpec, chunk_points: int) -> list[slice]:
    n0 = len(spec.axes[0].degrees)
    per_row = int(np.prod([len(a.degrees) for a in spec.axes[1:]])) if len(spec.axes) > 1 else 1
    rows = max(1, chunk_points // max(per_row, 1))
    return [slice(s, min(n0, s + rows)) for s in range(0, n0, rows)]


def compute_chunk(mech: Mechanism, spec: SweepSpec, poser: Poser, rows: slice) -> tuple[dict[str, Any], FloatArray]:
    """Poses and analysis of one chunk of rows of the grid.

    Returns
    -------
    dict of ndarray
        The grid variables of these rows, and ``W``, ``f_II`` (see :func:`analyze_poses`).
    axes : ndarray, shape (rows, ..., J, 3)
    """
    vec = _input_vectors(mech, spec, rows)
    axes, _ = poser.poses(vec)
    out = analyze_poses(mech, axes, spec.tol, signed=True)
    out["branch"] = np.where(out["assembled"], poser.branch, -1).astype(np.int32)
    return out, axes


def run(
    mech: Mechanism,
    spec: SweepSpec,
    out: str | os.PathLike[str] | None = None,
    *,
    resume: bool = False,
    chunk_points: int = 65536,
    progress: Callable[[str, int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    curves: bool = True,
    curve_step: float = 0.02,
) -> Any:
    """Compute a sweep (one swept input) or a map (two) and write it to NetCDF.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    out : path, optional
        The NetCDF file. Written after every `checkpoint_seconds` and at the end,
        atomically; after an interruption (KeyboardInterrupt or any exception) the rows
        computed so far are written (``computed`` true there, attribute ``complete`` 0)
        before the exception propagates.
    resume : bool
        Continue the file `out`: keep its computed rows, compute the rest, then locate
        the singular poses and trace the curves. The file must come from the same
        mechanism and arguments.
    chunk_points : int
        Samples per chunk (rows of the first swept input).
    progress : callable (stage, done, total), optional
        Stages ``"poses"`` (chunks), ``"locate"``, ``"curves"``. May raise to interrupt.
    curves : bool
        Trace the curves of a map.
    curve_step : float
        Largest continuation step, as a fraction of the map's larger side.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        For bad arguments; ResumeError where `out` was made by another sweep.
    """
    _check_spec(mech, spec)
    poser = Poser(mech, spec.branch)
    ds = None
    if resume:
        if out is None or not os.path.exists(out):
            raise InputError(f"--resume: no file {os.fspath(out) if out else ''!r} to resume")
        ds = open_dataset(out)
        if ds.attrs.get("spec") != spec.as_json(mech):
            raise ResumeError(f"--resume: {os.fspath(out)} was made with another mechanism or other arguments; "
                              "give the same ones, or drop --resume")
    if ds is None:
        ds = empty_dataset(mech, spec, poser)
    chunks = _chunks(spec, chunk_points)
    dims = tuple(a.name for a in spec.axes)
    last_write = time.monotonic()
    grid_axes: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}
    try:
        for k, rows in enumerate(chunks):
            if bool(ds["computed"][rows].all()):
                if progress is not None:
                    progress("poses", k + 1, len(chunks))
                continue
            values, axes = compute_chunk(mech, spec, poser, rows)
            grid_axes[k] = (axes, values.pop("W"), values.pop("f_II"))
            for name, value in values.items():
                if name in ds:
                    ds[name][{dims[0]: rows}] = value
            ds["computed"][{dims[0]: rows}] = True
            if out is not None and time.monotonic() - last_write >= checkpoint_seconds:
                write_dataset(ds, out)
                last_write = time.monotonic()
            if progress is not None:
                progress("poses", k + 1, len(chunks))
        if len(spec.axes) == 1 or curves:
            all_axes, all_w, all_f2 = _all_axes(mech, spec, poser, chunks, grid_axes)
        else:  # a map without curves needs no poses any more
            all_axes = all_w = all_f2 = None  # type: ignore[assignment]
        grid_axes.clear()
        ds = _finish(mech, spec, poser, ds, all_axes, progress, curves, curve_step, all_w, all_f2)
    except BaseException:
        if out is not None:
            ds.attrs["complete"] = 0
            write_dataset(ds, out)
        raise
    if out is not None:
        write_dataset(ds, out)
    return ds


def _all_axes(mech: Mechanism, spec: SweepSpec, poser: Poser, chunks: list[slice],
              have: dict[int, tuple[FloatArray, FloatArray, FloatArray]]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Poses, W and f_II of the whole grid (chunks computed in an earlier run: again)."""
    shape = tuple(len(a.degrees) for a in spec.axes)
    n_j, n_in = len(mech.joints), len(mech.inputs)
    axes = np.empty((*shape, n_j, 3))
    w = np.empty((*shape, 3, n_in))
    f2 = np.empty(shape)
    for k, rows in enumerate(chunks):
        if k in have:
            part = have.pop(k)
        else:
            values, ax = compute_chunk(mech, spec, poser, rows)
            part = (ax, values["W"], values["f_II"])
        axes[rows], w[rows], f2[rows] = part
    return axes, w, f2


def _finish(mech: Mechanism, spec: SweepSpec, poser: Poser, ds: Any, axes: FloatArray,
            progress: Callable[[str, int, int], None] | None, curves: bool, curve_step: float,
            w: FloatArray | None = None, f2: FloatArray | None = None) -> Any:
    found: list[SingularPose] = []
    traced: list[tuple[str, FloatArray]] = []
    if len(spec.axes) == 1:
        a = spec.axes[0]
        base = _input_vectors(mech, spec)[0].copy()
        found = locate_1d(mech, poser, base, mech.inputs.index(a.name), a.radians, axes, spec.tol, w, f2)
        if progress is not None:
            progress("locate", 1, 1)
    elif curves:
        traced = trace_curves(mech, poser, spec, axes, spec.tol, curve_step,
                              None if progress is None else (lambda d, t: progress("curves", d, t)), w, f2)
    old = [v for v in ds.data_vars if str(v).startswith(("singular_", "curve_"))]
    ds = ds.drop_vars(old).assign(_singular_vars(mech, found)).assign(_curve_vars(spec, traced))
    ds.attrs["complete"] = 1
    ds.attrs["curve_method"] = "continuation" if poser.closed else "grid edges"
    ds.attrs["locate_xtol_rad"] = LOCATE_XTOL
    return ds


# ====================================================================== summary
def summarize(ds: Any) -> dict[str, Any]:
    """Counts and extremes of a sweep or map Dataset, for the summary table.

    Returns
    -------
    dict
        ``samples``, ``computed``, ``assembled``, per type name the number of samples,
        ``ratio_min``/``ratio_max``, per measure its minimum, ``singular`` (list of
        dicts of the located poses), ``curves`` (number per type), ``complete``.
    """
    t = ds["type"].values
    comp = ds["computed"].values
    out: dict[str, Any] = {
        "samples": int(t.size),
        "computed": int(comp.sum()),
        "assembled": int(ds["assembled"].values.sum()),
        "complete": bool(int(ds.attrs.get("complete", 0))),
    }
    for code, name in enumerate(TYPE_NAMES):
        out[f"type_{name}"] = int(np.sum(t == code))
    r = ds["ratio"].values
    out["ratio_min"] = float(np.nanmin(r)) if np.isfinite(r).any() else None
    out["ratio_max"] = float(np.nanmax(r)) if np.isfinite(r).any() else None
    for v in ds.data_vars:
        if str(v).startswith("measure_"):
            m = ds[v].values
            out[str(v)] = float(np.nanmin(m)) if np.isfinite(m).any() else None
    inputs = str(ds.attrs.get("inputs", "")).split(",")
    sing = []
    n_sing = ds.sizes.get("singular", 0)
    for k in range(n_sing):
        sing.append({
            **{n: float(ds[f"singular_{n}"].values[k]) for n in inputs if f"singular_{n}" in ds},
            "type": str(ds["singular_type"].values[k]),
            "conditions": str(ds["singular_conditions"].values[k]),
        })
    out["singular"] = sing
    ids = ds["curve_id"].values if "curve_id" in ds else np.zeros(0)
    kinds = ds["curve_type"].values if "curve_type" in ds else np.zeros(0)
    curves: dict[str, int] = {}
    for cid in np.unique(ids):
        kind = str(kinds[ids == cid][0])
        curves[kind] = curves.get(kind, 0) + 1
    out["curves"] = curves
    return out


def spec_from_ranges(ranges: Mapping[str, tuple[float, float, float]], held: Mapping[str, float] | None = None,
                     tol: float = TOL, branch: int | None = None) -> SweepSpec:
    """A SweepSpec from ``{name: (start, stop, step)}`` in degrees (``held`` degrees)."""
    return SweepSpec(tuple(Axis(n, *map(float, r)) for n, r in ranges.items()),
                     {k: float(v) for k, v in (held or {}).items()}, float(tol), branch)


__all__ = [
    "Axis",
    "Poser",
    "ResumeError",
    "SingularPose",
    "SweepSpec",
    "analyze_poses",
    "compute_chunk",
    "empty_dataset",
    "is_square",
    "locate_1d",
    "measure_names",
    "open_dataset",
    "output_velocities",
    "run",
    "signed_measures",
    "spec_from_ranges",
    "submotions",
    "summarize",
    "trace_curve",
    "trace_curves",
    "type_i_crossing",
    "type_ii_measure",
    "write_dataset",
]
