"""Random spherical mechanisms at random poses, for property tests.

Every mechanism is built from its file form through :meth:`Mechanism.from_dict`, so the
loader is exercised too. A pose is any set of non-zero joint axes (link shapes are
defined by the axes they carry), so a random pose is simply random unit axes.

Topologies (``TOPOLOGIES``), with their joints as (name, links[0], links[1]):

- ``"four-bar"``: ground, crank, coupler, rocker; joints A..D in one loop (1 dof).
- ``"watt"``: Watt six-bar, the two ternary links ``t1``, ``t2`` joined to each other;
  two four-bar loops sharing joint ``J1`` (1 dof).
- ``"stephenson"``: Stephenson six-bar, the ternary links ``t1``, ``t2`` not joined to
  each other; a four-link and a five-link loop (1 dof).
- ``"5r"``: spherical 5R, one five-link loop, inputs at the two frame joints (2 dof).

Generators (``rng`` is a :class:`numpy.random.Generator`)::

    random_four_bar(rng)     random_watt(rng)     random_stephenson(rng)
    random_five_bar(rng)     random_mechanism(rng, kinds=KINDS)
    random_pose(rng, mech)   # the same mechanism at new random axes

Each takes ``shuffle=True`` (random frame, link order, joint order, the order of each
joint's two links, input and output choices) and ``sliders=True`` (some joints become
``slider`` joints, kinematically revolutes about the guide's axis).

Hypothesis strategies: :func:`unit_vectors`, :func:`mechanisms` (``kinds=...``).

Independent truth: :func:`reference_velocities` solves the joint equations
``omega[links[1]] - omega[links[0]] - thetadot_j u_j = 0`` (frame at rest) for every link
velocity and joint rate at once, by a null space computed here, without the library's
spanning tree or loop matrix.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st

from spherikin.model import Mechanism
from spherikin.spec import mechanism_from_dict

__all__ = [
    "KINDS",
    "TOPOLOGIES",
    "ReferenceVelocities",
    "Topology",
    "mechanism_dict",
    "mechanisms",
    "random_five_bar",
    "random_four_bar",
    "random_mechanism",
    "random_pose",
    "random_stephenson",
    "random_unit_vectors",
    "random_watt",
    "reference_velocities",
    "unit_vectors",
]


@dataclass(frozen=True)
class Topology:
    """Links and joints of a mechanism family, before a pose is chosen.

    Attributes
    ----------
    name : str
    links : tuple of str
    joints : tuple of (str, str, str)
        (joint name, links[0], links[1]).
    dof : int
        Spherical Gruebler mobility, the number of inputs.
    frame : str
        The frame when not shuffled.
    inputs : tuple of str
        Input joints when not shuffled.
    output : (str, str)
        (output link, reference link) when not shuffled.
    """

    name: str
    links: tuple[str, ...]
    joints: tuple[tuple[str, str, str], ...]
    dof: int
    frame: str
    inputs: tuple[str, ...]
    output: tuple[str, str]


def four_bar_file(name: str = "test four-bar") -> dict[str, Any]:
    """The file form of the example four-bar of docs/file-format.md (a fresh dict each call)."""
    return {
        "spherikin": 1,
        "name": name,
        "frame": "ground",
        "links": ["ground", "crank", "coupler", "rocker"],
        "joints": [
            {"name": "A", "type": "revolute", "links": ["ground", "crank"], "axis": [0.0, 0.0, 1.0]},
            {"name": "B", "type": "revolute", "links": ["crank", "coupler"], "axis": [0.5, 0.0, 0.866]},
            {"name": "C", "type": "revolute", "links": ["coupler", "rocker"], "axis": [0.7, 0.5, 0.5]},
            {"name": "D", "type": "revolute", "links": ["rocker", "ground"], "axis": [0.5, 0.7, 0.5]},
        ],
        "inputs": [{"joint": "A"}],
        "output": {"link": "rocker", "reference": "ground"},
    }


TOPOLOGIES: dict[str, Topology] = {
    "four-bar": Topology(
        "four-bar",
        ("ground", "crank", "coupler", "rocker"),
        (
            ("A", "ground", "crank"),
            ("B", "crank", "coupler"),
            ("C", "coupler", "rocker"),
            ("D", "rocker", "ground"),
        ),
        1,
        "ground",
        ("A",),
        ("rocker", "ground"),
    ),
    "watt": Topology(
        "watt",
        ("t1", "t2", "b1", "b2", "b3", "b4"),
        (
            ("J1", "t1", "t2"),
            ("J2", "t1", "b1"),
            ("J3", "b1", "b2"),
            ("J4", "b2", "t2"),
            ("J5", "t1", "b3"),
            ("J6", "b3", "b4"),
            ("J7", "b4", "t2"),
        ),
        1,
        "t1",
        ("J2",),
        ("b4", "t1"),
    ),
    "stephenson": Topology(
        "stephenson",
        ("t1", "t2", "b1", "b2", "b3", "b4"),
        (
            ("J1", "t1", "b1"),
            ("J2", "b1", "t2"),
            ("J3", "t1", "b2"),
            ("J4", "b2", "b3"),
            ("J5", "b3", "t2"),
            ("J6", "t1", "b4"),
            ("J7", "b4", "t2"),
        ),
        1,
        "t1",
        ("J3",),
        ("b3", "t1"),
    ),
    "5r": Topology(
        "5r",
        ("base", "arm1", "arm2", "distal1", "distal2"),
        (
            ("A1", "base", "arm1"),
            ("A2", "base", "arm2"),
            ("B1", "arm1", "distal1"),
            ("C", "distal1", "distal2"),
            ("B2", "distal2", "arm2"),
        ),
        2,
        "base",
        ("A1", "A2"),
        ("distal2", "base"),
    ),
}

#: Names of the topologies, in a fixed order.
KINDS: tuple[str, ...] = tuple(TOPOLOGIES)


def mechanism_dict(
    topology: Topology,
    axes: np.ndarray,
    *,
    frame: str | None = None,
    inputs: Sequence[str] | None = None,
    output: tuple[str, str] | None = None,
    link_order: Sequence[int] | None = None,
    joint_order: Sequence[int] | None = None,
    flipped: Sequence[bool] | None = None,
    sliders: Sequence[bool] | None = None,
    at: np.ndarray | None = None,
) -> dict:
    """The file form (``spherikin: 1``) of a topology at a pose.

    Parameters
    ----------
    topology : Topology
    axes : ndarray, shape (J, 3)
        Axis of each joint of ``topology.joints`` (in the topology's order), any length.
    frame, inputs, output
        Defaults from the topology.
    link_order : sequence of int, optional
        Permutation of the topology's links, giving their order in the file.
    joint_order : sequence of int, optional
        Permutation of the topology's joints, giving their order in the file.
    flipped : sequence of bool, optional
        Per joint (topology order): write its two links in the other order.
    sliders : sequence of bool, optional
        Per joint (topology order): make it a ``slider`` (with an ``at`` point).
    at : ndarray, shape (J, 3), optional
        The ``at`` points of the sliders.

    Returns
    -------
    dict
        Ready for :meth:`Mechanism.from_dict`.
    """
    n_links, n_joints = len(topology.links), len(topology.joints)
    link_order = range(n_links) if link_order is None else link_order
    joint_order = range(n_joints) if joint_order is None else joint_order
    flipped = [False] * n_joints if flipped is None else flipped
    sliders = [False] * n_joints if sliders is None else sliders
    joints = []
    for k in joint_order:
        name, a, b = topology.joints[k]
        if flipped[k]:
            a, b = b, a
        entry: dict = {
            "name": name,
            "type": "slider" if sliders[k] else "revolute",
            "links": [a, b],
            "axis": [float(c) for c in axes[k]],
        }
        if sliders[k] and at is not None:
            entry["at"] = [float(c) for c in at[k]]
        joints.append(entry)
    out = output or topology.output
    return {
        "spherikin": 1,
        "name": f"random {topology.name}",
        "frame": frame or topology.frame,
        "links": [topology.links[k] for k in link_order],
        "joints": joints,
        "inputs": [{"joint": j} for j in (inputs or topology.inputs)],
        "output": {"link": out[0], "reference": out[1]},
    }


def random_unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    """n unit vectors, uniform on the sphere.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _valid_inputs(topology: Topology, frame: str, chosen: Sequence[str]) -> bool:
    """Whether the chosen input joints form no loop (they can be driven independently)."""
    parent = {name: name for name in topology.links}

    def find(x: str) -> str:
        while parent[x] != x:
            x = parent[x]
        return x

    joints = {name: (a, b) for name, a, b in topology.joints}
    for name in chosen:
        ra, rb = find(joints[name][0]), find(joints[name][1])
        if ra == rb:
            return False
        parent[ra] = rb
    return True


def _random_choices(rng: np.random.Generator, topology: Topology) -> dict:
    n_links, n_joints = len(topology.links), len(topology.joints)
    frame = topology.links[int(rng.integers(n_links))]
    frame_joints = [name for name, a, b in topology.joints if frame in (a, b)]
    while True:
        pool = frame_joints if len(frame_joints) >= topology.dof and rng.random() < 0.7 else [
            j[0] for j in topology.joints
        ]
        inputs = [str(x) for x in rng.choice(pool, size=topology.dof, replace=False)]
        if _valid_inputs(topology, frame, inputs):
            break
    o, k = (topology.links[int(i)] for i in rng.choice(n_links, size=2, replace=False))
    if rng.random() < 0.6:
        k = frame
        if o == frame:
            o = next(name for name in topology.links if name != frame)
    return {
        "frame": frame,
        "inputs": inputs,
        "output": (o, k),
        "link_order": [int(i) for i in rng.permutation(n_links)],
        "joint_order": [int(i) for i in rng.permutation(n_joints)],
        "flipped": [bool(f) for f in rng.random(n_joints) < 0.5],
    }


def _random(rng: np.random.Generator, kind: str, shuffle: bool, sliders: bool) -> Mechanism:
    topology = TOPOLOGIES[kind]
    n_joints = len(topology.joints)
    axes = random_unit_vectors(rng, n_joints)
    choices = _random_choices(rng, topology) if shuffle else {}
    slider_flags = [bool(s) for s in rng.random(n_joints) < 0.3] if sliders else None
    at = random_unit_vectors(rng, n_joints) if sliders else None
    data = mechanism_dict(topology, axes, sliders=slider_flags, at=at, **choices)
    return mechanism_from_dict(data, source=f"random {kind}")


def random_four_bar(rng: np.random.Generator, *, shuffle: bool = True, sliders: bool = True) -> Mechanism:
    """A spherical four-bar at a random pose (random unit axes).

    Parameters
    ----------
    rng : numpy.random.Generator
    shuffle : bool
        Random frame, link and joint order, joint link order, input and output.
    sliders : bool
        Make about 30 % of the joints sliders.

    Returns
    -------
    Mechanism
    """
    return _random(rng, "four-bar", shuffle, sliders)


def random_watt(rng: np.random.Generator, *, shuffle: bool = True, sliders: bool = True) -> Mechanism:
    """A spherical Watt six-bar at a random pose; see :func:`random_four_bar`."""
    return _random(rng, "watt", shuffle, sliders)


def random_stephenson(rng: np.random.Generator, *, shuffle: bool = True, sliders: bool = True) -> Mechanism:
    """A spherical Stephenson six-bar at a random pose; see :func:`random_four_bar`."""
    return _random(rng, "stephenson", shuffle, sliders)


def random_five_bar(rng: np.random.Generator, *, shuffle: bool = True, sliders: bool = True) -> Mechanism:
    """A spherical 5R (2 dof) at a random pose; see :func:`random_four_bar`."""
    return _random(rng, "5r", shuffle, sliders)


def random_mechanism(
    rng: np.random.Generator, kinds: Sequence[str] = KINDS, *, shuffle: bool = True, sliders: bool = True
) -> Mechanism:
    """A random mechanism of one of `kinds` (names in :data:`KINDS`) at a random pose."""
    return _random(rng, str(rng.choice(list(kinds))), shuffle, sliders)


def random_pose(rng: np.random.Generator, mech: Mechanism) -> Mechanism:
    """The same mechanism at random unit joint axes."""
    return mech.with_axes(random_unit_vectors(rng, len(mech.joints)))


# ---------------------------------------------------------------------- independent truth
@dataclass(frozen=True)
class ReferenceVelocities:
    """Velocity analysis from the joint equations, computed without the library.

    Attributes
    ----------
    omega : ndarray, shape (L, 3, d)
        Angular velocity of each link (file order) relative to the frame, for each of d
        basis motions (orthonormal in the joint rates and link velocities together).
    rates : ndarray, shape (J, d)
        Joint rates (file order) of the basis motions.
    singular_values : ndarray
        Of the constraint matrix, descending (for conditioning checks).
    """

    omega: np.ndarray
    rates: np.ndarray
    singular_values: np.ndarray

    @property
    def dof(self) -> int:
        return int(self.rates.shape[1])

    def relative(self, a: int, b: int) -> np.ndarray:
        """omega_a - omega_b over the basis motions, shape (3, d)."""
        return self.omega[a] - self.omega[b]

    def condition(self) -> float:
        """Smallest non-zero singular value (how far the pose is from a rank change)."""
        rank = len(self.singular_values) - self.dof
        return float(self.singular_values[rank - 1]) if rank > 0 else float("inf")

    def min_relative_rate(self, welded: Sequence[tuple[int, int]] = ()) -> float:
        """Smallest |omega_a - omega_b| over all pairs of links (but the `welded` pairs,
        link indices, which a locked joint holds together) and basis motions.

        Near zero where two links (nearly) stop relative to each other: there the
        direction of their relative axis, the pole, is ill-conditioned.
        """
        n = self.omega.shape[0]
        if n < 2 or self.dof == 0:
            return 0.0
        rel = self.omega[:, None] - self.omega[None, :]  # (L, L, 3, d)
        speeds = np.linalg.norm(rel, axis=2)  # (L, L, d)
        keep = ~np.eye(n, dtype=bool)
        for a, b in welded:
            keep[a, b] = keep[b, a] = False
        return float(speeds[keep].min()) if keep.any() else float("inf")

    def is_generic(self, threshold: float = 1e-3, welded: Sequence[tuple[int, int]] = ()) -> bool:
        """A well-conditioned pose: a rank change of the constraints and two links at
        relative rest (but the `welded` pairs) both at least `threshold` away."""
        return self.condition() >= threshold and self.min_relative_rate(welded) >= threshold


def reference_velocities(mech: Mechanism, locked: Sequence[str] = (), tol: float = 1e-9) -> ReferenceVelocities:
    """Solve ``omega[links[1]] - omega[links[0]] = thetadot_j u_j`` for every joint j,
    ``omega[frame] = 0``, and ``thetadot_j = 0`` for `locked` joints.

    Unknowns: the 3 L link angular velocities and the J joint rates. The null space of
    this system (SVD, singular values <= `tol` count as zero) is every instantaneous
    motion.

    Returns
    -------
    ReferenceVelocities
    """
    n_links, n_joints = len(mech.links), len(mech.joints)
    index = {name: k for k, name in enumerate(mech.links)}
    n_unknowns = 3 * n_links + n_joints
    rows = []
    for j, joint in enumerate(mech.joints):
        a, b = index[joint.links[0]], index[joint.links[1]]
        u = np.asarray(joint.axis, dtype=float)
        block = np.zeros((3, n_unknowns))
        block[:, 3 * b : 3 * b + 3] += np.eye(3)
        block[:, 3 * a : 3 * a + 3] -= np.eye(3)
        block[:, 3 * n_links + j] = -u
        rows.append(block)
    frame = index[mech.frame]
    fixed = np.zeros((3, n_unknowns))
    fixed[:, 3 * frame : 3 * frame + 3] = np.eye(3)
    rows.append(fixed)
    for name in locked:
        j = [jt.name for jt in mech.joints].index(name)
        row = np.zeros((1, n_unknowns))
        row[0, 3 * n_links + j] = 1.0
        rows.append(row)
    a = np.concatenate(rows, axis=0)
    _, s, vt = np.linalg.svd(a)
    s_full = np.zeros(n_unknowns)
    s_full[: len(s)] = s
    rank = int(np.sum(s_full > tol))
    null = vt[rank:].T  # (n_unknowns, d)
    omega = null[: 3 * n_links].reshape(n_links, 3, -1)
    rates = null[3 * n_links :]
    return ReferenceVelocities(omega, rates, s_full)


# ---------------------------------------------------------------------- hypothesis
def unit_vectors(min_norm: float = 0.1) -> st.SearchStrategy[np.ndarray]:
    """Unit 3-vectors: triples in [-1, 1]^3 of norm >= `min_norm`, normalised.

    Returns
    -------
    strategy of ndarray, shape (3,)
    """
    component = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    return (
        st.tuples(component, component, component)
        .map(lambda t: np.array(t, dtype=float))
        .filter(lambda v: np.linalg.norm(v) >= min_norm)
        .map(lambda v: v / np.linalg.norm(v))
    )


@st.composite
def mechanisms(
    draw: st.DrawFn, kinds: Sequence[str] = KINDS, shuffle: bool = True, sliders: bool = True
) -> Mechanism:
    """Hypothesis strategy: a mechanism of one of `kinds` at a random pose.

    Draws the topology, every joint axis, and (with `shuffle`) the frame, input and
    output choices, link and joint order and joint link order; with `sliders`, which
    joints are sliders.
    """
    kind = draw(st.sampled_from(list(kinds)))
    topology = TOPOLOGIES[kind]
    n_links, n_joints = len(topology.links), len(topology.joints)
    axes = np.array([draw(unit_vectors()) for _ in range(n_joints)])
    choices: dict = {}
    if shuffle:
        frame = draw(st.sampled_from(topology.links))
        inputs = draw(
            st.lists(st.sampled_from([j[0] for j in topology.joints]), min_size=topology.dof,
                     max_size=topology.dof, unique=True).filter(lambda c: _valid_inputs(topology, frame, c))
        )
        o = draw(st.sampled_from(topology.links))
        k = draw(st.sampled_from([name for name in topology.links if name != o]))
        choices = {
            "frame": frame,
            "inputs": inputs,
            "output": (o, k),
            "link_order": draw(st.permutations(range(n_links))),
            "joint_order": draw(st.permutations(range(n_joints))),
            "flipped": draw(st.lists(st.booleans(), min_size=n_joints, max_size=n_joints)),
        }
    slider_flags = draw(st.lists(st.booleans(), min_size=n_joints, max_size=n_joints)) if sliders else None
    at = np.array([draw(unit_vectors()) for _ in range(n_joints)]) if sliders else None
    data = mechanism_dict(topology, axes, sliders=slider_flags, at=at, **choices)
    return mechanism_from_dict(data, source=f"random {kind}")


# ---------------------------------------------------------------------- JSON checks
def _reject_constant(name: str) -> float:
    raise ValueError(f"non-standard JSON constant {name} in the output")


def strict_json(text: str) -> Any:
    """Parse JSON, refusing NaN and Infinity (which are not JSON)."""
    return json.loads(text, parse_constant=_reject_constant)


def nonfinite_paths(obj: Any, path: str = "") -> list[str]:
    """Paths of every NaN or infinite float in a nested JSON-like value."""
    if isinstance(obj, float):
        return [] if math.isfinite(obj) else [path]
    if isinstance(obj, dict):
        return [p for k, v in obj.items() for p in nonfinite_paths(v, f"{path}.{k}")]
    if isinstance(obj, (list, tuple)):
        return [p for k, v in enumerate(obj) for p in nonfinite_paths(v, f"{path}[{k}]")]
    return []


# ---------------------------------------------------------------------- Gosselin-Angeles truth
def null_space_type(mech: Mechanism, axes: np.ndarray, inputs: Sequence[str], locked: Sequence[str] = (),
                    output_map: np.ndarray | None = None) -> str:
    """The Gosselin-Angeles type from null spaces computed in the tests (scipy).

    Type II where the `inputs` locked (with `locked`) still let the output move; type I where
    the output locked still lets an input move. The output map defaults to omega_ok.
    """
    from scipy.linalg import null_space

    from spherikin.kinematics.velocity import loop_equations, relative_velocity_map, selector

    m = loop_equations(mech, axes)
    if locked:
        m = np.vstack([m, selector(mech, list(locked))])
    om = (relative_velocity_map(mech, mech.output.link, mech.output.reference, axes)
          if output_map is None else output_map)
    e = selector(mech, list(inputs))
    with_in = null_space(np.vstack([m, e]), rcond=1e-10)
    with_out = null_space(np.vstack([m, om]), rcond=1e-10)
    type_ii = bool(with_in.shape[1]) and np.linalg.norm(om @ with_in) > 1e-8
    type_i = bool(with_out.shape[1]) and np.linalg.norm(e @ with_out) > 1e-8
    return {(False, False): "none", (True, False): "I", (False, True): "II", (True, True): "III"}[(type_i, type_ii)]
