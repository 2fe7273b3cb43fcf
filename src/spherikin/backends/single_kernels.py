"""The compiled kernels of :mod:`spherikin.backends.single`: one pose, no NumPy calls.

Each is the scalar twin of a NumPy function of the reference, evaluated in the same order
(named in its docstring). The singular value decompositions are one-sided Jacobi
(Hestenes) on matrices of at most a few dozen entries, where LAPACK's set-up costs far
more than the arithmetic: the singular values and the right singular vectors agree with
LAPACK's to rounding; where the reference's result depends on LAPACK's choice of a basis
of a null space of more than one dimension (a relation where the instantaneous dof has
jumped), the kernel says so (``out[FALLBACK]``) and the caller runs the reference.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..tolerances import TRIPLE_TOL
from .jit import njit, set_shell, shell_sign

#: Slots of the kernel's result vector ``out`` (the relation's poles take 0..17, three
#: each, in the order of :data:`spherikin.backends.reference.RELATION_POLES`).
COEF_A, COEF_B, RATIO, RATIO_POLES, RATIO_VELOCITY = 18, 19, 20, 21, 22
M8A, M8B, M9A, M9B, RANK_I, RANK_II, UNDETERMINED, TYPE, PAPER_TYPE = range(23, 32)
#: 1 where the reference must decide the pose (see the module's docstring), else 0.
FALLBACK = 32
N_OUT = 33
#: Flags of a velocity pole (``vflag``).
NO_VELOCITY, VELOCITY, FREE = 0, 1, 2
#: Jacobi: a pair of columns counts as orthogonal where |u.v| <= JACOBI_EPS |u| |v|, or
#: where one of them is below JACOBI_FLOOR times the Frobenius norm (a numerically null
#: column, whose direction is rounding noise); sweeps allowed (a handful suffice: the
#: convergence is quadratic).
JACOBI_EPS = 1e-15
JACOBI_FLOOR = 1e-15
JACOBI_SWEEPS = 60
#: Two choices of the reference (the pair of a triple normal, the chain of the relation)
#: count as tied where their measures agree to this (relative): the kernel's rounding
#: could then pick the other one, and the reference decides.
TIE = 1e-9


@njit(inline="always")
def _norm3(x: float, y: float, z: float) -> float:
    return math.sqrt(x * x + y * y + z * z)


@njit
def _svd(a: Any, want_v: bool) -> tuple[Any, Any, bool]:  # pragma: no cover
    """Singular values (descending, padded with zeros to the number of columns n, as
    velocity.padded_svd) and, if `want_v`, the right singular vectors as the columns of an
    (n, n) matrix in the same order; a (m, n) copy is rotated (one-sided Jacobi).
    The flag is False where the sweeps did not converge."""
    m, n = a.shape
    u = a.copy()
    v = np.eye(n) if want_v else np.empty((0, 0))
    frob2 = 0.0
    for r in range(m):
        for j in range(n):
            frob2 += u[r, j] * u[r, j]
    floor = JACOBI_FLOOR * JACOBI_FLOOR * frob2
    converged = False
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for i in range(n - 1):
            for j in range(i + 1, n):
                alpha = beta = gamma = 0.0
                for r in range(m):
                    alpha += u[r, i] * u[r, i]
                    beta += u[r, j] * u[r, j]
                    gamma += u[r, i] * u[r, j]
                if gamma == 0.0 or abs(gamma) <= JACOBI_EPS * math.sqrt(alpha) * math.sqrt(beta) \
                        or min(alpha, beta) <= floor:
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) > 1e150:
                    t = 0.5 / zeta
                else:
                    t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                for r in range(m):
                    x, y = u[r, i], u[r, j]
                    u[r, i] = c * x - sn * y
                    u[r, j] = sn * x + c * y
                if want_v:
                    for r in range(n):
                        x, y = v[r, i], v[r, j]
                        v[r, i] = c * x - sn * y
                        v[r, j] = sn * x + c * y
        if not rotated:
            converged = True
            break
    norms = np.empty(n)
    for j in range(n):
        acc = 0.0
        for r in range(m):
            acc += u[r, j] * u[r, j]
        norms[j] = math.sqrt(acc)
    order = np.argsort(-norms, kind="mergesort")
    s = np.zeros(n)
    for k in range(min(m, n)):
        s[k] = norms[order[k]]
    if want_v:
        vs = np.empty((n, n))
        for k in range(n):
            for r in range(n):
                vs[r, k] = v[r, order[k]]
        v = vs
    return s, v, converged


@njit
def _top_left(a: Any) -> tuple[float, float, float, float, float]:  # pragma: no cover
    """Of a (3, d) matrix: the two largest singular values (0 where d < 2) and the left
    singular vector of the largest (any sense)."""
    n = a.shape[1]
    if n == 1:  # no rotation: what _svd gives, without its set-up
        s0 = _norm3(a[0, 0], a[1, 0], a[2, 0])
        return s0, 0.0, a[0, 0] / s0, a[1, 0] / s0, a[2, 0] / s0
    s, v, _ = _svd(a, True)
    x = np.zeros(3)
    for r in range(3):
        acc = 0.0
        for j in range(n):
            acc += a[r, j] * v[j, 0]
        x[r] = acc
    nx = _norm3(x[0], x[1], x[2])
    s1 = s[1] if n > 1 else 0.0
    return s[0], s1, x[0] / nx, x[1] / nx, x[2] / nx


@njit
def _kennedy(ax: Any, n_nodes: int, prim: Any, steps: Any, cand: Any, n_cand: Any, tol: float) -> Any:  # pragma: no cover
    """poles.kennedy_poles of one pose: (n_nodes, n_nodes, 3), NaN where undetermined."""
    geo = np.full((n_nodes, n_nodes, 3), np.nan)
    wt = np.zeros((n_nodes, n_nodes))
    for t in range(prim.shape[0]):
        a, b, j = prim[t, 0], prim[t, 1], prim[t, 2]
        sg = shell_sign(ax[j, 0], ax[j, 1], ax[j, 2])
        for c in range(3):
            v = ax[j, c] * sg + 0.0
            geo[a, b, c] = v
            geo[b, a, c] = v
        wt[a, b] = 1.0
        wt[b, a] = 1.0
    mc = max(cand.shape[1], 1)
    normals = np.empty((mc, 3))
    cw = np.empty(mc)
    for t in range(steps.shape[0]):
        a, b, retry = steps[t, 0], steps[t, 1], steps[t, 2] == 1
        m = n_cand[t]
        for u in range(m):
            c = cand[t, u]
            x = geo[a, c, 1] * geo[c, b, 2] - geo[a, c, 2] * geo[c, b, 1]
            y = geo[a, c, 2] * geo[c, b, 0] - geo[a, c, 0] * geo[c, b, 2]
            z = geo[a, c, 0] * geo[c, b, 1] - geo[a, c, 1] * geo[c, b, 0]
            # geometry.normalize_or_nan: the norm scaled by the largest component
            if np.isnan(x) or np.isnan(y) or np.isnan(z):
                n = np.nan
            else:
                sc = max(abs(x), abs(y), abs(z))
                if np.isfinite(sc):
                    safe = sc if sc > 0 else 1.0
                    n = safe * _norm3(x / safe, y / safe, z / safe)
                else:
                    n = sc
            if n > tol and np.isfinite(n):
                normals[u, 0], normals[u, 1], normals[u, 2] = x / n, y / n, z / n
            else:
                normals[u, 0] = normals[u, 1] = normals[u, 2] = np.nan
            ln = _norm3(x, y, z)
            cw[u] = (0.0 if np.isnan(ln) else ln) * min(wt[a, c], wt[c, b])
        bq = 0.0
        bw = 0.0
        b0 = b1 = b2 = np.nan
        for u in range(m):
            for v in range(u + 1, m):
                x = normals[u, 1] * normals[v, 2] - normals[u, 2] * normals[v, 1]
                y = normals[u, 2] * normals[v, 0] - normals[u, 0] * normals[v, 2]
                z = normals[u, 0] * normals[v, 1] - normals[u, 1] * normals[v, 0]
                q = _norm3(x, y, z)
                if np.isnan(q):
                    q = 0.0
                w_ = q * min(cw[u], cw[v])
                if w_ > bw:
                    b0, b1, b2, bq, bw = x, y, z, q, w_
        if bq > tol:
            x, y, z = b0 / bq, b1 / bq, b2 / bq
            sg = shell_sign(x, y, z)
            p0, p1, p2 = x * sg + 0.0, y * sg + 0.0, z * sg + 0.0
        else:
            p0 = p1 = p2 = np.nan
            bw = 0.0
        if not (retry and not np.isnan(geo[a, b, 0]) and wt[a, b] >= bw):
            geo[a, b, 0], geo[a, b, 1], geo[a, b, 2] = p0, p1, p2
            wt[a, b] = bw
        for c in range(3):
            geo[b, a, c] = geo[a, b, c]
        wt[b, a] = wt[a, b]
    return geo


@njit(inline="always")
def _wab(path: Any, ax: Any, a: int, b: int, c: int, j: int) -> float:
    """Entry (c, j) of link_velocity_map[a] - link_velocity_map[b]."""
    return path[a, j] * ax[j, c] - path[b, j] * ax[j, c]


@njit
def _rank(ax: Any, cm: Any, rows: int, inputs: Any, o: int, k: int, point: int, path: Any,
          tol: float) -> tuple[float, float, bool]:  # pragma: no cover
    """singularity.rank_measures: (rank_I, rank_II) of [C; E; output map] over the motions
    that move the inputs or the output, and whether a decomposition failed."""
    n = ax.shape[0]
    n_in = inputs.shape[0]
    out = np.empty((3, n))
    for j in range(n):
        w0, w1, w2 = _wab(path, ax, o, k, 0, j), _wab(path, ax, o, k, 1, j), _wab(path, ax, o, k, 2, j)
        if point >= 0:  # -skew(p) @ w: the point's velocity
            p0, p1, p2 = ax[point, 0], ax[point, 1], ax[point, 2]
            out[0, j] = -(0.0 * w0 + -p2 * w1 + p1 * w2)
            out[1, j] = -(p2 * w0 + 0.0 * w1 + -p0 * w2)
            out[2, j] = -(-p1 * w0 + p0 * w1 + 0.0 * w2)
        else:
            out[0, j], out[1, j], out[2, j] = w0, w1, w2
    full = np.zeros((rows + n_in + 3, n))
    full[:rows] = cm[:rows]
    for r in range(n_in):
        full[rows + r, inputs[r]] = 1.0
    full[rows + n_in:] = out
    s_all, v, ok = _svd(full, True)
    idle = 0
    for i in range(n):
        if s_all[i] <= tol:
            idle += 1
    active = n - idle
    index = max(active - 1, 0)
    res = np.zeros(3)
    res[2] = 0.0 if ok else 1.0
    for which in range(2):
        extra = 3 if which == 0 else n_in
        m = np.empty((rows + extra, max(active, 1)))
        for i in range(rows + extra):
            for t in range(active):
                acc = 0.0
                if i < rows:
                    for j in range(n):
                        acc += cm[i, j] * v[j, t]
                elif which == 0:
                    for j in range(n):
                        acc += out[i - rows, j] * v[j, t]
                else:
                    acc = v[inputs[i - rows], t]
                m[i, t] = acc
        if active == 0:
            continue  # every motion idle: the values are 0
        sv, _, ok = _svd(m, False)
        res[which] = sv[index]
        if not ok:
            res[2] = 1.0
    return res[0], res[1], res[2] == 1.0


@njit
def _pole_kernel(ax: Any, loops: Any, path: Any, locked: Any, classes: Any, n_nodes: int, prim: Any, steps: Any,
                 cand: Any, n_cand: Any, vpairs: Any, rel: Any, rank_inputs: Any, tol: float, rank_tol: float,
                 kennedy_tol: float) -> tuple[Any, int, Any, Any, Any, Any, Any]:  # pragma: no cover
    """One single-dof (sub-)mechanism at one pose.

    rel = [relation?, rank?, input joint, i, f, o, k, f == k, output point or -1]. Returns
    geo (Kennedy poles), the rank (rank_tol), per pair of `vpairs` (b, a) its velocity
    pole, flag and discrepancy from the Kennedy pole, the result vector (slots above) and
    every joint axis on the positive shell.
    """
    n = ax.shape[0]
    n_loops = loops.shape[0]
    n_locked = locked.shape[0]
    shell = np.empty((n, 3))
    out = np.full(N_OUT, np.nan)
    out[FALLBACK] = 0.0
    n_v = vpairs.shape[0]
    vel = np.full((n_v, 3), np.nan)
    vflag = np.zeros(n_v, dtype=np.int64)
    disc = np.full(n_v, np.nan)
    for j in range(n):
        set_shell(shell[j], ax[j, 0], ax[j, 1], ax[j, 2])
        if not (np.isfinite(ax[j, 0]) and np.isfinite(ax[j, 1]) and np.isfinite(ax[j, 2])):
            out[FALLBACK] = 1.0
    geo = _kennedy(ax, n_nodes, prim, steps, cand, n_cand, kennedy_tol)
    if out[FALLBACK] == 1.0:  # not a pose: the reference says what it gives
        return geo, 0, vel, vflag, disc, out, shell
    # constraint matrix (loop equations, locked rows) and its SVD
    rows = 3 * n_loops + n_locked
    cm = np.zeros((rows, n))
    for k in range(n_loops):
        for c in range(3):
            for j in range(n):
                cm[3 * k + c, j] = loops[k, j] * ax[j, c]
    for r in range(n_locked):
        cm[3 * n_loops + r, locked[r]] = 1.0
    s, v, ok = _svd(cm, True)
    if not ok:
        out[FALLBACK] = 1.0
    rank = 0
    for i in range(n):
        if s[i] > rank_tol:
            rank += 1
    # instant poles by velocity: omega of b relative to a over the motions
    scale = 1.0
    for l_ in range(path.shape[0]):
        for j in range(n):
            for c in range(3):
                scale = max(scale, abs(path[l_, j] * ax[j, c]))
    d = n - rank
    if d > 0:
        omega = np.empty((3, d))
        for t in range(n_v):
            b, a = vpairs[t, 0], vpairs[t, 1]
            for c in range(3):
                for u in range(d):
                    acc = 0.0
                    for j in range(n):
                        acc += _wab(path, ax, b, a, c, j) * v[j, rank + u]
                    omega[c, u] = acc
            s0, s1, u0, u1, u2 = _top_left(omega)
            if d > 1 and s1 > rank_tol * max(s0, 1.0):
                vflag[t] = FREE
            elif s0 > rank_tol * scale:
                vflag[t] = VELOCITY
                set_shell(vel[t], u0, u1, u2)
                ca, cb = classes[a], classes[b]
                g0, g1, g2 = geo[ca, cb, 0], geo[ca, cb, 1], geo[ca, cb, 2]
                if not np.isnan(g0):
                    x = g1 * vel[t, 2] - g2 * vel[t, 1]
                    y = g2 * vel[t, 0] - g0 * vel[t, 2]
                    z = g0 * vel[t, 1] - g1 * vel[t, 0]
                    disc[t] = math.atan2(_norm3(x, y, z), abs(g0 * vel[t, 0] + g1 * vel[t, 1] + g2 * vel[t, 2]))
    if rel[0] == 1:
        _relation(ax, path, classes, geo, s, v, rel, tol, out)
    if rel[1] == 1:
        out[RANK_I], out[RANK_II], failed = _rank(ax, cm, rows, rank_inputs, rel[5], rel[6], rel[8], path, tol)
        if failed:
            out[FALLBACK] = 1.0
        if rel[0] == 1:
            _types(out, rel[7] == 1, tol)
    return geo, rank, vel, vflag, disc, out, shell


@njit
def _relation(ax: Any, path: Any, classes: Any, geo: Any, s: Any, v: Any, rel: Any, tol: float,
              out: Any) -> None:  # pragma: no cover
    """reference.single_dof_kernel up to the rank truth: poles, a, b, ratios, measures."""
    n = ax.shape[0]
    j2 = n - 2 if n >= 2 else 2 * n - 2
    dof_jump = s[j2] <= tol
    if dof_jump:  # the result depends on the basis of the null space: the reference decides
        out[FALLBACK] = 1.0
    joint, li, lf, lo, lk, same_fk = rel[2], rel[3], rel[4], rel[5], rel[6], rel[7] == 1
    # slots: P_if 0, P_ok 1, P_ik 2, P_kf 3, P_oi 4, P_of 5
    pa = np.array([li, lo, li, lk, lo, lo])
    pb = np.array([lf, lk, lk, lf, li, lf])
    w1 = np.empty(3)
    w2 = np.empty(3)
    for t in (0, 1, 4, 5, 2, 3):
        if same_fk and t >= 2 and t <= 3:
            continue
        a, b = pa[t], pb[t]
        ca, cb = classes[a], classes[b]
        if ca == cb:
            continue
        for c in range(3):
            acc1 = 0.0
            acc2 = 0.0
            for j in range(n):
                wc = _wab(path, ax, a, b, c, j)
                acc1 += wc * v[j, n - 1]
                acc2 += wc * v[j, j2]
            w1[c], w2[c] = acc1, acc2
        n1 = _norm3(w1[0], w1[1], w1[2])
        cx = w1[1] * w2[2] - w1[2] * w2[1]
        cy = w1[2] * w2[0] - w1[0] * w2[2]
        cz = w1[0] * w2[1] - w1[1] * w2[0]
        if dof_jump and _norm3(cx, cy, cz) > tol * max(1.0, n1 * _norm3(w2[0], w2[1], w2[2])):
            continue  # the pose does not fix this pole
        if not np.isnan(geo[ca, cb, 0]):
            out[3 * t], out[3 * t + 1], out[3 * t + 2] = geo[ca, cb, 0], geo[ca, cb, 1], geo[ca, cb, 2]
        elif n1 > tol:
            dn = max(n1, tol)
            set_shell(out[3 * t:3 * t + 3], w1[0] / dn, w1[1] / dn, w1[2] / dn)
    if same_fk:
        out[6], out[7], out[8] = out[0], out[1], out[2]
    p_if, p_ok, p_ik, p_kf, p_oi, p_of = out[0:3], out[3:6], out[6:9], out[9:12], out[12:15], out[15:18]
    n_oif = _triple_normal(p_oi, p_if, p_of, out)
    if same_fk:
        a_ = _ssine(p_if, p_oi, n_oif)
        b_ = _ssine(p_of, p_oi, n_oif)
    else:
        n_okf = _triple_normal(p_of, p_ok, p_kf, out)
        n_ikf = _triple_normal(p_if, p_ik, p_kf, out)
        n_oik = _triple_normal(p_oi, p_ik, p_ok, out)
        f10, f11 = _ssine(p_if, p_oi, n_oif), _ssine(p_of, p_kf, n_okf)
        f12, f13 = _ssine(p_of, p_oi, n_oif), _ssine(p_ok, p_kf, n_okf)
        f20, f21 = _ssine(p_if, p_kf, n_ikf), _ssine(p_ik, p_oi, n_oik)
        f22, f23 = _ssine(p_ik, p_kf, n_ikf), _ssine(p_ok, p_oi, n_oik)
        q1 = -1.0 if (np.isnan(f10) or np.isnan(f11) or np.isnan(f12) or np.isnan(f13)) else \
            min(abs(f10), abs(f11), abs(f12), abs(f13))
        q2 = -1.0 if (np.isnan(f20) or np.isnan(f21) or np.isnan(f22) or np.isnan(f23)) else \
            min(abs(f20), abs(f21), abs(f22), abs(f23))
        if q1 >= 0 and q2 >= 0 and abs(q1 - q2) <= TIE * max(q1, q2):
            out[FALLBACK] = 1.0  # the two chains are as good: the reference's rounding picks one
        if q1 >= q2:
            a_, b_ = f10 * f11, f12 * f13
        else:
            a_, b_ = f20 * f21, f22 * f23
    out[COEF_A], out[COEF_B] = a_, b_
    in_sign = shell_sign(ax[joint, 0], ax[joint, 1], ax[joint, 2])
    if (not np.isnan(b_)) and abs(b_) > tol and not np.isnan(a_):
        out[RATIO_POLES] = a_ / b_ * in_sign
    # the velocity ratio (the truth)
    th1, th2 = v[joint, n - 1], v[joint, j2]
    pk0 = 0.0 if np.isnan(p_ok[0]) else p_ok[0]
    pk1 = 0.0 if np.isnan(p_ok[1]) else p_ok[1]
    pk2 = 0.0 if np.isnan(p_ok[2]) else p_ok[2]
    for c in range(3):
        acc1 = 0.0
        acc2 = 0.0
        for j in range(n):
            wc = _wab(path, ax, lo, lk, c, j)
            acc1 += wc * v[j, n - 1]
            acc2 += wc * v[j, j2]
        w1[c], w2[c] = acc1, acc2
    r1 = w1[0] * pk0 + w1[1] * pk1 + w1[2] * pk2
    r2 = w2[0] * pk0 + w2[1] * pk1 + w2[2] * pk2
    th_norm = np.hypot(th1, th2)
    dof_two = s[n - 3] > tol if n >= 3 else True
    consistent = (abs(th1 * r2 - th2 * r1) <= tol * max(1.0, th_norm * np.hypot(r1, r2))) and dof_two \
        and not np.isnan(p_ok[0])
    moves_in = (th_norm if dof_jump else abs(th1)) > tol
    if moves_in and (not dof_jump or consistent):
        if dof_jump:
            out[RATIO_VELOCITY] = (th1 * r1 + th2 * r2) / (th_norm ** 2 if th_norm > tol else 1.0)
        else:
            out[RATIO_VELOCITY] = r1 / (th1 if abs(th1) > tol else 1.0)
    out[M8A] = _sine(p_of, p_if)
    out[M8B] = _sine(p_oi, p_ik)
    out[M9A] = _sine(p_ok, p_ik)
    out[M9B] = _sine(p_oi, p_of)
    und = np.isnan(p_if[0]) or np.isnan(p_ok[0]) or np.isnan(p_oi[0]) or np.isnan(p_of[0])
    if not same_fk:
        und = und or np.isnan(p_ik[0]) or np.isnan(p_kf[0])
    out[UNDETERMINED] = 1.0 if und else 0.0


@njit
def _types(out: Any, same_fk: bool, tol: float) -> None:  # pragma: no cover
    """The types from the measures and the rank truth, and the ratio the relation gives."""
    if same_fk:
        paper_i = out[M8B] <= tol
        paper_ii = out[M9B] <= tol
    else:
        paper_i = out[M8A] <= tol or out[M8B] <= tol
        paper_ii = out[M9A] <= tol or out[M9B] <= tol
    und = out[UNDETERMINED] == 1.0
    paper_i = paper_i or und
    paper_ii = paper_ii or und
    truth_i, truth_ii = out[RANK_I] <= tol, out[RANK_II] <= tol
    if truth_ii:
        out[RATIO] = np.nan
    elif truth_i:
        out[RATIO] = 0.0
    elif np.isnan(out[RATIO_POLES]):
        out[RATIO] = out[RATIO_VELOCITY]
    else:
        out[RATIO] = out[RATIO_POLES]
    out[TYPE] = (1.0 if truth_i else 0.0) + (2.0 if truth_ii else 0.0)
    out[PAPER_TYPE] = (1.0 if paper_i else 0.0) + (2.0 if paper_ii else 0.0)


@njit(inline="always")
def _ssine(p: Any, q: Any, nrm: Any) -> float:
    x = p[1] * q[2] - p[2] * q[1]
    y = p[2] * q[0] - p[0] * q[2]
    z = p[0] * q[1] - p[1] * q[0]
    return x * nrm[0] + y * nrm[1] + z * nrm[2]


@njit(inline="always")
def _sine(p: Any, q: Any) -> float:
    s = _norm3(p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])
    return 0.0 if np.isnan(s) else s


@njit(inline="always")
def _cross_len(x: Any, y: Any, out: Any, u: int) -> float:
    out[u, 0] = x[1] * y[2] - x[2] * y[1]
    out[u, 1] = x[2] * y[0] - x[0] * y[2]
    out[u, 2] = x[0] * y[1] - x[1] * y[0]
    return _norm3(out[u, 0], out[u, 1], out[u, 2])


@njit
def _triple_normal(p: Any, q: Any, r: Any, out: Any) -> Any:  # pragma: no cover
    """singularity._triple_normal: the best-conditioned pair's unit normal, else NaN.

    Where another pair is as well conditioned to TIE and gives another normal (the
    opposite one, for three poles on a great circle), which one the reference takes is
    decided by its rounding: out[FALLBACK] is set."""
    c = np.empty((3, 3))
    lengths = np.empty(3)
    lengths[0] = _cross_len(p, q, c, 0)
    lengths[1] = _cross_len(q, r, c, 1)
    lengths[2] = _cross_len(r, p, c, 2)
    normal = np.full(3, np.nan)
    best, top = 0, -1.0
    for u in range(3):
        if np.isnan(lengths[u]):
            return normal
        if lengths[u] > top:
            best, top = u, lengths[u]
    if top > TRIPLE_TOL:
        for u in range(3):
            if u != best and lengths[u] >= top * (1.0 - TIE) and c[u, 0] * c[best, 0] + c[u, 1] * c[best, 1] \
                    + c[u, 2] * c[best, 2] < (1.0 - TIE) * top * lengths[u]:
                out[FALLBACK] = 1.0
        normal[0], normal[1], normal[2] = c[best, 0] / top, c[best, 1] / top, c[best, 2] / top
    return normal


@njit
def _angle_kernel(ax: Any, ref0: Any, ref1: Any, fixed0: Any, at_file: Any, out_joint: int, out_sign: float,
                  four: Any) -> tuple[Any, Any, Any]:  # pragma: no cover
    """angles.pose_angles of one pose: absolute angles, offsets, and [psi, the four arcs
    of a four-bar A-D, A-B, B-C, C-D] (NaN where undefined)."""
    n = ax.shape[0]
    absolute = np.full(n, np.nan)
    for j in range(n):
        if ref1[j] < 0:
            continue
        if ref0[j] >= 0:
            r0 = ax[ref0[j]]
        elif not np.isnan(fixed0[j, 0]):
            r0 = fixed0[j]
        else:
            continue
        u, r1 = ax[j], ax[ref1[j]]
        cx = r0[1] * r1[2] - r0[2] * r1[1]
        cy = r0[2] * r1[0] - r0[0] * r1[2]
        cz = r0[0] * r1[1] - r0[1] * r1[0]
        # numpy.einsum's 3-term dot product: 0 + ((x0 y0 + x2 y2) + x1 y1), so that a zero
        # sine has its sign (+0: an angle of pi, not -pi)
        s = 0.0 + ((u[0] * cx + u[2] * cz) + u[1] * cy)
        c = (0.0 + ((r0[0] * r1[0] + r0[2] * r1[2]) + r0[1] * r1[1])) \
            - (0.0 + ((u[0] * r0[0] + u[2] * r0[2]) + u[1] * r0[1])) \
            * (0.0 + ((u[0] * r1[0] + u[2] * r1[2]) + u[1] * r1[1]))
        absolute[j] = math.atan2(s, c)
    offset = np.empty(n)
    for j in range(n):
        offset[j] = math.pi - (math.pi - (absolute[j] - at_file[j])) % (2 * math.pi)
    extra = np.full(5, np.nan)
    if out_joint >= 0:
        extra[0] = math.pi - (math.pi - out_sign * absolute[out_joint]) % (2 * math.pi)
    if four[0] >= 0:
        for t in range(4):
            p, q = ax[four[(0, 0, 1, 2)[t]]], ax[four[(3, 1, 2, 3)[t]]]
            extra[1 + t] = math.atan2(_norm3(p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2],
                                             p[0] * q[1] - p[1] * q[0]), p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
    return absolute, offset, extra


