"""The mechanism model: links, joints, inputs, output and a pose; topology and mobility.

The model knows nothing of poles or singularities; analyses take a :class:`Mechanism`
and return result objects.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from types import MappingProxyType
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .errors import SpecError

JointType = Literal["revolute", "slider"]

#: A vector whose length is this close to 1 is kept as it is, so that normalising twice
#: gives back the same floats (a lossless round trip of a file through ``as_dict``).
_UNIT_TOL = 1e-15


def unit_tuple(v: Sequence[float]) -> tuple[float, float, float]:
    """A 3-vector scaled to unit length, as a tuple of floats; idempotent.

    The caller checks that `v` is finite and non-zero. Vectors already within 1e-15 of
    unit length are returned unchanged, so ``unit_tuple(unit_tuple(v)) == unit_tuple(v)``
    exactly.

    Returns
    -------
    tuple of 3 float
    """
    x, y, z = (float(c) for c in v)
    n = math.hypot(x, y, z)
    if abs(n - 1.0) <= _UNIT_TOL:
        return (x, y, z)
    return (x / n, y / n, z / n)


@dataclass(frozen=True)
class Joint:
    """A one-dof joint: a rotation about an axis through O, fixed in both links.

    Parameters
    ----------
    name : str
    type : {"revolute", "slider"}
        A slider (the paper's slipping joint) is a block on ``links[1]`` sliding along a
        circular guide fixed to ``links[0]``; its axis is the guide circle's axis.
    links : (str, str)
        The joined links; the joint angle is the rotation of ``links[1]`` relative to
        ``links[0]``, right-handed about `axis`.
    axis : (float, float, float)
        Unit axis in frame coordinates at the mechanism's pose.
    at : (float, float, float) or None
        For a slider: a point of the block on its guide, for drawing.
    """

    name: str
    type: JointType
    links: tuple[str, str]
    axis: tuple[float, float, float]
    at: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Output:
    """Output link o and its reference link k (paper, Section 4).

    `point`, when set, names a joint of the output link whose axis point is the output
    variable instead of the link's rotation (e.g. point B of the 5R). The instant-pole method
    does not apply to such an output (the paper's conclusion); only the rank truth does.
    """

    link: str
    reference: str
    point: str | None = None


@dataclass(frozen=True)
class Topology:
    """Index structure of a mechanism, derived from its links and joints.

    Attributes
    ----------
    joint_links : ndarray of int, shape (J, 2)
        Link indices of each joint's ``links``.
    tree : tuple of int
        Joints of the spanning tree (input joints first, where they form no loop).
    chords : tuple of int
        Joints outside the tree; each closes one independent loop.
    path_matrix : ndarray, shape (L, J)
        ``path_matrix[l, j]`` is +1/-1 where tree joint j lies on the path from the frame
        to link l (sign: +1 when crossed from ``links[0]`` to ``links[1]``), else 0, so
        that the angular velocity of link l is ``sum_j path_matrix[l, j] * thetadot_j * u_j``.
    loop_matrix : ndarray, shape (n_loops, J)
        Signs s_j of the loop equations ``sum_j s_j thetadot_j u_j = 0``.
    carrier : ndarray of int, shape (J,)
        The link that carries each joint's axis in a walk from the frame: the link on the
        frame's side of a tree joint, ``links[0]`` of a chord.
    """

    joint_links: NDArray[np.int_]
    tree: tuple[int, ...]
    chords: tuple[int, ...]
    path_matrix: NDArray[np.float64]
    loop_matrix: NDArray[np.float64]
    carrier: NDArray[np.int_]


@dataclass(frozen=True)
class Mechanism:
    """An immutable spherical mechanism at a pose.

    Build one with :func:`spherikin.load_mechanism` (a file or a built-in) or
    :func:`spherikin.mechanism_from_dict`; :func:`spherikin.mechanism_as_dict` gives its
    file form. The model is a value: equal mechanisms compare and hash equal, and every
    structure derived from it (:attr:`topology`, the analysis plans) is a function of it.

    Attributes
    ----------
    name, description : str
    frame : str
        The fixed link (link 0 of the paper).
    links : tuple of str
    joints : tuple of Joint
    inputs : tuple of str
        Names of the actuated joints; input link i = ``links[1]``, reference f = ``links[0]``.
    output : Output
    """

    name: str
    frame: str
    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    inputs: tuple[str, ...]
    output: Output
    description: str = ""

    # ------------------------------------------------------------------ poses
    def with_axes(self, axes: NDArray[np.float64]) -> Mechanism:
        """The same mechanism at another pose.

        Parameters
        ----------
        axes : array_like, shape (J, 3)
            Joint axes in frame coordinates, in joint order; normalised (any non-zero
            length will do), each keeping its sense.

        Returns
        -------
        Mechanism
            Sharing this one's links, joints' names and types, inputs and output.

        Raises
        ------
        SpecError
            If `axes` has the wrong shape, or an axis is zero or not finite.
        """
        try:
            axes = np.asarray(axes, dtype=float)
        except (TypeError, ValueError) as exc:
            raise SpecError(f"expected axes as numbers of shape ({len(self.joints)}, 3), got {exc}", "axes") from None
        if axes.shape != (len(self.joints), 3):
            raise SpecError(f"expected axes of shape ({len(self.joints)}, 3), got {axes.shape}", "axes")
        for k, a in enumerate(axes):
            if not np.all(np.isfinite(a)) or math.hypot(*a) <= 1e-12:
                raise SpecError(f"expected a finite non-zero axis, got {a.tolist()}", f"axes[{k}]")
        joints = tuple(replace(j, axis=unit_tuple(a)) for j, a in zip(self.joints, axes))
        joints = tuple(self._carried_at(j, axes) for j in joints)
        return replace(self, joints=joints)

    def _carried_at(self, joint: Joint, axes: NDArray[np.float64]) -> Joint:
        """A slider's drawing point `at`, carried by its block (``links[1]``) to the new pose.

        The block's rotation is fitted to the axes it carries; the point is then put back
        on the guide circle (perpendicular to the slider's new axis).
        """
        if joint.at is None:
            return joint
        from .geometry import fit_rotation

        block = joint.links[1]
        idx = [k for k, j in enumerate(self.joints) if block in j.links]
        rotation = fit_rotation(self.axes[idx], axes[idx] / np.linalg.norm(axes[idx], axis=1, keepdims=True))
        at = rotation @ np.asarray(joint.at, dtype=float)
        u = np.asarray(joint.axis, dtype=float)
        at = at - (at @ u) * u
        if np.linalg.norm(at) <= 1e-12:
            return replace(joint, at=None)
        return replace(joint, at=unit_tuple(at))

    # ------------------------------------------------------------------ lookups
    @property
    def link_index(self) -> Mapping[str, int]:
        """Link name -> index in :attr:`links` (read-only)."""
        return _index(self.links)

    @property
    def joint_index(self) -> Mapping[str, int]:
        """Joint name -> index in :attr:`joints` (read-only)."""
        return _index(tuple(j.name for j in self.joints))

    @property
    def axes(self) -> NDArray[np.float64]:
        """Joint axes of the pose, shape (J, 3), unit, as written (sense kept)."""
        return np.array([j.axis for j in self.joints], dtype=float)

    @property
    def input_indices(self) -> tuple[int, ...]:
        """Joint indices of the inputs."""
        return tuple(self.joint_index[name] for name in self.inputs)

    @property
    def gruebler_dof(self) -> int:
        """Spherical Gruebler mobility 3 (L - 1) - 2 J."""
        return 3 * (len(self.links) - 1) - 2 * len(self.joints)

    @property
    def structure(self) -> tuple[str, tuple[str, ...], tuple[tuple[str, str], ...], tuple[int, ...]]:
        """The pose-independent key of the topology: frame, links, each joint's links, and
        the inputs' joint indices."""
        return (self.frame, self.links, tuple(j.links for j in self.joints), self.input_indices)

    @property
    def topology(self) -> Topology:
        """Spanning tree, chords, path and loop matrices (pose-independent).

        Built once per :attr:`structure`: every pose of a mechanism shares it.
        """
        return build_topology(*self.structure)


@lru_cache(maxsize=1024)
def _index(names: tuple[str, ...]) -> Mapping[str, int]:
    return MappingProxyType({name: k for k, name in enumerate(names)})


@lru_cache(maxsize=256)
def build_topology(frame: str, links: tuple[str, ...], joint_links: tuple[tuple[str, str], ...],
                   inputs: tuple[int, ...] = ()) -> Topology:
    """Spanning tree of the link graph (input joints first) and its independent loops.

    Works for any topology: each joint outside the tree closes one loop. The result is
    shared by every pose of a mechanism: its arrays are read-only.

    Parameters
    ----------
    frame : str
    links : tuple of str
    joint_links : tuple of (str, str)
        Each joint's ``links``, in joint order.
    inputs : tuple of int
        Joint indices of the inputs (they enter the tree first).

    Returns
    -------
    Topology
    """
    link_index = {name: k for k, name in enumerate(links)}
    n_links, n_joints = len(links), len(joint_links)
    jl = np.array([[link_index[a], link_index[b]] for a, b in joint_links], dtype=np.int64).reshape(n_joints, 2)
    parent = list(range(n_links))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    input_set = set(inputs)
    order = sorted(range(n_joints), key=lambda j: (j not in input_set, j))
    tree: list[int] = []
    for j in order:
        ra, rb = find(int(jl[j, 0])), find(int(jl[j, 1]))
        if ra != rb:
            parent[ra] = rb
            tree.append(j)
    chords = tuple(j for j in range(n_joints) if j not in set(tree))

    # Paths from the frame by breadth-first search over tree joints; the carrier of a
    # tree joint is the link on the frame's side of it, that of a chord its links[0].
    root = link_index[frame]
    path = np.zeros((n_links, n_joints))
    carrier = jl[:, 0].copy()
    seen = {root}
    queue = [root]
    adjacency: dict[int, list[tuple[int, int, float]]] = {k: [] for k in range(n_links)}
    for j in sorted(tree):
        a, b = int(jl[j, 0]), int(jl[j, 1])
        adjacency[a].append((j, b, +1.0))
        adjacency[b].append((j, a, -1.0))
    while queue:
        here = queue.pop(0)
        for j, there, sign in adjacency[here]:
            if there not in seen:
                seen.add(there)
                path[there] = path[here]
                path[there, j] = sign
                carrier[j] = here
                queue.append(there)
    loops = np.zeros((len(chords), n_joints))
    for k, c in enumerate(chords):
        a, b = int(jl[c, 0]), int(jl[c, 1])
        # omega_b - omega_a - thetadot_c u_c = 0
        loops[k] = path[b] - path[a]
        loops[k, c] -= 1.0
    for arr in (jl, path, loops, carrier):
        arr.flags.writeable = False
    return Topology(jl, tuple(sorted(tree)), chords, path, loops, carrier)
