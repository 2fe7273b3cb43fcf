"""One pose, compiled: the numbers of :func:`spherikin.analysis.analyze_pose` in one call.

The NumPy reference (:mod:`spherikin.kinematics`, :mod:`spherikin.backends.reference`)
is written for batches; on a single pose its time goes to NumPy's per-call overhead on
3-vectors and tiny matrices (and LAPACK's set-up of tiny SVDs), not to arithmetic. Here
one compiled kernel per single-dof (sub-)mechanism of the plan
(:mod:`spherikin.backends.plan`; :mod:`spherikin.backends.single_kernels`) evaluates, for
one pose, the same formulas in the same order:

* the repeated Kennedy construction (:func:`~spherikin.kinematics.poles.kennedy_poles`:
  the pair of candidate circles of largest propagated weight, retries that keep a better
  first pass);
* the singular value decomposition of the constraint matrix
  (:func:`~spherikin.kinematics.velocity.velocity_analysis`), the rank and the velocity
  poles of every pair of links not joined by a free joint
  (:func:`~spherikin.kinematics.poles.instant_poles`);
* for a relation: its six poles, a and b, the ratio from the poles and from the velocity
  analysis, the measures of 8a..9b and the types
  (:func:`~spherikin.backends.reference.single_dof_kernel`);
* the rank truth (:func:`~spherikin.kinematics.singularity.rank_measures`).

A second kernel gives the joint angles (:func:`~spherikin.kinematics.angles.pose_angles`)
and the four arcs of a four-bar. The plan's tables, the listing of the poles and
everything else that the pose does not change are built once per mechanism
(:func:`single_plan`). The results equal the reference's to rounding; where the
reference's result hangs on its rounding (a jump of the instantaneous dof, where it
depends on LAPACK's basis of the null space, or two tied choices of a triple normal or a
chain) the kernel flags the pose (``FALLBACK``) and the caller runs the reference.
``tests/test_single.py`` compares the two over built-ins, random mechanisms and
degenerate poses. Without numba the caller uses the reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics.angles import angle_plan
from ..kinematics.grashof import four_bar_roles
from ..kinematics.poles import Pole, _key
from ..model import Joint, Mechanism, unit_tuple
from ..tolerances import KENNEDY_TOL, RANK_TOL
from .jit import HAVE_NUMBA
from .plan import AnalysisPlan, SubPlan, analysis_plan
from .single_kernels import (
    COEF_A,
    COEF_B,
    FALLBACK,
    FREE,
    M8A,
    M8B,
    M9A,
    M9B,
    PAPER_TYPE,
    RANK_I,
    RANK_II,
    RATIO,
    RATIO_POLES,
    RATIO_VELOCITY,
    TYPE,
    UNDETERMINED,
    VELOCITY,
    _angle_kernel,
    _pole_kernel,
)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

__all__ = ["COEF_A", "COEF_B", "FALLBACK", "M8A", "M8B", "M9A", "M9B", "PAPER_TYPE", "RANK_I", "RANK_II", "RATIO",
           "RATIO_POLES", "RATIO_VELOCITY", "TYPE", "UNDETERMINED", "SinglePlan", "SubTables", "angles_of",
           "available", "poles_of", "posed", "run", "single_dof_tables", "single_plan", "statements", "sub_tables"]


# ====================================================================== tables (once per mechanism)
#: A pole of the listing: (STATIC, Pole) fixed by the structure; (JOINT, names, joint) a
#: free joint's axis; (KENNEDY, names, primary, pair, class a, class b) by construction or
#: by velocity.
STATIC, JOINT, KENNEDY = 0, 1, 2


@dataclass(frozen=True, eq=False)
class SubTables:
    """One single-dof (sub-)mechanism of the plan as the kernel reads it.

    Attributes
    ----------
    sub : SubPlan
    args : tuple
        The kernel's arguments after the pose, up to the tolerances.
    listing : tuple
        How to build each pole of :func:`~spherikin.kinematics.poles.instant_poles`,
        in its order (empty where the poles are not wanted).
    """

    sub: SubPlan
    args: tuple[Any, ...]
    listing: tuple[tuple[Any, ...], ...]


@dataclass(frozen=True, eq=False)
class SinglePlan:
    """Everything about one pose's analysis that the pose does not change.

    Attributes
    ----------
    plan : AnalysisPlan
    whole : SubTables
        The mechanism (nothing locked): its poles; for a 1-dof mechanism with an output
        link also its relation; its rank truth over every input.
    subs : tuple of SubTables
        n-dof with an output link: one per input, the others locked.
    angles : tuple
        The angle kernel's arguments after the pose.
    joints : tuple of str
    transmission : tuple of (str, int)
    four_bar_links : tuple of 4 str or None
        The links of a spherical four-bar, in the order of its arcs (its Grashof class).
    file_axes : ndarray, shape (J, 3)
        The file's pose (C-contiguous; never written).
    """

    plan: AnalysisPlan
    whole: SubTables
    subs: tuple[SubTables, ...]
    angles: tuple[Any, ...]
    joints: tuple[str, ...]
    transmission: tuple[tuple[str, int], ...]
    four_bar_links: tuple[str, str, str, str] | None
    file_axes: FloatArray


def available() -> bool:
    """Whether the compiled single-pose path runs (numba is installed)."""
    return HAVE_NUMBA


def _ints(rows: Any, width: int) -> IntArray:
    return np.array(rows, dtype=np.int64).reshape(-1, width)


def sub_tables(mech: Mechanism, plan: AnalysisPlan, sub: SubPlan, relation: bool, rank_inputs: tuple[int, ...],
               poles: bool = True) -> SubTables:
    """The kernel's tables of one sub-mechanism (`relation`: its relation and types;
    `rank_inputs`: the inputs of its rank truth, none for no rank truth; `poles`: the
    listing of every pole)."""
    kp = sub.kennedy
    prim = _ints([[a, b, j] for (a, b), j in kp.primary.items()], 3)
    steps = _ints([[s.pair[0], s.pair[1], int(s.retry)] for s in kp.steps], 3)
    width = max([len(s.candidates) for s in kp.steps] + [1])
    cand = np.zeros((len(kp.steps), width), dtype=np.int64)
    for t, s in enumerate(kp.steps):
        cand[t, :len(s.candidates)] = s.candidates
    n_cand = np.array([len(s.candidates) for s in kp.steps], dtype=np.int64)
    classes = np.array(sub.classes, dtype=np.int64)
    locked = set(sub.locked_indices)
    li = mech.link_index
    joined: dict[tuple[int, int], int] = {}
    for k, j in enumerate(mech.joints):
        joined.setdefault(_key(*(li[n] for n in j.links)), k)
    listing: list[tuple[Any, ...]] = []
    vpairs: list[tuple[int, int]] = []
    n = len(mech.links)
    for b in range(1, n if poles else 0):
        for a in range(b):
            names = (mech.links[b], mech.links[a])
            jk = joined.get((a, b))
            primary = jk is not None
            ca, cb = sub.classes[a], sub.classes[b]
            if ca == cb:
                listing.append((STATIC, Pole(names, None, primary, False, "locked" if primary or locked else "none")))
            elif primary and jk not in locked:
                listing.append((JOINT, names, jk))
            else:
                listing.append((KENNEDY, names, primary, len(vpairs), ca, cb))
                vpairs.append((b, a))
    r = sub.relation
    point = -1 if plan.output_point is None else plan.output_point
    rel = np.array([int(relation), int(bool(rank_inputs)), r.joint, r.i, r.f, plan.output_link,
                    plan.output_reference, int(sub.same_reference), point], dtype=np.int64)
    args = (np.ascontiguousarray(plan.loop_matrix, dtype=float), np.ascontiguousarray(plan.path_matrix, dtype=float),
            np.array(sub.locked_indices, dtype=np.int64), classes, int(kp.n_nodes), prim, steps, cand, n_cand,
            _ints(vpairs, 2), rel, np.array(rank_inputs, dtype=np.int64))
    return SubTables(sub, args, tuple(listing))


@lru_cache(maxsize=256)
def single_plan(mech: Mechanism) -> SinglePlan:
    """The :class:`SinglePlan` of a mechanism (cached on its value: the file's pose sets the
    arcs of its joint angles)."""
    plan = analysis_plan(mech)
    inputs = plan.input_indices
    one = len(mech.inputs) == 1 and plan.output_point is None
    whole = sub_tables(mech, plan, plan.whole, one, inputs[:1] if one else inputs)
    subs: tuple[SubTables, ...] = (whole,) if one else ()
    if len(mech.inputs) > 1 and plan.output_point is None:
        subs = tuple(sub_tables(mech, plan, s, True, (mech.joint_index[s.input],)) for s in plan.subs)
    ap = angle_plan(mech)
    fixed0 = np.array([f if f is not None else (np.nan, np.nan, np.nan) for f in ap.fixed0], dtype=float)
    fixed0 = fixed0.reshape(len(mech.joints), 3)
    roles = four_bar_roles(mech)
    four = np.array(roles.joints if roles is not None else (-1, -1, -1, -1), dtype=np.int64)
    ref0, ref1 = np.array(ap.ref0, dtype=np.int64), np.array(ap.ref1, dtype=np.int64)
    # the offsets are from the absolute angles of this kernel at the file's pose (0 there)
    at_file = _angle_kernel(np.ascontiguousarray(mech.axes), ref0, ref1, fixed0, np.zeros(len(mech.joints)), -1, 1.0,
                            four)[0]
    angles = (ref0, ref1, fixed0, at_file, ap.output_joint, ap.output_sign, four)
    names = tuple(j.name for j in mech.joints)
    return SinglePlan(plan, whole, subs, angles, names, tuple((names[j], j) for j in ap.transmission),
                      None if roles is None else roles.links, np.ascontiguousarray(mech.axes))


@lru_cache(maxsize=256)
def single_dof_tables(mech: Mechanism, sub: SubPlan) -> SubTables:
    """The tables of a relation alone (no pole listing), for
    :func:`spherikin.analysis.analyze_single_dof`."""
    return sub_tables(mech, analysis_plan(mech), sub, True, (sub.relation.joint,), poles=False)


# ====================================================================== one pose
def run(tables: SubTables, axes: FloatArray, tol: float) -> tuple[Any, ...]:
    """The kernel on one pose (J, 3), C-contiguous: (geo, rank, vel, vflag, disc, out, shell)."""
    return _pole_kernel(axes, *tables.args, tol, RANK_TOL, KENNEDY_TOL)  # type: ignore[no-any-return]


def poles_of(tables: SubTables, res: tuple[Any, ...]) -> tuple[Pole, ...]:
    """The poles of :func:`~spherikin.kinematics.poles.instant_poles` from a kernel result."""
    geo, _, vel, vflag, disc, _, shell = res
    flags, discs = vflag.tolist(), disc.tolist()
    out: list[Pole] = []
    for entry in tables.listing:
        kind = entry[0]
        if kind == STATIC:
            out.append(entry[1])
        elif kind == JOINT:
            p = shell[entry[2]]
            out.append(Pole(entry[1], p, True, True, "joint", p))
        else:
            _, names, primary, t, ca, cb = entry
            g = geo[ca, cb]
            g_point = None if math.isnan(g[0]) else g
            flag = flags[t]
            if flag == FREE:
                out.append(Pole(names, None, primary, False, "none", g_point))
            elif g_point is not None:
                if flag == VELOCITY:
                    out.append(Pole(names, g_point, primary, True, "kennedy", g_point, vel[t], discs[t]))
                else:
                    out.append(Pole(names, g_point, primary, True, "kennedy", g_point))
            elif flag == VELOCITY:
                out.append(Pole(names, vel[t], primary, True, "velocity", None, vel[t]))
            else:
                out.append(Pole(names, None, primary, False, "none"))
    return tuple(out)


def angles_of(sp: SinglePlan, axes: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The angle kernel on one pose: absolute angles, offsets, [psi, four arcs]."""
    return _angle_kernel(axes, *sp.angles)  # type: ignore[no-any-return]


def posed(mech: Mechanism, axes: Any) -> Mechanism:
    """``mech.with_axes(axes)``, built directly where `axes` is an array of finite, non-zero
    axes and no joint carries a drawing point (the same joints and mechanism, faster);
    otherwise ``with_axes`` itself, with its errors."""
    if not isinstance(axes, np.ndarray) or axes.shape != (len(mech.joints), 3) \
            or any(j.at is not None for j in mech.joints):
        return mech.with_axes(axes)
    joints = []
    for j, row in zip(mech.joints, np.asarray(axes, dtype=float).tolist()):
        # (a sum that overflows only sends a valid axis the slow way)
        if not math.isfinite(row[0] + row[1] + row[2]) or math.hypot(*row) <= 1e-12:
            return mech.with_axes(axes)  # raises, naming the axis
        joints.append(Joint(name=j.name, type=j.type, links=j.links, axis=unit_tuple(row), at=None))
    return Mechanism(name=mech.name, frame=mech.frame, links=mech.links, joints=tuple(joints), inputs=mech.inputs,
                     output=mech.output, description=mech.description)


def _sine(p: list[float], q: list[float]) -> float:
    """|p x q| (singularity._sine of finite vectors, in its order of operations)."""
    x, y, z = p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]
    return math.sqrt(x * x + y * y + z * z)


def statements(plans: Sequence[SubPlan], results: Sequence[FloatArray], rank_i: float, rank_ii: float,
               tol: float) -> tuple[dict[str, float], dict[str, bool], int, int]:
    """Statements 1a, 1b, 2, 3 of an n-dof mechanism from its sub-mechanisms' kernel results
    (reference.multi_dof_kernel of one pose): measures, which hold, the type codes of the
    rank truth (`rank_i`, `rank_ii` of the whole) and of the statements."""
    vals = [r.tolist() for r in results]
    m1a = min(v[M8B] if sp.same_reference else min(v[M8A], v[M8B]) for sp, v in zip(plans, vals))
    m2 = min(v[M9B] if sp.same_reference else min(v[M9A], v[M9B]) for sp, v in zip(plans, vals))
    if any(v[UNDETERMINED] == 1.0 for v in vals):
        m1a = m2 = 0.0
    p = [[0.0 if math.isnan(c) else c for c in v[3:6]] for v in vals]  # P_ok of each
    n = len(vals)
    m3 = max(_sine(p[u], p[w]) for u, w in combinations(range(n), 2)) if n >= 2 else 1.0
    m1b = 1.0
    if n >= 3:
        triples = []
        for u, v, w in combinations(range(n), 3):
            spread = max(_sine(p[u], p[v]), _sine(p[v], p[w]), _sine(p[w], p[u]))
            a, b, c = p[u], p[v], p[w]
            det = abs((a[1] * b[2] - a[2] * b[1]) * c[0] + (a[2] * b[0] - a[0] * b[2]) * c[1]
                      + (a[0] * b[1] - a[1] * b[0]) * c[2])
            triples.append(det / spread if spread > 0 else 0.0)
        m1b = min(triples)
    holds_3 = m3 <= tol and n >= 2
    holds = {"1a": m1a <= tol, "1b": m1b <= tol and n >= 3 and m1a > tol and m2 > tol and not holds_3,
             "2": m2 <= tol, "3": holds_3}
    truth = int(rank_i <= tol) + 2 * int(rank_ii <= tol)
    paper = int(holds["1a"] or holds["1b"]) + 2 * int(holds["2"] or holds["3"])
    return {"1a": m1a, "1b": m1b, "2": m2, "3": m3}, holds, truth, paper
