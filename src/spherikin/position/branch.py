"""Branch points of the loop equations, solved from their structure.

On a straight input path the solution curve of the loop equations F(x) = 0 (x: the free
tree angles and the path length lambda, F: n equations in n + 1 unknowns) is regular
where its Jacobian J = dF/dx has rank n. A *branch point* is where two solution curves
cross: J has rank n - 1 there (det dF/dq_free vanishes while lambda goes on). Points of
the curve next to it are only determined to about eps / (distance), so a branch point
cannot be located to full precision by sampling the curve; instead it is the solution of
the bordered system (the branch point with an unfolding parameter mu)::

    F(x) + mu psi = 0        (n)      psi: the left null vector of J
    J(x)^T psi    = 0        (n + 1)
    psi . psi - 1 = 0        (1)

in the 2n + 2 unknowns (x, psi, mu), which is regular at a branch point where the two
curves cross transversally (psi^T F'' restricted to the null space of J non-degenerate)
and has mu = 0 there. It is solved by Newton's method from a point close to it; the
Jacobian's block d(J^T psi)/dx (psi^T F'') is taken by central differences of the
analytic J, which only slows the quadratic convergence, not the accuracy: the residual
is evaluated exactly. At a fold (a turning point of lambda, psi^T dF/dlambda != 0) the
system has no solution with mu = 0, so a fold is never taken for a branch point.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Newton iterations allowed on the bordered system.
ITERATIONS = 20
#: Step of the central differences of J (radians).
HESSIAN_STEP = 1e-6
#: The bordered residual (and |mu|) at which the branch point is taken as solved.
RESIDUAL_TOL = 1e-14
#: How far (radians, in x) Newton may move from its start before the start is kept instead.
MAX_MOVE = 1e-4


def solve_branch_point(evaluate: Callable[[FloatArray], tuple[FloatArray, FloatArray]],
                       x0: FloatArray) -> FloatArray | None:
    """The branch point of F = 0 next to `x0`, by Newton on the bordered system, or None.

    Parameters
    ----------
    evaluate : callable x -> (F (n,), J (n, n + 1))
        The loop equations on the input path and their analytic Jacobian.
    x0 : ndarray, shape (n + 1,)
        A point near the branch point (e.g. located by bisection of det dF/dq_free).

    Returns
    -------
    ndarray, shape (n + 1,) or None
        The branch point; None where Newton does not converge within :data:`MAX_MOVE` of
        `x0` to a point with F = 0 and mu = 0 (no branch point there: e.g. a fold).
    """
    x = np.asarray(x0, dtype=float).copy()
    f, jac = evaluate(x)
    n = f.shape[0]
    if n == 0:
        return None
    psi = np.linalg.svd(jac)[0][:, -1]
    mu = 0.0
    best: tuple[float, FloatArray] | None = None
    for _ in range(ITERATIONS):
        f, jac = evaluate(x)
        g = np.concatenate([f + mu * psi, jac.T @ psi, [psi @ psi - 1.0]])
        res = float(np.max(np.abs(g)))
        if best is None or res < best[0]:
            best = (res, x.copy())
        if res <= RESIDUAL_TOL and abs(mu) <= RESIDUAL_TOL:
            break
        hess = _hessian(evaluate, x, psi)
        big = np.zeros((2 * n + 2, 2 * n + 2))
        big[:n, :n + 1] = jac
        big[:n, n + 1:2 * n + 1] = mu * np.eye(n)
        big[:n, -1] = psi
        big[n:2 * n + 1, :n + 1] = hess
        big[n:2 * n + 1, n + 1:2 * n + 1] = jac.T
        big[-1, n + 1:2 * n + 1] = 2.0 * psi
        try:
            delta = np.linalg.solve(big, -g)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(delta)):
            return None
        x = x + delta[:n + 1]
        psi = psi + delta[n + 1:2 * n + 1]
        mu = mu + float(delta[-1])
        if np.max(np.abs(x - x0)) > MAX_MOVE:
            return None
        if np.max(np.abs(delta)) <= 1e-16:
            break
    f, jac = evaluate(x)
    g = np.concatenate([f + mu * psi, jac.T @ psi, [psi @ psi - 1.0]])
    if float(np.max(np.abs(g))) > 1e3 * RESIDUAL_TOL or abs(mu) > 1e3 * RESIDUAL_TOL:
        return None
    return x


def _hessian(evaluate: Callable[[FloatArray], tuple[FloatArray, FloatArray]], x: FloatArray,
             psi: FloatArray) -> FloatArray:
    """d(J(x)^T psi)/dx (the Hessian of psi . F), by central differences of J."""
    m = x.shape[0]
    out = np.empty((m, m))
    for i in range(m):
        e = np.zeros(m)
        e[i] = HESSIAN_STEP
        jp = evaluate(x + e)[1]
        jm = evaluate(x - e)[1]
        out[:, i] = (jp.T @ psi - jm.T @ psi) / (2.0 * HESSIAN_STEP)
    return 0.5 * (out + out.T)


__all__ = ["solve_branch_point"]
