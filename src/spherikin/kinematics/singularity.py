"""Input-output relation and singularities (types I, II, III) from instant poles.

Single-dof mechanisms (paper Sections 4-5)
-----------------------------------------
For input link i relative to f (the input joint's links) and output link o relative to
k (the file's ``output``), write w_mn for the rate about the unit pole P_mn (positive
shell), so that omega_mn = w_mn P_mn. The paper's Eq. (2) with a, b of Eq. (7), read as
3-D cross products, is not an identity (NOTES.md; ``docs/method.md`` gives the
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
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import geometry
from ..model import Mechanism
from .poles import kennedy_poles, mechanism_kennedy_plan
from .velocity import constraint_matrix, link_velocity_map, output_map, padded_svd, selector

FloatArray = NDArray[np.float64]

#: Default tolerance on the dimensionless measures.
TOL = 1e-9

TYPE_NAMES = ("none", "I", "II", "III")
CONDITIONS_1DOF = ("8a", "8b", "9a", "9b")
STATEMENTS_NDOF = ("1a", "1b", "2", "3")


def type_code(type_i: NDArray[np.bool_], type_ii: NDArray[np.bool_]) -> NDArray[np.int8]:
    """0 none, 1 I, 2 II, 3 III from the two flags."""
    return (np.asarray(type_i, dtype=np.int8) + 2 * np.asarray(type_ii, dtype=np.int8)).astype(np.int8)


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
    bad = np.any(np.isnan(cands), axis=(-1, -2)) | (np.max(lengths, axis=-1) <= 1e-14)
    return np.where(bad[..., None], np.nan, pick / np.where(bad, 1.0, np.max(lengths, axis=-1))[..., None])


def _sine(p: FloatArray, q: FloatArray) -> FloatArray:
    """|p x q|: dimensionless distance of two axes; 0 where either is NaN (undetermined)."""
    s = np.linalg.norm(np.cross(p, q), axis=-1)
    return np.where(np.isnan(s), 0.0, s)


def single_dof_kernel(
    mech: Mechanism,
    axes: FloatArray,
    input_joint: str,
    locked: Sequence[str] = (),
    tol: float = TOL,
) -> dict[str, Any]:
    """Batched single-dof analysis: the six poles, the coefficient form, measures, types.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)
    input_joint : str
        The driven joint (input link i = its ``links[1]``, reference f = ``links[0]``).
    locked : sequence of str
        Other joints held fixed (Section 6's single-dof sub-mechanisms).
    tol : float

    Returns
    -------
    dict of ndarrays with leading shape (...):
        ``P_if, P_ok, P_ik, P_kf, P_oi, P_of`` (..., 3), NaN where not determined (or where
        the two links are one body); ``a``, ``b`` (coefficient form a w_if = b w_ok);
        ``ratio_poles`` (output rate about P_ok / input rate about the input axis as
        written, from the poles; NaN where the relation degenerates); ``ratio_velocity``
        (the same from the velocity analysis; NaN where the input cannot move);
        ``measure_8a`` ... ``measure_9b`` (sine of the arc between the two poles; 0 where
        a pole is not determined); ``rank_I``, ``rank_II``; ``undetermined`` (a needed
        pole is not determined); ``type`` and ``paper_type`` (int8 codes of TYPE_NAMES).
    """
    axes = np.asarray(axes, dtype=float)
    rel = RelationPoles.of(mech, input_joint)
    plan, classes = mechanism_kennedy_plan(mech, locked)
    geometric = kennedy_poles(plan, axes)
    n_joints = axes.shape[-2]

    cm = constraint_matrix(mech, axes, locked)
    s, v = padded_svd(cm)
    x1, x2 = v[..., :, n_joints - 1], v[..., :, n_joints - 2]
    dof_jump = s[..., n_joints - 2] <= tol
    w = link_velocity_map(mech, axes)

    def pole(a: int, b: int) -> FloatArray:
        ca, cb = classes[a], classes[b]
        if ca == cb:
            return np.full((*axes.shape[:-2], 3), np.nan)
        g = geometric[..., ca, cb, :]
        wab = w[..., a, :, :] - w[..., b, :, :]
        w1 = np.einsum("...cj,...j->...c", wab, x1)
        w2 = np.einsum("...cj,...j->...c", wab, x2)
        n1 = np.linalg.norm(w1, axis=-1)
        free = dof_jump & (np.linalg.norm(np.cross(w1, w2), axis=-1) > tol * np.maximum(1.0, n1 * np.linalg.norm(w2, axis=-1)))
        vel = geometry.to_positive_shell(np.where((n1 > tol)[..., None], w1, 0.0) / np.maximum(n1, tol)[..., None])
        vel = np.where((n1 > tol)[..., None], vel, np.nan)
        point = np.where(np.isnan(g[..., :1]), vel, g)
        return np.where(free[..., None], np.nan, point)

    i, f, o, k = rel.i, rel.f, rel.o, rel.k
    same_fk = classes[f] == classes[k]
    # The relation needs o, i, f distinct and o, k distinct, and k != i, o != f.
    applicable = len({classes[o], classes[i], classes[f]}) == 3 and classes[o] != classes[k] and \
        classes[k] != classes[i] and classes[o] != classes[f]
    p_if, p_ok, p_oi, p_of = pole(i, f), pole(o, k), pole(o, i), pole(o, f)
    p_ik = p_if if same_fk else pole(i, k)
    p_kf = np.full_like(p_if, np.nan) if same_fk else pole(k, f)

    n_oif = _triple_normal(p_oi, p_if, p_of)
    if same_fk:
        a = _signed_sine(p_if, p_oi, n_oif)
        b = _signed_sine(p_of, p_oi, n_oif)
        factors = np.stack([a, b], axis=-1)
    else:
        n_okf = _triple_normal(p_of, p_ok, p_kf)
        n_ikf = _triple_normal(p_if, p_ik, p_kf)
        n_oik = _triple_normal(p_oi, p_ik, p_ok)
        f1 = [_signed_sine(p_if, p_oi, n_oif), _signed_sine(p_of, p_kf, n_okf),
              _signed_sine(p_of, p_oi, n_oif), _signed_sine(p_ok, p_kf, n_okf)]
        f2 = [_signed_sine(p_if, p_kf, n_ikf), _signed_sine(p_ik, p_oi, n_oik),
              _signed_sine(p_ik, p_kf, n_ikf), _signed_sine(p_ok, p_oi, n_oik)]
        q1 = np.nan_to_num(np.min(np.abs(np.stack(f1, -1)), axis=-1), nan=-1.0)
        q2 = np.nan_to_num(np.min(np.abs(np.stack(f2, -1)), axis=-1), nan=-1.0)
        use1 = q1 >= q2
        a = np.where(use1, f1[0] * f1[1], f2[0] * f2[1])
        b = np.where(use1, f1[2] * f1[3], f2[2] * f2[3])
        factors = np.where(use1[..., None], np.stack(f1, -1), np.stack(f2, -1))
    in_sign = geometry.positive_shell_sign(axes[..., rel.joint, :])
    degenerate = np.any(np.isnan(factors), axis=-1) | (np.min(np.abs(np.nan_to_num(factors, nan=0.0)), axis=-1) <= tol)
    denominator_ok = np.abs(np.nan_to_num(b, nan=0.0)) > tol
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio_poles = np.where(denominator_ok & ~np.isnan(a), a / np.where(denominator_ok, b, 1.0) * in_sign, np.nan)
    # Where the relation's Kennedy triples degenerate only in the numerator (a = 0, type I),
    # the ratio is 0; where b or a triple degenerates, the relation gives no value.
    ratio_poles = np.where(degenerate & ~(np.abs(np.nan_to_num(a, nan=1.0)) <= tol) , np.where(denominator_ok, ratio_poles, np.nan), ratio_poles)

    # velocity ratio (truth)
    wok = w[..., o, :, :] - w[..., k, :, :]
    p_ok0 = np.nan_to_num(p_ok, nan=0.0)
    th1, th2 = x1[..., rel.joint], x2[..., rel.joint]
    w1 = np.sum(np.einsum("...cj,...j->...c", wok, x1) * p_ok0, axis=-1)
    w2 = np.sum(np.einsum("...cj,...j->...c", wok, x2) * p_ok0, axis=-1)
    th_norm = np.hypot(th1, th2)
    # Where the dof has jumped (idle motions), the ratio is still defined when every
    # motion gives the output rate as the same multiple of the input rate.
    # (Only for a two-dimensional null space and a determined output pole.)
    dof_two = s[..., n_joints - 3] > tol if n_joints >= 3 else np.ones_like(dof_jump)
    consistent = (np.abs(th1 * w2 - th2 * w1) <= tol * np.maximum(1.0, th_norm * np.hypot(w1, w2))) \
        & dof_two & ~np.isnan(p_ok[..., 0])
    moves_in = np.where(dof_jump, th_norm, np.abs(th1)) > tol
    with np.errstate(invalid="ignore", divide="ignore"):
        single = w1 / np.where(np.abs(th1) > tol, th1, 1.0)
        idle = (th1 * w1 + th2 * w2) / np.where(th_norm > tol, th_norm**2, 1.0)
    ratio_velocity = np.where(moves_in & (~dof_jump | consistent), np.where(dof_jump, idle, single), np.nan)

    measures = {
        "8a": _sine(p_of, p_if),
        "8b": _sine(p_oi, p_ik),
        "9a": _sine(p_ok, p_ik),
        "9b": _sine(p_oi, p_of),
    }
    needed = [p_if, p_ok, p_oi, p_of] + ([] if same_fk else [p_ik, p_kf])
    undetermined = np.any(np.stack([np.isnan(p[..., 0]) for p in needed], axis=-1), axis=-1)
    holds = {name: m <= tol for name, m in measures.items()}
    if same_fk:
        # (8a) and (9a) are then one condition, P_of = P_if: the common factor that the
        # paper discards (Sections 6.1, 6.2: "do not lead to any singular configuration").
        paper_i = holds["8b"]
        paper_ii = holds["9b"]
    else:
        paper_i = holds["8a"] | holds["8b"]
        paper_ii = holds["9a"] | holds["9b"]
    paper_i = paper_i | undetermined
    paper_ii = paper_ii | undetermined
    rank_i, rank_ii = rank_measures(mech, axes, [input_joint], locked, tol)
    truth_i, truth_ii = rank_i <= tol, rank_ii <= tol
    ratio = np.where(truth_ii, np.nan, np.where(truth_i, 0.0, np.where(np.isnan(ratio_poles), ratio_velocity, ratio_poles)))
    return {
        "P_if": p_if, "P_ok": p_ok, "P_ik": p_ik, "P_kf": p_kf, "P_oi": p_oi, "P_of": p_of,
        "a": a, "b": b,
        "ratio": ratio, "ratio_poles": ratio_poles, "ratio_velocity": ratio_velocity,
        **{f"measure_{k_}": v_ for k_, v_ in measures.items()},
        "rank_I": rank_i, "rank_II": rank_ii,
        "undetermined": undetermined,
        "same_reference": np.broadcast_to(same_fk, undetermined.shape),
        "applicable": np.broadcast_to(applicable, undetermined.shape),
        "type": type_code(truth_i, truth_ii),
        "paper_type": type_code(paper_i, paper_ii),
    }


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


def _f(x: Any) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def _vec(x: FloatArray) -> FloatArray | None:
    return None if np.isnan(x[0]) else np.asarray(x, dtype=float)


def _note_1dof(k: dict[str, Any], conditions: list[str], truth: str, paper: str) -> str | None:
    if truth == paper:
        if bool(k["same_reference"]) and ("8a" in conditions):
            return ("conditions 8a and 9a coincide here (f = k): P_of = P_if is the common factor that the "
                    "paper discards; no singularity by the rank truth")
        return None
    parts = [f"the pole conditions give type {paper}, the rank truth of the loop equations gives {truth}"]
    if bool(k["undetermined"]):
        parts.append("a pole of the relation is not determined (its Kennedy great circles coincide)")
    if bool(k["same_reference"]) and "8a" in conditions:
        parts.append("P_of = P_if (8a = 9a for f = k) is the paper's discarded common factor")
    elif conditions:
        parts.append(
            "condition(s) " + ", ".join(conditions) + " hold as pole coincidences in a degenerate Kennedy "
            "triple, which does not by itself lock the input or the output"
        )
    else:
        parts.append("no pole coincidence holds, yet the loop equations lose rank")
    return "; ".join(parts) + "; the rank truth decides"


def single_dof_result(k: dict[str, Any], input_joint: str, tol: float = TOL) -> SingleDofResult:
    """Build the result value of one pose from a :func:`single_dof_kernel` output (batch shape ())."""
    measures = {name: float(k[f"measure_{name}"]) for name in CONDITIONS_1DOF}
    measures["rank_I"] = float(k["rank_I"])
    measures["rank_II"] = float(k["rank_II"])
    conditions = [name for name in CONDITIONS_1DOF if measures[name] <= tol]
    truth = TYPE_NAMES[int(k["type"])]
    if not bool(k["applicable"]):
        note = ("the pole relation needs the output link o, the input link i and its reference f distinct, "
                "with k != i and o != f; here only the rank truth of the loop equations applies")
        sing = Singularity(truth, [], {"rank_I": measures["rank_I"], "rank_II": measures["rank_II"]}, None, note)
    else:
        paper = TYPE_NAMES[int(k["paper_type"])]
        sing = Singularity(truth, conditions, measures, paper, _note_1dof(k, conditions, truth, paper))
    poles = {name: _vec(k[name]) for name in ("P_if", "P_ok", "P_ik", "P_kf", "P_oi", "P_of")}
    return SingleDofResult(
        input_joint, _f(k["ratio"]), _f(k["ratio_poles"]), _f(k["ratio_velocity"]), _f(k["a"]), _f(k["b"]), poles, sing
    )



def analyze_single_dof(mech: Mechanism, axes: FloatArray | None = None, input_joint: str | None = None,
                       locked: Sequence[str] = (), tol: float = TOL) -> SingleDofResult:
    """Relation and singularity of a single-dof mechanism (or sub-mechanism) at one pose.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
    input_joint : str, optional
        Default: the mechanism's only input.
    locked : sequence of str
        Joints held fixed.
    tol : float
        Tolerance on the measures.

    Returns
    -------
    SingleDofResult

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> r = analyze_single_dof(load_mechanism("four-bar"))
    >>> r.singularity.type
    'none'
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    input_joint = input_joint or mech.inputs[0]
    k = single_dof_kernel(mech, axes, input_joint, locked, tol)
    return single_dof_result(k, input_joint, tol)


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


def multi_dof_kernel(mech: Mechanism, axes: FloatArray, tol: float = TOL) -> dict[str, Any]:
    """Batched n-dof analysis: sub-mechanism kernels, statement measures, types.

    Returns
    -------
    dict with ``sub`` (list of single-dof kernel dicts, one per input), ``measure_1a``,
    ``measure_1b``, ``measure_2``, ``measure_3``, ``rank_I``, ``rank_II`` (...),
    ``type`` and ``paper_type`` (int8 codes).
    """
    axes = np.asarray(axes, dtype=float)
    subs = []
    for name in mech.inputs:
        locked = [other for other in mech.inputs if other != name]
        subs.append(single_dof_kernel(mech, axes, name, locked, tol))
    same = [bool(np.all(s["same_reference"])) for s in subs]
    # a_i = 0: (8b), and (8a) unless it is the discarded common factor (f = k)
    m1a = np.min(np.stack([s["measure_8b"] if sm else np.minimum(s["measure_8a"], s["measure_8b"])
                           for s, sm in zip(subs, same)], -1), axis=-1)
    m2 = np.min(np.stack([s["measure_9b"] if sm else np.minimum(s["measure_9a"], s["measure_9b"])
                          for s, sm in zip(subs, same)], -1), axis=-1)
    undetermined = np.any(np.stack([s["undetermined"] for s in subs], -1), axis=-1)
    m1a = np.where(undetermined, 0.0, m1a)
    m2 = np.where(undetermined, 0.0, m2)
    p = [np.nan_to_num(s["P_ok"], nan=0.0) for s in subs]
    n = len(subs)
    if n >= 2:
        m3 = np.max(np.stack([_sine(p[u], p[v]) for u, v in combinations(range(n), 2)], -1), axis=-1)
    else:
        m3 = np.ones(axes.shape[:-2])
    if n >= 3:
        # Distance (sine) of one P_i from the great circle through the other two, taking the
        # best-conditioned circle of each triple: |det[P_u, P_v, P_w]| / max |P_x x P_y|.
        # Unlike the bare determinant it stays of the order of the P_i's spread near their
        # coincidence (statement 3), where the determinant is only quadratically small.
        triples = []
        for u, v, w_ in combinations(range(n), 3):
            spread = np.max(np.stack([_sine(p[u], p[v]), _sine(p[v], p[w_]), _sine(p[w_], p[u])], -1), axis=-1)
            det = np.abs(geometry.triple_product(p[u], p[v], p[w_]))
            with np.errstate(invalid="ignore", divide="ignore"):
                triples.append(np.where(spread > 0, det / np.where(spread > 0, spread, 1.0), 0.0))
        m1b = np.min(np.stack(triples, -1), axis=-1)
    else:
        m1b = np.ones(axes.shape[:-2])
    all_coeffs_nonzero = (m1a > tol) & (m2 > tol)
    holds_1a, holds_2, holds_3 = m1a <= tol, m2 <= tol, (m3 <= tol) & (n >= 2)
    holds_1b = (m1b <= tol) & (n >= 3) & all_coeffs_nonzero & ~holds_3
    paper_i = holds_1a | holds_1b
    paper_ii = holds_2 | holds_3
    rank_i, rank_ii = rank_measures(mech, axes, mech.inputs, (), tol)
    return {
        "sub": subs,
        "measure_1a": m1a, "measure_1b": m1b, "measure_2": m2, "measure_3": m3,
        "holds_1a": holds_1a, "holds_1b": holds_1b, "holds_2": holds_2, "holds_3": holds_3,
        "rank_I": rank_i, "rank_II": rank_ii,
        "type": type_code(rank_i <= tol, rank_ii <= tol),
        "paper_type": type_code(paper_i, paper_ii),
    }


def analyze_multi_dof(mech: Mechanism, axes: FloatArray | None = None, tol: float = TOL) -> MultiDofResult:
    """Statements 1-3 of Section 6 and the rank truth of an n-dof mechanism at one pose.

    Returns
    -------
    MultiDofResult
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    k = multi_dof_kernel(mech, axes, tol)
    subs = tuple(
        SubMechanism(name, tuple(o for o in mech.inputs if o != name), single_dof_result(s, name, tol))
        for name, s in zip(mech.inputs, k["sub"])
    )
    applicable = [name for name in STATEMENTS_NDOF
                  if not (name == "1b" and len(mech.inputs) < 3) and not (name == "3" and len(mech.inputs) < 2)]
    measures = {name: float(k[f"measure_{name}"]) for name in applicable}
    measures["rank_I"] = float(k["rank_I"])
    measures["rank_II"] = float(k["rank_II"])
    conditions = [name for name in STATEMENTS_NDOF if bool(k[f"holds_{name}"])]
    truth, paper = TYPE_NAMES[int(k["type"])], TYPE_NAMES[int(k["paper_type"])]
    note = None
    if not all(bool(s["applicable"]) for s in k["sub"]):
        note = ("the pole relation does not apply to every sub-mechanism (see their notes); "
                "only the rank truth of the loop equations applies")
        return MultiDofResult(subs, Singularity(truth, [], {n: measures[n] for n in ("rank_I", "rank_II")}, None, note))
    if truth != paper:
        note = (f"statements 1-3 give type {paper}, the rank truth of the loop equations gives {truth}; "
                + ("conditions " + ", ".join(conditions) + " hold" if conditions else "no statement holds")
                + " (see the submechanisms' notes); the rank truth decides")
    return MultiDofResult(subs, Singularity(truth, conditions, measures, paper, note))


def submechanism_dict(mech: Mechanism, sub: SubMechanism) -> dict[str, Any]:
    """JSON form of one sub-mechanism (DESIGN.md's ``submechanisms`` entries)."""
    from .poles import instant_poles

    r = sub.result
    return {
        "input": sub.input,
        "locked": list(sub.locked),
        "pole": None if sub.pole is None else [float(c) for c in sub.pole],
        "H": None if sub.h_pole is None else [float(c) for c in sub.h_pole],
        "ratio": r.ratio,
        "type": r.singularity.type,
        "conditions": r.singularity.conditions,
        "measures": {k: float(v) for k, v in r.singularity.measures.items()},
        "paper_type": r.singularity.paper_type,
        "note": r.singularity.note,
        "relation": r.relation_dict(),
        "poles": instant_poles(mech, locked=sub.locked).as_list(),
    }
