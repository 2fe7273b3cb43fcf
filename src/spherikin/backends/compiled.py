"""The compiled executor of the analysis plan: pose by pose, in parallel, no temporaries.

Profile (``benchmarks/profile_kernel.py``): the NumPy kernels of
:mod:`spherikin.backends.reference` spend three quarters of their time in batched
``numpy.linalg.svd`` calls on tiny matrices (four per pose of a four-bar: the null space
of the loop equations and three for the rank truth), whose per-matrix LAPACK overhead
dominates, and the rest in (..., 3) temporaries; the dyad closed form of
:mod:`spherikin.position` likewise in einsum/matmul on (..., 3, 3) stacks. Here the
same computations run pose by pose in compiled loops (numba), with no temporaries:

* :func:`analysis_kernel`: ratio, every measure, rank truth, types, for any mechanism
  with the spherical Gruebler count (any topology; the plan is built from the model),
  and the signed-measure data of :mod:`spherikin.sweeps` (W and det([C; E])).

The linear algebra is that of :mod:`spherikin.backends.linalg`; the compiled closed form
of the poses is :mod:`spherikin.backends.closed_form`. Each pose is *certified*: the kernel
flags a pose where sigma_min([C; e_in]) <= ``CERTIFY`` (near a jump of the
instantaneous dof or an idle motion, where the NumPy kernel's decisions on singular
values matter); flagged poses are recomputed by the NumPy kernel, so the results equal
it to rounding everywhere. Without numba installed everything falls back to NumPy.
"""


from __future__ import annotations

import math
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..tolerances import CERTIFY, KENNEDY_TOL
from .closed_form import closed_form_poses, file_mode, mode_signs
from .jit import (
    HAVE_NUMBA,
    MIN_BATCH,
    SERIAL_BELOW,
    njit,
    prange,
    set_shell,
    shell_sign,
    sine3,
    ssine,
    triple_normal,
)
from .linalg import _householder, _rank_measure, _to_q_basis
from .plan import AnalysisPlan, analysis_plan

FloatArray = NDArray[np.float64]

__all__ = ["HAVE_NUMBA", "MIN_BATCH", "analysis_kernel", "available", "closed_form_poses", "file_mode",
           "mode_signs", "plan_tables"]

@lru_cache(maxsize=64)
def plan_tables(plan: AnalysisPlan) -> tuple[Any, ...] | None:
    """The analysis plan as the index tables the compiled kernel reads; None where the
    kernel does not apply (an output point, or not the spherical Gruebler count)."""
    if plan.output_point is not None or not plan.subs or not plan.square:
        return None
    subs = plan.subs
    n_in = len(subs)
    s_count = len(subs)
    max_prim = max(len(s.kennedy.primary) for s in subs)
    max_steps = max(max(len(s.kennedy.steps) for s in subs), 1)
    max_cand = max([len(st.candidates) for s in subs for st in s.kennedy.steps] + [1])
    classes = np.array([s.classes for s in subs], dtype=np.int64)
    n_nodes = np.array([s.kennedy.n_nodes for s in subs], dtype=np.int64)
    prim = np.zeros((s_count, max(max_prim, 1), 3), dtype=np.int64)
    n_prim = np.zeros(s_count, dtype=np.int64)
    steps = np.zeros((s_count, max_steps, 3), dtype=np.int64)  # a, b, retry
    n_steps = np.zeros(s_count, dtype=np.int64)
    cand = np.zeros((s_count, max_steps, max_cand), dtype=np.int64)
    n_cand = np.zeros((s_count, max_steps), dtype=np.int64)
    locked = np.zeros((s_count, max(n_in - 1, 1)), dtype=np.int64)
    info = np.zeros((s_count, 8), dtype=np.int64)  # joint, i, f, o, k, same_fk, applicable, n_locked
    for s, sub in enumerate(subs):
        primary = [[a, b, j] for (a, b), j in sub.kennedy.primary.items()]
        n_prim[s] = len(primary)
        if primary:
            prim[s, :n_prim[s]] = primary
        n_steps[s] = len(sub.kennedy.steps)
        for t, step in enumerate(sub.kennedy.steps):
            steps[s, t] = [step.pair[0], step.pair[1], int(step.retry)]
            n_cand[s, t] = len(step.candidates)
            cand[s, t, :len(step.candidates)] = step.candidates
        locked[s, :len(sub.locked_indices)] = sub.locked_indices
        rel = sub.relation
        info[s] = [rel.joint, rel.i, rel.f, rel.o, rel.k, sub.same_reference, sub.applicable, len(sub.locked_indices)]
    return (classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked, info,
            np.ascontiguousarray(plan.loop_matrix), np.ascontiguousarray(plan.path_matrix),
            np.array(plan.input_indices, dtype=np.int64), plan.output_link, plan.output_reference,
            np.array(list(combinations(range(n_in), 2)) or [(0, 0)], dtype=np.int64).reshape(-1, 2),
            np.array(list(combinations(range(n_in), 3)) or [(0, 0, 0)], dtype=np.int64).reshape(-1, 3))


def available(mech: Mechanism) -> bool:
    """Whether the compiled kernel applies: numba installed, an output link (not a
    point) and the spherical Gruebler count ([C; E] square)."""
    return HAVE_NUMBA and plan_tables(analysis_plan(mech)) is not None


# ====================================================================== compiled kernel
#: Columns of a sub-mechanism's row of one pose inside the kernel (the results of one
#: single-dof kernel); the kernel returns the first and the three W columns.
SUB_FIELDS = ("ratio", "measure_8a", "measure_8b", "measure_9a", "measure_9b", "rank_I", "rank_II", "type",
              "paper_type", "undetermined", "P_ok_x", "P_ok_y", "P_ok_z", "W_x", "W_y", "W_z", "x_in")
N_SUB = 4


@njit(inline="always")
def _relative_velocity(path: Any, a: int, b: int, x: Any, ax: Any) -> tuple[float, float, float]:  # pragma: no cover
    """Angular velocity of link a relative to link b for joint rates x (the velocity map
    of :func:`spherikin.kinematics.velocity.link_velocity_map`)."""
    w0 = w1 = w2 = 0.0
    for j in range(ax.shape[0]):
        coef = (path[a, j] - path[b, j]) * x[j]
        w0 += coef * ax[j, 0]
        w1 += coef * ax[j, 1]
        w2 += coef * ax[j, 2]
    return w0, w1, w2


@njit
def _fill_constraints(ax: Any, s: int, loops: Any, locked: Any, n_locked: int, a: Any,
                      transpose: bool) -> int:  # pragma: no cover
    """Rows of [loop equations; locked selector] of sub s into a (or its transpose)."""
    n_j = ax.shape[0]
    n_loops = loops.shape[0]
    for j in range(n_j):
        for k in range(n_loops):
            for c in range(3):
                v = loops[k, j] * ax[j, c]
                if transpose:
                    a[j, 3 * k + c] = v
                else:
                    a[3 * k + c, j] = v
        for r in range(n_locked):
            v = 1.0 if locked[s, r] == j else 0.0
            if transpose:
                a[j, 3 * n_loops + r] = v
            else:
                a[3 * n_loops + r, j] = v
    return 3 * n_loops + n_locked




@njit
def _whole_rank(ax: Any, loops: Any, inputs: Any, o_link: int, k_link: int, path: Any, ct: Any, vs: Any,
                vnorm: Any, xr: Any, g: Any, w: Any, v: Any, pw: Any, res: Any) -> bool:  # pragma: no cover
    """Rank truth of the whole n-dof mechanism: res[0] = rank_I, res[1] = rank_II."""
    n_j = ax.shape[0]
    n_loops = loops.shape[0]
    n_in = inputs.shape[0]
    m_rows = 3 * n_loops
    for j in range(n_j):
        for k in range(n_loops):
            for c in range(3):
                ct[j, 3 * k + c] = loops[k, j] * ax[j, c]
    _householder(ct, n_j, m_rows, vs, vnorm)
    for r in range(n_in):
        for j in range(n_j):
            xr[r, j] = 1.0 if inputs[r] == j else 0.0
    _to_q_basis(xr, n_in, n_j, m_rows, vs, vnorm)
    rank_ii = _rank_measure(ct, m_rows, n_j, xr, n_in, g, w, v, pw)
    if not rank_ii > CERTIFY:
        return False
    for j in range(n_j):
        coef = path[o_link, j] - path[k_link, j]
        for c in range(3):
            xr[c, j] = coef * ax[j, c]
    _to_q_basis(xr, 3, n_j, m_rows, vs, vnorm)
    res[0] = _rank_measure(ct, m_rows, n_j, xr, 3, g, w, v, pw)
    res[1] = rank_ii
    return True


@njit
def _analyze_block(blk: int, n_blocks: int, axes: Any, classes: Any, n_nodes: Any, prim: Any, n_prim: Any,
                   steps: Any, n_steps: Any, cand: Any, n_cand: Any, locked: Any, info: Any, loops: Any, path: Any,
                   inputs: Any, o_link: int, k_link: int, pairs2: Any, triples: Any, tol: float,
                   out: Any, sub_out: Any, ok: Any) -> None:  # pragma: no cover
    """Poses blk, blk + n_blocks, ... (serial): out[e] = [ratio, m_1, m_2, m_3, m_4, rank_I,
    rank_II, type, paper_type, f_II] (1-dof: measures 8a, 8b, 9a, 9b; n-dof: 1a, 1b, 2, 3);
    sub_out[e, s] = SUB_FIELDS of each single-input sub-mechanism."""
    n = axes.shape[0]
    n_j = axes.shape[1]
    n_sub = info.shape[0]
    n_loops = loops.shape[0]
    nn = 1
    for s in range(n_sub):
        nn = max(nn, n_nodes[s])
    mc = max(cand.shape[2], 1)
    geo = np.empty((nn, nn, 3))
    wt = np.zeros((nn, nn))
    normals = np.empty((mc, 3))
    cw = np.empty(mc)
    x = np.empty(3)
    ct = np.empty((n_j, n_j))
    vs = np.zeros((n_j + 3, n_j + 3))
    vnorm = np.zeros(n_j + 3)
    x1 = np.empty(n_j)
    poles = np.empty((6, 3))
    pairs = np.empty((6, 2), dtype=np.int64)
    n_a = np.empty(3)
    n_b = np.empty(3)
    n_c = np.empty(3)
    n_d = np.empty(3)
    a2 = np.empty((n_j + 3, n_j))
    wmat = np.empty((n_j, n_j))
    res = np.empty(17)
    rr = np.empty(2)
    p = np.empty((n_sub, 3))
    subres = np.empty((n_sub, 17))
    xr = np.empty((max(3, inputs.shape[0]), n_j))
    tv = np.empty(n_j + 3)
    tp = np.empty(n_j + 3)
    for e in range(blk, n, n_blocks):
        ax = axes[e]
        good = True
        for s in range(n_sub):
            # ---- one single-dof (sub-)mechanism: reference.single_dof_kernel
            n_j = ax.shape[0]
            nn = n_nodes[s]
            # ---- the Kennedy construction of the plan, as kinematics.poles.kennedy_poles:
            # each pole by the pair of candidate circles of largest propagated weight
            # (a joint axis weighs 1; a circle the sine of its two poles times the lesser
            # weight; an intersection the sine of its circles times the lesser circle); a
            # retry step keeps the first pass's pole unless it is better conditioned
            for a in range(nn):
                for b in range(nn):
                    geo[a, b, 0] = geo[a, b, 1] = geo[a, b, 2] = np.nan
                    wt[a, b] = 0.0
            for t in range(n_prim[s]):
                a, b, j = prim[s, t, 0], prim[s, t, 1], prim[s, t, 2]
                sg = shell_sign(ax[j, 0], ax[j, 1], ax[j, 2])
                for c in range(3):
                    v = ax[j, c] * sg + 0.0
                    geo[a, b, c] = v
                    geo[b, a, c] = v
                wt[a, b] = wt[b, a] = 1.0
            for t in range(n_steps[s]):
                a, b, retry = steps[s, t, 0], steps[s, t, 1], steps[s, t, 2] == 1
                m = n_cand[s, t]
                for u in range(m):
                    c = cand[s, t, u]
                    x[0] = geo[a, c, 1] * geo[c, b, 2] - geo[a, c, 2] * geo[c, b, 1]
                    x[1] = geo[a, c, 2] * geo[c, b, 0] - geo[a, c, 0] * geo[c, b, 2]
                    x[2] = geo[a, c, 0] * geo[c, b, 1] - geo[a, c, 1] * geo[c, b, 0]
                    ln = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
                    if ln > KENNEDY_TOL and np.isfinite(ln):
                        normals[u, 0], normals[u, 1], normals[u, 2] = x[0] / ln, x[1] / ln, x[2] / ln
                    else:
                        normals[u, 0] = normals[u, 1] = normals[u, 2] = np.nan
                    cw[u] = (0.0 if np.isnan(ln) else ln) * min(wt[a, c], wt[c, b])
                bq = 0.0
                bw = 0.0
                b0 = b1 = b2 = np.nan
                for u in range(m):
                    for v in range(u + 1, m):
                        x[0] = normals[u, 1] * normals[v, 2] - normals[u, 2] * normals[v, 1]
                        x[1] = normals[u, 2] * normals[v, 0] - normals[u, 0] * normals[v, 2]
                        x[2] = normals[u, 0] * normals[v, 1] - normals[u, 1] * normals[v, 0]
                        q = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
                        if np.isnan(q):
                            q = 0.0
                        w_ = q * min(cw[u], cw[v])
                        if w_ > bw:
                            bq = q
                            bw = w_
                            b0, b1, b2 = x[0], x[1], x[2]
                if bq > KENNEDY_TOL:
                    sg = shell_sign(b0 / bq, b1 / bq, b2 / bq)
                    p0, p1, p2 = b0 / bq * sg + 0.0, b1 / bq * sg + 0.0, b2 / bq * sg + 0.0
                else:
                    p0 = p1 = p2 = np.nan
                    bw = 0.0
                if not (retry and not np.isnan(geo[a, b, 0]) and wt[a, b] >= bw):
                    geo[a, b, 0], geo[a, b, 1], geo[a, b, 2] = p0, p1, p2
                    wt[a, b] = bw
                for c in range(3):
                    geo[b, a, c] = geo[a, b, c]
                wt[b, a] = wt[a, b]
            joint, li, lf, lo, lk = info[s, 0], info[s, 1], info[s, 2], info[s, 3], info[s, 4]
            same_fk, n_locked = info[s, 5] == 1, info[s, 7]
            # null space of C ((J - 1) x J): Householder QR of C^T
            m_rows = _fill_constraints(ax, s, loops, locked, n_locked, ct, True)
            count = _householder(ct, n_j, m_rows, vs, vnorm)
            # (no dof jump: sigma_{J-1}(C) >= sigma_min([C; e_in]) by interlacing, and the
            # latter is certified below)
            det_r = 1.0
            for i in range(m_rows):
                det_r *= ct[i, i]
            for j in range(n_j):
                x1[j] = 0.0
            x1[n_j - 1] = 1.0
            for k in range(m_rows - 1, -1, -1):
                if vnorm[k] == 0.0:
                    continue
                d = 0.0
                for i in range(k, n_j):
                    d += vs[k, i] * x1[i]
                f = 2.0 * d / vnorm[k]
                for i in range(k, n_j):
                    x1[i] -= f * vs[k, i]
            # the cofactor vector x = det([C; q^T]) q = det(Q) det(R) q
            scale = det_r * (-1.0 if count % 2 == 1 else 1.0)
            pairs[0, 0], pairs[0, 1] = li, lf
            pairs[1, 0], pairs[1, 1] = lo, lk
            pairs[2, 0], pairs[2, 1] = lo, li
            pairs[3, 0], pairs[3, 1] = lo, lf
            pairs[4, 0], pairs[4, 1] = li, lk
            pairs[5, 0], pairs[5, 1] = lk, lf
            for t in range(6):
                if t >= 4 and same_fk:
                    continue
                a, b = pairs[t, 0], pairs[t, 1]
                ca, cb = classes[s, a], classes[s, b]
                if ca == cb:
                    poles[t, 0] = poles[t, 1] = poles[t, 2] = np.nan
                    continue
                if not np.isnan(geo[ca, cb, 0]):
                    poles[t, 0], poles[t, 1], poles[t, 2] = geo[ca, cb, 0], geo[ca, cb, 1], geo[ca, cb, 2]
                    continue
                w0, w1, w2 = _relative_velocity(path, a, b, x1, ax)
                n1 = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
                if n1 > tol:
                    set_shell(poles[t], w0 / n1, w1 / n1, w2 / n1)
                else:
                    poles[t, 0] = poles[t, 1] = poles[t, 2] = np.nan
            if same_fk:
                for c in range(3):
                    poles[4, c] = poles[0, c]
                    poles[5, c] = np.nan
            p_if, p_ok, p_oi, p_of, p_ik, p_kf = poles[0], poles[1], poles[2], poles[3], poles[4], poles[5]
            triple_normal(p_oi, p_if, p_of, n_a)
            if same_fk:
                a_ = ssine(p_if, p_oi, n_a)
                b_ = ssine(p_of, p_oi, n_a)
            else:
                triple_normal(p_of, p_ok, p_kf, n_b)
                triple_normal(p_if, p_ik, p_kf, n_c)
                triple_normal(p_oi, p_ik, p_ok, n_d)
                f10 = ssine(p_if, p_oi, n_a)
                f11 = ssine(p_of, p_kf, n_b)
                f12 = ssine(p_of, p_oi, n_a)
                f13 = ssine(p_ok, p_kf, n_b)
                f20 = ssine(p_if, p_kf, n_c)
                f21 = ssine(p_ik, p_oi, n_d)
                f22 = ssine(p_ik, p_kf, n_c)
                f23 = ssine(p_ok, p_oi, n_d)
                q1 = min(abs(f10), abs(f11), abs(f12), abs(f13))
                if np.isnan(f10) or np.isnan(f11) or np.isnan(f12) or np.isnan(f13):
                    q1 = -1.0
                q2 = min(abs(f20), abs(f21), abs(f22), abs(f23))
                if np.isnan(f20) or np.isnan(f21) or np.isnan(f22) or np.isnan(f23):
                    q2 = -1.0
                if q1 >= q2:
                    a_, b_ = f10 * f11, f12 * f13
                else:
                    a_, b_ = f20 * f21, f22 * f23
            in_sign = shell_sign(ax[joint, 0], ax[joint, 1], ax[joint, 2])
            ratio_poles = np.nan
            if (not np.isnan(b_)) and abs(b_) > tol and not np.isnan(a_):
                ratio_poles = a_ / b_ * in_sign
            thetadot = x1[joint]
            o0, o1, o2 = _relative_velocity(path, o_link, k_link, x1, ax)
            pk0 = 0.0 if np.isnan(p_ok[0]) else p_ok[0]
            pk1 = 0.0 if np.isnan(p_ok[1]) else p_ok[1]
            pk2 = 0.0 if np.isnan(p_ok[2]) else p_ok[2]
            w_ok = o0 * pk0 + o1 * pk1 + o2 * pk2
            ratio_velocity = w_ok / thetadot if abs(thetadot) > tol else np.nan
            m8a = sine3(p_of, p_if)
            m8b = sine3(p_oi, p_ik)
            m9a = sine3(p_ok, p_ik)
            m9b = sine3(p_oi, p_of)
            undetermined = np.isnan(p_if[0]) or np.isnan(p_ok[0]) or np.isnan(p_oi[0]) or np.isnan(p_of[0])
            if not same_fk:
                undetermined = undetermined or np.isnan(p_ik[0]) or np.isnan(p_kf[0])
            if same_fk:
                paper_i = m8b <= tol
                paper_ii = m9b <= tol
            else:
                paper_i = m8a <= tol or m8b <= tol
                paper_ii = m9a <= tol or m9b <= tol
            paper_i = paper_i or undetermined
            paper_ii = paper_ii or undetermined
            # rank truth: [C; e_in] (square; certified idle-free where its sigma_min is not
            # small) and [C; output map], in the basis of the QR of C^T above. A
            # sub-mechanism of an n-dof mechanism needs only the decisions rank <= tol
            # (its ratio): where the lower bound sigma_min(M) >= |det M| / ||M||_F^(J-1)
            # decides them (det [C; e_in] and det [C; row of the output map] are components
            # of the cofactor motion), the singular values are not computed.
            frob2 = float(n_locked)
            for k in range(n_loops):
                for j in range(n_j):
                    frob2 += loops[k, j] * loops[k, j]
            rank_ii = -1.0
            rank_i = -1.0
            if n_sub > 1:
                b_ii = abs(det_r * x1[joint]) / (frob2 + 1.0) ** (0.5 * (n_j - 1))
                if b_ii > CERTIFY:
                    rank_ii = b_ii
                    b_i = 0.0
                    for c in range(3):
                        r2 = 0.0
                        wc = 0.0
                        for j in range(n_j):
                            coef = (path[o_link, j] - path[k_link, j]) * ax[j, c]
                            r2 += coef * coef
                            wc += coef * x1[j]
                        b_i = max(b_i, abs(wc * det_r) / (frob2 + r2) ** (0.5 * (n_j - 1)))
                    if b_i > tol:
                        rank_i = b_i
            if rank_ii < 0.0:
                for j in range(n_j):
                    xr[0, j] = 1.0 if j == joint else 0.0
                _to_q_basis(xr, 1, n_j, m_rows, vs, vnorm)
                rank_ii = _rank_measure(ct, m_rows, n_j, xr, 1, wmat, a2, tv, tp)
                if not rank_ii > CERTIFY:
                    good = False
                    break
            if rank_i < 0.0:
                for j in range(n_j):
                    coef = path[o_link, j] - path[k_link, j]
                    for c in range(3):
                        xr[c, j] = coef * ax[j, c]
                _to_q_basis(xr, 3, n_j, m_rows, vs, vnorm)
                rank_i = _rank_measure(ct, m_rows, n_j, xr, 3, wmat, a2, tv, tp)
            truth_i = rank_i <= tol
            truth_ii = rank_ii <= tol
            if truth_ii:
                ratio = np.nan
            elif truth_i:
                ratio = 0.0
            elif np.isnan(ratio_poles):
                ratio = ratio_velocity
            else:
                ratio = ratio_poles
            res[0] = ratio
            res[1], res[2], res[3], res[4] = m8a, m8b, m9a, m9b
            res[5], res[6] = rank_i, rank_ii
            res[7] = (1.0 if truth_i else 0.0) + (2.0 if truth_ii else 0.0)
            res[8] = (1.0 if paper_i else 0.0) + (2.0 if paper_ii else 0.0)
            res[9] = 1.0 if undetermined else 0.0
            res[10], res[11], res[12] = p_ok[0], p_ok[1], p_ok[2]
            res[13], res[14], res[15] = o0 * scale, o1 * scale, o2 * scale
            res[16] = thetadot * scale
            for c in range(17):
                subres[s, c] = res[c]
        if good and n_sub > 1:
            good = _whole_rank(ax, loops, inputs, o_link, k_link, path, ct, vs, vnorm, xr, wmat, a2, tv, tp, rr)
        ok[e] = good
        if not good:
            continue
        for s in range(n_sub):
            sub_out[e, s, 0] = subres[s, 0]
            sub_out[e, s, 1] = subres[s, 13]
            sub_out[e, s, 2] = subres[s, 14]
            sub_out[e, s, 3] = subres[s, 15]
        last = n_sub - 1
        if n_sub == 1:
            for c in range(9):
                out[e, c] = subres[0, c]
            out[e, 9] = subres[0, 16]
            continue
        m1a = np.inf
        m2 = np.inf
        undetermined = False
        for s in range(n_sub):
            if info[s, 5] == 1:
                m1a = min(m1a, subres[s, 2])
                m2 = min(m2, subres[s, 4])
            else:
                m1a = min(m1a, subres[s, 1], subres[s, 2])
                m2 = min(m2, subres[s, 3], subres[s, 4])
            if subres[s, 9] != 0.0:
                undetermined = True
            for c in range(3):
                v = subres[s, 10 + c]
                p[s, c] = 0.0 if np.isnan(v) else v
        if undetermined:
            m1a = 0.0
            m2 = 0.0
        m3 = 1.0
        if n_sub >= 2:
            m3 = 0.0
            for t in range(pairs2.shape[0]):
                m3 = max(m3, sine3(p[pairs2[t, 0]], p[pairs2[t, 1]]))
        m1b = 1.0
        if n_sub >= 3:
            m1b = np.inf
            for t in range(triples.shape[0]):
                iu, iv, iw = triples[t, 0], triples[t, 1], triples[t, 2]
                spread = max(sine3(p[iu], p[iv]), sine3(p[iv], p[iw]), sine3(p[iw], p[iu]))
                det = abs(p[iu, 0] * (p[iv, 1] * p[iw, 2] - p[iv, 2] * p[iw, 1])
                          - p[iu, 1] * (p[iv, 0] * p[iw, 2] - p[iv, 2] * p[iw, 0])
                          + p[iu, 2] * (p[iv, 0] * p[iw, 1] - p[iv, 1] * p[iw, 0]))
                m1b = min(m1b, det / spread if spread > 0 else 0.0)
        h1a = m1a <= tol
        h2 = m2 <= tol
        h3 = (m3 <= tol) and n_sub >= 2
        h1b = (m1b <= tol) and n_sub >= 3 and (m1a > tol and m2 > tol) and not h3
        paper_i = h1a or h1b
        paper_ii = h2 or h3
        rank_i, rank_ii = rr[0], rr[1]
        out[e, 0] = np.nan
        out[e, 1], out[e, 2], out[e, 3], out[e, 4] = m1a, m1b, m2, m3
        out[e, 5], out[e, 6] = rank_i, rank_ii
        out[e, 7] = (1.0 if rank_i <= tol else 0.0) + (2.0 if rank_ii <= tol else 0.0)
        out[e, 8] = (1.0 if paper_i else 0.0) + (2.0 if paper_ii else 0.0)
        out[e, 9] = subres[last, 16]


@njit(parallel=True)
def _analysis_kernel(axes: Any, classes: Any, n_nodes: Any, prim: Any, n_prim: Any, steps: Any, n_steps: Any,
                     cand: Any, n_cand: Any, locked: Any, info: Any, loops: Any, path: Any, inputs: Any,
                     o_link: int, k_link: int, pairs2: Any, triples: Any, tol: float,
                     out: Any, sub_out: Any, ok: Any) -> None:  # pragma: no cover
    """All poses, in interleaved blocks over the threads (see _analyze_block)."""
    n_blocks = min(axes.shape[0], 64)
    for blk in prange(n_blocks):
        _analyze_block(blk, n_blocks, axes, classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked,
                       info, loops, path, inputs, o_link, k_link, pairs2, triples, tol, out, sub_out, ok)


def analysis_kernel(mech: Mechanism, axes: FloatArray, tol: float) -> tuple[dict[str, NDArray[Any]], FloatArray,
                                                                           FloatArray, NDArray[np.bool_]]:
    """The compiled analysis of assembled poses (N, J, 3).

    Returns
    -------
    results : dict of ndarray, shape (N,)
        As :func:`spherikin.sweeps.analyze_poses` (without ``assembled``).
    w : ndarray, shape (N, 3, n)
        Output velocities of the sub-mechanism motions (:func:`spherikin.sweeps.output_velocities`).
    f_ii : ndarray, shape (N,)
        det([C; E]) (:func:`spherikin.sweeps.type_ii_measure`).
    certified : ndarray of bool, shape (N,)
        False where the caller must recompute the pose with the NumPy kernel (the
        other entries of that pose are then undefined).
    """
    from ..kinematics.singularity import CONDITIONS_1DOF, STATEMENTS_NDOF

    plan = analysis_plan(mech)
    tables = plan_tables(plan)
    assert tables is not None
    (classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked, info, loops, path, inputs, o, k,
     pairs2, triples) = tables
    axes = np.ascontiguousarray(axes, dtype=float)
    n = axes.shape[0]
    n_in = len(mech.inputs)
    out = np.empty((n, 10))
    sub = np.empty((n, n_in, N_SUB))
    ok = np.zeros(n, dtype=np.bool_)
    if n:
        with np.errstate(invalid="ignore", divide="ignore"):
            args = (axes, classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked, info,
                    loops, path, inputs, o, k, pairs2, triples, float(tol), out, sub, ok)
            if n < SERIAL_BELOW:
                _analyze_block(0, 1, *args)
            else:
                _analysis_kernel(*args)
    if not ok.all():
        out[~ok] = np.nan
        sub[~ok] = np.nan
    names = CONDITIONS_1DOF if n_in == 1 else STATEMENTS_NDOF
    res: dict[str, NDArray[Any]] = {"ratio": out[:, 0]}
    for c, name in enumerate(names):
        res[f"measure_{name}"] = out[:, 1 + c]
    res["measure_rank_I"] = out[:, 5]
    res["measure_rank_II"] = out[:, 6]
    res["type"] = np.nan_to_num(out[:, 7], nan=-1).astype(np.int8)
    paper = np.nan_to_num(out[:, 8], nan=-1).astype(np.int8)
    if n_in == 1 and not bool(info[0, 6]):
        paper[:] = -1
    res["paper_type"] = paper
    if n_in > 1:
        for s, name in enumerate(mech.inputs):
            res[f"ratio_{name}"] = sub[:, s, 0]
    w = np.ascontiguousarray(np.swapaxes(sub[:, :, 1:4], -1, -2))
    return res, w, out[:, 9].copy(), ok
