"""Position analysis: assemble a pose for given inputs, track a branch, find every assembly mode.

A pose is reached from the file's pose by turning each input joint by a given angle
(radians) and solving the loop closure for the other joints, on the assembly branch
continuous with the file's pose.

Model
-----
Every link l has an orientation R_l (the frame's is the identity; at the file's pose all
are). The spanning tree of :attr:`Mechanism.topology` contains every input joint; its
joint angles q_t (from the file's pose) are the coordinates, and a tree joint t from
link p to link c gives ``R_c = R_p Rot(a_t, s q_t)`` (a_t the axis as written in the
file, s = +1 when crossed from ``links[0]`` to ``links[1]``). Each chord joint k between
links a and b closes a loop: its axis, fixed in both links, must agree::

    R_a a_k = R_b a_k                                   (3 equations of rank 2)

Numerically the two independent components ``E_k^T R_a^T R_b a_k = 0`` are used, with
E_k two unit vectors orthogonal to a_k. Their Jacobian is analytic,
``d(R_l x)/dq_t = s_t u_t x (R_l x)`` for the tree joints t on the path to l, and it has
exactly the rank of the loop equations of :mod:`spherikin.velocity` with the chord rates
eliminated: where the inputs are locked and it loses rank the mechanism is at an
*input dead centre* (a type II pose).

Algorithms
----------
* :func:`solve_pose` / :func:`solve_inputs`: pseudo-arclength continuation of the
  one-dimensional solution curve over the straight input path from the file's pose to
  the target (unknowns: the free tree angles and the path length lambda, in radians),
  with a tangent predictor and a Newton corrector. A step is halved where the corrector
  fails, where the tangent turns by more than 25 degrees or where a joint axis would
  move by more than 5 degrees. An input dead centre is where lambda(s) turns back along
  the arc length s: the sign change of the lambda component of the tangent is located by
  Brent's method (to about 1e-15 rad), the path stops there and says so; it never
  continues onto the other branch. A *branch point* (det dF/dq_free changes sign while
  lambda goes on: two solution curves cross, e.g. where two axes of a dyad coincide, or
  the Agile Eye's self-motion sheet) also stops the path, because the branch beyond it
  is not determined; it is located by guarded bisection and quadratic interpolation
  (typically to 1e-9 rad).
* :func:`solve_inputs_batch`: the same for arrays of targets. For a single dyad (the
  four-bar, slider-crank, 5R) reachability is decided exactly from the arc between the
  dyad's known axes sampled along the path with a Lipschitz bound, and the pose is the
  closed form; otherwise (and for undecided elements) vectorised natural-parameter
  continuation with per-element adaptive steps, a step being refused where the sign of
  det dF/dq_free changes (the two branches of a fold meet there) or the tangent turns;
  elements near a branch point or stalled next to their target are finished by the
  scalar solver.
* :func:`trace_path`: follows a sequence of inputs, each step continued from the last
  pose reached; unreachable steps are reported, not fatal.
* :func:`closed_form_modes`: the closed form for every mechanism whose loops, with the
  inputs set, can be closed one spherical RRR dyad at a time (two unknown links between
  two known joints: the middle axis lies at fixed arcs from the two known axes, a
  circle-circle intersection with 0 or 2 solutions). Applicability is decided from the
  topology (:func:`dyad_plan`): it covers the four-bar, the slider-crank, the 5R, and
  multi-loop mechanisms such as the shaper and the Watt six-bars.
* :func:`find_assembly_modes` / :func:`assembly_modes`: every distinct pose for given
  inputs: the closed form where it applies, otherwise multi-start Levenberg-Marquardt
  (rounds of random starts over the free tree angles, Gauss-Newton polish, de-duplication
  by joint axes; rounds continue until three rounds in a row find nothing new).
  Completeness was tested against the closed forms (the numeric search, forced on the
  four-bar, slider-crank, 5R, shaper and Watt six-bars, finds exactly the closed-form
  modes) and on the 3-RRR wrist with orthogonal arcs (Agile Eye), whose direct
  kinematics has 8 real solutions: the search finds 8 (``tests/test_position.py``).

Examples
--------
A Grashof crank-rocker (arcs ground 60, crank 20, coupler 50, rocker 45 degrees, input
angle 30): its crank turns fully and comes back to the file's pose.

>>> import math
>>> from spherikin import families
>>> from spherikin.spec import mechanism_from_dict
>>> mech = mechanism_from_dict(families.four_bar(*(math.radians(d) for d in (60, 20, 50, 45, 30))))
>>> solve_inputs(mech, {"A": math.radians(30)}).shape
(4, 3)
>>> bool(np.allclose(solve_inputs(mech, {"A": 2 * math.pi}), mech.axes))
True
>>> data = families.four_bar(*(math.radians(d) for d in (60, 20, 50, 45, 30)))
>>> data["inputs"] = [{"joint": "D"}]   # drive the rocker instead: it has dead centres
>>> solve_pose(mechanism_from_dict(data), {"D": math.radians(20)}).reason[:56]
'input D = 20 deg is beyond the dead centre at 2.08568196'
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache, partial
from itertools import product
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ..errors import AssemblyError, InputError
from ..model import Mechanism

FloatArray = NDArray[np.float64]

#: Default closure tolerance: the largest |R_a a_k - R_b a_k| over the chords (dimensionless).
DEFAULT_TOL = 1e-12
#: Largest motion of any joint axis in one continuation step (radians).
MAX_AXIS_STEP = math.radians(5.0)
#: Largest turn of the curve's tangent in one continuation step (radians).
MAX_TANGENT_TURN = math.radians(25.0)
#: First, largest and smallest continuation step along the arc length (radians).
FIRST_STEP = 0.05
MAX_STEP = 0.25
MIN_STEP = 1e-11
#: Continuation steps after which a path is abandoned.
MAX_STEPS = 200_000
#: Two poses are the same assembly mode when no joint axis differs by more than this.
MODE_ATOL = 1e-7
#: |lambda component of the unit tangent| below which a start point counts as a dead centre.
FOLD_START_TOL = 1e-9

_CORRECTOR_TOL = 1e-13
_CORRECTOR_ITERATIONS = 12
_AXIS_STEP_CHORD = 2.0 * math.sin(MAX_AXIS_STEP / 2.0)


# ====================================================================== results
@dataclass(frozen=True)
class DeadCentre:
    """An input dead centre located on a straight input path.

    There the loop equations with the inputs locked lose rank (type II): the solution
    curve turns back, and inputs beyond it cannot be reached on this branch.

    Attributes
    ----------
    values : dict[str, float]
        Every input's value at the dead centre, radians from the file's pose.
    axes : ndarray, shape (J, 3)
        The pose at the dead centre.
    sigma_min : float
        Smallest singular value of the loop equations with the inputs locked there
        (chord rates eliminated); zero at an exact dead centre.
    kind : {"fold", "branch point"}
        ``"fold"``: the path turns back there (the usual dead centre). ``"branch
        point"``: the rank is lost where branches cross (e.g. two axes of a dyad
        coincide); the path could go on, but the branch beyond is not determined, so it
        stops there too.
    """

    values: dict[str, float]
    axes: FloatArray
    sigma_min: float
    kind: str = "fold"

    def describe(self) -> str:
        """``A = 172.345 deg`` (every input that moves), for messages."""
        return _describe_values(self.values)


@dataclass(frozen=True)
class PoseSolution:
    """The result of one position solve (:func:`solve_pose`).

    Attributes
    ----------
    axes : ndarray, shape (J, 3)
        The pose reached: the requested one where `success`; otherwise the last pose
        reached on the path (the dead centre, where one stopped it).
    success : bool
    residual : float
        Loop closure error of `axes`: the largest |R_a a_k - R_b a_k| over the chords.
    iterations : int
        Newton iterations spent, all steps together.
    reason : str
        Empty on success; otherwise why, naming the input, its value and the cause.
    values : dict[str, float]
        The requested inputs, radians from the file's pose (every input, 0 where not given).
    reached : dict[str, float]
        The inputs at `axes`.
    joint_angles : ndarray, shape (J,)
        Every joint's angle at `axes` relative to the file's pose, radians (tree joints
        continuous along the path; chord joints in (-pi, pi]).
    steps : int
        Accepted continuation steps.
    dead_centre : DeadCentre or None
        The input dead centre that stopped the path, if any.
    method : str
        ``"continuation"`` or ``"continuation, closed form"`` (the branch found by
        continuation, the pose then taken from the closed form).
    """

    axes: FloatArray
    success: bool
    residual: float
    iterations: int
    reason: str
    values: dict[str, float]
    reached: dict[str, float]
    joint_angles: FloatArray
    steps: int = 0
    dead_centre: DeadCentre | None = None
    method: str = "continuation"
    tangent: FloatArray | None = field(default=None, repr=False, compare=False)
    """Unit tangent (free tree angles, then inputs) of the path at `axes` (internal use)."""


@dataclass(frozen=True)
class BatchSolution:
    """Poses for arrays of inputs (:func:`solve_inputs_batch`).

    Attributes
    ----------
    axes : ndarray, shape (..., J, 3)
        NaN where not reached.
    success : ndarray of bool, shape (...)
    residual : ndarray, shape (...)
        Loop closure error; NaN where not reached.
    joint_angles : ndarray, shape (..., J)
        Radians from the file's pose: the given values for the inputs, every other
        joint's relative rotation in (-pi, pi]; NaN where not reached.
    """

    axes: FloatArray
    success: NDArray[np.bool_]
    residual: FloatArray
    joint_angles: FloatArray


@dataclass(frozen=True)
class PathResult:
    """A traced path of inputs (:func:`trace_path`).

    Attributes
    ----------
    values : dict[str, ndarray]
        Every input along the path, shape (n,) each, radians from the file's pose.
    axes : ndarray, shape (n, J, 3)
        The pose at each step; NaN where the step was not reached.
    reached : ndarray of bool, shape (n,)
    residual : ndarray, shape (n,)
    joint_angles : ndarray, shape (n, J)
        Radians from the file's pose, continuous along the path (chord joints unwrapped).
    reasons : tuple of str
        Per step: empty where reached, otherwise why not.
    dead_centres : tuple of DeadCentre
        Every distinct dead centre that stopped a step, in the order met.
    dead_centre_steps : tuple of int
        For each dead centre, the first step it stopped.
    """

    values: dict[str, FloatArray]
    axes: FloatArray
    reached: NDArray[np.bool_]
    residual: FloatArray
    joint_angles: FloatArray
    reasons: tuple[str, ...]
    dead_centres: tuple[DeadCentre, ...]
    dead_centre_steps: tuple[int, ...]

    @property
    def dead_centre(self) -> DeadCentre | None:
        """The first dead centre met, or None."""
        return self.dead_centres[0] if self.dead_centres else None

    def __len__(self) -> int:
        return int(self.reached.shape[0])


@dataclass(frozen=True)
class AssemblyModes:
    """Every assembly mode for given inputs (:func:`find_assembly_modes`).

    Attributes
    ----------
    axes : ndarray, shape (m, J, 3)
        The distinct poses, nearest to the file's pose first.
    residual : ndarray, shape (m,)
    method : str
        ``"closed form"`` (exact: every mode) or ``"multi-start"`` (numeric search).
    values : dict[str, float]
        The inputs, radians from the file's pose.
    branch : int or None
        Index of the mode continuous with the file's pose along the straight input path,
        or None where that path is stopped by a dead centre (or it was not asked for).
    starts : int
        Numeric starts tried (0 for the closed form).
    branch_reason : str
        Why `branch` is None, where it was asked for.
    """

    axes: FloatArray
    residual: FloatArray
    method: str
    values: dict[str, float]
    branch: int | None = None
    starts: int = 0
    branch_reason: str = ""

    def __len__(self) -> int:
        return int(self.axes.shape[0])


class UnreachableInputError(AssemblyError):
    """The requested inputs cannot be reached on the branch of the file's pose.

    Attributes
    ----------
    input : str
        The (first) input joint that moves.
    value : float
        Its requested value, radians.
    values : dict[str, float]
        Every requested input, radians.
    reason : str
        Why, e.g. ``input A = 190 deg is beyond the dead centre at 172.3 deg reached
        from the file's pose``.
    dead_centre : DeadCentre or None
    """

    def __init__(self, input: str, value: float, reason: str, values: dict[str, float] | None = None,
                 dead_centre: DeadCentre | None = None) -> None:
        self.input = input
        self.value = value
        self.values = dict(values or {input: value})
        self.reason = reason
        self.dead_centre = dead_centre
        super().__init__(reason)


# ====================================================================== kinematics kernel
def _fmt_deg(x: float) -> str:
    return f"{math.degrees(x):.9g}"


def _describe_values(values: Mapping[str, float], only_moving: bool = False) -> str:
    items = [(k, v) for k, v in values.items() if not only_moving or v != 0.0]
    return ", ".join(f"{k} = {_fmt_deg(v)} deg" for k, v in items)


def _orthonormal_pair(a: FloatArray) -> FloatArray:
    """Two unit vectors orthogonal to unit a (and to each other), as columns (3, 2)."""
    helper = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = _cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = _cross(a, e1)
    return np.stack([e1, e2], axis=-1)


class _Chain:
    """Link orientations as functions of the tree joint angles q (from the file's pose).

    All methods broadcast over leading batch axes of ``q`` (..., J); chord entries of q
    are ignored.
    """

    def __init__(self, mech: Mechanism) -> None:
        topo = mech.topology
        self.mech = mech
        self.n_joints = len(mech.joints)
        self.n_links = len(mech.links)
        self.body_axes = mech.axes / np.linalg.norm(mech.axes, axis=-1, keepdims=True)
        jl = topo.joint_links
        self.frame = mech.link_index[mech.frame]
        adjacency: dict[int, list[tuple[int, int, float]]] = {k: [] for k in range(self.n_links)}
        for t in topo.tree:
            a, b = int(jl[t, 0]), int(jl[t, 1])
            adjacency[a].append((t, b, 1.0))
            adjacency[b].append((t, a, -1.0))
        order: list[tuple[int, int, int, float]] = []
        seen, queue = {self.frame}, [self.frame]
        while queue:
            here = queue.pop(0)
            for t, there, sign in adjacency[here]:
                if there not in seen:
                    seen.add(there)
                    order.append((t, here, there, sign))
                    queue.append(there)
        self.order = order
        carrier = np.zeros(self.n_joints, dtype=int)
        for t, parent, _child, _sign in order:
            carrier[t] = parent
        self.chords = np.array(topo.chords, dtype=int)
        self.chord_a = np.array([int(jl[k, 0]) for k in topo.chords], dtype=int)
        self.chord_b = np.array([int(jl[k, 1]) for k in topo.chords], dtype=int)
        carrier[self.chords] = self.chord_a
        self.carrier = carrier
        self.joint_links = jl
        self.path = topo.path_matrix
        # d(R_b a - ...)/dq_t sign pattern of the chord loops over tree joints
        self.loop_tree = self.path[self.chord_b] - self.path[self.chord_a]  # (C, J); zero on chords
        self.inputs = np.array(mech.input_indices, dtype=int)
        inputs = set(mech.input_indices)
        self.tree = np.array(topo.tree, dtype=int)
        self.free = np.array([t for t in topo.tree if t not in inputs], dtype=int)
        self.chord_axes = self.body_axes[self.chords]  # (C, 3)
        self.bases = (
            np.stack([_orthonormal_pair(a) for a in self.chord_axes])
            if len(self.chords)
            else np.zeros((0, 3, 2))
        )
        a = self.body_axes
        self.skews = np.stack([_skew(v) for v in a])  # (J, 3, 3)
        self.outers = a[:, :, None] * a[:, None, :]
        self.n_free = len(self.free)
        self.n_inputs = len(self.inputs)

    # ------------------------------------------------------------------ forward maps
    def rotations(self, q: FloatArray) -> FloatArray:
        """Link orientations R, shape (..., L, 3, 3)."""
        batch = q.shape[:-1]
        rot = np.empty((*batch, self.n_links, 3, 3))
        rot[..., self.frame, :, :] = np.eye(3)
        eye = np.eye(3)
        for t, parent, child, sign in self.order:
            angle = sign * q[..., t]
            c = np.cos(angle)[..., None, None]
            s = np.sin(angle)[..., None, None]
            local = c * eye + s * self.skews[t] + (1.0 - c) * self.outers[t]
            rot[..., child, :, :] = rot[..., parent, :, :] @ local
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
        cross = _cross(u[..., None, :, :], wb[..., :, None, :])  # (..., C, J, 3)
        cross = cross * self.loop_tree[..., None]
        y = np.einsum("...kba,...kjb->...kja", ra, cross)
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
        ja = _cross(uf[..., None, :, :], wa[..., :, None, :]) * pa[..., None]
        jb = _cross(uf[..., None, :, :], wb[..., :, None, :]) * pb[..., None]
        jac = np.swapaxes(ja - jb, -1, -2)  # (..., C, 3, n)
        n = 3 * len(self.chords)
        return (wa - wb).reshape(*wa.shape[:-2], n), jac.reshape(*jac.shape[:-3], n, self.n_free)

    def joint_angles(self, q: FloatArray, rot: FloatArray) -> FloatArray:
        """Every joint's angle from the file's pose: q for tree joints, the relative
        rotation about the chord's axis for chords (in (-pi, pi]). Shape (..., J)."""
        out = np.array(q, dtype=float, copy=True)
        if len(self.chords):
            rel = np.einsum("...kba,...kbc->...kac", rot[..., self.chord_a, :, :], rot[..., self.chord_b, :, :])
            axial = 0.5 * np.stack(
                [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]],
                axis=-1,
            )
            sin = np.sum(axial * self.chord_axes, axis=-1)
            cos = 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1.0)
            out[..., self.chords] = np.arctan2(sin, cos)
        return out

    def sigma_min(self, q: FloatArray) -> float:
        """Smallest singular value of dF/dq_free at q (inputs locked)."""
        if not self.n_free:
            return float("inf")
        rot = self.rotations(q)
        _, jac = self.square(rot, self.axes(rot))
        return float(np.linalg.svd(jac[:, self.free], compute_uv=False)[-1])


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis (broadcasting), without numpy's axis juggling."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@lru_cache(maxsize=32)
def _chain(mech: Mechanism) -> _Chain:
    """The kernel of a mechanism at its pose (built once per mechanism value)."""
    return _Chain(mech)


# ====================================================================== input handling
def _input_values(mech: Mechanism, values: Mapping[str, ArrayLike]) -> tuple[FloatArray, tuple[int, ...]]:
    """Validate input names and values; returns (..., n_in) radians and the batch shape."""
    if not isinstance(values, Mapping):
        raise InputError(f"expected a mapping of input names to radians, got {type(values).__name__}")
    for name in values:
        if name not in mech.inputs:
            label = mech.name or "the mechanism"
            raise InputError(f"{name!r} is not an input joint of {label}; inputs are {', '.join(mech.inputs)}")
    try:
        arrays = [np.asarray(values.get(name, 0.0), dtype=float) for name in mech.inputs]
    except (TypeError, ValueError):
        raise InputError("expected numbers of radians as input values") from None
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in zip(mech.inputs, arrays))
        raise InputError(f"input arrays do not broadcast to one shape ({shapes})") from None
    out = np.stack([np.broadcast_to(a, shape) for a in arrays], axis=-1) if arrays else np.zeros((*shape, 0))
    if not np.all(np.isfinite(out)):
        raise InputError("expected finite input values, got a NaN or infinity")
    return out, shape


def _as_dict(mech: Mechanism, vec: FloatArray) -> dict[str, float]:
    return {name: float(v) for name, v in zip(mech.inputs, vec)}


# ====================================================================== continuation
@dataclass
class _Segment:
    """The straight input path v0 + lam * d (|d| = 1, 0 <= lam <= length) of one solve."""

    chain: _Chain
    v0: FloatArray
    direction: FloatArray
    length: float
    iterations: int = 0

    def q_of(self, x: FloatArray) -> FloatArray:
        q = np.zeros(self.chain.n_joints)
        q[self.chain.free] = x[:-1]
        q[self.chain.inputs] = self.v0 + x[-1] * self.direction
        return q

    def values_of(self, x: FloatArray) -> FloatArray:
        return self.v0 + x[-1] * self.direction

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """F (n,), its Jacobian over (free angles, lam) (n, n + 1), and the axes (J, 3)."""
        c = self.chain
        rot = c.rotations(self.q_of(x))
        u = c.axes(rot)
        f, jac = c.square(rot, u)
        jg = np.concatenate([jac[:, c.free], (jac[:, c.inputs] @ self.direction)[:, None]], axis=1)
        return f, jg, u

    def tangent(self, jg: FloatArray, ref: FloatArray) -> FloatArray:
        """Unit tangent of the curve F = 0 at a point, oriented along `ref`."""
        a = np.vstack([jg, ref])
        b = np.zeros(len(ref))
        b[-1] = 1.0
        try:
            tau = np.linalg.solve(a, b)
        except np.linalg.LinAlgError:
            tau = np.linalg.svd(jg)[2][-1]
        out: FloatArray = np.asarray(tau / np.linalg.norm(tau), dtype=np.float64)
        return out if out @ ref >= 0 else -out

    def correct(self, x: FloatArray, row: FloatArray, target: float) -> tuple[bool, FloatArray]:
        """Newton on F(x) = 0 with the extra equation row . x = target."""
        prev = math.inf
        for it in range(_CORRECTOR_ITERATIONS):
            f, jg, _ = self.evaluate(x)
            g = float(row @ x - target)
            res = max(float(np.max(np.abs(f))) if f.size else 0.0, abs(g))
            if res <= _CORRECTOR_TOL:
                return True, x
            try:
                delta = np.linalg.solve(np.vstack([jg, row]), -np.append(f, g))
            except np.linalg.LinAlgError:
                return False, x
            self.iterations += 1
            size = float(np.linalg.norm(delta))
            if not math.isfinite(size) or size > 1.0 or (it >= 2 and size > 0.9 * prev):
                return False, x
            prev = size
            x = x + delta
        f, _, _ = self.evaluate(x)
        return bool(f.size == 0 or np.max(np.abs(f)) <= 1e-11), x

    def point_at(self, x0: FloatArray, tau0: FloatArray, s: float) -> tuple[bool, FloatArray]:
        """The curve's point at arc-length coordinate s from x0 along tau0 (pseudo-arclength)."""
        return self.correct(x0 + s * tau0, tau0, float(tau0 @ x0) + s)

    def polish(self, x: FloatArray) -> FloatArray:
        """Newton on the free angles at fixed lam, kept only if it stays at the point."""
        c = self.chain
        if not c.n_free:
            return x
        y = x.copy()
        for _ in range(6):
            f, jg, _ = self.evaluate(y)
            if not f.size or np.max(np.abs(f)) <= 1e-16:
                break
            delta = np.linalg.lstsq(jg[:, :-1], -f, rcond=None)[0]
            self.iterations += 1
            y[:-1] += delta
            if np.linalg.norm(y - x) > 1e-8:
                return x
        return y


@dataclass
class _ContinuationResult:
    success: bool
    x: FloatArray
    tangent: FloatArray
    steps: int
    reason: str = ""
    fold: FloatArray | None = None  # x at the located dead centre
    fold_at_start: bool = False
    kind: str = "fold"


def _continue(seg: _Segment, x0: FloatArray, arrival: FloatArray | None = None) -> _ContinuationResult:
    """Pseudo-arclength continuation from x0 (lam = 0) to lam = seg.length.

    `arrival` (free-angle part of the tangent with which the start point was reached)
    orients the start where it is itself a dead centre.
    """
    n = seg.chain.n_free
    _, jg, u = seg.evaluate(x0)
    if not seg.chain.n_free:  # the inputs alone fix the pose
        tau = np.zeros(1)
        tau[-1] = 1.0
        return _ContinuationResult(True, np.array([seg.length]), tau, 1)
    _, sv, vt = np.linalg.svd(jg)
    if sv[-1] <= 1e-10 * max(1.0, sv[0]):
        return _ContinuationResult(False, x0, vt[-1], 0,
                                   "the starting pose is a singular point of the loop equations "
                                   "(more than one branch passes through it)")
    tau = vt[-1] / np.linalg.norm(vt[-1])
    at_fold = abs(tau[-1]) < FOLD_START_TOL
    if at_fold:
        if arrival is None or not np.any(arrival):
            return _ContinuationResult(False, x0, tau, 0,
                                       "the starting pose is an input dead centre: the branch beyond it "
                                       "is not determined", x0.copy(), True)
        if tau[:n] @ arrival[:n] > 0:
            tau = -tau
    elif tau[-1] < 0:
        tau = -tau
    x, h, steps = x0.copy(), min(FIRST_STEP, max(seg.length, MIN_STEP) * 2.0), 0
    det = float(np.linalg.det(jg[:, :-1]))
    while True:
        if steps >= MAX_STEPS:
            return _ContinuationResult(False, x, tau, steps, f"no convergence in {MAX_STEPS} continuation steps")
        before = seg.iterations
        ok, x_new = seg.point_at(x, tau, h)
        easy = seg.iterations - before <= 3
        tau_new = tau
        if ok:
            _, jg_new, u_new = seg.evaluate(x_new)
            tau_new = seg.tangent(jg_new, tau)
            ok = (
                float(tau_new @ tau) >= math.cos(MAX_TANGENT_TURN)
                and float(np.max(np.linalg.norm(u_new - u, axis=-1))) <= _AXIS_STEP_CHORD
                and float(np.linalg.norm(x_new - (x + h * tau))) <= 0.5 * h + 1e-12
            )
        if not ok:
            h *= 0.5
            if h < MIN_STEP:
                where = _describe_values(_as_dict(seg.chain.mech, seg.values_of(x)), only_moving=False)
                return _ContinuationResult(False, x, tau, steps,
                                           f"the continuation stalled at {where} (steps below "
                                           f"{MIN_STEP:g} rad: a bifurcation or lock-up of the loop equations)")
            continue
        steps += 1
        if at_fold and steps == 1 and x_new[-1] <= x0[-1]:
            return _ContinuationResult(False, x0, tau, steps, "", x0.copy(), True)
        if tau_new[-1] <= 0.0 and not (at_fold and steps == 1):
            # lam(s) turned back between x and x_new: locate the fold by Brent's method
            s_fold = _brent(partial(_tangent_lam, seg, x, tau), 0.0, h)
            x_fold = seg.point_at(x, tau, s_fold)[1]
            if x_fold[-1] >= seg.length:  # the target lies before the fold
                return _finish(seg, _arc_point_at_target(seg, x, tau, s_fold), tau, steps)
            return _ContinuationResult(False, x, tau, steps, "", x_fold)
        det_new = float(np.linalg.det(jg_new[:, :-1]))
        if det * det_new < 0.0:
            # det dF/dq_free changed sign while lam went on: a branch point (branches cross;
            # the loop equations with the inputs locked lose rank). Locate it and stop.
            x_b = _locate_branch(seg, x, tau, x_new, h, det, det_new)
            if x_b[-1] >= seg.length:
                s_b = float(tau @ (x_b - x))
                return _finish(seg, _arc_point_at_target(seg, x, tau, s_b), tau, steps)
            return _ContinuationResult(False, x, tau, steps, "", x_b, kind="branch point")
        if x_new[-1] >= seg.length:
            landed = _land(seg, x, tau, u, h)
            if landed is None:
                landed = _arc_point_at_target(seg, x, tau, h)
            return _finish(seg, landed, tau, steps)
        x, tau, u, det = x_new, tau_new, u_new, det_new
        h = min(h * (1.6 if easy else 1.0), MAX_STEP)


def _land(seg: _Segment, x: FloatArray, tau: FloatArray, u: FloatArray, h: float) -> FloatArray | None:
    """Newton at lam = length from the linear predictor, inside an accepted fold-free step
    from x; None where its checks fail (then Brent along the arc decides)."""
    if tau[-1] <= 1e-3:
        return None
    s_lin = (seg.length - x[-1]) / tau[-1]
    if not 0.0 <= s_lin <= h * 1.5:
        return None
    row = np.zeros_like(x)
    row[-1] = 1.0
    pred = x + s_lin * tau
    ok, x_t = seg.correct(pred, row, seg.length)
    if not ok or np.linalg.norm(x_t - pred) > 0.5 * s_lin + 1e-12:
        return None
    _, jg, u_t = seg.evaluate(x_t)
    tau_t = seg.tangent(jg, tau)
    if tau_t[-1] <= 0.0 or float(np.max(np.linalg.norm(u_t - u, axis=-1))) > _AXIS_STEP_CHORD:
        return None
    return x_t


def _finish(seg: _Segment, x: FloatArray, tau: FloatArray, steps: int) -> _ContinuationResult:
    if x[-1] != seg.length:
        x = x.copy()
        x[-1] = seg.length
        x = seg.polish(x)
    _, jg, _ = seg.evaluate(x)
    return _ContinuationResult(True, x, seg.tangent(jg, tau), steps)


def _lam_minus_target(seg: _Segment, x0: FloatArray, tau0: FloatArray, s: float) -> float:
    return float(seg.point_at(x0, tau0, s)[1][-1] - seg.length)


def _arc_point_at_target(seg: _Segment, x0: FloatArray, tau0: FloatArray, s_max: float) -> FloatArray:
    """The point of the arc from x0 (s in [0, s_max], lam increasing) where lam = length."""
    s_t = _brent(partial(_lam_minus_target, seg, x0, tau0), 0.0, s_max)
    return seg.point_at(x0, tau0, s_t)[1]


def _locate_branch(seg: _Segment, x0: FloatArray, tau0: FloatArray, x1: FloatArray, h: float,
                   det0: float, det1: float) -> FloatArray:
    """The point of the arc x0 -> x1 (arc coordinate 0 -> h) where det dF/dq_free vanishes.

    Bisection on converged corrector points, each started from the interpolation of the
    bracket's ends (next to a branch point two curves cross and the corrector could land
    on the other one; a probe whose determinant is out of line with the bracket counts as
    failed), down to a bracket of 1e-5 h; then det and the point are interpolated
    quadratically through the last three points. Typically within 1e-9 rad.
    """
    pts = {0.0: (x0, det0), h: (x1, det1)}
    lo, hi = 0.0, h
    base = float(tau0 @ x0)
    while hi - lo > max(1e-5 * h, 1e-12):
        (xl, dl), (xh, dh) = pts[lo], pts[hi]
        found = False
        for frac in (0.5, 0.25, 0.75, 0.375, 0.625):
            sm = lo + frac * (hi - lo)
            guess = xl + (xh - xl) * frac
            ok, xm = seg.correct(guess, tau0, base + sm)
            if not ok:
                continue
            _, jg, _ = seg.evaluate(xm)
            dm = float(np.linalg.det(jg[:, :-1]))
            if abs(dm) > 1.5 * max(abs(dl), abs(dh)):
                continue
            pts[sm] = (xm, dm)
            if dm * det0 > 0:
                lo = sm
            else:
                hi = sm
            found = True
            break
        if not found:
            break
    keys = sorted(pts, key=lambda k: min(abs(k - lo), abs(k - hi)))[:3]
    keys.sort()
    if len(keys) < 3:
        return pts[lo][0]
    ss = np.array(keys)
    dd = np.array([pts[k][1] for k in keys])
    coeff = np.polyfit(ss - lo, dd, 2)
    roots = [r.real + lo for r in np.roots(coeff) if abs(r.imag) < 1e-12 and lo - 1e-12 <= r.real + lo <= hi + 1e-12]
    s_star = min(roots, key=lambda r: abs(r - 0.5 * (lo + hi))) if roots else 0.5 * (lo + hi)
    xs = np.array([pts[k][0] for k in keys])
    weights = [np.prod([(s_star - keys[m]) / (keys[i] - keys[m]) for m in range(3) if m != i]) for i in range(3)]
    return np.asarray(sum(w * x for w, x in zip(weights, xs)), dtype=float)


def _tangent_lam(seg: _Segment, x0: FloatArray, tau0: FloatArray, s: float) -> float:
    _, x = seg.point_at(x0, tau0, s)
    _, jg, _ = seg.evaluate(x)
    return float(seg.tangent(jg, tau0)[-1])


def _brent(fun: Callable[[float], float], a: float, b: float) -> float:
    fa, fb = fun(a), fun(b)
    if fa == 0.0:
        return a
    if fb == 0.0 or fa * fb > 0:
        return b
    return float(brentq(fun, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def _solve_from(
    mech: Mechanism,
    chain: _Chain,
    q0: FloatArray,
    v0: FloatArray,
    v1: FloatArray,
    arrival: FloatArray | None,
    tol: float,
) -> PoseSolution:
    """Continue from the solved pose q0 (inputs v0) to the inputs v1."""
    delta = v1 - v0
    length = float(np.linalg.norm(delta))
    direction = delta / length if length > 0 else np.zeros_like(delta)
    seg = _Segment(chain, v0, direction, length)
    x0 = np.append(q0[chain.free], 0.0)
    values = _as_dict(mech, v1)
    if length == 0.0:
        x = seg.polish(x0)
        res = _result_pose(mech, chain, seg, x, 0, values, tol, arrival)
        return res
    out = _continue(seg, x0, arrival)
    if out.success:
        return _result_pose(mech, chain, seg, out.x, out.steps, values, tol, out.tangent)
    dead = None
    if out.fold is not None:
        qf = seg.q_of(out.fold)
        rot = chain.rotations(qf)
        dead = DeadCentre(_as_dict(mech, seg.values_of(out.fold)), chain.axes(rot), chain.sigma_min(qf),
                          out.kind)
    x_end = out.fold if out.fold is not None else out.x
    q_end = seg.q_of(x_end)
    rot = chain.rotations(q_end)
    reason = out.reason or _beyond_message(values, dead, v0, mech, out.fold_at_start)
    return PoseSolution(
        axes=chain.axes(rot),
        success=False,
        residual=float(chain.closure(rot)),
        iterations=seg.iterations,
        reason=reason,
        values=values,
        reached=_as_dict(mech, seg.values_of(x_end)),
        joint_angles=chain.joint_angles(q_end, rot),
        steps=out.steps,
        dead_centre=dead,
        tangent=_full_tangent(chain, seg, out.tangent),
    )


def _full_tangent(chain: _Chain, seg: _Segment, tau: FloatArray) -> FloatArray:
    return np.concatenate([tau[:-1], tau[-1] * seg.direction])


def _beyond_message(values: dict[str, float], dead: DeadCentre | None, v0: FloatArray, mech: Mechanism,
                    at_start: bool) -> str:
    moving = {k: v for (k, v), start in zip(values.items(), v0) if v != start}
    if not moving:
        moving = dict(values)
    if dead is None:
        return "not reached"
    where = "reached from the file's pose" if not np.any(v0) else "reached from " + _describe_values(
        _as_dict(mech, v0))
    if at_start:
        where = "where the path starts"
    what = "the dead centre" if dead.kind == "fold" else "a branch point"
    why = "the loop equations with the inputs locked lose rank there"
    if dead.kind != "fold":
        why += " and branches cross: the branch beyond it is not determined"
    if len(moving) == 1:
        (name, value), = moving.items()
        return (f"input {name} = {_fmt_deg(value)} deg is beyond {what} at "
                f"{_fmt_deg(dead.values[name])} deg {where} ({why})")
    dead_moving = {k: dead.values[k] for k in moving}
    return (f"inputs {_describe_values(moving)} are beyond {what} at {_describe_values(dead_moving)} "
            f"on the straight input path {where} ({why})")


def _result_pose(mech: Mechanism, chain: _Chain, seg: _Segment, x: FloatArray, steps: int,
                 values: dict[str, float], tol: float, tangent: FloatArray | None) -> PoseSolution:
    q = seg.q_of(x)
    rot = chain.rotations(q)
    axes = chain.axes(rot)
    residual = float(chain.closure(rot))
    method = "continuation"
    plan = dyad_plan(mech)
    if plan is not None:
        modes, valid, _ = _closed_form_all(mech, plan, seg.values_of(x))
        if np.any(valid):
            cand = modes[valid]
            dist = np.max(np.linalg.norm(cand - axes, axis=-1), axis=-1)
            k = int(np.argmin(dist))
            if dist[k] <= 1e-6:
                axes = cand[k]
                residual = float(_closure_of_axes(mech, axes))
                method = "continuation, closed form"
    success = residual <= tol
    tangent_full = None
    if tangent is not None:
        tangent_full = _full_tangent(chain, seg, tangent) if tangent.shape[0] == chain.n_free + 1 else tangent
    return PoseSolution(
        axes=axes,
        success=success,
        residual=residual,
        iterations=seg.iterations,
        reason="" if success else f"the loop closure error {residual:.3g} exceeds the tolerance {tol:g}",
        values=values,
        reached=_as_dict(mech, seg.values_of(x)),
        joint_angles=chain.joint_angles(q, rot),
        steps=steps,
        method=method,
        tangent=tangent_full,
    )


def _closure_of_axes(mech: Mechanism, axes: FloatArray) -> float:
    """Closure error of a pose given by axes: every link must keep the arcs between its axes."""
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


# ====================================================================== public solvers
def solve_pose(mech: Mechanism, values: Mapping[str, float], *, tol: float = DEFAULT_TOL) -> PoseSolution:
    """Solve the pose reached by turning the inputs from the file's pose.

    Pseudo-arclength continuation along the straight input path from the file's pose
    (every input 0) to `values`, on the branch continuous with the file's pose; it stops
    at an input dead centre instead of jumping to the other branch. Where the closed
    form applies (:func:`dyad_plan`) the final pose is taken from it, on the branch the
    continuation found.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to float
        Input joint name -> angle in radians by which it turns from the file's pose;
        inputs not named stay at 0.
    tol : float
        Required loop closure error (the largest |R_a a_k - R_b a_k| over the chords).

    Returns
    -------
    PoseSolution
        Never raises for an unreachable input: ``success`` is False and ``reason`` says
        which input, which value and why.

    Raises
    ------
    InputError
        For a name that is not an input joint, or a non-finite value.

    Examples
    --------
    >>> import math
    >>> from spherikin.spec import load_mechanism
    >>> sol = solve_pose(load_mechanism("four-bar"), {"A": math.radians(45)})
    >>> sol.success, sol.residual < 1e-12
    (True, True)
    """
    vec, shape = _input_values(mech, values)
    if shape != ():
        raise InputError(f"expected one value per input, got arrays of shape {shape}; use solve_inputs_batch")
    chain = _chain(mech)
    return _solve_from(mech, chain, np.zeros(chain.n_joints), np.zeros(chain.n_inputs), vec, None, tol)


def solve_inputs(mech: Mechanism, values: Mapping[str, float], *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The pose (joint axes) reached by turning the inputs from the file's pose.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to float
        Input joint name -> radians; inputs not named stay at 0.
    tol : float
        Required loop closure error.

    Returns
    -------
    ndarray, shape (J, 3)
        Unit joint axes in frame coordinates, in joint order, each with its sense as written.

    Raises
    ------
    UnreachableInputError
        (an :class:`~spherikin.errors.AssemblyError`) where the path from the file's pose
        meets a dead centre first, naming the input, the value and the dead centre.
    InputError
        For a name that is not an input joint, or a non-finite value.

    Examples
    --------
    >>> import math
    >>> from spherikin.spec import load_mechanism
    >>> solve_inputs(load_mechanism("four-bar"), {"A": math.radians(30)}).shape
    (4, 3)
    """
    sol = solve_pose(mech, values, tol=tol)
    if not sol.success:
        raise _unreachable(mech, sol)
    return sol.axes


def _unreachable(mech: Mechanism, sol: PoseSolution) -> UnreachableInputError:
    moving = [k for k, v in sol.values.items() if v != 0.0] or list(sol.values)
    name = moving[0] if moving else ""
    return UnreachableInputError(name, sol.values.get(name, 0.0), sol.reason, sol.values, sol.dead_centre)


def trace_path(
    mech: Mechanism,
    path: Mapping[str, ArrayLike],
    *,
    tol: float = DEFAULT_TOL,
    progress: Callable[[int, int], None] | None = None,
) -> PathResult:
    """Follow a path of inputs step by step on the branch of the file's pose.

    The first step is continued from the file's pose, every later one from the last
    pose reached. A step beyond a dead centre is reported unreached (with the located
    dead centre) and the path goes on from the last pose reached, so a path that comes
    back is reached again, on the same branch.

    Parameters
    ----------
    mech : Mechanism
    path : mapping of str to array_like, shape (n,)
        Input joint name -> its angle at each step, radians from the file's pose
        (scalars broadcast); inputs not named stay at 0.
    tol : float
    progress : callable (done, total), optional
        Called after each step.

    Returns
    -------
    PathResult
        Per-step axes (n, J, 3), reached flags, residuals, reasons and the dead centres.

    Raises
    ------
    InputError

    Examples
    --------
    >>> import math
    >>> from spherikin import families
    >>> from spherikin.spec import mechanism_from_dict
    >>> mech = mechanism_from_dict(families.four_bar(*(math.radians(d) for d in (60, 20, 50, 45, 30))))
    >>> result = trace_path(mech, {"A": np.linspace(0, 2 * np.pi, 73)})
    >>> bool(result.reached.all()), result.axes.shape
    (True, (73, 4, 3))
    """
    vec, shape = _input_values(mech, path)
    if len(shape) > 1:
        raise InputError(f"expected one-dimensional input paths, got shape {shape}")
    vec = vec.reshape(-1, len(mech.inputs))
    n = vec.shape[0]
    chain = _chain(mech)
    n_j = chain.n_joints
    axes = np.full((n, n_j, 3), np.nan)
    reached = np.zeros(n, dtype=bool)
    residual = np.full(n, np.nan)
    angles = np.full((n, n_j), np.nan)
    reasons: list[str] = []
    dead: list[DeadCentre] = []
    dead_steps: list[int] = []
    q_anchor = np.zeros(n_j)
    v_anchor = np.zeros(chain.n_inputs)
    arrival: FloatArray | None = None
    blocked: tuple[FloatArray, float, DeadCentre, str] | None = None  # direction, distance, dead centre
    for k in range(n):
        target = vec[k]
        sol: PoseSolution | None = None
        if blocked is not None:
            d = target - v_anchor
            dist = float(np.linalg.norm(d))
            if dist > blocked[1] and dist > 0 and np.allclose(d / dist, blocked[0], atol=1e-12, rtol=0):
                sol = None
                reasons.append(_beyond_message(_as_dict(mech, target), blocked[2], v_anchor, mech, False))
                if progress is not None:
                    progress(k + 1, n)
                continue
        sol = _solve_from(mech, chain, q_anchor, v_anchor, target, arrival, tol)
        if sol.success:
            axes[k] = sol.axes
            reached[k] = True
            residual[k] = sol.residual
            angles[k] = sol.joint_angles
            reasons.append("")
            q_anchor = _tree_angles(chain, sol)
            v_anchor = target.copy()
            arrival = sol.tangent
            blocked = None
        else:
            reasons.append(sol.reason)
            if sol.dead_centre is not None:
                dc = sol.dead_centre
                if not any(_same_values(dc.values, other.values) for other in dead):
                    dead.append(dc)
                    dead_steps.append(k)
                d = target - v_anchor
                dist = float(np.linalg.norm(d))
                dvec = np.array([dc.values[name] for name in mech.inputs]) - v_anchor
                if dist > 0:
                    blocked = (d / dist, float(np.linalg.norm(dvec)), dc, sol.reason)
        if progress is not None:
            progress(k + 1, n)
    # unwrap chord angles along the reached steps
    if len(chain.chords) and reached.any():
        idx = np.nonzero(reached)[0]
        angles[np.ix_(idx, chain.chords)] = np.unwrap(angles[np.ix_(idx, chain.chords)], axis=0)
    return PathResult(
        values={name: vec[:, i].copy() for i, name in enumerate(mech.inputs)},
        axes=axes,
        reached=reached,
        residual=residual,
        joint_angles=angles,
        reasons=tuple(reasons),
        dead_centres=tuple(dead),
        dead_centre_steps=tuple(dead_steps),
    )


def _tree_angles(chain: _Chain, sol: PoseSolution) -> FloatArray:
    q = np.zeros(chain.n_joints)
    q[chain.tree] = sol.joint_angles[chain.tree]
    return q


def _same_values(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return all(abs(a[k] - b[k]) <= 1e-9 for k in a)


# ====================================================================== batch
def solve_inputs_batch(
    mech: Mechanism,
    values: Mapping[str, ArrayLike],
    *,
    tol: float = DEFAULT_TOL,
    chunk: int = 8192,
) -> BatchSolution:
    """Poses for arrays of inputs, each reached from the file's pose on its branch.

    Each element is what :func:`solve_pose` gives for it (the straight input path from
    the file's pose, stopping at dead centres and branch points), computed for all
    elements at once. For a single RRR dyad (four-bar, slider-crank, 5R driven at the
    frame) the path is decided from the dyad's arc |p q|, which must stay inside
    [|alpha_1 - alpha_2|, alpha_1 + alpha_2]: sampled along the path with a Lipschitz
    bound it proves a path inside or blocked, and the pose is the closed form on the
    file's branch. Other mechanisms, and paths the samples leave undecided (within
    1e-7 rad of a fold), go through natural-parameter continuation with a tangent
    predictor, a vectorised Newton corrector and per-element adaptive steps; a step is
    refused where a joint axis would move by more than 5 degrees, where the tangent turns
    by more than 25 degrees or where det dF/dq_free changes sign (the two branches of a
    fold), so no element changes branch. Elements next to a branch point, or stalled
    within 1e-6 rad of their target, are finished by :func:`solve_pose`. Where the
    closed form applies, the poses are taken from it on the branch found.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to array_like
        Input joint name -> radians from the file's pose; the arrays broadcast to one
        batch shape (...); inputs not named stay at 0.
    tol : float
        Required loop closure error.
    chunk : int
        Elements solved together (bounds the memory).

    Returns
    -------
    BatchSolution
        ``axes`` of shape (..., J, 3), NaN where not reached; ``success`` (...).

    Raises
    ------
    InputError

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> out = solve_inputs_batch(load_mechanism("four-bar"), {"A": np.linspace(0, np.pi, 5)})
    >>> out.axes.shape, bool(out.success.all())
    ((5, 4, 3), True)
    """
    vec, shape = _input_values(mech, values)
    chain = _chain(mech)
    flat = vec.reshape(-1, chain.n_inputs)
    total = flat.shape[0]
    step = max(1, int(chunk))
    rot = np.full((total, chain.n_links, 3, 3), np.nan)
    ok = np.zeros(total, dtype=bool)
    todo = np.ones(total, dtype=bool)
    plan = dyad_plan(mech)
    fast = _fast_dyad_data(mech, plan)
    if fast is not None and plan is not None:
        signs = fast[-1]
        for start in range(0, total, max(1, step // 4)):
            sl = np.arange(start, min(total, start + max(1, step // 4)))
            status = _fast_reachability(fast, flat[sl])
            todo[sl] = status == 0
            hit = sl[status == 1]
            if len(hit):
                rot[hit] = _closed_form_links(mech, plan, flat[hit], signs)[2]
                ok[hit] = True
    rest = np.nonzero(todo)[0]
    for start in range(0, len(rest), step):
        idx = rest[start:start + step]
        q, good = _continue_batch(mech, chain, flat[idx], tol)
        rot[idx[good]] = chain.rotations(q[good])
        ok[idx[good]] = True
    safe = np.where(ok[:, None, None, None], rot, np.eye(3))
    axes = chain.axes(safe)
    residual = chain.closure(safe)
    if plan is not None and len(rest) and ok[rest].any():
        idx = rest[ok[rest]]
        modes, valid, _ = _closed_form_all(mech, plan, flat[idx])
        dist = np.max(np.linalg.norm(modes - axes[idx, None], axis=-1), axis=-1)
        dist = np.where(valid, dist, np.inf)
        best = np.argmin(dist, axis=-1)
        near = dist[np.arange(len(idx)), best] <= 1e-6
        axes[idx[near]] = modes[np.arange(len(idx)), best][near]
    angles = _relative_angles(mech, safe)
    angles[:, chain.inputs] = flat
    ok &= residual <= tol
    axes[~ok] = np.nan
    residual = np.where(ok, residual, np.nan)
    angles[~ok] = np.nan
    return BatchSolution(
        axes=axes.reshape(*shape, chain.n_joints, 3),
        success=ok.reshape(shape),
        residual=residual.reshape(shape),
        joint_angles=angles.reshape(*shape, chain.n_joints),
    )


def _relative_angles(mech: Mechanism, rot: FloatArray) -> FloatArray:
    """Each joint's rotation of links[1] relative to links[0] about its axis, in (-pi, pi],
    from link orientations (..., L, 3, 3). Returns shape (..., J)."""
    jl = mech.topology.joint_links
    body = _chain(mech).body_axes
    rel = np.einsum("...jba,...jbc->...jac", rot[..., jl[:, 0], :, :], rot[..., jl[:, 1], :, :])
    axial = 0.5 * np.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]],
        axis=-1,
    )
    return np.asarray(np.arctan2(np.sum(axial * body, axis=-1), 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1.0)))


#: Largest change of the dyad arc |p q| between two samples of the fast batch check (radians).
_FAST_SAMPLE_ARC = 0.05


def _fast_dyad_data(mech: Mechanism, plan: DyadPlan | None) -> tuple[Any, ...] | None:
    """What the closed-form batch path needs, or None where it does not apply.

    It applies to a single dyad whose two links carry no input joint between them
    (arcs alpha_1 = |p m|, alpha_2 = |m q| fixed), whose known axes p and q are each
    turned by at most one input, and a file pose off the dyad's fold: the four-bar,
    slider-crank and 5R driven at their frame joints.
    """
    if plan is None or len(plan.dyads) != 1:
        return None
    d = plan.dyads[0]
    body = plan.body_of_link
    if sum(1 for b in body if b == d.x) != 1 or sum(1 for b in body if b == d.y) != 1:
        return None
    signs = _file_signs(mech, plan)
    if signs is None:
        return None
    a = mech.axes
    jl = mech.topology.joint_links
    alpha1 = math.acos(float(np.clip(a[d.p] @ a[d.m], -1, 1)))
    alpha2 = math.acos(float(np.clip(a[d.m] @ a[d.q], -1, 1)))
    lo, hi = abs(alpha1 - alpha2), min(alpha1 + alpha2, 2 * math.pi - alpha1 - alpha2)
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    parent = {child: (j, par, sign) for j, par, child, sign in plan.inner}

    def chain_to(link: int) -> list[tuple[int, float]]:
        out = []  # (input position, sign), innermost first
        while link in parent:
            j, par, sign = parent[link]
            out.append((pos[j], sign))
            link = par
        return out

    def known_link(j: int, unknown_body: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == unknown_body else int(jl[j, 0])

    chain_p, chain_q = chain_to(known_link(d.p, d.x)), chain_to(known_link(d.q, d.y))
    if len(chain_p) > 1 or len(chain_q) > 1:
        return None
    joints = mech.input_indices
    return (_harmonic(a[d.p], chain_p, a, joints), _harmonic(a[d.q], chain_q, a, joints), lo, hi, signs)


def _harmonic(v: FloatArray, steps: list[tuple[int, float]], axes: FloatArray,
              joints: tuple[int, ...]) -> tuple[FloatArray, int | None]:
    """v carried by at most one input rotation, as v(theta) = V0 + V1 cos(theta) + V2 sin(theta).

    Returns the (3, 3) rows V0, V1, V2 and the input's position (None: v is fixed).
    """
    if not steps:
        return np.stack([v, np.zeros(3), np.zeros(3)]), None
    (k, sign), = steps
    axis = axes[joints[k]]
    along = (axis @ v) * axis
    return np.stack([along, v - along, sign * _cross(axis, v)]), k


def _fast_reachability(data: tuple[Any, ...], targets: FloatArray) -> NDArray[np.int8]:
    """Decide the straight paths 0 -> target of a single dyad by the arc |p(t) q(t)|.

    The dyad closes iff lo <= |p q| <= hi (lo = |alpha_1 - alpha_2|, hi =
    min(alpha_1 + alpha_2, 2 pi - alpha_1 - alpha_2)), and the arc changes at most at
    rate L = |input of p| + |input of q| (unit vectors turned about unit axes). Samples
    with margins m_i, m_{i+1} > 0 and m_i + m_{i+1} > L dt prove the interval between
    them inside (reached: 1); a negative margin at a sample proves the path blocked (-1);
    anything else (margins within 1e-7 rad) is left to the numeric continuation (0).
    Undecided paths are sampled four times finer, down to L dt <= 0.003. p . q is
    evaluated from its harmonic expansion (each of p, q turns about one input axis).

    Returns
    -------
    ndarray of int8, shape (B,)
    """
    (vp, kp), (vq, kq), lo, hi = data[0], data[1], data[2], data[3]
    coeff = vp @ vq.T  # coeff[i, j] = Vp_i . Vq_j
    b = targets.shape[0]
    ap = targets[:, kp] if kp is not None else np.zeros(b)
    aq = targets[:, kq] if kq is not None else np.zeros(b)
    speed = np.abs(ap) + np.abs(aq)
    out = np.zeros(b, dtype=np.int8)
    open_ = np.arange(b)
    n = 9
    while len(open_) and n <= 4097:
        t = np.linspace(0.0, 1.0, n)
        thp, thq = t * ap[open_, None], t * aq[open_, None]
        fp = (1.0, np.cos(thp), np.sin(thp))
        fq = (1.0, np.cos(thq), np.sin(thq))
        g = sum(coeff[i, j] * fp[i] * fq[j] for i in range(3) for j in range(3))
        arc = np.arccos(np.clip(g, -1.0, 1.0))  # within 1e-8 rad near 0 and pi: below the margins used
        margin = np.minimum(arc - lo, hi - arc)
        bound = speed[open_, None] / (n - 1) * (1 + 1e-9) + 1e-7
        blocked = np.any(margin < -1e-7, axis=-1)
        inside = np.all(margin > 1e-7, axis=-1) & np.all(margin[:, 1:] + margin[:, :-1] > bound, axis=-1)
        out[open_] = np.where(inside, 1, np.where(blocked, -1, 0))
        # refine the undecided paths while their samples are coarser than the sample arc
        coarse = speed[open_] / (n - 1) > _FAST_SAMPLE_ARC / 16
        open_ = open_[(out[open_] == 0) & coarse]
        n = 4 * (n - 1) + 1
    return out


def _solve_batch(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve a stack of square systems, least squares for any exactly singular one."""
    try:
        out = np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.einsum("...ij,...j->...i", np.linalg.pinv(a), b)
    return np.asarray(out, dtype=float)


def _continue_batch(
    mech: Mechanism, chain: _Chain, targets: FloatArray, tol: float
) -> tuple[FloatArray, NDArray[np.bool_]]:
    m = targets.shape[0]
    n_j = chain.n_joints
    free, inputs = chain.free, chain.inputs
    q = np.zeros((m, n_j))
    length = np.linalg.norm(targets, axis=-1)
    done = length == 0.0
    failed = np.zeros(m, dtype=bool)
    if not chain.n_free:
        q[:, inputs] = targets
        return q, np.ones(m, dtype=bool)
    t = np.zeros(m)
    h = np.minimum(1.0, FIRST_STEP / np.maximum(length, 1e-300))
    rot0 = chain.rotations(np.zeros(n_j))
    _, jac0 = chain.square(rot0, chain.axes(rot0))
    det0 = np.linalg.det(jac0[:, free])
    if abs(det0) <= 1e-12:  # the file's pose is itself at a dead centre: decide one by one
        failed[:] = ~done
        t[:] = 0.0
    sign0 = np.sign(det0)
    suspect = np.zeros(m, dtype=bool)
    active = ~done & ~failed
    rounds = 0
    while active.any() and rounds < 100_000:
        rounds += 1
        idx = np.nonzero(active)[0]
        qa, ta, ha, d = q[idx], t[idx], h[idx], targets[idx]
        rot = chain.rotations(qa)
        u0 = chain.axes(rot)
        _, jac = chain.square(rot, u0)
        rate = -_solve_batch(jac[..., free], np.einsum("kij,kj->ki", jac[..., inputs], d))
        # near a singular pose that is not a fold (dq/dlam bounded, the locked loop equations
        # nearly rank-deficient: a branch point) the scalar solver decides
        la = length[idx]
        tau_lam = 1.0 / np.sqrt(1.0 + np.sum((rate / la[:, None]) ** 2, axis=-1))
        sigma = np.linalg.svd(jac[..., free], compute_uv=False)[:, -1]
        near_branch = (sigma < 1e-3) & (tau_lam > 0.2)
        if near_branch.any():
            suspect[idx[near_branch]] = True
            active = ~done & ~failed & ~suspect
            continue
        tn = np.minimum(ta + ha, 1.0)
        qp = qa.copy()
        qp[:, free] += (tn - ta)[:, None] * rate
        qp[:, inputs] = tn[:, None] * d
        qc = qp.copy()
        conv = np.zeros(len(idx), dtype=bool)
        bad = np.zeros(len(idx), dtype=bool)
        prev = np.full(len(idx), np.inf)
        for it in range(_CORRECTOR_ITERATIONS):
            r = chain.rotations(qc)
            f, jc = chain.square(r, chain.axes(r))
            res = np.max(np.abs(f), axis=-1)
            conv |= res <= _CORRECTOR_TOL
            work = ~conv & ~bad
            if not work.any():
                break
            delta = -_solve_batch(jc[work][:, :, free], f[work])
            size = np.linalg.norm(delta, axis=-1)
            diverge = ~np.isfinite(size) | (size > 1.0) | ((it >= 2) & (size > 0.9 * prev[work]))
            widx = np.nonzero(work)[0]
            bad[widx[diverge]] = True
            keep = widx[~diverge]
            qc[np.ix_(keep, free)] += delta[~diverge]
            prev[keep] = size[~diverge]
        r = chain.rotations(qc)
        uc = chain.axes(r)
        f, jc = chain.square(r, uc)
        res = np.max(np.abs(f), axis=-1)
        conv = ~bad & (res <= 1e-11)
        same_side = np.sign(np.linalg.det(jc[..., free])) == sign0
        small_jump = np.max(np.linalg.norm(uc - u0, axis=-1), axis=-1) <= _AXIS_STEP_CHORD
        moved = np.linalg.norm(qp[:, free] - qa[:, free], axis=-1)
        predicted = np.linalg.norm(qc[:, free] - qp[:, free], axis=-1) <= 0.5 * moved + 1e-9
        rate_new = -_solve_batch(jc[..., free], np.einsum("kij,kj->ki", jc[..., inputs], d))
        t_old = np.concatenate([rate / la[:, None], np.ones((len(idx), 1))], axis=-1)
        t_new = np.concatenate([rate_new / la[:, None], np.ones((len(idx), 1))], axis=-1)
        turn = np.sum(t_old * t_new, axis=-1) / (np.linalg.norm(t_old, axis=-1) * np.linalg.norm(t_new, axis=-1))
        smooth = turn >= math.cos(MAX_TANGENT_TURN)
        accept = conv & same_side & small_jump & predicted & smooth
        acc = idx[accept]
        q[acc] = qc[accept]
        t[acc] = tn[accept]
        h[acc] = np.minimum(h[acc] * 1.6, MAX_STEP / np.maximum(length[acc], 1e-300))
        rej = idx[~accept]
        h[rej] *= 0.5
        finished = t[idx] >= 1.0
        done[idx[finished]] = True
        failed[rej[h[rej] * length[rej] < 1e-9]] = True
        active = ~done & ~failed & ~suspect
    failed |= active | suspect
    # finish one by one the elements that stalled close to their target, that met a
    # suspected branch point, or all where the start is a fold
    for k in np.nonzero(failed)[0]:
        if abs(det0) > 1e-12 and (1.0 - t[k]) * length[k] > 1e-6 and not suspect[k]:
            continue
        sol = _solve_from(mech, chain, np.zeros(n_j), np.zeros(chain.n_inputs), targets[k], None, tol)
        if sol.success:
            q[k] = np.zeros(n_j)
            q[k, chain.tree] = sol.joint_angles[chain.tree]
            failed[k] = False
    q[failed] = np.nan
    return q, ~failed


# ====================================================================== closed forms: RRR dyads
@dataclass(frozen=True)
class Dyad:
    """One spherical RRR dyad of a :class:`DyadPlan`.

    Two unknown bodies X and Y, joined by the middle joint m; X is joined to the known
    bodies by the joint p only, Y by the joint q only. With the axes of p and q known,
    the axis of m lies at a fixed arc from each: a circle-circle intersection.

    Attributes
    ----------
    p, m, q : int
        Joint indices.
    x, y : int
        Body indices (see :class:`DyadPlan`).
    """

    p: int
    m: int
    q: int
    x: int
    y: int


@dataclass(frozen=True)
class DyadPlan:
    """How to close a mechanism's loops one RRR dyad at a time (pose-independent).

    Attributes
    ----------
    body_of_link : tuple of int
        Links joined by input joints form one rigid body once the inputs are set; body 0
        holds the frame.
    roots : tuple of int
        The link whose orientation stands for each body.
    inner : tuple of (int, int, int, float)
        Input joints inside bodies in breadth-first order: (joint, parent link, child
        link, sign).
    dyads : tuple of Dyad
        In the order they are solved.
    """

    body_of_link: tuple[int, ...]
    roots: tuple[int, ...]
    inner: tuple[tuple[int, int, int, float], ...]
    dyads: tuple[Dyad, ...]


@lru_cache(maxsize=64)
def dyad_plan(mech: Mechanism) -> DyadPlan | None:
    """The dyad decomposition of a mechanism, or None where it has none.

    Decided from the topology alone: with the input joints locked, links joined by
    inputs form bodies; the frame's body is known; repeatedly, two unknown bodies X, Y
    joined by exactly one joint m, where X has exactly one joint p and Y exactly one
    joint q to known bodies, are solved and become known. Where every body becomes
    known the closed form applies. (The four-bar, slider-crank and 5R are single loops,
    one dyad; the shaper and Watt six-bars are two dyads; the 3-RRR and 3-RRP are not
    decomposable.) Also None where a dyad link carries p and m (or m and q) on one axis.

    Returns
    -------
    DyadPlan or None
    """
    return _build_dyad_plan(mech)


def _build_dyad_plan(mech: Mechanism) -> DyadPlan | None:
    jl = mech.topology.joint_links
    n_links = len(mech.links)
    inputs = set(mech.input_indices)
    frame = mech.link_index[mech.frame]
    # bodies: components of links joined by input joints
    body = [-1] * n_links
    roots: list[int] = []
    inner: list[tuple[int, int, int, float]] = []
    for start in [frame] + [k for k in range(n_links) if k != frame]:
        if body[start] >= 0:
            continue
        b = len(roots)
        roots.append(start)
        body[start] = b
        queue = [start]
        while queue:
            here = queue.pop(0)
            for j in sorted(inputs):
                a, c = int(jl[j, 0]), int(jl[j, 1])
                for this, other, sign in ((a, c, 1.0), (c, a, -1.0)):
                    if this == here and body[other] < 0:
                        body[other] = b
                        inner.append((j, here, other, sign))
                        queue.append(other)
    n_bodies = len(roots)
    edges = []  # (joint, body, body) for non-input joints
    for j in range(len(mech.joints)):
        if j in inputs:
            continue
        ba, bb = body[int(jl[j, 0])], body[int(jl[j, 1])]
        if ba == bb:
            return None  # a joint inside a rigid body: overconstrained here
        edges.append((j, ba, bb))
    known = {0}
    dyads: list[Dyad] = []
    while len(known) < n_bodies:
        found = None
        for j, ba, bb in edges:
            if ba in known or bb in known:
                continue
            for x, y in ((ba, bb), (bb, ba)):
                between = [e for e in edges if {e[1], e[2]} == {x, y}]
                px = [e[0] for e in edges if (e[1] == x and e[2] in known) or (e[2] == x and e[1] in known)]
                qy = [e[0] for e in edges if (e[1] == y and e[2] in known) or (e[2] == y and e[1] in known)]
                if len(between) == 1 and len(px) == 1 and len(qy) == 1:
                    found = Dyad(px[0], j, qy[0], x, y)
                    break
            if found:
                break
        if found is None:
            return None
        dyads.append(found)
        known |= {found.x, found.y}
    plan = DyadPlan(tuple(body), tuple(roots), tuple(inner), tuple(dyads))
    # non-degenerate at the file's pose: each dyad link's two axes apart
    file_axes = mech.axes
    for d in plan.dyads:
        for j1, j2 in ((d.p, d.m), (d.m, d.q)):
            if np.linalg.norm(_cross(file_axes[j1], file_axes[j2])) < 1e-9:
                return None
    return plan


def _frame_of(p: FloatArray, m: FloatArray) -> FloatArray:
    """Orthonormal frame (columns) from two unit vectors: p, the part of m orthogonal to p, p x that."""
    e1 = p
    e2 = m - np.sum(m * p, axis=-1, keepdims=True) * p
    with np.errstate(invalid="ignore", divide="ignore"):
        e2 = e2 / np.linalg.norm(e2, axis=-1, keepdims=True)
    e3 = _cross(e1, e2)
    return np.stack([e1, e2, e3], axis=-1)


def circle_intersection(
    p: ArrayLike, q: ArrayLike, cos_p: ArrayLike, cos_q: ArrayLike, sign: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """The unit vector m with m . p = cos_p and m . q = cos_q on the side `sign` of p x q.

    The two circles of angular radii arccos(cos_p) about p and arccos(cos_q) about q
    meet in 0, 1 or 2 points, m = a p + b q + c (p x q) with c = sign * sqrt(D / (1 - g^2)),
    g = p . q.

    Parameters
    ----------
    p, q : array_like, shape (..., 3)
        Unit vectors.
    cos_p, cos_q : array_like, shape (...)
    sign : array_like, shape (...)
        +1 or -1: the sign of det[p, q, m].

    Returns
    -------
    m : ndarray, shape (..., 3)
        NaN where the circles do not meet (D < -1e-12) or p and q are parallel.
    discriminant : ndarray, shape (...)
        D = 1 - a^2 - b^2 - 2 a b g: positive where the circles cross, 0 where they touch
        (the fold of a dyad: an input dead centre).

    Examples
    --------
    >>> m, d = circle_intersection([1, 0, 0], [0, 1, 0], 0.0, 0.0, 1.0)
    >>> m
    array([0., 0., 1.])
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    cp, cq = np.asarray(cos_p, dtype=float), np.asarray(cos_q, dtype=float)
    g = np.sum(p * q, axis=-1)
    den = 1.0 - g * g
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (cp - cq * g) / den
        b = (cq - cp * g) / den
        disc = 1.0 - a * a - b * b - 2.0 * a * b * g
        c = np.asarray(sign, dtype=float) * np.sqrt(np.clip(disc, 0.0, None) / den)
    m = a[..., None] * p + b[..., None] * q + c[..., None] * _cross(p, q)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = m / np.linalg.norm(m, axis=-1, keepdims=True)
    bad = ~(disc >= -1e-12) | ~(den > 1e-14)
    m = np.where(bad[..., None], np.nan, m)
    return m, np.where(den > 1e-14, disc, np.nan)


def _inner_rotations(mech: Mechanism, plan: DyadPlan, vec: FloatArray) -> FloatArray:
    """Orientation of each link relative to its body's root, shape (..., L, 3, 3)."""
    a = mech.axes
    batch = vec.shape[:-1]
    rel = np.broadcast_to(np.eye(3), (*batch, len(mech.links), 3, 3)).copy()
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    for j, parent, child, sign in plan.inner:
        angle = sign * vec[..., pos[j]]
        c = np.cos(angle)[..., None, None]
        s = np.sin(angle)[..., None, None]
        local = c * np.eye(3) + s * _skew(a[j]) + (1.0 - c) * np.outer(a[j], a[j])
        rel[..., child, :, :] = rel[..., parent, :, :] @ local
    return rel


def _closed_form(
    mech: Mechanism, plan: DyadPlan, vec: FloatArray, signs: tuple[float, ...]
) -> tuple[FloatArray, FloatArray]:
    """Axes (..., J, 3) of the closed-form mode with the given dyad signs, and the
    discriminants (..., n_dyads)."""
    axes, disc, _ = _closed_form_links(mech, plan, vec, signs)
    return axes, disc


def _closed_form_links(
    mech: Mechanism, plan: DyadPlan, vec: FloatArray, signs: tuple[float, ...]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """As :func:`_closed_form`, also returning the link orientations (..., L, 3, 3)."""
    a = mech.axes
    jl = mech.topology.joint_links
    batch = vec.shape[:-1]
    rel = _inner_rotations(mech, plan, vec)
    n_bodies = len(plan.roots)
    rb = np.full((*batch, n_bodies, 3, 3), np.nan)
    rb[..., 0, :, :] = np.eye(3)
    body = plan.body_of_link
    discs = []

    def side(j: int, b: int) -> int:
        return int(jl[j, 0]) if body[int(jl[j, 0])] == b else int(jl[j, 1])

    def other(j: int, b: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == b else int(jl[j, 0])

    for d, sign in zip(plan.dyads, signs):
        kp, kq = other(d.p, d.x), other(d.q, d.y)
        p = np.einsum("...ab,b->...a", rb[..., body[kp], :, :] @ rel[..., kp, :, :], a[d.p])
        q = np.einsum("...ab,b->...a", rb[..., body[kq], :, :] @ rel[..., kq, :, :], a[d.q])
        px = np.einsum("...ab,b->...a", rel[..., side(d.p, d.x), :, :], a[d.p])
        mx = np.einsum("...ab,b->...a", rel[..., side(d.m, d.x), :, :], a[d.m])
        qy = np.einsum("...ab,b->...a", rel[..., side(d.q, d.y), :, :], a[d.q])
        my = np.einsum("...ab,b->...a", rel[..., side(d.m, d.y), :, :], a[d.m])
        m, disc = circle_intersection(p, q, np.sum(px * mx, axis=-1), np.sum(qy * my, axis=-1),
                                      np.full(batch, sign))
        discs.append(disc)
        rb[..., d.x, :, :] = _frame_of(p, m) @ np.swapaxes(_frame_of(px, mx), -1, -2)
        rb[..., d.y, :, :] = _frame_of(q, m) @ np.swapaxes(_frame_of(qy, my), -1, -2)
    links = rb[..., list(body), :, :] @ rel
    chain = _chain(mech)
    axes = np.einsum("...jab,jb->...ja", links[..., chain.carrier, :, :], a)
    return axes, np.stack(discs, axis=-1) if discs else np.zeros((*batch, 0)), links


def _closed_form_all(
    mech: Mechanism, plan: DyadPlan, vec: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_], FloatArray]:
    """Every sign pattern: axes (..., M, J, 3), valid (..., M), signs (M, n_dyads)."""
    patterns = list(product((1.0, -1.0), repeat=len(plan.dyads)))
    outs = [_closed_form(mech, plan, vec, s) for s in patterns]
    axes = np.stack([o[0] for o in outs], axis=-3)
    valid = np.all(np.isfinite(axes), axis=(-1, -2))
    return axes, valid, np.array(patterns).reshape(len(patterns), len(plan.dyads))


@dataclass(frozen=True)
class ClosedFormModes:
    """Every closed-form assembly mode over a batch of inputs (:func:`closed_form_modes`).

    Attributes
    ----------
    axes : ndarray, shape (..., M, J, 3)
        Mode k has dyad signs ``signs[k]``; NaN where it does not assemble.
    valid : ndarray of bool, shape (..., M)
    discriminants : ndarray, shape (..., M, n_dyads)
        Of each dyad's circle intersection: 0 at a dyad's fold (input dead centre).
    signs : ndarray, shape (M, n_dyads)
        +1 / -1: the side of the great circle through a dyad's known axes p, q on which
        its middle axis m lies (sign of det[p, q, m]); the label of the branch.
    file_mode : int or None
        The mode of the file's pose (its signs), None where the file's pose is at a fold.
    """

    axes: FloatArray
    valid: NDArray[np.bool_]
    discriminants: FloatArray
    signs: FloatArray
    file_mode: int | None


def closed_form_modes(mech: Mechanism, values: Mapping[str, ArrayLike]) -> ClosedFormModes | None:
    """All assembly modes in closed form, batched; None where no dyad plan exists.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to array_like
        Input joint name -> radians from the file's pose (arrays broadcast).

    Returns
    -------
    ClosedFormModes or None
        ``axes`` of shape (..., 2**n_dyads, J, 3).

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> modes = closed_form_modes(load_mechanism("four-bar"), {"A": [0.0, 0.5]})
    >>> modes.axes.shape, modes.valid.tolist()
    ((2, 2, 4, 3), [[True, True], [True, True]])
    """
    plan = dyad_plan(mech)
    if plan is None:
        return None
    vec, _ = _input_values(mech, values)
    patterns = list(product((1.0, -1.0), repeat=len(plan.dyads)))
    outs = [_closed_form(mech, plan, vec, s) for s in patterns]
    axes = np.stack([o[0] for o in outs], axis=-3)
    disc = np.stack([o[1] for o in outs], axis=-2)
    valid = np.all(np.isfinite(axes), axis=(-1, -2))
    file_signs = _file_signs(mech, plan)
    file_mode = patterns.index(file_signs) if file_signs is not None else None
    signs = np.array(patterns).reshape(len(patterns), len(plan.dyads))
    return ClosedFormModes(axes, valid, disc, signs, file_mode)


def _file_signs(mech: Mechanism, plan: DyadPlan) -> tuple[float, ...] | None:
    """Dyad signs det[p, q, m] at the file's pose (inputs 0: every orientation the identity)."""
    a = mech.axes
    out = []
    for d in plan.dyads:
        det = float(np.linalg.det(np.stack([a[d.p], a[d.q], a[d.m]])))
        if abs(det) < 1e-12:
            return None
        out.append(1.0 if det > 0 else -1.0)
    return tuple(out)


# ====================================================================== assembly modes
def _distinct(axes: FloatArray, atol: float = MODE_ATOL) -> list[int]:
    keep: list[int] = []
    for k in range(axes.shape[0]):
        if not any(np.max(np.abs(axes[k] - axes[i])) <= atol for i in keep):
            keep.append(k)
    return keep


def _sorted_from_file(mech: Mechanism, axes: FloatArray) -> FloatArray:
    if not len(axes):
        return axes
    d = np.sum((axes - mech.axes) ** 2, axis=(-1, -2))
    return axes[np.argsort(d, kind="stable")]


def _multistart(
    mech: Mechanism, chain: _Chain, vec: FloatArray, tol: float, seed: int | None,
    batch: int = 96, min_rounds: int = 3, stable_rounds: int = 3, max_rounds: int = 60,
) -> tuple[FloatArray, int]:
    rng = np.random.default_rng(seed)
    found: list[FloatArray] = []
    quiet = 0
    starts = 0
    for round_ in range(max_rounds):
        q = np.zeros((batch, chain.n_joints))
        q[:, chain.inputs] = vec
        q[:, chain.free] = rng.uniform(-math.pi, math.pi, (batch, chain.n_free))
        starts += batch
        q = _levenberg_marquardt(chain, q)
        q = _gauss_newton(chain, q)
        rot = chain.rotations(q)
        res = chain.closure(rot)
        axes = chain.axes(rot)[res <= tol]
        new = 0
        for cand in axes[_distinct(axes)]:
            if not any(np.max(np.abs(cand - f)) <= MODE_ATOL for f in found):
                found.append(cand)
                new += 1
        quiet = 0 if new else quiet + 1
        if round_ + 1 >= min_rounds and quiet >= stable_rounds:
            break
    return (np.array(found) if found else np.zeros((0, chain.n_joints, 3))), starts


def _levenberg_marquardt(chain: _Chain, q: FloatArray, iterations: int = 120) -> FloatArray:
    q = q.copy()
    free = chain.free
    mu = np.full(q.shape[0], 1e-2)
    rot = chain.rotations(q)
    r, jac = chain.full(rot, chain.axes(rot))
    cost = np.sum(r * r, axis=-1)
    eye = np.eye(chain.n_free)
    for _ in range(iterations):
        work = cost > 1e-26
        if not work.any():
            break
        jt = np.swapaxes(jac[work], -1, -2)
        a = jt @ jac[work] + mu[work, None, None] * eye
        g = np.einsum("kij,kj->ki", jt, r[work])
        delta = -_solve_batch(a, g)
        trial = q[work].copy()
        trial[:, free] += delta
        rt = chain.rotations(trial)
        rr, jj = chain.full(rt, chain.axes(rt))
        ct = np.sum(rr * rr, axis=-1)
        better = ct < cost[work]
        widx = np.nonzero(work)[0]
        up = widx[better]
        q[up] = trial[better]
        cost[up] = ct[better]
        r[up] = rr[better]
        jac[up] = jj[better]
        mu[up] = np.maximum(mu[up] * 0.3, 1e-12)
        down = widx[~better]
        mu[down] = np.minimum(mu[down] * 4.0, 1e8)
    return q


def _gauss_newton(chain: _Chain, q: FloatArray, iterations: int = 8) -> FloatArray:
    q = q.copy()
    for _ in range(iterations):
        rot = chain.rotations(q)
        r, jac = chain.full(rot, chain.axes(rot))
        close = np.max(np.abs(r), axis=-1) <= 1e-4
        if not close.any():
            break
        delta = -np.einsum("kij,kj->ki", np.linalg.pinv(jac[close]), r[close])
        idx = np.nonzero(close)[0]
        q[np.ix_(idx, chain.free)] += delta
    return q


def find_assembly_modes(
    mech: Mechanism,
    values: Mapping[str, float],
    *,
    method: Literal["auto", "closed form", "numeric"] = "auto",
    tol: float = DEFAULT_TOL,
    seed: int | None = 0,
    mark_branch: bool = True,
) -> AssemblyModes:
    """Every distinct assembly mode (pose) for given inputs.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to float
        Input joint name -> radians from the file's pose; inputs not named stay at 0.
    method : {"auto", "closed form", "numeric"}
        ``"auto"``: the closed form where :func:`dyad_plan` applies (exact), else the
        numeric multi-start search. ``"numeric"`` forces the search (used to test it).
    tol : float
        Loop closure error a mode must meet.
    seed : int or None
        Seed of the random starts (reproducible by default).
    mark_branch : bool
        Also solve the branch continuous with the file's pose and mark its mode.

    Returns
    -------
    AssemblyModes
        ``axes`` (m, J, 3), nearest to the file's pose first; m = 0 where the
        mechanism cannot be assembled.

    Raises
    ------
    InputError
        For a bad input name or value, or ``method="closed form"`` where it does not apply.

    Notes
    -----
    The numeric search runs rounds of 96 random starts uniform over the free tree
    angles, each through Levenberg-Marquardt on the full closure residual (3 per chord:
    no spurious roots) and Gauss-Newton polish; modes closer than 1e-7 in every axis are
    one; rounds stop when three in a row find nothing new. Its completeness was tested
    against the closed forms and the 8 real direct-kinematics solutions of the Agile-Eye
    3-RRR (see the module docstring).

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> len(find_assembly_modes(load_mechanism("four-bar"), {"A": 0.3}))
    2
    """
    vec, shape = _input_values(mech, values)
    if shape != ():
        raise InputError(f"expected one value per input, got arrays of shape {shape}")
    chain = _chain(mech)
    plan = dyad_plan(mech)
    if method == "closed form" and plan is None:
        raise InputError("the closed form does not apply: the loops cannot be closed one RRR dyad at a time")
    if method not in ("auto", "closed form", "numeric"):
        raise InputError(f"method: expected 'auto', 'closed form' or 'numeric', got {method!r}")
    starts = 0
    if plan is not None and method != "numeric":
        axes, valid, _ = _closed_form_all(mech, plan, vec)
        axes = axes[valid]
        axes = axes[_distinct(axes)]
        label = "closed form"
    else:
        axes, starts = _multistart(mech, chain, vec, tol, seed)
        label = "multi-start"
    axes = _sorted_from_file(mech, axes)
    residual = np.array([_closure_of_axes(mech, a) for a in axes])
    branch, why = None, ""
    if mark_branch and len(axes):
        sol = solve_pose(mech, _as_dict(mech, vec), tol=tol)
        if sol.success:
            dist = np.max(np.linalg.norm(axes - sol.axes, axis=-1), axis=-1)
            k = int(np.argmin(dist))
            if dist[k] <= 1e-6:
                branch = k
            else:
                why = "the pose continued from the file's pose is not among the modes found"
        else:
            why = sol.reason
    return AssemblyModes(axes, residual, label, _as_dict(mech, vec), branch, starts, why)


def assembly_modes(mech: Mechanism, values: Mapping[str, float], *, tol: float = DEFAULT_TOL,
                   method: Literal["auto", "closed form", "numeric"] = "auto", seed: int | None = 0) -> FloatArray:
    """Every distinct pose for given inputs, as an array.

    See :func:`find_assembly_modes` for the method and its completeness.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to float
        Input joint name -> radians from the file's pose.

    Returns
    -------
    ndarray, shape (m, J, 3)
        Nearest to the file's pose first.

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> assembly_modes(load_mechanism("four-bar"), {"A": 0.3}).shape
    (2, 4, 3)
    """
    return find_assembly_modes(mech, values, method=method, tol=tol, seed=seed, mark_branch=False).axes


__all__ = [
    "AssemblyModes",
    "BatchSolution",
    "ClosedFormModes",
    "DeadCentre",
    "Dyad",
    "DyadPlan",
    "PathResult",
    "PoseSolution",
    "UnreachableInputError",
    "assembly_modes",
    "circle_intersection",
    "closed_form_modes",
    "dyad_plan",
    "find_assembly_modes",
    "solve_inputs",
    "solve_inputs_batch",
    "solve_pose",
    "trace_path",
]
