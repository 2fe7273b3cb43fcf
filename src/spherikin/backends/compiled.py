"""The compiled executor of the analysis plan: blocks of poses, one pose per SIMD lane.

The NumPy kernels of :mod:`spherikin.backends.reference` spend most of their time in
batched ``numpy.linalg.svd`` calls on tiny matrices (four per pose of a four-bar) and in
(..., 3) temporaries. Here the same computations run in compiled loops (numba) over
blocks of :data:`BLOCK` poses in structure-of-arrays form (:mod:`spherikin.backends.lanes`,
:mod:`spherikin.backends.linalg`): every step is a loop over the plan's tables around a
loop over the block's poses, which compiles to vector instructions; the blocks run in
parallel. :func:`analysis_kernel` gives the ratio, every measure, the rank truth and the
types, for any mechanism with the spherical Gruebler count (any topology; the plan is
built from the model), and the signed-measure data of :mod:`spherikin.sweeps` (W and
det([C; E])). The compiled closed form of the poses is :mod:`spherikin.backends.closed_form`.

Each pose is *certified*: the kernel flags a pose where sigma_min([C; e_in]) <= ``CERTIFY``
(near a jump of the instantaneous dof or an idle motion, where the NumPy kernel's
decisions on singular values matter); flagged poses are recomputed by the NumPy kernel,
so the results equal it to rounding everywhere. For the sub-mechanisms of an n-dof
mechanism only the decisions rank <= tol are needed (their ratios): where the lower
bound sigma_min(M) >= |det M| / ||M||_F^(J-1) decides them, the singular values are
computed for none but the poses it leaves open. Without numba everything falls back to
NumPy.
"""

from __future__ import annotations

import math
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..tolerances import CERTIFY
from .closed_form import closed_form_poses, file_mode, mode_signs
from .jit import HAVE_NUMBA, MIN_BATCH, SERIAL_BELOW, njit, prange
from .lanes import kennedy_lanes, lane_sine, pole_lanes, relation_lanes
from .linalg import qr_lanes, rank_lanes, reflect_lanes
from .plan import AnalysisPlan, analysis_plan

FloatArray = NDArray[np.float64]

__all__ = ["BLOCK", "HAVE_NUMBA", "MIN_BATCH", "analysis_kernel", "available", "closed_form_poses", "file_mode",
           "mode_signs", "plan_tables", "run_kernel"]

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
#: sha256 of the sources of :mod:`~spherikin.backends.lanes` and
#: :mod:`~spherikin.backends.linalg`, in that order. numba's on-disk cache of the kernels
#: below is keyed on this file's text alone, not on the helpers compiled into them:
#: changing a helper changes this line too (``tests/test_backends.py`` checks it), so
#: that no stale kernel is loaded from the cache.
HELPER_SOURCES = "0249e1bc58534cab54dfd648ea95c971927d801770da7b8474c070011001fefe"
#: Poses of one block (the lanes of the structure-of-arrays steps).
BLOCK = 128
#: Rows of the kernel's float output: ratio, the four measures, rank_I, rank_II, f_II,
#: then (n-dof) the ratio of each sub-mechanism.
ROW_RATIO, ROW_RANK_I, ROW_RANK_II, ROW_F_II, ROW_SUB = 0, 5, 6, 7, 8
#: Columns of a sub-mechanism's row of one pose inside the kernel: those of
#: :func:`spherikin.backends.lanes.relation_lanes`, then rank_I, rank_II.
S_RANK_I, S_RANK_II = 16, 17


@njit
def _fill_constraints(nb: int, ax: Any, s: int, loops: Any, locked: Any, n_locked: int, a: Any) -> int:  # pragma: no cover
    """C^T of sub s (loop equations and the locked selector rows) into a[:J, :m, e]."""
    n_j = ax.shape[0]
    n_loops = loops.shape[0]
    for j in range(n_j):
        for k in range(n_loops):
            for c in range(3):
                coef = loops[k, j]
                for e in range(nb):
                    a[j, 3 * k + c, e] = coef * ax[j, c, e]
        for r in range(n_locked):
            v = 1.0 if locked[s, r] == j else 0.0
            for e in range(nb):
                a[j, 3 * n_loops + r, e] = v
    return 3 * n_loops + n_locked


@njit
def _output_rows(nb: int, ax: Any, path: Any, o_link: int, k_link: int, xr: Any) -> None:  # pragma: no cover
    """xr[0..2, :, e]: the output map (omega of o relative to k per joint rate)."""
    n_j = ax.shape[0]
    for j in range(n_j):
        coef = path[o_link, j] - path[k_link, j]
        for c in range(3):
            for e in range(nb):
                xr[c, j, e] = coef * ax[j, c, e]


@njit
def _analyze_block(start: int, stop: int, axes: Any, dummy: Any, classes: Any, n_nodes: Any, prim: Any,
                   n_prim: Any, steps: Any, n_steps: Any, cand: Any, n_cand: Any, locked: Any, info: Any,
                   loops: Any, path: Any, inputs: Any, o_link: int, k_link: int, pairs2: Any, triples: Any,
                   tol: float, paper_applies: bool, vals: Any, codes: Any, w_out: Any, cert: Any,
                   assembled: Any) -> None:  # pragma: no cover
    """Poses start..stop-1, block by block (serial). vals[:, e]: ratio, m_1..m_4 (1-dof:
    measures 8a, 8b, 9a, 9b; n-dof: 1a, 1b, 2, 3), rank_I, rank_II, f_II, then the ratio
    of each sub-mechanism (n-dof); codes[:, e]: type, paper_type; w_out[e]: W (where
    w_out has a row per pose); cert[e]: False where the reference must recompute the
    pose; assembled[e]: its axes are finite (else NaN and -1)."""
    B = BLOCK
    n_j = axes.shape[1]
    n_sub = info.shape[0]
    n_loops = loops.shape[0]
    n_in = inputs.shape[0]
    want_w = w_out.shape[0] == axes.shape[0]
    nn = 1
    for s in range(n_sub):
        nn = max(nn, n_nodes[s])
    mc = max(cand.shape[2], 1)
    ax = np.empty((n_j, 3, B))
    fin = np.empty(B, dtype=np.bool_)
    geo = np.empty((nn, nn, 3, B))
    wt = np.empty((nn, nn, B))
    normals = np.empty((mc, 3, B))
    cw = np.empty((mc, B))
    best = np.empty((5, B))
    ct = np.empty((n_j, n_j, B))
    vs = np.zeros((n_j, n_j, B))
    vnorm = np.zeros((n_j, B))
    count = np.empty(B, dtype=np.int64)
    d = np.empty(B)
    f = np.empty(B)
    x1 = np.empty((1, n_j, B))
    poles = np.empty((6, 3, B))
    det_r = np.empty(B)
    scale = np.empty(B)
    subres = np.empty((n_sub, 18, B))
    n_x = max(3, n_in)
    xr = np.empty((n_x, n_j, B))
    g = np.empty((n_j, n_j, B))
    v = np.empty((n_j, B))
    pw = np.empty((n_j, B))
    sc = np.empty((8, B))
    lam = np.empty(B)
    state = np.empty(B, dtype=np.int64)
    wj = np.empty((n_j + n_x + 3, n_j))
    lanes = np.empty(B, dtype=np.int64)
    sig = np.empty(B)
    good = np.empty(B, dtype=np.bool_)
    rr = np.empty((2, B))
    om = np.empty((3, B))
    bnd = np.empty((6, B))
    # per sub: the squared Frobenius norm of C (rows of unit axes and selector rows)
    frob = np.empty(n_sub)
    for s in range(n_sub):
        frob[s] = float(info[s, 7])
        for k in range(n_loops):
            for j in range(n_j):
                frob[s] += loops[k, j] * loops[k, j]
    for e0 in range(start, stop, B):
        nb = min(B, stop - e0)
        for e in range(nb):
            fin[e] = True
        for j in range(n_j):
            for c in range(3):
                for e in range(nb):
                    val = axes[e0 + e, j, c]
                    fin[e] = fin[e] and abs(val) < np.inf
        for j in range(n_j):
            for c in range(3):
                for e in range(nb):
                    ax[j, c, e] = axes[e0 + e, j, c] if fin[e] else dummy[j, c]
        for e in range(nb):
            good[e] = True
        for s in range(n_sub):
            # ---- one single-dof (sub-)mechanism: reference.single_dof_kernel
            kennedy_lanes(s, nb, ax, n_nodes[s], prim, n_prim, steps, n_steps, cand, n_cand, geo, wt, normals, cw,
                          best)
            joint, li, lf, lo, lk = info[s, 0], info[s, 1], info[s, 2], info[s, 3], info[s, 4]
            same_fk, n_locked = info[s, 5] == 1, info[s, 7]
            # null space of C ((J - 1) x J): Householder QR of C^T (no dof jump:
            # sigma_{J-1}(C) >= sigma_min([C; e_in]) by interlacing, certified below)
            m_rows = _fill_constraints(nb, ax, s, loops, locked, n_locked, ct)
            qr_lanes(ct, n_j, m_rows, nb, vs, vnorm, count, d, f)
            for e in range(nb):
                det_r[e] = 1.0
            for i in range(m_rows):
                for e in range(nb):
                    det_r[e] *= ct[i, i, e]
            for j in range(n_j):
                val = 1.0 if j == n_j - 1 else 0.0
                for e in range(nb):
                    x1[0, j, e] = val
            reflect_lanes(x1, 0, n_j, m_rows, nb, vs, vnorm, d, f, True)
            # the cofactor motion det([C; q^T]) q = det(Q) det(R) q
            for e in range(nb):
                scale[e] = det_r[e] * (-1.0 if count[e] % 2 == 1 else 1.0)
            # the six poles P_if, P_ok, P_oi, P_of, P_ik, P_kf
            for t in range(6):
                if t >= 4 and same_fk:
                    continue
                if t == 0:
                    a, b = li, lf
                elif t == 1:
                    a, b = lo, lk
                elif t == 2:
                    a, b = lo, li
                elif t == 3:
                    a, b = lo, lf
                elif t == 4:
                    a, b = li, lk
                else:
                    a, b = lk, lf
                pole_lanes(nb, ax, path, a, b, classes[s, a], classes[s, b], x1[0], geo, tol, poles, t, om)
            if same_fk:
                for c in range(3):
                    for e in range(nb):
                        poles[4, c, e] = poles[0, c, e]
                        poles[5, c, e] = np.nan
            res = subres[s]
            relation_lanes(nb, ax, path, joint, o_link, k_link, same_fk, tol, poles, x1[0], scale, res, om)
            # rank truth: [C; e_in] (certified idle-free where its sigma_min is not small)
            # and [C; output map], in the basis of the QR of C^T above. For a sub of an
            # n-dof mechanism the bound |det M| / ||M||_F^(J-1) (det [C; e_in] and
            # det [C; row of the output map] are components of the cofactor motion)
            # decides rank <= tol where it can; its value then stands for the rank.
            cnt = 0
            for e in range(nb):
                res[S_RANK_II, e] = -1.0
                res[S_RANK_I, e] = -1.0
            if n_sub > 1:
                root = math.sqrt(frob[s] + 1.0)
                den = 1.0 + 1e-12
                for _p in range(n_j - 1):
                    den *= root
                # bnd[0..2]: squared norms of the output map's rows, bnd[3..5]: those rows
                # times the motion
                for c in range(6):
                    for e in range(nb):
                        bnd[c, e] = 0.0
                for j in range(n_j):
                    rel = path[o_link, j] - path[k_link, j]
                    for c in range(3):
                        for e in range(nb):
                            coef = rel * ax[j, c, e]
                            bnd[c, e] += coef * coef
                            bnd[3 + c, e] += coef * x1[0, j, e]
                # om[c]: ||[C; row c]||_F^(J-1), a little enlarged (a bound for certain)
                for c in range(3):
                    for e in range(nb):
                        bnd[c, e] = math.sqrt(frob[s] + bnd[c, e])
                        om[c, e] = 1.0 + 1e-12
                    for _p in range(n_j - 1):
                        for e in range(nb):
                            om[c, e] *= bnd[c, e]
                for e in range(nb):
                    b_ii = abs(det_r[e] * x1[0, joint, e]) / den
                    res[S_RANK_II, e] = b_ii if b_ii > CERTIFY else -1.0
                    b_i = max(abs(bnd[3, e] * det_r[e]) / om[0, e], abs(bnd[4, e] * det_r[e]) / om[1, e],
                              abs(bnd[5, e] * det_r[e]) / om[2, e])
                    res[S_RANK_I, e] = b_i if (b_ii > CERTIFY and b_i > tol) else -1.0
            for e in range(nb):
                lanes[cnt] = e
                cnt += 1 if (res[S_RANK_II, e] < 0.0 and good[e]) else 0
            if cnt:
                for j in range(n_j):
                    val = 1.0 if j == joint else 0.0
                    for e in range(nb):
                        xr[0, j, e] = val
                reflect_lanes(xr, 0, n_j, m_rows, nb, vs, vnorm, d, f, False)
                rank_lanes(ct, m_rows, n_j, xr, 1, lanes, cnt, g, v, pw, sc, lam, state, wj, sig)
                for q in range(cnt):
                    e = lanes[q]
                    res[S_RANK_II, e] = sig[e]
                    good[e] = good[e] and sig[e] > CERTIFY
            cnt = 0
            for e in range(nb):
                lanes[cnt] = e
                cnt += 1 if (res[S_RANK_I, e] < 0.0 and good[e]) else 0
            if cnt:
                _output_rows(nb, ax, path, o_link, k_link, xr)
                for c in range(3):
                    reflect_lanes(xr, c, n_j, m_rows, nb, vs, vnorm, d, f, False)
                rank_lanes(ct, m_rows, n_j, xr, 3, lanes, cnt, g, v, pw, sc, lam, state, wj, sig)
                for q in range(cnt):
                    e = lanes[q]
                    res[S_RANK_I, e] = sig[e]
        if n_sub > 1:
            # rank truth of the whole n-dof mechanism: [C; E] (certified) and [C; output map]
            m_rows = _fill_constraints(nb, ax, 0, loops, locked, 0, ct)
            qr_lanes(ct, n_j, m_rows, nb, vs, vnorm, count, d, f)
            cnt = 0
            for e in range(nb):
                lanes[cnt] = e
                cnt += 1 if good[e] else 0
            for r in range(n_in):
                for j in range(n_j):
                    val = 1.0 if inputs[r] == j else 0.0
                    for e in range(nb):
                        xr[r, j, e] = val
                reflect_lanes(xr, r, n_j, m_rows, nb, vs, vnorm, d, f, False)
            rank_lanes(ct, m_rows, n_j, xr, n_in, lanes, cnt, g, v, pw, sc, lam, state, wj, sig)
            for q in range(cnt):
                e = lanes[q]
                rr[1, e] = sig[e]
                good[e] = sig[e] > CERTIFY
            cnt = 0
            for e in range(nb):
                lanes[cnt] = e
                cnt += 1 if good[e] else 0
            _output_rows(nb, ax, path, o_link, k_link, xr)
            for c in range(3):
                reflect_lanes(xr, c, n_j, m_rows, nb, vs, vnorm, d, f, False)
            rank_lanes(ct, m_rows, n_j, xr, 3, lanes, cnt, g, v, pw, sc, lam, state, wj, sig)
            for q in range(cnt):
                rr[0, lanes[q]] = sig[lanes[q]]
        _write_block(e0, nb, n_sub, info, pairs2, triples, tol, paper_applies, subres, rr, fin, good, want_w,
                     vals, codes, w_out, cert, assembled)


@njit
def _write_block(e0: int, nb: int, n_sub: int, info: Any, pairs2: Any, triples: Any, tol: float,
                 paper_applies: bool, subres: Any, rr: Any, fin: Any, good: Any, want_w: bool, vals: Any,
                 codes: Any, w_out: Any, cert: Any, assembled: Any) -> None:  # pragma: no cover
    """The outputs of one block: a 1-dof mechanism's are its sub-mechanism's; an n-dof
    mechanism's statements 1a, 1b, 2, 3 come from its sub-mechanisms (Section 6)."""
    nan = np.nan
    last = n_sub - 1
    for e in range(nb):
        o = e0 + e
        ok = good[e] and fin[e]
        assembled[o] = fin[e]
        cert[o] = good[e] or not fin[e]
        if want_w:
            for s in range(n_sub):
                for c in range(3):
                    w_out[o, c, s] = subres[s, 12 + c, e] if ok else nan
        vals[ROW_F_II, o] = subres[last, 15, e] if ok else nan
        if n_sub == 1:
            rank_i, rank_ii = subres[0, S_RANK_I, e], subres[0, S_RANK_II, e]
            truth_i, truth_ii = rank_i <= tol, rank_ii <= tol
            rp, rv = subres[0, 0, e], subres[0, 1, e]
            ratio = nan if truth_ii else (0.0 if truth_i else (rv if math.isnan(rp) else rp))
            vals[ROW_RATIO, o] = ratio if ok else nan
            for c in range(4):
                vals[1 + c, o] = subres[0, 2 + c, e] if ok else nan
            vals[ROW_RANK_I, o] = rank_i if ok else nan
            vals[ROW_RANK_II, o] = rank_ii if ok else nan
            tc = (1 if truth_i else 0) + (2 if truth_ii else 0)
            pc = (1 if subres[0, 7, e] != 0.0 else 0) + (2 if subres[0, 8, e] != 0.0 else 0)
            codes[0, o] = tc if ok else -1
            codes[1, o] = (pc if paper_applies else -1) if ok else -1
            continue
        m1a = np.inf
        m2 = np.inf
        und = False
        for s in range(n_sub):
            sub_ii = subres[s, S_RANK_II, e] <= tol
            sub_i = subres[s, S_RANK_I, e] <= tol
            rp, rv = subres[s, 0, e], subres[s, 1, e]
            ratio = nan if sub_ii else (0.0 if sub_i else (rv if math.isnan(rp) else rp))
            vals[ROW_SUB + s, o] = ratio if ok else nan
            if info[s, 5] == 1:
                m1a = min(m1a, subres[s, 3, e])
                m2 = min(m2, subres[s, 5, e])
            else:
                m1a = min(m1a, subres[s, 2, e], subres[s, 3, e])
                m2 = min(m2, subres[s, 4, e], subres[s, 5, e])
            und = und or subres[s, 6, e] != 0.0
        m1a = 0.0 if und else m1a
        m2 = 0.0 if und else m2
        m3 = 1.0
        if n_sub >= 2:
            m3 = 0.0
            for t in range(pairs2.shape[0]):
                u, w = pairs2[t, 0], pairs2[t, 1]
                m3 = max(m3, lane_sine(_z(subres[u, 9, e]), _z(subres[u, 10, e]), _z(subres[u, 11, e]),
                                       _z(subres[w, 9, e]), _z(subres[w, 10, e]), _z(subres[w, 11, e])))
        m1b = 1.0
        if n_sub >= 3:
            m1b = np.inf
            for t in range(triples.shape[0]):
                iu, iv, iw = triples[t, 0], triples[t, 1], triples[t, 2]
                u0, u1, u2 = _z(subres[iu, 9, e]), _z(subres[iu, 10, e]), _z(subres[iu, 11, e])
                v0, v1, v2 = _z(subres[iv, 9, e]), _z(subres[iv, 10, e]), _z(subres[iv, 11, e])
                w0, w1, w2 = _z(subres[iw, 9, e]), _z(subres[iw, 10, e]), _z(subres[iw, 11, e])
                spread = max(lane_sine(u0, u1, u2, v0, v1, v2), lane_sine(v0, v1, v2, w0, w1, w2),
                             lane_sine(w0, w1, w2, u0, u1, u2))
                det = abs(u0 * (v1 * w2 - v2 * w1) - u1 * (v0 * w2 - v2 * w0) + u2 * (v0 * w1 - v1 * w0))
                m1b = min(m1b, det / spread if spread > 0 else 0.0)
        h1a = m1a <= tol
        h2 = m2 <= tol
        h3 = (m3 <= tol) and n_sub >= 2
        h1b = (m1b <= tol) and n_sub >= 3 and (m1a > tol and m2 > tol) and not h3
        paper_i = h1a or h1b
        paper_ii = h2 or h3
        rank_i, rank_ii = rr[0, e], rr[1, e]
        vals[ROW_RATIO, o] = nan
        vals[1, o], vals[2, o], vals[3, o], vals[4, o] = m1a, m1b, m2, m3
        vals[ROW_RANK_I, o], vals[ROW_RANK_II, o] = rank_i, rank_ii
        if not ok:
            for c in range(1, 8 + n_sub):
                vals[c, o] = nan
        codes[0, o] = ((1 if rank_i <= tol else 0) + (2 if rank_ii <= tol else 0)) if ok else -1
        codes[1, o] = ((1 if paper_i else 0) + (2 if paper_ii else 0)) if ok else -1


@njit(inline="always")
def _z(x: float) -> float:  # pragma: no cover
    return 0.0 if math.isnan(x) else x


@njit(parallel=True)
def _analysis_kernel(axes: Any, dummy: Any, classes: Any, n_nodes: Any, prim: Any, n_prim: Any, steps: Any,
                     n_steps: Any, cand: Any, n_cand: Any, locked: Any, info: Any, loops: Any, path: Any,
                     inputs: Any, o_link: int, k_link: int, pairs2: Any, triples: Any, tol: float,
                     paper_applies: bool, vals: Any, codes: Any, w_out: Any, cert: Any,
                     assembled: Any) -> None:  # pragma: no cover
    """All poses, in contiguous runs of blocks over the threads (see _analyze_block); a
    thread takes the next run when it is done with one, so that a thread slowed down by
    other work on the machine does not hold up the others."""
    n = axes.shape[0]
    n_blocks = (n + BLOCK - 1) // BLOCK
    n_runs = min(n_blocks, 256)
    for run in prange(n_runs):
        start = (run * n_blocks) // n_runs * BLOCK
        stop = min(((run + 1) * n_blocks) // n_runs * BLOCK, n)
        _analyze_block(start, stop, axes, dummy, classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand,
                       locked, info, loops, path, inputs, o_link, k_link, pairs2, triples, tol, paper_applies,
                       vals, codes, w_out, cert, assembled)


def run_kernel(mech: Mechanism, axes: FloatArray, tol: float, want_w: bool = True) -> tuple[
        FloatArray, NDArray[np.int8], FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
    """The compiled analysis of poses (N, J, 3), as the kernel writes it.

    Returns
    -------
    vals : ndarray, shape (8 + n, N)
        Rows: ratio, the four measures (1-dof: 8a, 8b, 9a, 9b; n-dof: 1a, 1b, 2, 3),
        rank_I, rank_II, f_II (det([C; E])), then (n-dof) the ratio of each input's
        sub-mechanism; NaN where not assembled or not certified.
    codes : ndarray of int8, shape (2, N)
        type and paper_type (-1 where not assembled or not certified).
    w : ndarray, shape (N, 3, n)
        W (:func:`spherikin.kinematics.velocity.output_velocities`); shape (0, 3, n)
        unless `want_w`.
    certified : ndarray of bool, shape (N,)
        False where the caller must recompute the pose with the NumPy kernel.
    assembled : ndarray of bool, shape (N,)
        The pose's axes are finite.
    """
    plan = analysis_plan(mech)
    tables = plan_tables(plan)
    assert tables is not None
    (classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked, info, loops, path, inputs, o, k,
     pairs2, triples) = tables
    axes = np.ascontiguousarray(axes, dtype=float)
    n = axes.shape[0]
    n_in = len(mech.inputs)
    vals = np.empty((ROW_SUB + n_in, n))
    codes = np.empty((2, n), dtype=np.int8)
    w = np.empty((n if want_w else 0, 3, n_in))
    cert = np.empty(n, dtype=np.bool_)
    assembled = np.empty(n, dtype=np.bool_)
    if n:
        paper_applies = n_in > 1 or bool(info[0, 6])
        dummy = np.ascontiguousarray(mech.axes, dtype=float)
        args = (axes, dummy, classes, n_nodes, prim, n_prim, steps, n_steps, cand, n_cand, locked, info,
                loops, path, inputs, o, k, pairs2, triples, float(tol), paper_applies, vals, codes, w, cert, assembled)
        if n < SERIAL_BELOW:
            _analyze_block(0, n, *args)
        else:
            import numba

            # the runs are handed to the threads one at a time (see _analysis_kernel)
            previous = numba.get_parallel_chunksize()
            numba.set_parallel_chunksize(1)
            try:
                _analysis_kernel(*args)
            finally:
                numba.set_parallel_chunksize(previous)
    return vals, codes, w, cert, assembled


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
        other entries of that pose are then NaN).
    """
    vals, codes, w, cert, _assembled = run_kernel(mech, axes, tol)
    return result_dict(mech, vals, codes), w, vals[ROW_F_II], cert


def result_dict(mech: Mechanism, vals: FloatArray, codes: NDArray[np.int8]) -> dict[str, NDArray[Any]]:
    """The Dataset's variables (views of the kernel's rows) by name."""
    from ..kinematics.singularity import CONDITIONS_1DOF, STATEMENTS_NDOF

    n_in = len(mech.inputs)
    names = CONDITIONS_1DOF if n_in == 1 else STATEMENTS_NDOF
    res: dict[str, NDArray[Any]] = {"ratio": vals[ROW_RATIO]}
    if n_in > 1:
        for s, name in enumerate(mech.inputs):
            res[f"ratio_{name}"] = vals[ROW_SUB + s]
    for c, name in enumerate(names):
        res[f"measure_{name}"] = vals[1 + c]
    res["measure_rank_I"] = vals[ROW_RANK_I]
    res["measure_rank_II"] = vals[ROW_RANK_II]
    res["type"] = codes[0]
    res["paper_type"] = codes[1]
    return res
