"""One pose from its inputs, compiled: the closed form where a single dyad's path is proved.

:func:`spherikin.analysis.analyze` with inputs needs the pose that
:func:`spherikin.position.solve_inputs` gives: the continuation from the file's pose along
the straight input path, stopped by a dead centre, and for a closed-form mechanism the
closed form on the branch it reached. For a single RRR dyad (the four-bar, the
slider-crank, the 5R driven at the frame) :func:`spherikin.position.solve_inputs_batch`
decides that path exactly (``position.batch._fast_reachability``: the dyad's arc |p q|
sampled with a Lipschitz bound stays inside [|alpha_1 - alpha_2|, alpha_1 + alpha_2]),
and the pose is then the closed form with the file's dyad signs. :func:`solve` is that
decision and that closed form for one pose, in compiled code
(:func:`spherikin.backends.closed_form.closed_form_poses`), with the closure check of
:func:`~spherikin.position.chain.closure_of_axes`. Where it does not prove the path
inside (a dead centre on it, or a margin within 1e-7 rad), or for any other mechanism or
input, it returns None and the caller runs :func:`~spherikin.position.solve_inputs`,
which also gives the errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..position.batch import _FAST_SAMPLE_ARC, fast_dyad_data
from ..position.continuation import DEFAULT_TOL
from .closed_form import _closed_form_block, _dyad_tables, mode_signs
from .jit import HAVE_NUMBA, njit

FloatArray = NDArray[np.float64]

__all__ = ["solve"]


@njit
def _reach(coeff: Any, ap: float, aq: float, lo: float, hi: float, fine: float) -> int:  # pragma: no cover
    """position.batch._fast_reachability of one target: 1 the straight path from the file's
    pose stays inside the dyad's range (reached), -1 it leaves it (blocked), 0 undecided."""
    speed = abs(ap) + abs(aq)
    n = 9
    status = 0
    while n <= 4097:
        step = 1.0 / (n - 1)
        bound = speed / (n - 1) * (1 + 1e-9) + 1e-7
        blocked = False
        inside = True
        prev = 0.0
        for k in range(n):
            t = 1.0 if k == n - 1 else k * step + 0.0
            thp, thq = t * ap, t * aq
            fp0, fp1, fp2 = 1.0, math.cos(thp), math.sin(thp)
            fq0, fq1, fq2 = 1.0, math.cos(thq), math.sin(thq)
            g = 0.0
            for i in range(3):
                fi = fp0 if i == 0 else (fp1 if i == 1 else fp2)
                g += coeff[i, 0] * fi * fq0
                g += coeff[i, 1] * fi * fq1
                g += coeff[i, 2] * fi * fq2
            arc = math.acos(min(max(g, -1.0), 1.0))
            margin = min(arc - lo, hi - arc)
            if margin < -1e-7:
                blocked = True
            if not margin > 1e-7 or (k > 0 and not margin + prev > bound):
                inside = False
            prev = margin
        status = 1 if inside else (-1 if blocked else 0)
        if status != 0 or not speed / (n - 1) > fine:
            break
        n = 4 * (n - 1) + 1
    return status


@njit
def _closure(axes: Any, axes0: Any, joints: Any, counts: Any) -> float:  # pragma: no cover
    """position.chain.closure_of_axes: the largest change of the arcs between the axes each
    link carries (and of the handedness of its first three)."""
    worst = 0.0
    for link in range(joints.shape[0]):
        c = counts[link]
        for u in range(c):
            for w in range(c):
                ju, jw = joints[link, u], joints[link, w]
                g1 = axes[ju, 0] * axes[jw, 0] + axes[ju, 1] * axes[jw, 1] + axes[ju, 2] * axes[jw, 2]
                g0 = axes0[ju, 0] * axes0[jw, 0] + axes0[ju, 1] * axes0[jw, 1] + axes0[ju, 2] * axes0[jw, 2]
                worst = max(worst, abs(g1 - g0))
        if c >= 3:
            worst = max(worst, abs(_det3(axes, joints[link]) - _det3(axes0, joints[link])))
    return worst


@njit(inline="always")
def _det3(a: Any, idx: Any) -> float:
    p, q, r = a[idx[0]], a[idx[1]], a[idx[2]]
    return p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) + p[2] * (q[0] * r[1] - q[1] * r[0])


@njit
def _solve_kernel(coeff: Any, ap: float, aq: float, lo: float, hi: float, fine: float, vec: Any, axes0: Any,
                  body: Any, inner: Any, inner_sign: Any, dyads: Any, signs: Any, carrier: Any, n_bodies: int,
                  joints: Any, counts: Any, tol: float) -> tuple[bool, Any]:  # pragma: no cover
    """_reach, then the closed form of the mode `signs` (backends.closed_form) and its
    closure: (True, axes) where the path is proved and the pose closes within `tol`."""
    out = np.empty((1, axes0.shape[0], 3))
    if _reach(coeff, ap, aq, lo, hi, fine) != 1:
        return False, out[0]
    disc = np.empty((1, dyads.shape[0]))
    _closed_form_block(0, 1, vec, axes0, body, inner, inner_sign, dyads, signs, carrier, n_bodies, out, disc)
    for j in range(axes0.shape[0]):
        for c in range(3):
            if not np.isfinite(out[0, j, c]):
                return False, out[0]
    return _closure(out[0], axes0, joints, counts) <= tol, out[0]


@lru_cache(maxsize=64)
def _tables(mech: Mechanism) -> tuple[Any, ...] | None:
    """The pose-independent data of :func:`solve`; None where it does not apply."""
    fast = fast_dyad_data(mech)
    signs = mode_signs(mech)
    if fast is None or signs is None:
        return None
    (vp, kp), (vq, kq), lo, hi, file = fast
    jl = mech.topology.joint_links
    carried = [[j for j in range(len(mech.joints)) if link in (jl[j, 0], jl[j, 1])] for link in range(len(mech.links))]
    carried = [c if len(c) >= 2 else [] for c in carried]
    width = max([len(c) for c in carried] + [1])
    joints = np.zeros((len(carried), width), dtype=np.int64)
    for k, c in enumerate(carried):
        joints[k, :len(c)] = c
    counts = np.array([len(c) for c in carried], dtype=np.int64)
    body, inner, inner_sign, dyads, carrier, n_bodies = _dyad_tables(mech)
    mode = np.array(signs[signs.index(file)], dtype=float)
    return (np.ascontiguousarray(vp @ vq.T), kp, kq, float(lo), float(hi), np.ascontiguousarray(mech.axes),
            (body, inner, inner_sign, dyads, mode, carrier, n_bodies), joints, counts)


def _input_vector(mech: Mechanism, values: Any) -> list[float] | None:
    """The inputs (radians, in the mechanism's order) where every name is an input and every
    value a finite number; None otherwise (the solver's validation then speaks)."""
    if not isinstance(values, Mapping):
        return None
    for name, v in values.items():
        if name not in mech.inputs or not isinstance(v, (int, float)) or not math.isfinite(v):
            return None
    return [float(values.get(name, 0.0)) for name in mech.inputs]


def solve(mech: Mechanism, values: Mapping[str, float]) -> FloatArray | None:
    """The pose of :func:`spherikin.position.solve_inputs` where a single dyad's straight path
    is proved inside its range; None where it is not (or the mechanism is no single dyad,
    or numba is missing): the caller then runs the continuation.

    Returns
    -------
    ndarray, shape (J, 3) or None
    """
    if not HAVE_NUMBA:
        return None
    tables = _tables(mech)
    vec = _input_vector(mech, values)
    if tables is None or vec is None:
        return None
    coeff, kp, kq, lo, hi, axes0, closed, joints, counts = tables
    target = np.array([vec])
    if len(vec) > 1:  # the continuation's end point v0 + length * direction (solve_from)
        length = float(np.linalg.norm(target[0]))
        if length > 0:
            target[0] = np.zeros(len(vec)) + length * (target[0] / length)
    ap = float(target[0, kp]) if kp is not None else 0.0
    aq = float(target[0, kq]) if kq is not None else 0.0
    ok, axes = _solve_kernel(coeff, ap, aq, lo, hi, _FAST_SAMPLE_ARC / 16, target, axes0, *closed, joints, counts,
                             DEFAULT_TOL)
    return axes if ok else None
