"""The NumPy reference executor of the analysis plan: batched over poses ``(..., J, 3)``.

For each single-dof (sub-)mechanism of the plan (:mod:`spherikin.backends.plan`) it
evaluates, in this order and with the tolerances of :mod:`spherikin.tolerances`:

1. the six poles of the relation, P_if, P_ok, P_ik, P_kf, P_oi, P_of, from the repeated
   Kennedy construction of the plan (:func:`~spherikin.kinematics.poles.kennedy_poles`)
   and, where it leaves one undetermined, from the null space of the loop equations;
2. the coefficient form a w_if = b w_ok of the input-output relation (Eqs. (2), (7) as
   corrected: signed sines on Kennedy circles, chained through f or k where f != k);
3. the measures of conditions (8a)-(9b) and the rank truth rank_I, rank_II;
4. the types: ``type`` from the rank truth, ``paper_type`` from the pole conditions.

For an n-dof mechanism it then forms statements 1a, 1b, 2 and 3 of Section 6 from the
sub-mechanisms and the rank truth of the whole. The compiled executor
(:mod:`spherikin.backends.compiled`) runs the same plan pose by pose.

What a caller already has is passed in, not recomputed: the Kennedy poles of the plan
(``geometric``) and the singular value decomposition of the constraint matrix (``svd``,
as :func:`~spherikin.kinematics.velocity.velocity_analysis` makes it).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from .. import geometry
from ..kinematics.poles import kennedy_poles
from ..kinematics.singularity import _signed_sine, _sine, _triple_normal, rank_measures, type_code
from ..kinematics.velocity import constraint_matrix, link_velocity_map, padded_svd
from ..model import Mechanism
from ..tolerances import TOL
from .plan import SubPlan, analysis_plan, sub_plan

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The six poles of the relation, in the order of :class:`SubArrays`' fields.
RELATION_POLES = ("P_if", "P_ok", "P_ik", "P_kf", "P_oi", "P_of")


@dataclass(frozen=True)
class SubArrays:
    """The analysis of one single-dof (sub-)mechanism over a batch of poses.

    Every array has the batch's leading shape ``(...)``; poles have a trailing 3.

    Attributes
    ----------
    P_if, P_ok, P_ik, P_kf, P_oi, P_of : ndarray, shape (..., 3)
        The relation's poles on the positive shell; NaN where not determined (or where
        the two links are one body). For f = k, P_ik = P_if and P_kf is NaN.
    a, b : ndarray
        The coefficient form a w_if = b w_ok.
    ratio : ndarray
        Output rate about P_ok / input rate about the input axis as written: 0 at type I,
        NaN at type II (or where undefined).
    ratio_poles, ratio_velocity : ndarray
        The ratio from the poles (NaN where the relation degenerates) and from the
        velocity analysis (NaN where the input cannot move).
    measures : dict of str to ndarray
        Conditions 8a, 8b, 9a, 9b: the sine of the arc between the two poles (0 where a
        pole is not determined).
    rank_I, rank_II : ndarray
        The rank truth (smallest singular values; 0 exactly at type I / II).
    undetermined : ndarray of bool
        A pole the relation needs is not determined.
    type, paper_type : ndarray of int8
        0 none, 1 I, 2 II, 3 III: the rank truth and the pole conditions.
    same_reference, applicable : bool
        Of the plan (:class:`~spherikin.backends.plan.SubPlan`).
    """

    P_if: FloatArray
    P_ok: FloatArray
    P_ik: FloatArray
    P_kf: FloatArray
    P_oi: FloatArray
    P_of: FloatArray
    a: FloatArray
    b: FloatArray
    ratio: FloatArray
    ratio_poles: FloatArray
    ratio_velocity: FloatArray
    measures: dict[str, FloatArray]
    rank_I: FloatArray
    rank_II: FloatArray
    undetermined: BoolArray
    type: NDArray[np.int8]
    paper_type: NDArray[np.int8]
    same_reference: bool
    applicable: bool

    def pole(self, name: str) -> FloatArray:
        """One of :data:`RELATION_POLES` by its paper name."""
        return getattr(self, name)  # type: ignore[no-any-return]


@dataclass(frozen=True)
class MultiArrays:
    """The analysis of an n-dof mechanism over a batch of poses (Section 6).

    Attributes
    ----------
    subs : tuple of SubArrays
        The single-dof sub-mechanisms, in the order of the inputs.
    measures : dict of str to ndarray
        Statements 1a, 1b, 2, 3 (dimensionless, 0 where they hold).
    holds : dict of str to ndarray of bool
        Whether each statement holds (1b only where no a_i, b_i is 0 and 3 does not hold).
    rank_I, rank_II : ndarray
        The rank truth of the whole mechanism.
    type, paper_type : ndarray of int8
    """

    subs: tuple[SubArrays, ...]
    measures: dict[str, FloatArray]
    holds: dict[str, BoolArray]
    rank_I: FloatArray
    rank_II: FloatArray
    type: NDArray[np.int8]
    paper_type: NDArray[np.int8]


def single_dof_kernel(
    mech: Mechanism,
    axes: FloatArray,
    input_joint: str | None = None,
    locked: tuple[str, ...] | list[str] = (),
    tol: float = TOL,
    *,
    sub: SubPlan | None = None,
    geometric: FloatArray | None = None,
    svd: tuple[FloatArray, FloatArray] | None = None,
) -> SubArrays:
    """Batched single-dof analysis of one (sub-)mechanism of the plan.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)
    input_joint : str, optional
        The driven joint (input link i = its ``links[1]``, reference f = ``links[0]``);
        default the mechanism's first input.
    locked : sequence of str
        Other joints held fixed (Section 6's single-dof sub-mechanisms).
    tol : float
    sub : SubPlan, optional
        The plan of this sub-mechanism (else built from `input_joint` and `locked`).
    geometric : ndarray, shape (..., n_nodes, n_nodes, 3), optional
        ``kennedy_poles(sub.kennedy, axes)``, where the caller has it.
    svd : (ndarray (..., J), ndarray (..., J, J)), optional
        ``padded_svd`` of the constraint matrix (loop equations and locked rows).

    Returns
    -------
    SubArrays
    """
    axes = np.asarray(axes, dtype=float)
    if sub is None:
        sub = _sub_of(mech, input_joint or mech.inputs[0], tuple(locked))
    rel, classes = sub.relation, sub.classes
    if geometric is None:
        geometric = kennedy_poles(sub.kennedy, axes)
    n_joints = axes.shape[-2]
    s, v = padded_svd(constraint_matrix(mech, axes, sub.locked)) if svd is None else svd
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
        free = dof_jump & (np.linalg.norm(np.cross(w1, w2), axis=-1)
                           > tol * np.maximum(1.0, n1 * np.linalg.norm(w2, axis=-1)))
        vel = geometry.to_positive_shell(np.where((n1 > tol)[..., None], w1, 0.0) / np.maximum(n1, tol)[..., None])
        vel = np.where((n1 > tol)[..., None], vel, np.nan)
        point = np.where(np.isnan(g[..., :1]), vel, g)
        return np.where(free[..., None], np.nan, point)

    i, f, o, k = rel.i, rel.f, rel.o, rel.k
    same_fk = sub.same_reference
    p_if, p_ok, p_oi, p_of = pole(i, f), pole(o, k), pole(o, i), pole(o, f)
    p_ik = p_if if same_fk else pole(i, k)
    p_kf = np.full_like(p_if, np.nan) if same_fk else pole(k, f)
    a, b = _coefficients(p_if, p_ok, p_ik, p_kf, p_oi, p_of, same_fk)

    in_sign = geometry.positive_shell_sign(axes[..., rel.joint, :])
    # The relation gives a value where b is not 0 and a is determined (a = 0 at type I
    # gives the ratio 0); where b vanishes or a pole is missing it gives none.
    denominator_ok = np.abs(np.nan_to_num(b, nan=0.0)) > tol
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio_poles = np.where(denominator_ok & ~np.isnan(a), a / np.where(denominator_ok, b, 1.0) * in_sign, np.nan)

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
    rank_i, rank_ii = rank_measures(mech, axes, [sub.input], sub.locked, tol)
    truth_i, truth_ii = rank_i <= tol, rank_ii <= tol
    ratio = np.where(truth_ii, np.nan,
                     np.where(truth_i, 0.0, np.where(np.isnan(ratio_poles), ratio_velocity, ratio_poles)))
    return SubArrays(p_if, p_ok, p_ik, p_kf, p_oi, p_of, a, b, ratio, ratio_poles, ratio_velocity, measures,
                     rank_i, rank_ii, undetermined, type_code(truth_i, truth_ii), type_code(paper_i, paper_ii),
                     same_fk, sub.applicable)


def _coefficients(p_if: FloatArray, p_ok: FloatArray, p_ik: FloatArray, p_kf: FloatArray, p_oi: FloatArray,
                  p_of: FloatArray, same_fk: bool) -> tuple[FloatArray, FloatArray]:
    """a, b of the coefficient form a w_if = b w_ok (signed sines on Kennedy circles)."""
    n_oif = _triple_normal(p_oi, p_if, p_of)
    if same_fk:
        a = _signed_sine(p_if, p_oi, n_oif)
        b = _signed_sine(p_of, p_oi, n_oif)
        return a, b
    n_okf = _triple_normal(p_of, p_ok, p_kf)
    n_ikf = _triple_normal(p_if, p_ik, p_kf)
    n_oik = _triple_normal(p_oi, p_ik, p_ok)
    f1 = [_signed_sine(p_if, p_oi, n_oif), _signed_sine(p_of, p_kf, n_okf),
          _signed_sine(p_of, p_oi, n_oif), _signed_sine(p_ok, p_kf, n_okf)]
    f2 = [_signed_sine(p_if, p_kf, n_ikf), _signed_sine(p_ik, p_oi, n_oik),
          _signed_sine(p_ik, p_kf, n_ikf), _signed_sine(p_ok, p_oi, n_oik)]
    # the chain (through f or through k) whose smallest factor is largest
    q1 = np.nan_to_num(np.min(np.abs(np.stack(f1, -1)), axis=-1), nan=-1.0)
    q2 = np.nan_to_num(np.min(np.abs(np.stack(f2, -1)), axis=-1), nan=-1.0)
    use1 = q1 >= q2
    a = np.where(use1, f1[0] * f1[1], f2[0] * f2[1])
    b = np.where(use1, f1[2] * f1[3], f2[2] * f2[3])
    return a, b


def _sub_of(mech: Mechanism, input_joint: str, locked: tuple[str, ...]) -> SubPlan:
    """The plan's sub-mechanism driven by `input_joint` with `locked` held."""
    plan = analysis_plan(mech)
    for sub in (*plan.subs, plan.whole):
        if sub.input == input_joint and set(sub.locked) == set(locked):
            return sub
    return sub_plan(mech, input_joint, tuple(locked))  # outside the plan (tests, figures)


def multi_dof_kernel(mech: Mechanism, axes: FloatArray, tol: float = TOL, *,
                     subs: tuple[SubArrays, ...] | None = None) -> MultiArrays:
    """Batched n-dof analysis: sub-mechanisms, statements 1a, 1b, 2, 3 and the rank truth.

    Parameters
    ----------
    mech : Mechanism
    axes : ndarray, shape (..., J, 3)
    tol : float
    subs : tuple of SubArrays, optional
        The sub-mechanisms' analyses, where the caller has them.

    Returns
    -------
    MultiArrays
    """
    axes = np.asarray(axes, dtype=float)
    plan = analysis_plan(mech)
    if subs is None:
        subs = tuple(single_dof_kernel(mech, axes, sub=sp, tol=tol) for sp in plan.subs)
    # a_i = 0: (8b), and (8a) unless it is the discarded common factor (f = k)
    m1a = np.min(np.stack([s.measures["8b"] if s.same_reference else np.minimum(s.measures["8a"], s.measures["8b"])
                           for s in subs], -1), axis=-1)
    m2 = np.min(np.stack([s.measures["9b"] if s.same_reference else np.minimum(s.measures["9a"], s.measures["9b"])
                          for s in subs], -1), axis=-1)
    undetermined = np.any(np.stack([s.undetermined for s in subs], -1), axis=-1)
    m1a = np.where(undetermined, 0.0, m1a)
    m2 = np.where(undetermined, 0.0, m2)
    p = [np.nan_to_num(s.P_ok, nan=0.0) for s in subs]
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
    return MultiArrays(
        subs,
        {"1a": m1a, "1b": m1b, "2": m2, "3": m3},
        {"1a": holds_1a, "1b": holds_1b, "2": holds_2, "3": holds_3},
        rank_i, rank_ii, type_code(rank_i <= tol, rank_ii <= tol), type_code(paper_i, paper_ii),
    )
