"""Compiled linear algebra of the analysis kernel, on blocks of poses (one pose per lane).

Arrays are structure-of-arrays, the pose of the block last (``[..., e]``), so that the
innermost loops run over the poses and compile to vector instructions (see
:mod:`spherikin.backends.lanes`). The null space of the loop equations comes from a
Householder QR of C^T; the rank measures, smallest singular values of [C; X], from the
Gram matrix of [C; X] in the basis of that QR (Householder tridiagonalisation,
Laguerre's method) or, where they are below 0.1, as ||[C; X] y|| for the singular
vector y of inverse iteration on that Gram matrix (to the absolute accuracy of LAPACK's);
one-sided Jacobi on the pose's own matrix where Laguerre's method does not settle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .jit import njit


@njit
def _jacobi_columns(w: Any, m: int, n: int) -> float:  # pragma: no cover
    """Smallest singular value of w[:m, :n] (m >= n) by one-sided Jacobi on its columns
    (absolute accuracy of the order of eps ||w||, like LAPACK's)."""
    for _sweep in range(40):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(m):
                    alpha += w[i, p] * w[i, p]
                    beta += w[i, q] * w[i, q]
                    gamma += w[i, p] * w[i, q]
                if abs(gamma) <= 2e-15 * math.sqrt(alpha * beta) or gamma == 0.0:
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(m):
                    wp = w[i, p]
                    wq = w[i, q]
                    w[i, p] = c * wp - s * wq
                    w[i, q] = s * wp + c * wq
        if not rotated:
            break
    smallest = np.inf
    for j in range(n):
        s2 = 0.0
        for i in range(m):
            s2 += w[i, j] * w[i, j]
        smallest = min(smallest, s2)
    return math.sqrt(smallest)


@njit
def qr_lanes(a: Any, m: int, n: int, nb: int, vs: Any, vnorm: Any, count: Any, d: Any,
             f: Any) -> None:  # pragma: no cover
    """In-place Householder QR of a[:m, :n, e] (m >= n) for each pose e < nb: R in the
    upper triangle; the reflectors in vs[k, k:m, e] with squared norms vnorm[k, e] (0: no
    reflector); count[e] the number of reflectors applied (det Q = (-1)^count).
    d, f: scratch (B,)."""
    for e in range(nb):
        count[e] = 0
    for k in range(n):
        for e in range(nb):
            d[e] = 0.0
        for i in range(k, m):
            for e in range(nb):
                d[e] += a[i, k, e] * a[i, k, e]
        for e in range(nb):
            norm = math.sqrt(d[e])
            f[e] = -norm if a[k, k, e] >= 0 else norm
        for i in range(k, m):
            for e in range(nb):
                vs[k, i, e] = a[i, k, e]
        for e in range(nb):
            vs[k, k, e] -= f[e]
            d[e] = 0.0
        for i in range(k, m):
            for e in range(nb):
                d[e] += vs[k, i, e] * vs[k, i, e]
        for e in range(nb):
            vnorm[k, e] = d[e]
            count[e] += 1 if d[e] != 0.0 else 0
        for j in range(k, n):
            for e in range(nb):
                d[e] = 0.0
            for i in range(k, m):
                for e in range(nb):
                    d[e] += vs[k, i, e] * a[i, j, e]
            for e in range(nb):
                vn = vnorm[k, e]
                f[e] = 2.0 * d[e] / vn if vn != 0.0 else 0.0
            for i in range(k, m):
                for e in range(nb):
                    a[i, j, e] -= f[e] * vs[k, i, e]


@njit
def reflect_lanes(x: Any, r: int, n_j: int, m_rows: int, nb: int, vs: Any, vnorm: Any, d: Any, f: Any,
                  backwards: bool) -> None:  # pragma: no cover
    """Row r of x[:, :n_j, e] times Q (the reflectors in order; ``backwards``: Q times the
    column x[r], the reflectors in reverse order), where C^T = Q R is the QR of qr_lanes."""
    for kk in range(m_rows):
        k = m_rows - 1 - kk if backwards else kk
        for e in range(nb):
            d[e] = 0.0
        for i in range(k, n_j):
            for e in range(nb):
                d[e] += vs[k, i, e] * x[r, i, e]
        for e in range(nb):
            vn = vnorm[k, e]
            f[e] = 2.0 * d[e] / vn if vn != 0.0 else 0.0
        for i in range(k, n_j):
            for e in range(nb):
                x[r, i, e] -= f[e] * vs[k, i, e]


@njit
def _tri_smallest_lanes(g: Any, n: int, cnt: int, v: Any, pw: Any, sc: Any, lam: Any,
                        state: Any) -> None:  # pragma: no cover
    """Smallest eigenvalue lam[q] of the symmetric g[:n, :n, q] (destroyed) for q < cnt:
    Householder tridiagonalisation, then Laguerre's method on the tridiagonal
    characteristic polynomial from 0 (for a real-rooted polynomial it increases
    monotonically to the smallest root, cubically; g positive semidefinite). Absolute
    accuracy about eps ||g||; lam = -1 where it does not settle. sc: scratch (8, C)."""
    for k in range(n - 2):
        for q in range(cnt):
            sc[0, q] = 0.0
        for i in range(k + 1, n):
            for q in range(cnt):
                sc[0, q] += g[i, k, q] * g[i, k, q]
        for i in range(k + 1, n):
            for q in range(cnt):
                v[i, q] = g[i, k, q]
        for q in range(cnt):
            x0 = g[k + 1, k, q]
            root = math.sqrt(sc[0, q])
            alpha = -root if x0 >= 0 else root
            sc[1, q] = alpha
            v[k + 1, q] -= alpha
            sc[2, q] = 0.0
        for i in range(k + 1, n):
            for q in range(cnt):
                sc[2, q] += v[i, q] * v[i, q]
        for q in range(cnt):
            sc[3, q] = 0.0  # kv
        for i in range(k + 1, n):
            for q in range(cnt):
                sc[4, q] = 0.0
            for j in range(k + 1, n):
                for q in range(cnt):
                    sc[4, q] += g[i, j, q] * v[j, q]
            for q in range(cnt):
                vn = sc[2, q]
                pw[i, q] = 2.0 * sc[4, q] / vn if vn != 0.0 else 0.0
                sc[3, q] += v[i, q] * pw[i, q]
        for q in range(cnt):
            vn = sc[2, q]
            sc[3, q] = sc[3, q] / vn if vn != 0.0 else 0.0
        for i in range(k + 1, n):
            for q in range(cnt):
                pw[i, q] -= sc[3, q] * v[i, q]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                for q in range(cnt):
                    g[i, j, q] -= v[i, q] * pw[j, q] + pw[i, q] * v[j, q]
        for q in range(cnt):
            old = g[k + 1, k, q]
            g[k + 1, k, q] = sc[1, q] if sc[2, q] != 0.0 else old
    # Laguerre's method from 0; state: 0 running, 1 settled (lam), 2 failed (-1)
    for q in range(cnt):
        lam[q] = 0.0
        state[q] = 0
    for _it in range(60):
        for q in range(cnt):
            sc[0, q] = 1.0  # p0
            sc[1, q] = 0.0  # dp0
            sc[2, q] = 0.0  # ddp0
            sc[3, q] = g[0, 0, q] - lam[q]  # p1
            sc[4, q] = -1.0  # dp1
            sc[5, q] = 0.0  # ddp1
        for k in range(1, n):
            for q in range(cnt):
                e2 = g[k, k - 1, q] * g[k, k - 1, q]
                dk = g[k, k, q] - lam[q]
                p0, dp0, ddp0, p1, dp1, ddp1 = sc[0, q], sc[1, q], sc[2, q], sc[3, q], sc[4, q], sc[5, q]
                sc[0, q], sc[1, q], sc[2, q] = p1, dp1, ddp1
                sc[3, q] = dk * p1 - e2 * p0
                sc[4, q] = -p1 + dk * dp1 - e2 * dp0
                sc[5, q] = -2.0 * dp1 + dk * ddp1 - e2 * ddp0
        running = 0
        for q in range(cnt):
            p1, dp1, ddp1 = sc[3, q], sc[4, q], sc[5, q]
            gg = dp1 / p1
            hh = gg * gg - ddp1 / p1
            rad = (n - 1) * (n * hh - gg * gg)
            den = gg - math.sqrt(max(0.0, rad))
            step = -n / den
            at_root = p1 <= 0.0
            finite = (abs(p1) < np.inf) & (abs(dp1) < np.inf) & (abs(ddp1) < np.inf)
            fail = (not at_root) & ((not finite) | (den == 0.0))
            done = at_root | ((not fail) & (step <= 4e-16 * lam[q]))
            st = state[q]
            now = lam[q]
            state[q] = st if st != 0 else (2 if fail else (1 if done else 0))
            lam[q] = now + step if ((st == 0) & (not fail) & (not done)) else now
            running += 1 if state[q] == 0 else 0
        if running == 0:
            break
    for q in range(cnt):
        now = lam[q]
        lam[q] = now if state[q] == 1 else -1.0


@njit
def rank_lanes(r: Any, m_rows: int, n_j: int, x: Any, n_x: int, lanes: Any, cnt: int, g: Any, v: Any, pw: Any,
               sc: Any, lam: Any, state: Any, w: Any, out: Any) -> None:  # pragma: no cover
    """out[lanes[q]] = the smallest of the n_j singular values of [C; X] of pose lanes[q],
    q < cnt, from the QR C^T = Q R (R the upper triangle of r[:m_rows, :m_rows, e]) and
    the rows of X Q (x[:n_x, :, e]): in the Q basis the matrix is [[R^T, 0], [X Q]], whose
    Gram matrix is [[R R^T, 0], [0, 0]] + (X Q)^T (X Q). The Gram route where the value
    is at least 0.1 (absolute error about 1e-15), the Rayleigh quotient of its inverse
    iteration below (:func:`_rayleigh_lanes`), one-sided Jacobi on the pose's matrix
    where Laguerre's method does not settle (w: scratch (m_rows + n_x, n_j))."""
    if m_rows + n_x < n_j:
        for q in range(cnt):
            out[lanes[q]] = 0.0
        return
    every = cnt > 0 and lanes[cnt - 1] == cnt - 1  # lanes 0..cnt-1: no gather
    for i in range(n_j):
        for j in range(i, n_j):
            for q in range(cnt):
                g[i, j, q] = 0.0
            if j < m_rows:
                for k in range(j, m_rows):
                    if every:
                        for q in range(cnt):
                            g[i, j, q] += r[i, k, q] * r[j, k, q]
                    else:
                        for q in range(cnt):
                            e = lanes[q]
                            g[i, j, q] += r[i, k, e] * r[j, k, e]
            for t in range(n_x):
                if every:
                    for q in range(cnt):
                        g[i, j, q] += x[t, i, q] * x[t, j, q]
                else:
                    for q in range(cnt):
                        e = lanes[q]
                        g[i, j, q] += x[t, i, e] * x[t, j, e]
            for q in range(cnt):
                g[j, i, q] = g[i, j, q]
    _tri_smallest_lanes(g, n_j, cnt, v, pw, sc, lam, state)
    small = 0
    for q in range(cnt):
        e = lanes[q]
        now = lam[q]
        out[e] = math.sqrt(now) if now >= 1e-2 else -1.0
        state[small] = q
        small += 1 if (now < 1e-2) & (now >= 0.0) else 0
    if small:
        _rayleigh_lanes(r, m_rows, n_j, x, n_x, lanes, state, small, lam, g, v, pw, sc, out)
    for q in range(cnt):
        e = lanes[q]
        if lam[q] >= 0.0:
            continue
        for i in range(m_rows):
            for j in range(n_j):
                w[i, j] = r[j, i, e] if j <= i else 0.0
        for t in range(n_x):
            for j in range(n_j):
                w[m_rows + t, j] = x[t, j, e]
        out[e] = _jacobi_columns(w, m_rows + n_x, n_j)


@njit
def _rayleigh_lanes(r: Any, m_rows: int, n_j: int, x: Any, n_x: int, lanes: Any, sel: Any, cnt: int, lam: Any,
                    g: Any, y: Any, z: Any, sc: Any, out: Any) -> None:  # pragma: no cover
    """out[e] for e = lanes[sel[p]], p < cnt: the smallest singular value of [C; X] as
    ||M y|| for the unit vector y of two steps of inverse iteration on G - lam I (G the
    Gram matrix, lam[sel[p]] >= 0 its smallest eigenvalue from below, by Laguerre;
    Cholesky, a pivot below 1e-15 trace(G) raised to it), M = [[R^T, 0], [X Q]] itself:
    the value is good to about eps ||M|| absolute, like LAPACK's (the error of y enters
    squared), where sqrt(lam) is good to eps ||G|| / sigma only."""
    for i in range(n_j):
        for j in range(i, n_j):
            for p in range(cnt):
                g[i, j, p] = 0.0
            if j < m_rows:
                for k in range(j, m_rows):
                    for p in range(cnt):
                        e = lanes[sel[p]]
                        g[i, j, p] += r[i, k, e] * r[j, k, e]
            for t in range(n_x):
                for p in range(cnt):
                    e = lanes[sel[p]]
                    g[i, j, p] += x[t, i, e] * x[t, j, e]
            for p in range(cnt):
                g[j, i, p] = g[i, j, p]
    for p in range(cnt):
        sc[0, p] = 0.0
        sc[2, p] = lam[sel[p]]
    for i in range(n_j):
        for p in range(cnt):
            sc[0, p] += g[i, i, p]
    # G - lam I = L L^T, L in the lower triangle of g
    for j in range(n_j):
        for p in range(cnt):
            sc[1, p] = g[j, j, p] - sc[2, p]
        for k in range(j):
            for p in range(cnt):
                sc[1, p] -= g[j, k, p] * g[j, k, p]
        for p in range(cnt):
            floor = 1e-15 * sc[0, p]
            d = sc[1, p]
            g[j, j, p] = math.sqrt(max(floor, d))
        for i in range(j + 1, n_j):
            for p in range(cnt):
                sc[1, p] = g[i, j, p]
            for k in range(j):
                for p in range(cnt):
                    sc[1, p] -= g[i, k, p] * g[j, k, p]
            for p in range(cnt):
                g[i, j, p] = sc[1, p] / g[j, j, p]
    for i in range(n_j):
        for p in range(cnt):
            y[i, p] = 1.0
    for _it in range(2):
        for i in range(n_j):  # L z = y
            for p in range(cnt):
                sc[1, p] = y[i, p]
            for k in range(i):
                for p in range(cnt):
                    sc[1, p] -= g[i, k, p] * z[k, p]
            for p in range(cnt):
                z[i, p] = sc[1, p] / g[i, i, p]
        for ii in range(n_j):  # L^T y = z
            i = n_j - 1 - ii
            for p in range(cnt):
                sc[1, p] = z[i, p]
            for k in range(i + 1, n_j):
                for p in range(cnt):
                    sc[1, p] -= g[k, i, p] * y[k, p]
            for p in range(cnt):
                y[i, p] = sc[1, p] / g[i, i, p]
        for p in range(cnt):
            sc[1, p] = 0.0
        for i in range(n_j):
            for p in range(cnt):
                sc[1, p] += y[i, p] * y[i, p]
        for p in range(cnt):
            sc[1, p] = 1.0 / math.sqrt(sc[1, p])
        for i in range(n_j):
            for p in range(cnt):
                y[i, p] *= sc[1, p]
    # ||M y||^2: the rows of R^T, then those of X Q
    for p in range(cnt):
        sc[1, p] = 0.0
    for i in range(m_rows):
        for p in range(cnt):
            sc[3, p] = 0.0
        for k in range(i + 1):
            for p in range(cnt):
                sc[3, p] += r[k, i, lanes[sel[p]]] * y[k, p]
        for p in range(cnt):
            sc[1, p] += sc[3, p] * sc[3, p]
    for t in range(n_x):
        for p in range(cnt):
            sc[3, p] = 0.0
        for j in range(n_j):
            for p in range(cnt):
                sc[3, p] += x[t, j, lanes[sel[p]]] * y[j, p]
        for p in range(cnt):
            sc[1, p] += sc[3, p] * sc[3, p]
    for p in range(cnt):
        out[lanes[sel[p]]] = math.sqrt(sc[1, p])
