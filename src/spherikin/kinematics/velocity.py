"""Velocity analysis: the loop equations, their null space, relative angular velocities.

For joint axes u_j (unit, frame coordinates) and joint rates thetadot_j, each
independent loop gives three scalar equations (NOTES.md, "Independent truth")::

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

from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Singular values below this count as zero in rank decisions (dimensionless: axes are unit).
RANK_TOL = 1e-9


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
    motions : ndarray, shape (J, d)
        Orthonormal basis of the joint-rate null space; d is the instantaneous dof.
    link_map : ndarray, shape (L, 3, J)
        Joint rates -> link angular velocities (frame coordinates).
    """

    singular_values: FloatArray
    motions: FloatArray
    link_map: FloatArray

    @property
    def dof(self) -> int:
        """Instantaneous degrees of freedom (dimension of the null space)."""
        return int(self.motions.shape[1])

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
    m = loop_equations(mech, axes)
    if locked:
        m = np.concatenate([m, selector(mech, locked)], axis=0)
    s, v = padded_svd(m)
    rank = int(np.sum(s > tol))
    return VelocityAnalysis(s, v[:, rank:], link_velocity_map(mech, axes))


def instantaneous_dof(mech: Mechanism, axes: FloatArray | None = None, tol: float = RANK_TOL) -> int:
    """J minus the rank of the loop equations at the pose."""
    return velocity_analysis(mech, axes, tol=tol).dof
