"""Velocity analysis: the loop equations, their null space, relative angular velocities.

For joint axes u_j (unit, frame coordinates) and joint rates thetadot_j, each
independent loop gives three scalar equations (``docs/method.md``, section 2)::

    sum_j s_j thetadot_j u_j = 0        (s_j = +1 / -1 by the loop's direction)

The angular velocity of link l relative to the frame is
``sum_j path_matrix[l, j] thetadot_j u_j`` over the spanning tree. Everything here
broadcasts over leading batch axes of the axes array ``(..., J, 3)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import geometry
from ..model import Mechanism
from ..tolerances import RANK_TOL

FloatArray = NDArray[np.float64]



def loop_equations(mech: Mechanism, axes: FloatArray | None = None) -> FloatArray:
    """Coefficient matrix M of the loop equations, ``M @ thetadot = 0``.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (..., J, 3), optional
        Joint axes; the mechanism's pose by default.

    Returns
    -------
    ndarray, shape (..., 3 * n_loops, J)
        Rows 3k..3k+2 are the x, y, z components of loop k.
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    loops = mech.topology.loop_matrix
    m = np.einsum("kj,...jc->...kcj", loops, axes)
    return m.reshape(*axes.shape[:-2], 3 * loops.shape[0], axes.shape[-2])


def link_velocity_map(mech: Mechanism, axes: FloatArray | None = None) -> FloatArray:
    """Linear map from joint rates to each link's angular velocity relative to the frame.

    Returns
    -------
    ndarray, shape (..., L, 3, J)
        ``omega_l = result[..., l, :, :] @ thetadot`` (rad/s for rates in rad/s).
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    return np.einsum("lj,...jc->...lcj", mech.topology.path_matrix, axes)


def relative_velocity_map(
    mech: Mechanism, link: str | int, reference: str | int, axes: FloatArray | None = None
) -> FloatArray:
    """Map from joint rates to omega of `link` relative to `reference`.

    Returns
    -------
    ndarray, shape (..., 3, J)
    """
    a = mech.link_index[link] if isinstance(link, str) else link
    b = mech.link_index[reference] if isinstance(reference, str) else reference
    w = link_velocity_map(mech, axes)
    return w[..., a, :, :] - w[..., b, :, :]


def selector(mech: Mechanism, joints: Sequence[str | int]) -> FloatArray:
    """Rows picking the rates of the given joints: shape (len(joints), J)."""
    idx = [mech.joint_index[j] if isinstance(j, str) else j for j in joints]
    out = np.zeros((len(idx), len(mech.joints)))
    out[np.arange(len(idx)), idx] = 1.0
    return out


def padded_svd(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values and right singular vectors of a stack of matrices.

    Singular values are padded with zeros to the number of columns, so that the last
    columns of ``vt`` transposed always span the numerical null space.

    Returns
    -------
    s : ndarray, shape (..., n)
        Descending.
    v : ndarray, shape (..., n, n)
        Columns are right singular vectors.
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[-1]
    if a.shape[-2] == 0:
        batch = a.shape[:-2]
        return np.zeros((*batch, n)), np.broadcast_to(np.eye(n), (*batch, n, n)).copy()
    _, s, vt = np.linalg.svd(a, full_matrices=True)
    if s.shape[-1] < n:
        s = np.concatenate([s, np.zeros((*s.shape[:-1], n - s.shape[-1]))], axis=-1)
    return s, np.swapaxes(vt, -1, -2)


@dataclass(frozen=True)
class VelocityAnalysis:
    """Instantaneous motions of a mechanism at one pose.

    Attributes
    ----------
    singular_values : ndarray, shape (J,)
        Of the constraint matrix (loop equations, plus locked joints), descending, padded.
    basis : ndarray, shape (J, J)
        Its right singular vectors (columns, in the order of `singular_values`).
    rank : int
        The number of singular values above the tolerance.
    link_map : ndarray, shape (L, 3, J)
        Joint rates -> link angular velocities (frame coordinates).
    """

    singular_values: FloatArray
    basis: FloatArray
    rank: int
    link_map: FloatArray

    @property
    def motions(self) -> FloatArray:
        """Orthonormal basis of the joint-rate null space, shape (J, d)."""
        return self.basis[:, self.rank:]

    @property
    def dof(self) -> int:
        """Instantaneous degrees of freedom (dimension of the null space)."""
        return len(self.singular_values) - self.rank

    def relative(self, a: int, b: int) -> FloatArray:
        """Angular velocities of link a relative to link b over the motion basis.

        Returns
        -------
        ndarray, shape (3, d)
        """
        return (self.link_map[a] - self.link_map[b]) @ self.motions


def velocity_analysis(
    mech: Mechanism,
    axes: FloatArray | None = None,
    locked: Sequence[str] = (),
    tol: float = RANK_TOL,
) -> VelocityAnalysis:
    """Null space of the loop equations (with `locked` joints' rates set to zero).

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
    locked : sequence of str
        Joint names whose rates are held at zero (the paper's locked inputs, Section 6).
    tol : float
        Singular values <= tol count as zero.

    Returns
    -------
    VelocityAnalysis

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> velocity_analysis(load_mechanism("four-bar")).dof
    1
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    s, v = padded_svd(constraint_matrix(mech, axes, locked))
    return VelocityAnalysis(s, v, int(np.sum(s > tol)), link_velocity_map(mech, axes))


def instantaneous_dof(mech: Mechanism, axes: FloatArray | None = None, tol: float = RANK_TOL) -> int:
    """J minus the rank of the loop equations at the pose."""
    return velocity_analysis(mech, axes, tol=tol).dof


def constraint_matrix(mech: Mechanism, axes: FloatArray, locked: Sequence[str] = ()) -> FloatArray:
    """Loop equations with rows fixing the `locked` joints' rates at zero.

    Returns
    -------
    ndarray, shape (..., 3 n_loops + len(locked), J)
    """
    m = loop_equations(mech, axes)
    if locked:
        rows = np.broadcast_to(selector(mech, locked), (*m.shape[:-2], len(locked), m.shape[-1]))
        m = np.concatenate([m, rows], axis=-2)
    return m


def output_map(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """Joint rates -> the output's velocity.

    For an output link: omega_ok, its angular velocity relative to the reference. For an
    output point (``output.point``, a joint's axis point p on the output link): the point's
    velocity relative to the reference, omega_ok x p.

    Returns
    -------
    ndarray, shape (..., 3, J)
    """
    w = link_velocity_map(mech, axes)
    o, k = mech.link_index[mech.output.link], mech.link_index[mech.output.reference]
    out = w[..., o, :, :] - w[..., k, :, :]
    if mech.output.point is not None:
        p = np.asarray(axes, dtype=float)[..., mech.joint_index[mech.output.point], :]
        out = -np.einsum("...ab,...bj->...aj", geometry.skew(p), out)
    return out


def stack_det(a: FloatArray) -> FloatArray:
    """Determinants of a stack of square matrices (empty: 1)."""
    if a.shape[-1] == 0:
        return np.ones(a.shape[:-2])
    return np.linalg.det(a)


def is_square(mech: Mechanism) -> bool:
    """Whether [C; E] is square: the loop equations have J - n rows (Gruebler count)."""
    return 3 * len(mech.topology.chords) + len(mech.inputs) == len(mech.joints)


def submotions(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """The motions x_i of the single-input sub-mechanisms, as cofactor vectors.

    x_i is the cofactor vector of [C; E without row i] ((J - 1) x J for the Gruebler
    count): ``x_i[j] = det([C; E without row i; e_j])``, continuous in the pose and
    zero where that sub-mechanism cannot move.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)

    Returns
    -------
    ndarray, shape (..., J, n)
        NaN where [C; E] is not square.
    """
    axes = np.asarray(axes, dtype=float)
    n_j, n_in = axes.shape[-2], len(mech.inputs)
    batch = axes.shape[:-2]
    if not is_square(mech):
        return np.full((*batch, n_j, n_in), np.nan)
    c = loop_equations(mech, axes)
    cols = []
    for i in range(n_in):
        others = [name for k, name in enumerate(mech.inputs) if k != i]
        a = np.concatenate([c, np.broadcast_to(selector(mech, others), (*batch, len(others), n_j))], axis=-2)
        # x = det([A; q]) q with q the unit null vector of A (adjugate column)
        q = padded_svd(a)[1][..., :, n_j - 1]
        d = stack_det(np.concatenate([a, q[..., None, :]], axis=-2))
        cols.append(d[..., None] * q)
    return np.stack(cols, axis=-1)


def output_velocities(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """W = Omega [x_1 .. x_n]: the output velocity of each sub-mechanism motion.

    Returns
    -------
    ndarray, shape (..., 3, n)
    """
    axes = np.asarray(axes, dtype=float)
    return np.einsum("...aj,...jn->...an", output_map(mech, axes), submotions(mech, axes))


def type_ii_measure(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """f_II = det([C; E]), signed; zero at type II. NaN where [C; E] is not square.

    Returns
    -------
    ndarray, shape (...)
    """
    axes = np.asarray(axes, dtype=float)
    if not is_square(mech):
        return np.full(axes.shape[:-2], np.nan)
    c = loop_equations(mech, axes)
    e = np.broadcast_to(selector(mech, mech.inputs), (*c.shape[:-2], len(mech.inputs), c.shape[-1]))
    return stack_det(np.concatenate([c, e], axis=-2))
