"""The chain kinematics of the position analysis: link orientations from tree joint angles.

Model
-----
Every link l has an orientation R_l (the frame's is the identity; at the file's pose all
are). The spanning tree of :attr:`~spherikin.model.Mechanism.topology` contains every
input joint; its joint angles q_t (from the file's pose) are the coordinates, and a tree
joint t from link p to link c gives ``R_c = R_p Rot(a_t, s q_t)`` (a_t the axis as
written in the file, s = +1 when crossed from ``links[0]`` to ``links[1]``). Each chord
joint k between links a and b closes a loop: its axis, fixed in both links, must agree::

    R_a a_k = R_b a_k                                   (3 equations of rank 2)

Numerically the two independent components ``E_k^T R_a^T R_b a_k = 0`` are used, with
E_k two unit vectors orthogonal to a_k. Their Jacobian is analytic,
``d(R_l x)/dq_t = s_t u_t x (R_l x)`` for the tree joints t on the path to l, and it has
exactly the rank of the loop equations of :mod:`spherikin.kinematics.velocity` with the
chord rates eliminated: where the inputs are locked and it loses rank the mechanism is at
an *input dead centre* (a type II pose).

The walk from the frame (which link carries each axis, the signs s_t, the tree joints on
the path to each link) is the mechanism's :class:`~spherikin.model.Topology`.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..geometry import cross, orthonormal_pair, rodrigues, rodrigues_terms
from ..model import Mechanism

FloatArray = NDArray[np.float64]


class Chain:
    """Link orientations as functions of the tree joint angles q (from the file's pose).

    All methods broadcast over leading batch axes of ``q`` (..., J); chord entries of q
    are ignored. Build one with :func:`chain_of` (once per mechanism).

    Parameters
    ----------
    mech : Mechanism

    Attributes
    ----------
    order : list of (int, int, int, float)
        Tree joints as (joint, parent link, child link, sign), parents before children.
    carrier : ndarray of int, shape (J,)
        The link that carries each joint's axis (:attr:`Topology.carrier`).
    inputs, free, tree, chords : ndarray of int
        Joint indices: the inputs, the tree joints that are not inputs, all tree joints,
        the chords.
    """

    def __init__(self, mech: Mechanism) -> None:
        topo = mech.topology
        jl = topo.joint_links
        self.mech = mech
        self.n_joints = len(mech.joints)
        self.n_links = len(mech.links)
        self.body_axes = mech.axes / np.linalg.norm(mech.axes, axis=-1, keepdims=True)
        self.frame = mech.link_index[mech.frame]
        self.path = topo.path_matrix
        depth = np.count_nonzero(self.path, axis=1)
        order = []
        for t in topo.tree:
            parent = int(topo.carrier[t])
            child = int(jl[t, 1]) if parent == int(jl[t, 0]) else int(jl[t, 0])
            order.append((t, parent, child, float(self.path[child, t])))
        self.order = sorted(order, key=lambda e: int(depth[e[2]]))
        self.carrier = topo.carrier
        self.joint_links = jl
        self.chords = np.array(topo.chords, dtype=int)
        self.chord_a = np.array([int(jl[k, 0]) for k in topo.chords], dtype=int)
        self.chord_b = np.array([int(jl[k, 1]) for k in topo.chords], dtype=int)
        # d(R_b a - ...)/dq_t sign pattern of the chord loops over tree joints
        self.loop_tree = self.path[self.chord_b] - self.path[self.chord_a]  # (C, J); zero on chords
        self.inputs = np.array(mech.input_indices, dtype=int)
        inputs = set(mech.input_indices)
        self.tree = np.array(topo.tree, dtype=int)
        self.free = np.array([t for t in topo.tree if t not in inputs], dtype=int)
        self.chord_axes = self.body_axes[self.chords]  # (C, 3)
        self.bases = orthonormal_pair(self.chord_axes) if len(self.chords) else np.zeros((0, 3, 2))
        kx, outer = rodrigues_terms(self.body_axes)
        self.terms = [(kx[j], outer[j]) for j in range(self.n_joints)]
        self.n_free = len(self.free)
        self.n_inputs = len(self.inputs)

    # ------------------------------------------------------------------ forward maps
    def rotations(self, q: FloatArray) -> FloatArray:
        """Link orientations R, shape (..., L, 3, 3)."""
        batch = q.shape[:-1]
        rot = np.empty((*batch, self.n_links, 3, 3))
        rot[..., self.frame, :, :] = np.eye(3)
        for t, parent, child, sign in self.order:
            rot[..., child, :, :] = rot[..., parent, :, :] @ rodrigues(self.terms[t], sign * q[..., t])
        return rot

    def axes(self, rot: FloatArray) -> FloatArray:
        """Joint axes in frame coordinates, shape (..., J, 3)."""
        return np.einsum("...jab,jb->...ja", rot[..., self.carrier, :, :], self.body_axes)

    def closure(self, rot: FloatArray) -> FloatArray:
        """Loop closure error: the largest |R_a a_k - R_b a_k| over the chords, shape (...)."""
        if not len(self.chords):
            return np.zeros(rot.shape[:-3])
        wa = np.einsum("...kab,kb->...ka", rot[..., self.chord_a, :, :], self.chord_axes)
        wb = np.einsum("...kab,kb->...ka", rot[..., self.chord_b, :, :], self.chord_axes)
        return np.max(np.linalg.norm(wa - wb, axis=-1), axis=-1)

    def square(self, rot: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Square residual F (2 per chord) and its Jacobian over all joints.

        Returns
        -------
        F : ndarray, shape (..., 2C)
        jac : ndarray, shape (..., 2C, J)
            Zero in the chord columns.
        """
        ra = rot[..., self.chord_a, :, :]  # (..., C, 3, 3)
        wb = np.einsum("...kab,kb->...ka", rot[..., self.chord_b, :, :], self.chord_axes)
        v = np.einsum("...kba,...kb->...ka", ra, wb)  # R_a^T R_b a_k
        f = np.einsum("kai,...ka->...ki", self.bases, v)
        du = cross(u[..., None, :, :], wb[..., :, None, :])  # (..., C, J, 3)
        du = du * self.loop_tree[..., None]
        y = np.einsum("...kba,...kjb->...kja", ra, du)
        jac = np.einsum("kai,...kja->...kij", self.bases, y)
        n = 2 * len(self.chords)
        return f.reshape(*f.shape[:-2], n), jac.reshape(*jac.shape[:-3], n, self.n_joints)

    def full(self, rot: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Full residual r_k = R_a a_k - R_b a_k and its Jacobian over the free joints.

        Returns
        -------
        r : ndarray, shape (..., 3C)
        jac : ndarray, shape (..., 3C, n_free)
        """
        wa = np.einsum("...kab,kb->...ka", rot[..., self.chord_a, :, :], self.chord_axes)
        wb = np.einsum("...kab,kb->...ka", rot[..., self.chord_b, :, :], self.chord_axes)
        uf = u[..., self.free, :]  # (..., n, 3)
        pa = self.path[self.chord_a][:, self.free]  # (C, n)
        pb = self.path[self.chord_b][:, self.free]
        ja = cross(uf[..., None, :, :], wa[..., :, None, :]) * pa[..., None]
        jb = cross(uf[..., None, :, :], wb[..., :, None, :]) * pb[..., None]
        jac = np.swapaxes(ja - jb, -1, -2)  # (..., C, 3, n)
        n = 3 * len(self.chords)
        return (wa - wb).reshape(*wa.shape[:-2], n), jac.reshape(*jac.shape[:-3], n, self.n_free)

    def relative_angles(self, rot: FloatArray, joints: NDArray[np.int_]) -> FloatArray:
        """Each joint's rotation of its ``links[1]`` relative to its ``links[0]`` about its
        axis, in (-pi, pi], from link orientations (..., L, 3, 3). Shape (..., len(joints))."""
        jl = self.joint_links
        return _relative_angles(rot, jl[joints, 0], jl[joints, 1], self.body_axes[joints])

    def joint_angles(self, q: FloatArray, rot: FloatArray) -> FloatArray:
        """Every joint's angle from the file's pose: q for tree joints, the relative
        rotation about the chord's axis for chords (in (-pi, pi]). Shape (..., J)."""
        out = np.array(q, dtype=float, copy=True)
        if len(self.chords):
            out[..., self.chords] = _relative_angles(rot, self.chord_a, self.chord_b, self.chord_axes)
        return out

    def tree_angles(self, joint_angles: FloatArray) -> FloatArray:
        """The coordinates q (J,) of a pose from its joint angles: chord entries zeroed."""
        q = np.zeros(self.n_joints)
        q[self.tree] = joint_angles[self.tree]
        return q

    def sigma_min(self, q: FloatArray) -> float:
        """Smallest singular value of dF/dq_free at q (inputs locked)."""
        if not self.n_free:
            return float("inf")
        rot = self.rotations(q)
        _, jac = self.square(rot, self.axes(rot))
        return float(np.linalg.svd(jac[:, self.free], compute_uv=False)[-1])


def _relative_angles(rot: FloatArray, a: NDArray[np.int_], b: NDArray[np.int_], axes: FloatArray) -> FloatArray:
    """The angle of each rotation R_a^T R_b about its axis (it turns about that axis), (..., K)."""
    rel = np.einsum("...kba,...kbc->...kac", rot[..., a, :, :], rot[..., b, :, :])
    axial = 0.5 * np.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]],
        axis=-1,
    )
    sin = np.sum(axial * axes, axis=-1)
    cos = 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1.0)
    return np.asarray(np.arctan2(sin, cos))


@lru_cache(maxsize=32)
def chain_of(mech: Mechanism) -> Chain:
    """The :class:`Chain` of a mechanism at its pose (built once per mechanism value)."""
    return Chain(mech)


def closure_of_axes(mech: Mechanism, axes: FloatArray) -> float:
    """Closure error of a pose given by its axes (J, 3): every link must keep the arcs
    between its axes (and, carrying three or more, their handedness)."""
    body = mech.axes
    jl = mech.topology.joint_links
    worst = 0.0
    for link in range(len(mech.links)):
        idx = np.nonzero((jl[:, 0] == link) | (jl[:, 1] == link))[0]
        if len(idx) < 2:
            continue
        g0 = body[idx] @ body[idx].T
        g1 = axes[idx] @ axes[idx].T
        worst = max(worst, float(np.max(np.abs(g1 - g0))))
        if len(idx) >= 3:  # orientation (handedness) of the carried axes is kept too
            d0 = np.linalg.det(body[idx[:3]])
            d1 = np.linalg.det(axes[idx[:3]])
            worst = max(worst, abs(d1 - d0))
    return worst


def solve_stack(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve a stack of square systems (..., n, n) x = (..., n), least squares for any
    exactly singular one."""
    try:
        out = np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.einsum("...ij,...j->...i", np.linalg.pinv(a), b)
    return np.asarray(out, dtype=float)


# ---------------------------------------------------------------------- input handling
def input_values(mech: Mechanism, values: Mapping[str, ArrayLike],
                 argument: str = "values") -> tuple[FloatArray, tuple[int, ...]]:
    """Validate input names and values.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to array_like
        Input joint name -> radians; the arrays broadcast; inputs not named are 0.
    argument : str
        The caller's name of the argument, for the errors.

    Returns
    -------
    vec : ndarray, shape (..., n_inputs)
        Radians, in the mechanism's input order.
    shape : tuple of int
        The batch shape (...).

    Raises
    ------
    InputError
        For a name that is not an input, a value that is not a finite number, or arrays
        that do not broadcast.
    """
    if not isinstance(values, Mapping):
        raise InputError(f"expected a mapping of input names to radians, got {type(values).__name__}", argument)
    for name in values:
        if name not in mech.inputs:
            label = mech.name or "the mechanism"
            raise InputError(f"{name!r} is not an input joint of {label}; inputs are {', '.join(mech.inputs)}",
                             argument)
    try:
        arrays = [np.asarray(values.get(name, 0.0), dtype=float) for name in mech.inputs]
    except (TypeError, ValueError):
        raise InputError("expected numbers of radians as input values", argument) from None
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in zip(mech.inputs, arrays))
        raise InputError(f"input arrays do not broadcast to one shape ({shapes})", argument) from None
    out = np.stack([np.broadcast_to(a, shape) for a in arrays], axis=-1) if arrays else np.zeros((*shape, 0))
    if not np.all(np.isfinite(out)):
        raise InputError("expected finite input values, got a NaN or infinity", argument)
    return out, shape


def as_dict(mech: Mechanism, vec: FloatArray) -> dict[str, float]:
    """Input values (n_inputs,) as a mapping of input names to float radians."""
    return {name: float(v) for name, v in zip(mech.inputs, vec)}
