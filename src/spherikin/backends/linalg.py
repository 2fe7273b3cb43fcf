"""Compiled linear algebra of the analysis kernel, pose by pose on tiny matrices.

The null space of the loop equations comes from a Householder QR of C^T; the rank
measures, smallest singular values of [C; X], from the Gram matrix of [C; X] in the basis
of that QR (Householder tridiagonalisation, Laguerre's method), or, where they are below
1e-2, from one-sided Jacobi (to the absolute accuracy of LAPACK's).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .jit import njit


@njit
def _householder(a: Any, m: int, n: int, vs: Any, vnorm: Any) -> int:  # pragma: no cover
    """In-place Householder QR of a[:m, :n] (m >= n): R in the upper triangle; the
    reflectors in vs[k, k:m] with squared norms vnorm[k] (0: skipped). Returns the
    number of reflectors applied (det Q = (-1)^count)."""
    count = 0
    for k in range(n):
        s = 0.0
        for i in range(k, m):
            s += a[i, k] * a[i, k]
        norm = math.sqrt(s)
        if norm == 0.0:
            vnorm[k] = 0.0
            continue
        alpha = -norm if a[k, k] >= 0 else norm
        for i in range(k, m):
            vs[k, i] = a[i, k]
        vs[k, k] -= alpha
        vn = 0.0
        for i in range(k, m):
            vn += vs[k, i] * vs[k, i]
        vnorm[k] = vn
        if vn == 0.0:
            continue
        count += 1
        for j in range(k, n):
            d = 0.0
            for i in range(k, m):
                d += vs[k, i] * a[i, j]
            f = 2.0 * d / vn
            for i in range(k, m):
                a[i, j] -= f * vs[k, i]
    return count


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
def _tri_smallest(g: Any, n: int, v: Any, pw: Any) -> float:  # pragma: no cover
    """Smallest eigenvalue of the symmetric g[:n, :n] (destroyed): Householder
    tridiagonalisation, then Newton's method on the tridiagonal characteristic
    polynomial from 0 (monotone for real-rooted polynomials; g must be positive
    semidefinite). Absolute accuracy about eps ||g||; -1 where Newton does not settle."""
    for k in range(n - 2):
        norm2 = 0.0
        for i in range(k + 1, n):
            norm2 += g[i, k] * g[i, k]
        if norm2 == 0.0:
            continue
        x0 = g[k + 1, k]
        alpha = -math.sqrt(norm2) if x0 >= 0 else math.sqrt(norm2)
        for i in range(k + 1, n):
            v[i] = g[i, k]
        v[k + 1] -= alpha
        vn = 0.0
        for i in range(k + 1, n):
            vn += v[i] * v[i]
        if vn == 0.0:
            continue
        kv = 0.0
        for i in range(k + 1, n):
            acc = 0.0
            for j in range(k + 1, n):
                acc += g[i, j] * v[j]
            pw[i] = 2.0 * acc / vn
            kv += v[i] * pw[i]
        kv /= vn
        for i in range(k + 1, n):
            pw[i] -= kv * v[i]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                g[i, j] -= v[i] * pw[j] + pw[i] * v[j]
        g[k + 1, k] = alpha
    # Laguerre's method from 0: for a real-rooted polynomial it increases monotonically to
    # the smallest root, cubically
    lam = 0.0
    for _it in range(60):
        p0, dp0, ddp0 = 1.0, 0.0, 0.0
        p1, dp1, ddp1 = g[0, 0] - lam, -1.0, 0.0
        for k in range(1, n):
            e2 = g[k, k - 1] * g[k, k - 1]
            dk = g[k, k] - lam
            p2 = dk * p1 - e2 * p0
            dp2 = -p1 + dk * dp1 - e2 * dp0
            ddp2 = -2.0 * dp1 + dk * ddp1 - e2 * ddp0
            p0, dp0, ddp0, p1, dp1, ddp1 = p1, dp1, ddp1, p2, dp2, ddp2
        if p1 <= 0.0:
            # at (or, by rounding, just past) the smallest root: p > 0 left of it
            return lam
        if not (np.isfinite(p1) and np.isfinite(dp1) and np.isfinite(ddp1)):
            return -1.0
        gg = dp1 / p1
        hh = gg * gg - ddp1 / p1
        rad = (n - 1) * (n * hh - gg * gg)
        den = gg - math.sqrt(max(0.0, rad))
        if den == 0.0:
            return -1.0
        step = -n / den
        if step <= 4e-16 * lam:
            return lam
        lam += step
    return -1.0


@njit
def _to_q_basis(x: Any, n_x: int, n_j: int, m_rows: int, vs: Any, vnorm: Any) -> None:  # pragma: no cover
    """Rows of x[:n_x, :n_j] times Q, where C^T = Q R is the QR whose reflectors are vs."""
    for r in range(n_x):
        for k in range(m_rows):
            if vnorm[k] == 0.0:
                continue
            d = 0.0
            for i in range(k, n_j):
                d += vs[k, i] * x[r, i]
            f = 2.0 * d / vnorm[k]
            for i in range(k, n_j):
                x[r, i] -= f * vs[k, i]


@njit
def _rank_measure(r: Any, m_rows: int, n_j: int, x: Any, n_x: int, g: Any, w: Any, v: Any,
                  pw: Any) -> float:  # pragma: no cover
    """Smallest of the n_j singular values of [C; X], from the QR C^T = Q R (R the upper
    triangle of r[:m_rows, :m_rows]) and X Q (rows of x): in the Q basis the matrix is
    [[R^T, 0], [X Q]], whose Gram matrix is [[R R^T, 0], [0, 0]] + (X Q)^T (X Q). The
    Gram route is used where the value is at least 1e-2 (relative error below 1e-13),
    one-sided Jacobi otherwise."""
    if m_rows + n_x < n_j:
        return 0.0
    for i in range(n_j):
        for j in range(i, n_j):
            acc = 0.0
            if j < m_rows:
                for k in range(j, m_rows):
                    acc += r[i, k] * r[j, k]
            for t in range(n_x):
                acc += x[t, i] * x[t, j]
            g[i, j] = acc
            g[j, i] = acc
    lam = _tri_smallest(g, n_j, v, pw)
    if lam >= 1e-4:
        return math.sqrt(lam)
    for i in range(m_rows):
        for j in range(n_j):
            w[i, j] = r[j, i] if j <= i else 0.0
    for t in range(n_x):
        for j in range(n_j):
            w[m_rows + t, j] = x[t, j]
    return _jacobi_columns(w, m_rows + n_x, n_j)


