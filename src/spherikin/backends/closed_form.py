"""The compiled closed form: the poses of one dyad assembly mode over a batch of inputs.

The same formulas and branch labels as :func:`spherikin.position.closed_form_modes`, run
in compiled loops (numba) with no temporaries; the plan is the
:class:`~spherikin.position.DyadPlan` of the mechanism. A batch runs in contiguous blocks
over the threads, each block :data:`LANES` poses at a time with one pose per SIMD lane
(:func:`_closed_form_lanes`); :func:`_closed_form_block` is the same arithmetic pose by
pose (one pose: no scratch of lanes). Both give the same bits, so a batch's poses do not
depend on how it is cut.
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


#: Poses per lane block of :func:`_closed_form_lanes` (the innermost loops, vectorised).
LANES = 64


@njit
def _closed_form_lanes(lo: int, hi: int, vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any,
                       dyads: Any, signs: Any, carrier: Any, n_bodies: int, out: Any,
                       disc_out: Any) -> None:  # pragma: no cover
    """Poses lo to hi of the dyad closed form, :data:`LANES` at a time, one pose per SIMD
    lane (structure of arrays: the last index of the scratch is the lane).

    The arithmetic of each pose is that of :func:`_closed_form_block`, in the same order
    (the same bits); only the loops are turned inside out.
    """
    n_links = body.shape[0]
    n_j = axes0.shape[0]
    n_inner = inner.shape[0]
    n_dyads = dyads.shape[0]
    L = LANES
    rel = np.empty((n_links, 9, L))
    rb = np.empty((n_bodies, 9, L))
    for l_ in range(n_links):
        for i in range(9):
            for e in range(L):
                rel[l_, i, e] = 1.0 if i % 4 == 0 else 0.0
    for b in range(n_bodies):
        for i in range(9):
            for e in range(L):
                rb[b, i, e] = (1.0 if i % 4 == 0 else 0.0) if b == 0 else np.nan
    cs = np.empty((2, L))
    dd = np.empty((max(n_dyads, 1), L))
    res = np.empty((n_j, 3, L))
    sc = np.empty((19, L))
    for start in range(lo, hi, L):
        nl = min(L, hi - start)
        for t in range(n_inner):
            jt, parent, child, k = inner[t, 0], inner[t, 1], inner[t, 2], inner[t, 3]
            a0, a1, a2 = axes0[jt, 0], axes0[jt, 1], axes0[jt, 2]
            sg = inner_sign[t]
            for e in range(nl):
                angle = sg * vec[start + e, k]
                cs[0, e] = math.cos(angle)
                cs[1, e] = math.sin(angle)
            rp = rel[parent]
            rc = rel[child]
            for e in range(nl):
                c, s = cs[0, e], cs[1, e]
                tt = 1.0 - c
                l00 = c + tt * a0 * a0
                l01 = tt * a0 * a1 - s * a2
                l02 = tt * a0 * a2 + s * a1
                l10 = tt * a1 * a0 + s * a2
                l11 = c + tt * a1 * a1
                l12 = tt * a1 * a2 - s * a0
                l20 = tt * a2 * a0 - s * a1
                l21 = tt * a2 * a1 + s * a0
                l22 = c + tt * a2 * a2
                for i in range(3):
                    r0, r1, r2 = rp[3 * i, e], rp[3 * i + 1, e], rp[3 * i + 2, e]
                    rc[3 * i, e] = r0 * l00 + r1 * l10 + r2 * l20
                    rc[3 * i + 1, e] = r0 * l01 + r1 * l11 + r2 * l21
                    rc[3 * i + 2, e] = r0 * l02 + r1 * l12 + r2 * l22
        for d in range(n_dyads):
            jp, jm, jq, bx, by = dyads[d, 0], dyads[d, 1], dyads[d, 2], dyads[d, 3], dyads[d, 4]
            kp, kq = dyads[d, 5], dyads[d, 6]
            ap0, ap1, ap2 = axes0[jp, 0], axes0[jp, 1], axes0[jp, 2]
            am0, am1, am2 = axes0[jm, 0], axes0[jm, 1], axes0[jm, 2]
            aq0, aq1, aq2 = axes0[jq, 0], axes0[jq, 1], axes0[jq, 2]
            sgn = signs[d]
            r_kp, r_kq, b_kp, b_kq = rel[kp], rel[kq], rb[body[kp]], rb[body[kq]]
            r_px, r_mx, r_qy, r_my = rel[dyads[d, 7]], rel[dyads[d, 8]], rel[dyads[d, 9]], rel[dyads[d, 10]]
            for e in range(nl):
                # p = rb[body kp] rel[kp] a_p, q likewise
                v0 = r_kp[0, e] * ap0 + r_kp[1, e] * ap1 + r_kp[2, e] * ap2
                v1 = r_kp[3, e] * ap0 + r_kp[4, e] * ap1 + r_kp[5, e] * ap2
                v2 = r_kp[6, e] * ap0 + r_kp[7, e] * ap1 + r_kp[8, e] * ap2
                p0 = b_kp[0, e] * v0 + b_kp[1, e] * v1 + b_kp[2, e] * v2
                p1 = b_kp[3, e] * v0 + b_kp[4, e] * v1 + b_kp[5, e] * v2
                p2 = b_kp[6, e] * v0 + b_kp[7, e] * v1 + b_kp[8, e] * v2
                v0 = r_kq[0, e] * aq0 + r_kq[1, e] * aq1 + r_kq[2, e] * aq2
                v1 = r_kq[3, e] * aq0 + r_kq[4, e] * aq1 + r_kq[5, e] * aq2
                v2 = r_kq[6, e] * aq0 + r_kq[7, e] * aq1 + r_kq[8, e] * aq2
                q0 = b_kq[0, e] * v0 + b_kq[1, e] * v1 + b_kq[2, e] * v2
                q1 = b_kq[3, e] * v0 + b_kq[4, e] * v1 + b_kq[5, e] * v2
                q2 = b_kq[6, e] * v0 + b_kq[7, e] * v1 + b_kq[8, e] * v2
                px0 = r_px[0, e] * ap0 + r_px[1, e] * ap1 + r_px[2, e] * ap2
                px1 = r_px[3, e] * ap0 + r_px[4, e] * ap1 + r_px[5, e] * ap2
                px2 = r_px[6, e] * ap0 + r_px[7, e] * ap1 + r_px[8, e] * ap2
                mx0 = r_mx[0, e] * am0 + r_mx[1, e] * am1 + r_mx[2, e] * am2
                mx1 = r_mx[3, e] * am0 + r_mx[4, e] * am1 + r_mx[5, e] * am2
                mx2 = r_mx[6, e] * am0 + r_mx[7, e] * am1 + r_mx[8, e] * am2
                qy0 = r_qy[0, e] * aq0 + r_qy[1, e] * aq1 + r_qy[2, e] * aq2
                qy1 = r_qy[3, e] * aq0 + r_qy[4, e] * aq1 + r_qy[5, e] * aq2
                qy2 = r_qy[6, e] * aq0 + r_qy[7, e] * aq1 + r_qy[8, e] * aq2
                my0 = r_my[0, e] * am0 + r_my[1, e] * am1 + r_my[2, e] * am2
                my1 = r_my[3, e] * am0 + r_my[4, e] * am1 + r_my[5, e] * am2
                my2 = r_my[6, e] * am0 + r_my[7, e] * am1 + r_my[8, e] * am2
                cp = px0 * mx0 + px1 * mx1 + px2 * mx2
                cq = qy0 * my0 + qy1 * my1 + qy2 * my2
                g = p0 * q0 + p1 * q1 + p2 * q2
                den = 1.0 - g * g
                aa = (cp - cq * g) / den
                bb = (cq - cp * g) / den
                disc = 1.0 - aa * aa - bb * bb - 2.0 * aa * bb * g
                sc[18, e] = disc if den > 1e-14 else np.nan
                c = sgn * math.sqrt(max(disc, 0.0) / den)
                x0 = p1 * q2 - p2 * q1
                x1 = p2 * q0 - p0 * q2
                x2 = p0 * q1 - p1 * q0
                m0 = aa * p0 + bb * q0 + c * x0
                m1 = aa * p1 + bb * q1 + c * x1
                m2 = aa * p2 + bb * q2 + c * x2
                nm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
                nm = nm if (disc >= -1e-12) and (den > 1e-14) else np.nan
                m0, m1, m2 = m0 / nm, m1 / nm, m2 / nm
                _rb_lane(p0, p1, p2, m0, m1, m2, px0, px1, px2, mx0, mx1, mx2, sc, 0, e)
                _rb_lane(q0, q1, q2, m0, m1, m2, qy0, qy1, qy2, my0, my1, my2, sc, 9, e)
            # written apart from what the loop reads, so that it vectorises
            o_x, o_y, dk = rb[bx], rb[by], dd[d]
            for i in range(9):
                for e in range(nl):
                    o_x[i, e] = sc[i, e]
                    o_y[i, e] = sc[9 + i, e]
            for e in range(nl):
                dk[e] = sc[18, e]
        for j in range(n_j):
            lk = carrier[j]
            r_l, b_l = rel[lk], rb[body[lk]]
            a0, a1, a2 = axes0[j, 0], axes0[j, 1], axes0[j, 2]
            rj = res[j]
            for e in range(nl):
                v0 = r_l[0, e] * a0 + r_l[1, e] * a1 + r_l[2, e] * a2
                v1 = r_l[3, e] * a0 + r_l[4, e] * a1 + r_l[5, e] * a2
                v2 = r_l[6, e] * a0 + r_l[7, e] * a1 + r_l[8, e] * a2
                rj[0, e] = b_l[0, e] * v0 + b_l[1, e] * v1 + b_l[2, e] * v2
                rj[1, e] = b_l[3, e] * v0 + b_l[4, e] * v1 + b_l[5, e] * v2
                rj[2, e] = b_l[6, e] * v0 + b_l[7, e] * v1 + b_l[8, e] * v2
        for e in range(nl):
            bad = False
            for j in range(n_j):
                bad = bad | (not (np.isfinite(res[j, 0, e]) and np.isfinite(res[j, 1, e])
                                  and np.isfinite(res[j, 2, e])))
            for j in range(n_j):
                for i in range(3):
                    out[start + e, j, i] = np.nan if bad else res[j, i, e]
            for d in range(n_dyads):
                disc_out[start + e, d] = dd[d, e]


@njit(inline="always")
def _rb_lane(p0: float, p1: float, p2: float, m0: float, m1: float, m2: float, s0: float, s1: float, s2: float,
             t0: float, t1: float, t2: float, o: Any, r: int, e: int) -> None:  # pragma: no cover
    """o[r:r + 9, e] = _frame(p, m) _frame(s, t)^T, row-major (a body's orientation)."""
    d = m0 * p0 + m1 * p1 + m2 * p2
    e0, e1, e2 = m0 - d * p0, m1 - d * p1, m2 - d * p2
    n = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    e0, e1, e2 = e0 / n, e1 / n, e2 / n
    c0, c1, c2 = p1 * e2 - p2 * e1, p2 * e0 - p0 * e2, p0 * e1 - p1 * e0
    d = t0 * s0 + t1 * s1 + t2 * s2
    f0, f1, f2 = t0 - d * s0, t1 - d * s1, t2 - d * s2
    n = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    f0, f1, f2 = f0 / n, f1 / n, f2 / n
    g0, g1, g2 = s1 * f2 - s2 * f1, s2 * f0 - s0 * f2, s0 * f1 - s1 * f0
    # rows of the first frame: (p_i, e_i, c_i); of the second: (s_j, f_j, g_j)
    o[r + 0, e] = p0 * s0 + e0 * f0 + c0 * g0
    o[r + 1, e] = p0 * s1 + e0 * f1 + c0 * g1
    o[r + 2, e] = p0 * s2 + e0 * f2 + c0 * g2
    o[r + 3, e] = p1 * s0 + e1 * f0 + c1 * g0
    o[r + 4, e] = p1 * s1 + e1 * f1 + c1 * g1
    o[r + 5, e] = p1 * s2 + e1 * f2 + c1 * g2
    o[r + 6, e] = p2 * s0 + e2 * f0 + c2 * g0
    o[r + 7, e] = p2 * s1 + e2 * f1 + c2 * g1
    o[r + 8, e] = p2 * s2 + e2 * f2 + c2 * g2


#: Poses per block of the parallel closed form (contiguous, so threads write apart).
BLOCK_POSES = 2048


@njit(parallel=True)
def _closed_form_kernel(vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any, dyads: Any,
                        signs: Any, carrier: Any, n_bodies: int, out: Any, disc_out: Any) -> None:  # pragma: no cover
    """All poses, in contiguous blocks over the threads."""
    n = vec.shape[0]
    n_blocks = max(1, min(256, n // BLOCK_POSES))
    for blk in prange(n_blocks):
        _closed_form_lanes((n * blk) // n_blocks, (n * (blk + 1)) // n_blocks, vec, axes0, body, inner, inner_sign,
                           dyads, signs, carrier, n_bodies, out, disc_out)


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
                _closed_form_lanes(0, flat.shape[0], *args)
            else:
                _closed_form_kernel(*args)
    return out.reshape(*batch, n_j, 3), disc.reshape(*batch, len(dyads))


