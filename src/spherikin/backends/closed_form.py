"""The compiled closed form: the poses of one dyad assembly mode over a batch of inputs.

The same formulas and branch labels as :func:`spherikin.position.closed_form_modes`, run
pose by pose in compiled loops (numba) with no temporaries; the plan is the
:class:`~spherikin.position.DyadPlan` of the mechanism.
"""

from __future__ import annotations

import math
from functools import lru_cache
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..position import closed_form_modes, dyad_plan
from .jit import SERIAL_BELOW, njit, prange

FloatArray = NDArray[np.float64]

def mode_signs(mech: Mechanism) -> tuple[tuple[float, ...], ...] | None:
    """The sign patterns of the closed-form modes, in the order of ``closed_form_modes``.

    Returns
    -------
    tuple of tuple of float, or None
        None where the mechanism has no dyad plan.
    """
    plan = dyad_plan(mech)
    if plan is None:
        return None
    return tuple(product((1.0, -1.0), repeat=len(plan.dyads)))


def file_mode(mech: Mechanism) -> int | None:
    """Index of the closed-form mode of the file's pose (None: no plan, or at a fold)."""
    modes = closed_form_modes(mech, {mech.inputs[0]: 0.0}) if mech.inputs else None
    return None if modes is None else modes.file_mode


@lru_cache(maxsize=64)
def _dyad_tables(mech: Mechanism) -> tuple[Any, ...]:
    """Index tables of the dyad plan for the compiled closed form (cached)."""
    plan = dyad_plan(mech)
    assert plan is not None
    jl = mech.topology.joint_links
    body = np.array(plan.body_of_link, dtype=np.int64)
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    inner = np.array([[j, parent, child, pos[j]] for j, parent, child, _s in plan.inner], dtype=np.int64).reshape(-1, 4)
    inner_sign = np.array([s for *_r, s in plan.inner], dtype=float)

    def side(j: int, b: int) -> int:
        return int(jl[j, 0]) if body[int(jl[j, 0])] == b else int(jl[j, 1])

    def other(j: int, b: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == b else int(jl[j, 0])

    rows = []
    for d in plan.dyads:
        kp, kq = other(d.p, d.x), other(d.q, d.y)
        rows.append([d.p, d.m, d.q, d.x, d.y, kp, kq, side(d.p, d.x), side(d.m, d.x), side(d.q, d.y),
                     side(d.m, d.y)])
    dyads = np.array(rows, dtype=np.int64).reshape(-1, 11)
    carrier = np.ascontiguousarray(mech.topology.carrier, dtype=np.int64)
    return (body, inner, inner_sign, dyads, carrier, len(plan.roots))


@njit(inline="always")
def _rodrigues(a0: float, a1: float, a2: float, angle: float, out: Any) -> None:
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    out[0, 0] = c + t * a0 * a0
    out[0, 1] = t * a0 * a1 - s * a2
    out[0, 2] = t * a0 * a2 + s * a1
    out[1, 0] = t * a1 * a0 + s * a2
    out[1, 1] = c + t * a1 * a1
    out[1, 2] = t * a1 * a2 - s * a0
    out[2, 0] = t * a2 * a0 - s * a1
    out[2, 1] = t * a2 * a1 + s * a0
    out[2, 2] = c + t * a2 * a2


@njit(inline="always")
def _matvec(r: Any, v: Any, out: Any) -> None:
    for i in range(3):
        out[i] = r[i, 0] * v[0] + r[i, 1] * v[1] + r[i, 2] * v[2]


@njit(inline="always")
def _frame(p: Any, m: Any, out: Any) -> None:
    """Columns p, unit(m - (m.p) p), p x that (position._frame_of)."""
    d = m[0] * p[0] + m[1] * p[1] + m[2] * p[2]
    e0, e1, e2 = m[0] - d * p[0], m[1] - d * p[1], m[2] - d * p[2]
    n = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    e0, e1, e2 = e0 / n, e1 / n, e2 / n
    out[0, 0], out[1, 0], out[2, 0] = p[0], p[1], p[2]
    out[0, 1], out[1, 1], out[2, 1] = e0, e1, e2
    out[0, 2] = p[1] * e2 - p[2] * e1
    out[1, 2] = p[2] * e0 - p[0] * e2
    out[2, 2] = p[0] * e1 - p[1] * e0


@njit(inline="always")
def _mv(r: Any, ri: int, v: Any, vi: int, out: Any, oi: int) -> None:
    """out[oi] = r[ri] v[vi] (a 3 x 3 matrix of a stack times a vector of a stack)."""
    for i in range(3):
        out[oi, i] = r[ri, i, 0] * v[vi, 0] + r[ri, i, 1] * v[vi, 1] + r[ri, i, 2] * v[vi, 2]


@njit(inline="always")
def _frame_rows(w: Any, ip: int, im: int, f: Any, k: int) -> None:
    """_frame of the vectors w[ip], w[im] into f[k]."""
    p0, p1, p2 = w[ip, 0], w[ip, 1], w[ip, 2]
    d = w[im, 0] * p0 + w[im, 1] * p1 + w[im, 2] * p2
    e0, e1, e2 = w[im, 0] - d * p0, w[im, 1] - d * p1, w[im, 2] - d * p2
    n = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    e0, e1, e2 = e0 / n, e1 / n, e2 / n
    f[k, 0, 0], f[k, 1, 0], f[k, 2, 0] = p0, p1, p2
    f[k, 0, 1], f[k, 1, 1], f[k, 2, 1] = e0, e1, e2
    f[k, 0, 2] = p1 * e2 - p2 * e1
    f[k, 1, 2] = p2 * e0 - p0 * e2
    f[k, 2, 2] = p0 * e1 - p1 * e0


@njit(inline="always")
def _frame_product(f: Any, rb: Any, b: int) -> None:
    """rb[b] = f[0] f[1]^T."""
    for i in range(3):
        for j in range(3):
            rb[b, i, j] = f[0, i, 0] * f[1, j, 0] + f[0, i, 1] * f[1, j, 1] + f[0, i, 2] * f[1, j, 2]


@njit
def _closed_form_block(blk: int, n_blocks: int, vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any,
                       dyads: Any, signs: Any, carrier: Any, n_bodies: int, out: Any,
                       disc_out: Any) -> None:  # pragma: no cover
    """The poses of block `blk` of `n_blocks` contiguous blocks of the batch (serial).

    The scratch (link and body orientations) is set up once per block: the identity of
    every link, whose children the inner joints' rotations overwrite at every pose, and
    the bodies, each overwritten by the dyad that solves it. No array views are taken in
    the loop over the poses (each would count references).
    """
    n = vec.shape[0]
    lo = (n * blk) // n_blocks
    hi = (n * (blk + 1)) // n_blocks
    n_links = body.shape[0]
    n_j = axes0.shape[0]
    n_inner = inner.shape[0]
    n_dyads = dyads.shape[0]
    rel = np.empty((n_links, 3, 3))
    rb = np.empty((n_bodies, 3, 3))
    for l_ in range(n_links):
        for i in range(3):
            for j in range(3):
                rel[l_, i, j] = 1.0 if i == j else 0.0
    for b in range(n_bodies):
        for i in range(3):
            for j in range(3):
                rb[b, i, j] = (1.0 if i == j else 0.0) if b == 0 else np.nan
    local = np.empty((3, 3))
    f = np.empty((2, 3, 3))
    # rows: 0 scratch, 1 p, 2 q, 3 px, 4 mx, 5 qy, 6 my, 7 m
    w = np.empty((8, 3))
    for e in range(lo, hi):
        for t in range(n_inner):
            jt, parent, child, k = inner[t, 0], inner[t, 1], inner[t, 2], inner[t, 3]
            _rodrigues(axes0[jt, 0], axes0[jt, 1], axes0[jt, 2], inner_sign[t] * vec[e, k], local)
            for i in range(3):
                r0, r1, r2 = rel[parent, i, 0], rel[parent, i, 1], rel[parent, i, 2]
                for j in range(3):
                    rel[child, i, j] = r0 * local[0, j] + r1 * local[1, j] + r2 * local[2, j]
        for d in range(n_dyads):
            jp, jm, jq, bx, by = dyads[d, 0], dyads[d, 1], dyads[d, 2], dyads[d, 3], dyads[d, 4]
            kp, kq = dyads[d, 5], dyads[d, 6]
            # p = rb[body kp] rel[kp] a_p, q likewise
            _mv(rel, kp, axes0, jp, w, 0)
            _mv(rb, body[kp], w, 0, w, 1)
            _mv(rel, kq, axes0, jq, w, 0)
            _mv(rb, body[kq], w, 0, w, 2)
            _mv(rel, dyads[d, 7], axes0, jp, w, 3)
            _mv(rel, dyads[d, 8], axes0, jm, w, 4)
            _mv(rel, dyads[d, 9], axes0, jq, w, 5)
            _mv(rel, dyads[d, 10], axes0, jm, w, 6)
            p0, p1, p2 = w[1, 0], w[1, 1], w[1, 2]
            q0, q1, q2 = w[2, 0], w[2, 1], w[2, 2]
            cp = w[3, 0] * w[4, 0] + w[3, 1] * w[4, 1] + w[3, 2] * w[4, 2]
            cq = w[5, 0] * w[6, 0] + w[5, 1] * w[6, 1] + w[5, 2] * w[6, 2]
            g = p0 * q0 + p1 * q1 + p2 * q2
            den = 1.0 - g * g
            aa = (cp - cq * g) / den
            bb = (cq - cp * g) / den
            disc = 1.0 - aa * aa - bb * bb - 2.0 * aa * bb * g
            disc_out[e, d] = disc if den > 1e-14 else np.nan
            c = signs[d] * math.sqrt(max(disc, 0.0) / den)
            x0 = p1 * q2 - p2 * q1
            x1 = p2 * q0 - p0 * q2
            x2 = p0 * q1 - p1 * q0
            m0 = aa * p0 + bb * q0 + c * x0
            m1 = aa * p1 + bb * q1 + c * x1
            m2 = aa * p2 + bb * q2 + c * x2
            nm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
            if not (disc >= -1e-12) or not (den > 1e-14):
                nm = np.nan
            w[7, 0], w[7, 1], w[7, 2] = m0 / nm, m1 / nm, m2 / nm
            _frame_rows(w, 1, 7, f, 0)
            _frame_rows(w, 3, 4, f, 1)
            _frame_product(f, rb, bx)
            _frame_rows(w, 2, 7, f, 0)
            _frame_rows(w, 5, 6, f, 1)
            _frame_product(f, rb, by)
        bad = False
        for j in range(n_j):
            lk = carrier[j]
            _mv(rel, lk, axes0, j, w, 0)
            _mv(rb, body[lk], w, 0, w, 1)
            x0, x1, x2 = w[1, 0], w[1, 1], w[1, 2]
            out[e, j, 0], out[e, j, 1], out[e, j, 2] = x0, x1, x2
            if not (np.isfinite(x0) and np.isfinite(x1) and np.isfinite(x2)):
                bad = True
        if bad:
            for j in range(n_j):
                for i in range(3):
                    out[e, j, i] = np.nan


#: Poses per block of the parallel closed form (contiguous, so threads write apart).
BLOCK_POSES = 2048


@njit(parallel=True)
def _closed_form_kernel(vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any, dyads: Any,
                        signs: Any, carrier: Any, n_bodies: int, out: Any, disc_out: Any) -> None:  # pragma: no cover
    """All poses, in contiguous blocks over the threads."""
    n_blocks = max(1, min(256, vec.shape[0] // BLOCK_POSES))
    for blk in prange(n_blocks):
        _closed_form_block(blk, n_blocks, vec, axes0, body, inner, inner_sign, dyads, signs, carrier, n_bodies,
                           out, disc_out)


def closed_form_poses(mech: Mechanism, values: FloatArray, mode: int) -> tuple[FloatArray, FloatArray]:
    """Poses of one closed-form assembly mode over a batch of inputs.

    Parameters
    ----------
    mech : Mechanism
        With a dyad plan (:func:`spherikin.position.dyad_plan` is not None).
    values : ndarray, shape (..., n_inputs)
        Input offsets from the file's pose, radians, in the order of ``mech.inputs``.
    mode : int
        Index into :func:`mode_signs`.

    Returns
    -------
    axes : ndarray, shape (..., J, 3)
        NaN where the mode does not assemble.
    discriminants : ndarray, shape (..., n_dyads)
        Of each dyad's circle intersection (negative where it does not close, 0 at its
        fold); NaN where an earlier dyad already failed.

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> mech = load_mechanism("four-bar")
    >>> axes, disc = closed_form_poses(mech, np.zeros((1, 1)), file_mode(mech))
    >>> bool(np.allclose(axes[0], mech.axes))
    True
    """
    signs = mode_signs(mech)
    if signs is None:
        raise ValueError("closed_form_poses needs a mechanism with a dyad plan")
    body, inner, inner_sign, dyads, carrier, n_bodies = _dyad_tables(mech)
    vec = np.asarray(values, dtype=float)
    batch = vec.shape[:-1]
    flat = np.ascontiguousarray(vec.reshape(-1, vec.shape[-1]))
    n_j = len(mech.joints)
    out = np.empty((flat.shape[0], n_j, 3))
    disc = np.empty((flat.shape[0], len(dyads)))
    if flat.shape[0]:
        with np.errstate(invalid="ignore", divide="ignore"):
            args = (flat, np.ascontiguousarray(mech.axes), body, inner, inner_sign, dyads,
                    np.array(signs[mode], dtype=float), carrier, n_bodies, out, disc)
            if flat.shape[0] < SERIAL_BELOW:
                _closed_form_block(0, 1, *args)
            else:
                _closed_form_kernel(*args)
    return out.reshape(*batch, n_j, 3), disc.reshape(*batch, len(dyads))


