"""Input-output relation and singularities (types I, II, III) from instant poles.

Single-dof mechanisms (paper Sections 4-5)
-----------------------------------------
For input link i relative to f (the input joint's links) and output link o relative to
k (the file's ``output``), write w_mn for the rate about the unit pole P_mn (positive
shell), so that omega_mn = w_mn P_mn. The paper's Eq. (2) with a, b of Eq. (7), read as
3-D cross products, is not an identity (``docs/method.md`` gives the
counter-example). What holds is the three-link relation, for any three links x, y, z
(their poles on one great circle by Kennedy's theorem)::

    w_xz (P_xz x P_xy) = w_yz (P_yz x P_xy)

Chained through f (or k) it gives the coefficient form ``a w_if = b w_ok`` with scalar
factors that are signed sines of arcs on Kennedy great circles:

* f = k:      a = [P_if, P_oi],                 b = [P_of, P_oi]
* chain via f: a = [P_if, P_oi] [P_of, P_kf],    b = [P_of, P_oi] [P_ok, P_kf]
* chain via k: a = [P_if, P_kf] [P_ik, P_oi],    b = [P_ik, P_kf] [P_ok, P_oi]

where [p, q] = (p x q) . n is the signed sine of the arc from q to p on the great circle
of unit normal n through the triple's three poles. A factor vanishes exactly where two
poles coincide: a = 0 at (8b) P_oi = P_ik, b = 0 at (9b) P_oi = P_of and, through the
Kennedy triple (o, i, k), at (9a) P_ok = P_ik. Conditions (8a) P_of = P_if and, for
f != k, the others are evaluated as pole coincidences with their own measures.

Rank truth (Gosselin-Angeles)
-----------------------------
From the loop equations M thetadot = 0 (plus locked joints): type II where the inputs
locked still allow an output motion, type I where the output locked still allows an
input motion; the measures are the smallest singular values of the stacked systems,
restricted to motions that move the inputs or the output. The reported ``type`` is the
rank truth; ``paper_type`` is what the pole conditions alone give.

n-dof mechanisms (paper Section 6)
----------------------------------
The i-th single-dof mechanism locks every input but the i-th. P_i is its pole of the
output link relative to the reference, H_i its P_oi. Statement 1: type I if some a_i = 0
(1a) or, for n >= 3, three P_i on one great circle while no a_i, b_i is 0 (1b).
Statement 2: type II if some b_i = 0. Statement 3: all P_i coincident (a particular II).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..tolerances import TOL, TRIPLE_TOL
from .velocity import constraint_matrix, output_map, padded_svd, selector

FloatArray = NDArray[np.float64]


TYPE_NAMES = ("none", "I", "II", "III")
CONDITIONS_1DOF = ("8a", "8b", "9a", "9b")
STATEMENTS_NDOF = ("1a", "1b", "2", "3")


def type_code(type_i: NDArray[np.bool_], type_ii: NDArray[np.bool_]) -> NDArray[np.int8]:
    """0 none, 1 I, 2 II, 3 III from the two flags."""
    return (np.asarray(type_i, dtype=np.int8) + 2 * np.asarray(type_ii, dtype=np.int8)).astype(np.int8)


def type_summary(kind: str, paper_type: str | None) -> str:
    """The type and the paper's conditions in words, as ``spherikin analyze`` and the figures say them.

    ``type II (paper's conditions: II)`` where they agree; where they differ, which one the
    type is: ``type none by the rank truth; the paper's conditions give III``; and
    ``type I by the rank truth; the paper's conditions do not apply`` where they do not
    apply (`paper_type` None).
    """
    if paper_type is None:
        return f"type {kind} by the rank truth; the paper's conditions do not apply"
    if paper_type == kind:
        return f"type {kind} (paper's conditions: {paper_type})"
    return f"type {kind} by the rank truth; the paper's conditions give {paper_type}"


# ---------------------------------------------------------------------- rank truth
POINT_OUTPUT_NOTE = (
    "the output is a point (the axis point of joint {joint}), not a link: the instant-pole method "
    "needs an output link whose motion is a rotation about a pole, and cannot be applied (the paper's "
    "conclusion); the type given is the rank truth of the loop equations for the point's velocity"
)


def point_output_singularity(mech: Mechanism, axes: FloatArray | None = None, tol: float = TOL) -> Singularity:
    """Rank truth alone, for a mechanism whose output is a point (the pole method does not apply)."""
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    rank_i, rank_ii = rank_measures(mech, axes, mech.inputs, (), tol)
    truth = TYPE_NAMES[int(type_code(rank_i <= tol, rank_ii <= tol))]
    return Singularity(truth, [], {"rank_I": float(rank_i), "rank_II": float(rank_ii)}, None,
                       POINT_OUTPUT_NOTE.format(joint=mech.output.point))


def rank_measures(
    mech: Mechanism,
    axes: FloatArray,
    inputs: Sequence[str],
    locked: Sequence[str] = (),
    tol: float = TOL,
) -> tuple[FloatArray, FloatArray]:
    """Gosselin-Angeles rank truth of the loop equations.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)
    inputs : sequence of str
        The driven joints.
    locked : sequence of str
        Joints held fixed in addition (a single-dof sub-mechanism of Section 6).
    tol : float
        Singular values <= tol mark motions that move neither inputs nor output (idle
        motions, discounted).

    Returns
    -------
    rank_i, rank_ii : ndarray, shape (...)
        Smallest singular value of [constraints; output map] (type I: zero where the
        output locked still allows an input motion) and of [constraints; input rows]
        (type II: zero where the inputs locked still allow an output motion), over the
        motions that move the inputs or the output.
    """
    axes = np.asarray(axes, dtype=float)
    n_joints = axes.shape[-2]
    c = constraint_matrix(mech, axes, locked)
    batch = c.shape[:-2]
    e = np.broadcast_to(selector(mech, inputs), (*batch, len(inputs), n_joints))
    out = output_map(mech, axes)
    s_all, v = padded_svd(np.concatenate([c, e, out], axis=-2))
    idle = np.sum(s_all <= tol, axis=-1)
    active = np.arange(n_joints) < (n_joints - idle)[..., None]
    index = np.maximum(n_joints - idle - 1, 0)[..., None]

    def smallest(a: FloatArray) -> FloatArray:
        s = padded_svd(a @ (v * active[..., None, :]))[0]
        return np.take_along_axis(s, index, axis=-1)[..., 0]

    return smallest(np.concatenate([c, out], axis=-2)), smallest(np.concatenate([c, e], axis=-2))


# ---------------------------------------------------------------------- 1-dof relation
@dataclass(frozen=True)
class RelationPoles:
    """Link indices of the single-dof relation: input i rel. f, output o rel. k."""

    i: int
    f: int
    o: int
    k: int
    joint: int

    @classmethod
    def of(cls, mech: Mechanism, input_joint: str) -> RelationPoles:
        j = mech.joints[mech.joint_index[input_joint]]
        li = mech.link_index
        return cls(li[j.links[1]], li[j.links[0]], li[mech.output.link], li[mech.output.reference],
                   mech.joint_index[input_joint])


def _signed_sine(p: FloatArray, q: FloatArray, n: FloatArray) -> FloatArray:
    return np.sum(np.cross(p, q) * n, axis=-1)


def _triple_normal(p: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """Unit normal of the great circle through three (Kennedy-collinear) poles.

    Uses the best-conditioned pair; NaN where all three coincide or one is NaN.
    """
    cands = np.stack([np.cross(p, q), np.cross(q, r), np.cross(r, p)], axis=-2)
    lengths = np.linalg.norm(cands, axis=-1)
    lengths = np.where(np.isnan(lengths), -1.0, lengths)
    best = np.argmax(lengths, axis=-1)
    pick = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    bad = np.any(np.isnan(cands), axis=(-1, -2)) | (np.max(lengths, axis=-1) <= TRIPLE_TOL)
    return np.where(bad[..., None], np.nan, pick / np.where(bad, 1.0, np.max(lengths, axis=-1))[..., None])


def _sine(p: FloatArray, q: FloatArray) -> FloatArray:
    """|p x q|: dimensionless distance of two axes; 0 where either is NaN (undetermined)."""
    s = np.linalg.norm(np.cross(p, q), axis=-1)
    return np.where(np.isnan(s), 0.0, s)


# ---------------------------------------------------------------------- results
@dataclass(frozen=True)
class Singularity:
    """Classification of one pose (the ``singularity`` object of the JSON).

    Attributes
    ----------
    type : str
        "none", "I", "II" or "III": the rank truth of the loop equations.
    conditions : list of str
        The paper's conditions that hold: "8a".."9b" (1-dof) or "1a", "1b", "2", "3".
    measures : dict[str, float]
        Per condition, dimensionless, 0 exactly where it holds; plus rank_I, rank_II.
    paper_type : str or None
        What the paper's pole conditions alone give (None where they do not apply).
    note : str or None
        Why, where paper_type differs from type (or where the method does not apply).
    """

    type: str
    conditions: list[str]
    measures: dict[str, float]
    paper_type: str | None
    note: str | None = None

    def summary(self) -> str:
        """:func:`type_summary` of this pose."""
        return type_summary(self.type, self.paper_type)

    def as_dict(self) -> dict[str, Any]:
        return {
            "type": self.type,
            "conditions": list(self.conditions),
            "measures": {k: float(v) for k, v in self.measures.items()},
            "paper_type": self.paper_type,
            "note": self.note,
        }


@dataclass(frozen=True)
class SingleDofResult:
    """The relation and classification of a single-dof mechanism at one pose."""

    input: str
    ratio: float | None
    ratio_poles: float | None
    ratio_velocity: float | None
    a: float | None
    b: float | None
    poles: dict[str, FloatArray | None]
    singularity: Singularity

    def relation_dict(self) -> dict[str, Any]:
        """JSON form of the relation a w_if = b w_ok and its six poles."""
        return {
            "input": self.input,
            "a": self.a,
            "b": self.b,
            "ratio_poles": self.ratio_poles,
            "ratio_velocity": self.ratio_velocity,
            "poles": {k: (None if v is None else [float(c) for c in v]) for k, v in self.poles.items()},
        }


# ---------------------------------------------------------------------- n-dof
@dataclass(frozen=True)
class SubMechanism:
    """The i-th single-dof mechanism: all inputs but `input` locked (Section 6)."""

    input: str
    locked: tuple[str, ...]
    result: SingleDofResult

    @property
    def pole(self) -> FloatArray | None:
        """P_i: pole of the output link relative to its reference."""
        return self.result.poles["P_ok"]

    @property
    def h_pole(self) -> FloatArray | None:
        """H_i: pole of the output link relative to input link i (P_oi)."""
        return self.result.poles["P_oi"]


@dataclass(frozen=True)
class MultiDofResult:
    """Statements 1-3 and the rank truth of an n-dof mechanism at one pose."""

    submechanisms: tuple[SubMechanism, ...]
    singularity: Singularity


