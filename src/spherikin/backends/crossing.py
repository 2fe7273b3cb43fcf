"""The signed type I measures of a chunk of a sweep or map, compiled (numba).

``g = det(W_p^T W_q)`` of :func:`spherikin.sweeps.measures.type_i_crossing` (the
reference, NumPy), for every sample of a grid's rows at once: of each sample with itself
(``signed_I``), with the previous sample along the first swept input (``signed_I_step_<first>``)
and, for a map, along the second. The formulas are the reference's for one and two
inputs, a product of two 3 x 3 determinants (cofactors) for three; one pass over W, no
temporaries.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .jit import HAVE_NUMBA, njit, prange

FloatArray = NDArray[np.float64]

#: Rows of the grid per block of the parallel kernel.
ROW_BLOCK = 2048
#: The numbers of inputs (columns of W) the kernel handles.
MAX_INPUTS = 3


@njit(inline="always")
def _det3(w: Any, i: int) -> float:  # pragma: no cover
    return (w[i, 0, 0] * (w[i, 1, 1] * w[i, 2, 2] - w[i, 1, 2] * w[i, 2, 1])
            - w[i, 0, 1] * (w[i, 1, 0] * w[i, 2, 2] - w[i, 1, 2] * w[i, 2, 0])
            + w[i, 0, 2] * (w[i, 1, 0] * w[i, 2, 1] - w[i, 1, 1] * w[i, 2, 0]))


@njit(inline="always")
def _g(wp: Any, i: int, wq: Any, k: int) -> float:  # pragma: no cover
    """det(W_p^T W_q) of pose i of `wp` and pose k of `wq` (arrays (M, 3, n))."""
    n = wp.shape[2]
    if n == 1:
        return wp[i, 0, 0] * wq[k, 0, 0] + wp[i, 1, 0] * wq[k, 1, 0] + wp[i, 2, 0] * wq[k, 2, 0]
    if n == 2:
        a0, a1, a2 = wp[i, 0, 0], wp[i, 1, 0], wp[i, 2, 0]
        b0, b1, b2 = wp[i, 0, 1], wp[i, 1, 1], wp[i, 2, 1]
        c0, c1, c2 = wq[k, 0, 0], wq[k, 1, 0], wq[k, 2, 0]
        d0, d1, d2 = wq[k, 0, 1], wq[k, 1, 1], wq[k, 2, 1]
        return ((a1 * b2 - a2 * b1) * (c1 * d2 - c2 * d1) + (a2 * b0 - a0 * b2) * (c2 * d0 - c0 * d2)
                + (a0 * b1 - a1 * b0) * (c0 * d1 - c1 * d0))
    return _det3(wp, i) * _det3(wq, k)


@njit
def _crossing_rows(lo: int, hi: int, cols: int, w: Any, prev: Any, has_prev: bool, second: bool, g_self: Any,
                   step0: Any, step1: Any) -> None:  # pragma: no cover
    """Rows lo to hi of a grid of `cols` samples per row (W flat, row-major)."""
    for r in range(lo, hi):
        for c in range(cols):
            i = r * cols + c
            g_self[i] = _g(w, i, w, i)
            if r > 0:
                step0[i] = _g(w, i - cols, w, i)
            elif has_prev:
                step0[i] = _g(prev, c, w, i)
            else:
                step0[i] = np.nan
            if second:
                step1[i] = _g(w, i - 1, w, i) if c > 0 else np.nan


@njit(parallel=True)
def crossing_kernel(rows: int, cols: int, w: Any, prev: Any, has_prev: bool, second: bool, g_self: Any, step0: Any,
                    step1: Any) -> None:  # pragma: no cover
    """Every row of the grid, in contiguous blocks of rows over the threads."""
    n_blocks = max(1, min(256, rows, (rows * cols) // ROW_BLOCK))
    for blk in prange(n_blocks):
        _crossing_rows((rows * blk) // n_blocks, (rows * (blk + 1)) // n_blocks, cols, w, prev, has_prev, second,
                       g_self, step0, step1)


def type_i_crossings(w: FloatArray, prev: FloatArray | None = None,
                     second: bool = False) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """The signed type I measures of a chunk of rows of a sweep or map.

    Parameters
    ----------
    w : ndarray, shape (rows, [cols,] 3, n)
        W of every sample (:func:`spherikin.kinematics.velocity.output_velocities`),
        n at most :data:`MAX_INPUTS`.
    prev : ndarray, shape ([cols,] 3, n), optional
        W of the row before the chunk (the first row's steps; NaN without it).
    second : bool
        Also the steps along the second swept input (a map).

    Returns
    -------
    g_self : ndarray, shape (rows, [cols])
        det(W^T W) of each sample.
    step0 : ndarray, shape (rows, [cols])
        det(W_prev^T W) with the previous sample along the first input.
    step1 : ndarray, shape (rows, cols), or None
        Along the second input (NaN in the first column); None unless `second`.

    Raises
    ------
    RuntimeError
        Without numba.
    ValueError
        For more than :data:`MAX_INPUTS` inputs.
    """
    if not HAVE_NUMBA:  # pragma: no cover - exercised where numba is missing
        raise RuntimeError("type_i_crossings needs numba")
    w = np.asarray(w, dtype=float)
    n = w.shape[-1]
    if not 1 <= n <= MAX_INPUTS:
        raise ValueError(f"type_i_crossings handles 1 to {MAX_INPUTS} inputs, got {n}")
    grid = w.shape[:-2]
    rows = grid[0] if grid else 1
    cols = int(np.prod(grid[1:])) if len(grid) > 1 else 1
    flat = np.ascontiguousarray(w.reshape(rows * cols, 3, n))
    has_prev = prev is not None
    before = np.ascontiguousarray(np.asarray(prev, dtype=float).reshape(cols, 3, n)) if has_prev else flat[:0]
    g_self = np.empty(rows * cols)
    step0 = np.empty(rows * cols)
    step1 = np.empty(rows * cols if second else 0)
    if rows * cols:
        args = (cols, flat, before, has_prev, second, g_self, step0, step1)
        crossing_kernel(rows, *args)  # one entry point for every chunk (a small one is one block)
    return g_self.reshape(grid), step0.reshape(grid), (step1.reshape(grid) if second else None)


__all__ = ["MAX_INPUTS", "crossing_kernel", "type_i_crossings"]
