"""Steps of the compiled analysis over a block of poses at once, one pose per SIMD lane.

Every array of a block is structure-of-arrays: its last index is the pose of the block
(``[..., e]``, contiguous), so each step below is a loop over the plan's tables (joints,
Kennedy steps, candidate circles) around an innermost loop over the poses, which the
compiler turns into vector instructions (four or eight poses per instruction). Decisions
that differ between poses are selects, not branches; no step allocates.

The arithmetic of each pose is that of the per-pose formulas of
:mod:`spherikin.backends.jit` and of the reference (:mod:`spherikin.backends.reference`),
in the same order, except that a vector is normalised by one division and three
products (a rounding's difference); every decision is taken on the same values.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..tolerances import KENNEDY_TOL, SHELL_ATOL, TRIPLE_TOL
from .jit import njit

NAN = np.nan


@njit(inline="always")
def lane_sign(x: float, y: float, z: float) -> float:  # pragma: no cover
    """:func:`spherikin.backends.jit.shell_sign` as a select (no branch)."""
    sz = 1.0 if z > 0 else (-1.0 if z < 0 else 0.0)
    sy = 1.0 if y > 0 else -1.0
    sx = 1.0 if x > 0 else -1.0
    return sx if abs(x) > SHELL_ATOL else (sy if abs(y) > SHELL_ATOL else sz)


@njit(inline="always")
def lane_sine(p0: float, p1: float, p2: float, q0: float, q1: float, q2: float) -> float:  # pragma: no cover
    """:func:`spherikin.backends.jit.sine3` of two scalar triples."""
    x = p1 * q2 - p2 * q1
    y = p2 * q0 - p0 * q2
    z = p0 * q1 - p1 * q0
    s = math.sqrt(x * x + y * y + z * z)
    return 0.0 if math.isnan(s) else s


@njit(inline="always")
def lane_ssine(p0: float, p1: float, p2: float, q0: float, q1: float, q2: float, n0: float, n1: float,
               n2: float) -> float:  # pragma: no cover
    """:func:`spherikin.backends.jit.ssine` of scalar triples."""
    x = p1 * q2 - p2 * q1
    y = p2 * q0 - p0 * q2
    z = p0 * q1 - p1 * q0
    return x * n0 + y * n1 + z * n2


@njit(inline="always")
def lane_normal(p0: float, p1: float, p2: float, q0: float, q1: float, q2: float, r0: float, r1: float,
                r2: float) -> tuple[float, float, float]:  # pragma: no cover
    """:func:`spherikin.backends.jit.triple_normal` of scalar triples."""
    c00, c01, c02 = p1 * q2 - p2 * q1, p2 * q0 - p0 * q2, p0 * q1 - p1 * q0
    c10, c11, c12 = q1 * r2 - q2 * r1, q2 * r0 - q0 * r2, q0 * r1 - q1 * r0
    c20, c21, c22 = r1 * p2 - r2 * p1, r2 * p0 - r0 * p2, r0 * p1 - r1 * p0
    l0 = math.sqrt(c00 * c00 + c01 * c01 + c02 * c02)
    l1 = math.sqrt(c10 * c10 + c11 * c11 + c12 * c12)
    l2 = math.sqrt(c20 * c20 + c21 * c21 + c22 * c22)
    bad = math.isnan(l0) | math.isnan(l1) | math.isnan(l2)
    first = (l0 >= l1) & (l0 >= l2)
    second = l1 >= l2
    best = l0 if first else (l1 if second else l2)
    x = c00 if first else (c10 if second else c20)
    y = c01 if first else (c11 if second else c21)
    z = c02 if first else (c12 if second else c22)
    bad = bad | (not best > TRIPLE_TOL)
    inv = 1.0 / best
    return (NAN if bad else x * inv), (NAN if bad else y * inv), (NAN if bad else z * inv)


@njit
def kennedy_lanes(s: int, nb: int, ax: Any, nn: int, prim: Any, n_prim: Any, steps: Any, n_steps: Any,
                  cand: Any, n_cand: Any, geo: Any, wt: Any, normals: Any, cw: Any,
                  best: Any) -> None:  # pragma: no cover
    """The Kennedy construction of sub-mechanism s (:func:`spherikin.kinematics.poles.kennedy_poles`)
    for poses 0..nb-1 of the block: geo[a, b, :, e] the pole of bodies a, b (NaN where
    undetermined), wt[a, b, e] its propagated weight. Each secondary pole is taken from
    the pair of candidate circles of largest weight (a joint axis weighs 1; a circle the
    sine of its two poles times their lesser weight; an intersection the sine of its
    circles times the lesser circle); a retry step keeps the first pass's pole unless
    the new one is better conditioned."""
    for a in range(nn):
        for b in range(nn):
            for c in range(3):
                for e in range(nb):
                    geo[a, b, c, e] = NAN
            for e in range(nb):
                wt[a, b, e] = 0.0
    for t in range(n_prim[s]):
        a, b, j = prim[s, t, 0], prim[s, t, 1], prim[s, t, 2]
        for e in range(nb):
            x, y, z = ax[j, 0, e], ax[j, 1, e], ax[j, 2, e]
            sg = lane_sign(x, y, z)
            geo[a, b, 0, e] = x * sg + 0.0
            geo[a, b, 1, e] = y * sg + 0.0
            geo[a, b, 2, e] = z * sg + 0.0
            geo[b, a, 0, e] = x * sg + 0.0
            geo[b, a, 1, e] = y * sg + 0.0
            geo[b, a, 2, e] = z * sg + 0.0
            wt[a, b, e] = 1.0
            wt[b, a, e] = 1.0
    for t in range(n_steps[s]):
        a, b, retry = steps[s, t, 0], steps[s, t, 1], steps[s, t, 2] == 1
        m = n_cand[s, t]
        for u in range(m):
            c = cand[s, t, u]
            for e in range(nb):
                x0 = geo[a, c, 1, e] * geo[c, b, 2, e] - geo[a, c, 2, e] * geo[c, b, 1, e]
                x1 = geo[a, c, 2, e] * geo[c, b, 0, e] - geo[a, c, 0, e] * geo[c, b, 2, e]
                x2 = geo[a, c, 0, e] * geo[c, b, 1, e] - geo[a, c, 1, e] * geo[c, b, 0, e]
                ln = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
                ok = (ln > KENNEDY_TOL) & (abs(ln) < np.inf)
                inv = 1.0 / ln
                normals[u, 0, e] = x0 * inv if ok else NAN
                normals[u, 1, e] = x1 * inv if ok else NAN
                normals[u, 2, e] = x2 * inv if ok else NAN
                cw[u, e] = (0.0 if math.isnan(ln) else ln) * min(wt[a, c, e], wt[c, b, e])
        for e in range(nb):
            best[0, e] = 0.0
            best[1, e] = 0.0
            best[2, e] = NAN
            best[3, e] = NAN
            best[4, e] = NAN
        for u in range(m):
            for v in range(u + 1, m):
                for e in range(nb):
                    x0 = normals[u, 1, e] * normals[v, 2, e] - normals[u, 2, e] * normals[v, 1, e]
                    x1 = normals[u, 2, e] * normals[v, 0, e] - normals[u, 0, e] * normals[v, 2, e]
                    x2 = normals[u, 0, e] * normals[v, 1, e] - normals[u, 1, e] * normals[v, 0, e]
                    q = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
                    q = 0.0 if math.isnan(q) else q
                    w_ = q * min(cw[u, e], cw[v, e])
                    c0, c1, c2, c3, c4 = best[0, e], best[1, e], best[2, e], best[3, e], best[4, e]
                    take = w_ > c1
                    best[0, e] = q if take else c0
                    best[1, e] = w_ if take else c1
                    best[2, e] = x0 if take else c2
                    best[3, e] = x1 if take else c3
                    best[4, e] = x2 if take else c4
        for e in range(nb):
            bq = best[0, e]
            ok = bq > KENNEDY_TOL
            inv = 1.0 / bq
            x, y, z = best[2, e] * inv, best[3, e] * inv, best[4, e] * inv
            sg = lane_sign(x, y, z)
            p0 = x * sg + 0.0 if ok else NAN
            p1 = y * sg + 0.0 if ok else NAN
            p2 = z * sg + 0.0 if ok else NAN
            bw = best[1, e]
            bw = bw if ok else 0.0
            g0, g1, g2, w0 = geo[a, b, 0, e], geo[a, b, 1, e], geo[a, b, 2, e], wt[a, b, e]
            keep = retry & (not math.isnan(g0)) & (w0 >= bw)
            p0 = g0 if keep else p0
            p1 = g1 if keep else p1
            p2 = g2 if keep else p2
            bw = w0 if keep else bw
            geo[a, b, 0, e] = p0
            geo[a, b, 1, e] = p1
            geo[a, b, 2, e] = p2
            geo[b, a, 0, e] = p0
            geo[b, a, 1, e] = p1
            geo[b, a, 2, e] = p2
            wt[a, b, e] = bw
            wt[b, a, e] = bw


@njit
def velocity_lanes(nb: int, ax: Any, path: Any, la: int, lb: int, x1: Any, om: Any) -> None:  # pragma: no cover
    """om[:, e]: the angular velocity of link la relative to link lb in the motion x1[:, e]
    (the velocity map of :func:`spherikin.kinematics.velocity.link_velocity_map`)."""
    n_j = ax.shape[0]
    for c in range(3):
        for e in range(nb):
            om[c, e] = 0.0
    for j in range(n_j):
        rel = path[la, j] - path[lb, j]
        for e in range(nb):
            coef = rel * x1[j, e]
            om[0, e] += coef * ax[j, 0, e]
            om[1, e] += coef * ax[j, 1, e]
            om[2, e] += coef * ax[j, 2, e]


@njit
def pole_lanes(nb: int, ax: Any, path: Any, la: int, lb: int, ca: int, cb: int, x1: Any, geo: Any, tol: float,
               poles: Any, t: int, om: Any) -> None:  # pragma: no cover
    """poles[t, :, e]: the pole of links la, lb (bodies ca, cb) of each pose: the Kennedy
    pole where it is determined, else the direction of the relative angular velocity of
    the motion x1 (NaN where it is below tol, or where the two links are one body).
    om: scratch (3, B)."""
    if ca == cb:
        for c in range(3):
            for e in range(nb):
                poles[t, c, e] = NAN
        return
    velocity_lanes(nb, ax, path, la, lb, x1, om)
    for e in range(nb):
        w0, w1, w2 = om[0, e], om[1, e], om[2, e]
        n1 = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        moving = n1 > tol
        inv = 1.0 / n1
        u0, u1, u2 = w0 * inv, w1 * inv, w2 * inv
        sg = lane_sign(u0, u1, u2)
        g0, g1, g2 = geo[ca, cb, 0, e], geo[ca, cb, 1, e], geo[ca, cb, 2, e]
        v0 = u0 * sg + 0.0
        v1 = u1 * sg + 0.0
        v2 = u2 * sg + 0.0
        v0 = v0 if moving else NAN
        v1 = v1 if moving else NAN
        v2 = v2 if moving else NAN
        known = not math.isnan(g0)
        poles[t, 0, e] = g0 if known else v0
        poles[t, 1, e] = g1 if known else v1
        poles[t, 2, e] = g2 if known else v2


@njit
def relation_lanes(nb: int, ax: Any, path: Any, joint: int, o_link: int, k_link: int, same_fk: bool, tol: float,
                   poles: Any, x1: Any, scale: Any, res: Any, om: Any) -> None:  # pragma: no cover
    """The input-output relation of one single-dof (sub-)mechanism from its six poles
    (poles[0..5] = P_if, P_ok, P_oi, P_of, P_ik, P_kf) and its motion x1 (scaled to the
    cofactor motion by scale): res[0] ratio_poles, res[1] ratio_velocity, res[2..5]
    measures 8a, 8b, 9a, 9b, res[6] undetermined, res[7] paper_I, res[8] paper_II,
    res[9..11] P_ok, res[12..14] W (the output velocity of the cofactor motion),
    res[15] thetadot of it (:func:`spherikin.backends.reference.single_dof_kernel`).
    om: scratch (3, B)."""
    velocity_lanes(nb, ax, path, o_link, k_link, x1, om)
    # the coefficients a, b (into res[0], res[1] for the moment)
    if same_fk:
        for e in range(nb):
            if_0, if_1, if_2 = poles[0, 0, e], poles[0, 1, e], poles[0, 2, e]
            oi_0, oi_1, oi_2 = poles[2, 0, e], poles[2, 1, e], poles[2, 2, e]
            of_0, of_1, of_2 = poles[3, 0, e], poles[3, 1, e], poles[3, 2, e]
            na0, na1, na2 = lane_normal(oi_0, oi_1, oi_2, if_0, if_1, if_2, of_0, of_1, of_2)
            res[0, e] = lane_ssine(if_0, if_1, if_2, oi_0, oi_1, oi_2, na0, na1, na2)
            res[1, e] = lane_ssine(of_0, of_1, of_2, oi_0, oi_1, oi_2, na0, na1, na2)
    else:
        for e in range(nb):
            if_0, if_1, if_2 = poles[0, 0, e], poles[0, 1, e], poles[0, 2, e]
            ok_0, ok_1, ok_2 = poles[1, 0, e], poles[1, 1, e], poles[1, 2, e]
            oi_0, oi_1, oi_2 = poles[2, 0, e], poles[2, 1, e], poles[2, 2, e]
            of_0, of_1, of_2 = poles[3, 0, e], poles[3, 1, e], poles[3, 2, e]
            ik_0, ik_1, ik_2 = poles[4, 0, e], poles[4, 1, e], poles[4, 2, e]
            kf_0, kf_1, kf_2 = poles[5, 0, e], poles[5, 1, e], poles[5, 2, e]
            na0, na1, na2 = lane_normal(oi_0, oi_1, oi_2, if_0, if_1, if_2, of_0, of_1, of_2)
            nb0, nb1, nb2 = lane_normal(of_0, of_1, of_2, ok_0, ok_1, ok_2, kf_0, kf_1, kf_2)
            nc0, nc1, nc2 = lane_normal(if_0, if_1, if_2, ik_0, ik_1, ik_2, kf_0, kf_1, kf_2)
            nd0, nd1, nd2 = lane_normal(oi_0, oi_1, oi_2, ik_0, ik_1, ik_2, ok_0, ok_1, ok_2)
            f10 = lane_ssine(if_0, if_1, if_2, oi_0, oi_1, oi_2, na0, na1, na2)
            f11 = lane_ssine(of_0, of_1, of_2, kf_0, kf_1, kf_2, nb0, nb1, nb2)
            f12 = lane_ssine(of_0, of_1, of_2, oi_0, oi_1, oi_2, na0, na1, na2)
            f13 = lane_ssine(ok_0, ok_1, ok_2, kf_0, kf_1, kf_2, nb0, nb1, nb2)
            f20 = lane_ssine(if_0, if_1, if_2, kf_0, kf_1, kf_2, nc0, nc1, nc2)
            f21 = lane_ssine(ik_0, ik_1, ik_2, oi_0, oi_1, oi_2, nd0, nd1, nd2)
            f22 = lane_ssine(ik_0, ik_1, ik_2, kf_0, kf_1, kf_2, nc0, nc1, nc2)
            f23 = lane_ssine(ok_0, ok_1, ok_2, oi_0, oi_1, oi_2, nd0, nd1, nd2)
            q1 = min(abs(f10), abs(f11), abs(f12), abs(f13))
            q1 = -1.0 if math.isnan(f10) | math.isnan(f11) | math.isnan(f12) | math.isnan(f13) else q1
            q2 = min(abs(f20), abs(f21), abs(f22), abs(f23))
            q2 = -1.0 if math.isnan(f20) | math.isnan(f21) | math.isnan(f22) | math.isnan(f23) else q2
            use1 = q1 >= q2
            a1, b1, a2, b2 = f10 * f11, f12 * f13, f20 * f21, f22 * f23
            res[0, e] = a1 if use1 else a2
            res[1, e] = b1 if use1 else b2
    for e in range(nb):
        if_0, if_1, if_2 = poles[0, 0, e], poles[0, 1, e], poles[0, 2, e]
        ok_0, ok_1, ok_2 = poles[1, 0, e], poles[1, 1, e], poles[1, 2, e]
        oi_0, oi_1, oi_2 = poles[2, 0, e], poles[2, 1, e], poles[2, 2, e]
        of_0, of_1, of_2 = poles[3, 0, e], poles[3, 1, e], poles[3, 2, e]
        ik_0, ik_1, ik_2 = poles[4, 0, e], poles[4, 1, e], poles[4, 2, e]
        kf_0 = poles[5, 0, e]
        a_, b_ = res[0, e], res[1, e]
        in_sign = lane_sign(ax[joint, 0, e], ax[joint, 1, e], ax[joint, 2, e])
        has = (not math.isnan(b_)) & (abs(b_) > tol) & (not math.isnan(a_))
        ratio = a_ / b_ * in_sign
        res[0, e] = ratio if has else NAN
        o0, o1, o2 = om[0, e], om[1, e], om[2, e]
        thetadot = x1[joint, e]
        w_ok = (o0 * (0.0 if math.isnan(ok_0) else ok_0) + o1 * (0.0 if math.isnan(ok_1) else ok_1)
                + o2 * (0.0 if math.isnan(ok_2) else ok_2))
        ratio_v = w_ok / thetadot
        res[1, e] = ratio_v if abs(thetadot) > tol else NAN
        m8a = lane_sine(of_0, of_1, of_2, if_0, if_1, if_2)
        m8b = lane_sine(oi_0, oi_1, oi_2, ik_0, ik_1, ik_2)
        m9a = lane_sine(ok_0, ok_1, ok_2, ik_0, ik_1, ik_2)
        m9b = lane_sine(oi_0, oi_1, oi_2, of_0, of_1, of_2)
        und = math.isnan(if_0) | math.isnan(ok_0) | math.isnan(oi_0) | math.isnan(of_0)
        und = und | ((not same_fk) & (math.isnan(ik_0) | math.isnan(kf_0)))
        paper_i = (m8b <= tol) | ((not same_fk) & (m8a <= tol))
        paper_ii = (m9b <= tol) | ((not same_fk) & (m9a <= tol))
        res[2, e], res[3, e], res[4, e], res[5, e] = m8a, m8b, m9a, m9b
        res[6, e] = 1.0 if und else 0.0
        res[7, e] = 1.0 if (paper_i | und) else 0.0
        res[8, e] = 1.0 if (paper_ii | und) else 0.0
        res[9, e], res[10, e], res[11, e] = ok_0, ok_1, ok_2
        sc = scale[e]
        res[12, e], res[13, e], res[14, e] = o0 * sc, o1 * sc, o2 * sc
        res[15, e] = thetadot * sc
