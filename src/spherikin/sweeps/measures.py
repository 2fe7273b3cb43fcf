"""The signed measures whose sign changes bracket the singularities, for Brent's method.

For a mechanism with the spherical Gruebler count, the loop equations C (J - n rows)
and the n input rows E make a square matrix; ``f_II = det([C; E])`` changes sign where
the inputs locked let the output move (type II). For type I, let x_i be the motion of
the i-th single-input mechanism (all other inputs locked), the cofactor vector of
[C; E without row i] (a polynomial in the pose: continuous, with no sign ambiguity),
and W = Omega [x_1 .. x_n] (3 x n) the output velocities of these motions
(:func:`spherikin.kinematics.velocity.output_velocities`). Type I is where W loses
rank; between two poses p, q the sign of ``det(W_p^T W_q)`` tells whether it was
crossed, and ``g(q) = det(W_p^T W(q))`` is the signed function that Brent's method
zeroes (``W_p`` held fixed). At a dead centre of the position analysis (a fold of a
dyad: the boundary of the assembled region, type II) the signed function is the
dyad's discriminant (:class:`spherikin.sweeps.poser.Poser`).

Where [C; E] is not square (a mechanism without the spherical Gruebler count,
:func:`spherikin.kinematics.velocity.is_square`) the signed measures do not exist.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..kinematics.velocity import output_velocities, stack_det, type_ii_measure
from ..model import Mechanism

FloatArray = NDArray[np.float64]


def type_i_crossing(w_p: FloatArray, w_q: FloatArray) -> FloatArray:
    """g = det(W_p^T W_q): negative where type I lies between poses p and q.

    Parameters
    ----------
    w_p, w_q : ndarray, shape (..., 3, n)
        :func:`~spherikin.kinematics.velocity.output_velocities` at the two poses
        (rad/s of the output per rad/s of each input).

    Returns
    -------
    ndarray, shape (...)
        Positive at q = p (a Gram determinant), zero where W_q loses rank.
    """
    w_p, w_q = np.asarray(w_p, dtype=float), np.asarray(w_q, dtype=float)
    n = w_p.shape[-1]
    if n == 1:
        return np.sum(w_p[..., 0] * w_q[..., 0], axis=-1)
    if n == 2:
        # (w1p . w1q)(w2p . w2q) - (w1p . w2q)(w2p . w1q) = (w1p x w2p) . (w1q x w2q)
        a, b, c, d = w_p[..., 0], w_p[..., 1], w_q[..., 0], w_q[..., 1]
        return ((a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]) * (c[..., 1] * d[..., 2] - c[..., 2] * d[..., 1])
                + (a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]) * (c[..., 2] * d[..., 0] - c[..., 0] * d[..., 2])
                + (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) * (c[..., 0] * d[..., 1] - c[..., 1] * d[..., 0]))
    if n == 3:
        return np.linalg.det(w_p) * np.linalg.det(w_q)
    return stack_det(np.einsum("...ak,...al->...kl", w_p, w_q))


def signed_measures(mech: Mechanism, axes: FloatArray, reference: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """The signed type I and type II measures of poses.

    Parameters
    ----------
    mech : Mechanism
        With the spherical Gruebler count.
    axes : ndarray, shape (..., J, 3)
        Unit joint axes of the poses.
    reference : ndarray, shape (..., 3, n), optional
        W_p of a reference pose; by default each pose's own (then f_I >= 0).

    Returns
    -------
    f_i, f_ii : ndarray, shape (...)
        ``det(W_p^T W)`` and ``det([C; E])``.
    """
    w = output_velocities(mech, axes)
    ref = w if reference is None else reference
    return type_i_crossing(ref, w), type_ii_measure(mech, axes)


__all__ = ["signed_measures", "type_i_crossing"]
