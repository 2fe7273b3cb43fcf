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


@njit
def _closed_form_block(blk: int, n_blocks: int, vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any,
                       dyads: Any, signs: Any, carrier: Any, n_bodies: int, out: Any,
                       disc_out: Any) -> None:  # pragma: no cover
    """Poses blk, blk + n_blocks, ... of the dyad closed form (serial)."""
    n = vec.shape[0]
    n_links = body.shape[0]
    n_j = axes0.shape[0]
    rel = np.empty((n_links, 3, 3))
    rb = np.empty((n_bodies, 3, 3))
    local = np.empty((3, 3))
    tmp = np.empty((3, 3))
    f1 = np.empty((3, 3))
    f2 = np.empty((3, 3))
    p = np.empty(3)
    q = np.empty(3)
    px = np.empty(3)
    mx = np.empty(3)
    qy = np.empty(3)
    my = np.empty(3)
    v1 = np.empty(3)
    mm = np.empty(3)
    for e in range(blk, n, n_blocks):
        for l_ in range(n_links):
            for i in range(3):
                for j in range(3):
                    rel[l_, i, j] = 1.0 if i == j else 0.0
        for t in range(inner.shape[0]):
            jt, parent, child, k = inner[t, 0], inner[t, 1], inner[t, 2], inner[t, 3]
            _rodrigues(axes0[jt, 0], axes0[jt, 1], axes0[jt, 2], inner_sign[t] * vec[e, k], local)
            for i in range(3):
                for j in range(3):
                    tmp[i, j] = rel[parent, i, 0] * local[0, j] + rel[parent, i, 1] * local[1, j] \
                        + rel[parent, i, 2] * local[2, j]
            rel[child] = tmp
        for b in range(n_bodies):
            for i in range(3):
                for j in range(3):
                    rb[b, i, j] = (1.0 if i == j else 0.0) if b == 0 else np.nan
        for d in range(dyads.shape[0]):
            jp, jm, jq, bx, by, kp, kq, spx, smx, sqy, smy = dyads[d]
            # p = rb[body kp] rel[kp] a_p, q likewise
            _matvec(rel[kp], axes0[jp], v1)
            _matvec(rb[body[kp]], v1, p)
            _matvec(rel[kq], axes0[jq], v1)
            _matvec(rb[body[kq]], v1, q)
            _matvec(rel[spx], axes0[jp], px)
            _matvec(rel[smx], axes0[jm], mx)
            _matvec(rel[sqy], axes0[jq], qy)
            _matvec(rel[smy], axes0[jm], my)
            cp = px[0] * mx[0] + px[1] * mx[1] + px[2] * mx[2]
            cq = qy[0] * my[0] + qy[1] * my[1] + qy[2] * my[2]
            g = p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
            den = 1.0 - g * g
            aa = (cp - cq * g) / den
            bb = (cq - cp * g) / den
            disc = 1.0 - aa * aa - bb * bb - 2.0 * aa * bb * g
            disc_out[e, d] = disc if den > 1e-14 else np.nan
            c = signs[d] * math.sqrt(max(disc, 0.0) / den)
            x0 = p[1] * q[2] - p[2] * q[1]
            x1 = p[2] * q[0] - p[0] * q[2]
            x2 = p[0] * q[1] - p[1] * q[0]
            m0 = aa * p[0] + bb * q[0] + c * x0
            m1 = aa * p[1] + bb * q[1] + c * x1
            m2 = aa * p[2] + bb * q[2] + c * x2
            nm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
            if not (disc >= -1e-12) or not (den > 1e-14):
                nm = np.nan
            mm[0], mm[1], mm[2] = m0 / nm, m1 / nm, m2 / nm
            _frame(p, mm, f1)
            _frame(px, mx, f2)
            for i in range(3):
                for j in range(3):
                    rb[bx, i, j] = f1[i, 0] * f2[j, 0] + f1[i, 1] * f2[j, 1] + f1[i, 2] * f2[j, 2]
            _frame(q, mm, f1)
            _frame(qy, my, f2)
            for i in range(3):
                for j in range(3):
                    rb[by, i, j] = f1[i, 0] * f2[j, 0] + f1[i, 1] * f2[j, 1] + f1[i, 2] * f2[j, 2]
        bad = False
        for j in range(n_j):
            lk = carrier[j]
            bk = body[lk]
            _matvec(rel[lk], axes0[j], v1)
            _matvec(rb[bk], v1, p)
            for i in range(3):
                out[e, j, i] = p[i]
                if not np.isfinite(p[i]):
                    bad = True
        if bad:
            for j in range(n_j):
                for i in range(3):
                    out[e, j, i] = np.nan


@njit(parallel=True)
def _closed_form_kernel(vec: Any, axes0: Any, body: Any, inner: Any, inner_sign: Any, dyads: Any,
                        signs: Any, carrier: Any, n_bodies: int, out: Any, disc_out: Any) -> None:  # pragma: no cover
    """All poses, in interleaved blocks over the threads."""
    n_blocks = min(vec.shape[0], 64)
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


