"""The analysis of one pose, as one typed result: pose, poles, relation, singularity.

This is what ``spherikin analyze`` prints; the command line only formats it. The pipeline
of one pose, each step computed once and passed on:

1. the velocity analysis of the loop equations (:mod:`spherikin.kinematics.velocity`);
2. the Kennedy construction of the plan (:mod:`spherikin.backends.plan`) and every
   instant pole (:mod:`spherikin.kinematics.poles`);
3. the relation and singularity of each single-dof (sub-)mechanism by the NumPy reference
   executor (:mod:`spherikin.backends.reference`), from the poles and singular values of
   steps 1-2, and for an n-dof mechanism statements 1-3 of Section 6;
4. the typed results of :mod:`spherikin.kinematics.singularity`, with the notes that
   explain where the paper's pole conditions and the rank truth disagree.

Steps 1-3 run by default in the compiled kernels of :mod:`spherikin.backends.single` (one
call per single-dof sub-mechanism; the same formulas, equal to rounding), which hand a
pose to the NumPy reference where its answer would hang on rounding; ``engine="numpy"``
runs the reference. With inputs, a single dyad whose path from the file's pose is proved
reachable takes its closed form at once (:mod:`spherikin.backends.single_solve`).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .backends.plan import SubPlan, analysis_plan
from .backends.reference import (
    RELATION_POLES,
    SubArrays,
    _sub_of,
    multi_dof_kernel,
    single_dof_kernel,
)
from .checks import check_arguments, check_engine, check_poses, check_tol  # noqa: F401  (check_tol: spherikin.analysis.check_tol)
from .errors import SpherikinError
from .kinematics.angles import PoseAngles, point_paths, pose_angles
from .kinematics.grashof import GrashofClass, four_bar_grashof, grashof_of_arcs
from .kinematics.poles import InstantPoles, instant_poles, kennedy_poles
from .kinematics.singularity import (
    CONDITIONS_1DOF,
    POINT_OUTPUT_NOTE,
    STATEMENTS_NDOF,
    TYPE_NAMES,
    MultiDofResult,
    SingleDofResult,
    Singularity,
    SubMechanism,
    point_output_singularity,
)
from .kinematics.velocity import velocity_analysis
from .model import Mechanism
from .position import PathResult, solve_inputs
from .tolerances import TOL

FloatArray = NDArray[np.float64]

NOT_APPLICABLE_NDOF_NOTE = ("the pole relation does not apply to every sub-mechanism (see their notes); "
                            "only the rank truth of the loop equations applies")
NOT_APPLICABLE_NOTE = ("the pole relation needs the output link o, the input link i and its reference f distinct, "
                       "with k != i and o != f; here only the rank truth of the loop equations applies")


@dataclass(frozen=True)
class SubMechanismAnalysis:
    """One single-dof sub-mechanism of an n-dof mechanism (all inputs but one locked).

    Attributes
    ----------
    sub : SubMechanism
        Its relation and singularity (P_i, H_i, the measures of 8a..9b).
    poles : InstantPoles
        Every pole of the sub-mechanism (welded links are one body).
    """

    sub: SubMechanism
    poles: InstantPoles

    def as_dict(self) -> dict[str, Any]:
        """One entry of ``submechanisms`` in ``analyze --json`` (docs/json.md)."""
        sub, r = self.sub, self.sub.result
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
            "poles": self.poles.as_list(),
        }


@dataclass(frozen=True)
class PoseAnalysis:
    """Everything ``analyze`` reports about one pose of a mechanism.

    Attributes
    ----------
    mechanism : Mechanism
        At the analysed pose.
    dof : int
        The mobility (spherical Gruebler, 3 (L - 1) - 2 J).
    instantaneous_dof : int
        J minus the rank of the loop equations at the pose.
    poles : InstantPoles
        Every pole of every pair of links.
    ratio : float or None
        1-dof: output rate about P_ok / input rate about the input axis as written; None
        where undefined (type II), for an n-dof mechanism and for an output point.
    relation : SingleDofResult or None
        1-dof with an output link: the relation a w_if = b w_ok and its six poles.
    singularity : Singularity
    submechanisms : tuple of SubMechanismAnalysis or None
        n-dof: one per input (empty for an output point); None for 1-dof.
    grashof : GrashofClass or None
        A spherical four-bar (4 links, 4 revolute joints in one loop, the input at the
        frame): its spherical Grashof class from its arcs
        (:func:`spherikin.kinematics.grashof.grashof_class`); None for any other mechanism.
    angles : PoseAngles or None
        Every joint's absolute angle and offset from the file's pose, the output angle ψ
        and the transmission angles (:mod:`spherikin.kinematics.angles`, radians).
    """

    mechanism: Mechanism
    dof: int
    instantaneous_dof: int
    poles: InstantPoles
    ratio: float | None
    relation: SingleDofResult | None
    singularity: Singularity
    submechanisms: tuple[SubMechanismAnalysis, ...] | None = None
    grashof: GrashofClass | None = None
    angles: PoseAngles | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON object of ``analyze --json`` (docs/json.md)."""
        mech = self.mechanism
        out: dict[str, Any] = {
            "name": mech.name,
            "dof": self.dof,
            "instantaneous_dof": self.instantaneous_dof,
            "pose": {j.name: [float(c) for c in j.axis] for j in mech.joints},
            "poles": self.poles.as_list(),
            "ratio": self.ratio,
        }
        if self.relation is not None:
            out["relation"] = self.relation.relation_dict()
        out["singularity"] = self.singularity.as_dict()
        if self.submechanisms is not None:
            out["submechanisms"] = [s.as_dict() for s in self.submechanisms]
        if self.angles is not None:
            angles = self.angles.as_dict()
            out["angles"] = angles["angles"]
            if len(mech.inputs) == 1 and mech.output.point is None:
                out["output_angle"] = angles["output_angle"]
            out["transmission"] = angles["transmission"]
        if self.grashof is not None:
            out["grashof"] = self.grashof.as_dict()
        return out


def analyze_pose(mech: Mechanism, axes: FloatArray | None = None, tol: float = TOL, *,
                 engine: str = "auto") -> PoseAnalysis:
    """Analyse one pose: mobility and instantaneous dof, every instant pole, the
    input-output relation and the singularity classification.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
        The pose; the mechanism's own by default.
    tol : float
        Tolerance of the singularity conditions (dimensionless measures).
    engine : {"auto", "compiled", "numpy"}
        ``"auto"`` and ``"compiled"``: the compiled single-pose kernels of
        :mod:`spherikin.backends.single` where numba is installed; ``"numpy"``: the NumPy
        reference (the same results to rounding).

    Returns
    -------
    PoseAnalysis

    Raises
    ------
    InputError
        If `tol` is not a positive number, or for an unknown `engine`.

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> result = analyze_pose(load_mechanism("four-bar"))
    >>> result.dof, result.singularity.type
    (1, 'none')
    """
    check_arguments(mech, tol)  # the public boundary: a Mechanism, a positive tol
    check_engine(engine)
    if engine != "numpy" and _compiled_available():
        return _analyze_compiled(mech, axes, tol)
    return _analyze_reference(mech, axes, tol)


@lru_cache(maxsize=1)
def _compiled_available() -> bool:
    """Whether numba is installed, not imported (``engine="numpy"`` never imports it)."""
    return importlib.util.find_spec("numba") is not None


def _analyze_reference(mech: Mechanism, axes: FloatArray | None, tol: float) -> PoseAnalysis:
    """analyze_pose by the NumPy reference."""
    angles = pose_angles(mech, axes)
    if axes is not None:
        mech = mech.with_axes(axes)
    axes = mech.axes
    plan = analysis_plan(mech)
    va = velocity_analysis(mech, axes)
    geometric = kennedy_poles(plan.whole.kennedy, axes)
    poles = instant_poles(mech, axes, geometric=geometric, velocity=va)
    dof, inst = mech.gruebler_dof, va.dof
    if plan.output_point is not None:
        subs = () if len(mech.inputs) > 1 else None
        return PoseAnalysis(mech, dof, inst, poles, None, None, point_output_singularity(mech, axes, tol), subs,
                            four_bar_grashof(mech), angles)
    if len(mech.inputs) == 1:
        k = single_dof_kernel(mech, axes, sub=plan.subs[0], tol=tol, geometric=geometric,
                              svd=(va.singular_values, va.basis))
        single = single_dof_result(k, mech.inputs[0], tol)
        return PoseAnalysis(mech, dof, inst, poles, single.ratio, single, single.singularity,
                            grashof=four_bar_grashof(mech), angles=angles)
    arrays, sub_poles = [], []
    for sub in plan.subs:
        k, p = _sub_analysis(mech, axes, sub, tol)
        arrays.append(k)
        sub_poles.append(p)
    multi = multi_dof_result(mech, multi_dof_kernel(mech, axes, tol, subs=tuple(arrays)), tol)
    subs_out = tuple(SubMechanismAnalysis(s, p) for s, p in zip(multi.submechanisms, sub_poles))
    return PoseAnalysis(mech, dof, inst, poles, None, None, multi.singularity, subs_out, angles=angles)


def _analyze_compiled(mech: Mechanism, axes: FloatArray | None, tol: float) -> PoseAnalysis:
    """analyze_pose by the compiled kernels of :mod:`spherikin.backends.single`."""
    from .backends import single as single_pose
    sp = single_pose.single_plan(mech)
    plan = sp.plan
    if axes is None:
        posed, raw = mech, sp.file_axes
        ax = raw
    else:
        posed = single_pose.posed(mech, axes)
        raw = np.array(axes, dtype=float, order="C")  # writable: one signature of the kernels
        ax = posed.axes
    absolute, offset, extra = single_pose.angles_of(sp, raw)
    psi = None if sp.angles[4] < 0 else np.asarray(extra[0])
    angles = PoseAngles(sp.joints, absolute, offset, psi, {name: np.abs(absolute[j]) for name, j in sp.transmission})
    grashof = None
    if sp.four_bar_links is not None:
        grashof = grashof_of_arcs((float(extra[1]), float(extra[2]), float(extra[3]), float(extra[4])),
                                  sp.four_bar_links)
    res = single_pose.run(sp.whole, ax, tol)
    out = res[5].tolist()
    if out[single_pose.FALLBACK]:
        return _analyze_reference(mech, axes, tol)
    poles = InstantPoles(single_pose.poles_of(sp.whole, res), mech.links)
    dof, inst = mech.gruebler_dof, len(mech.joints) - res[1]
    rank_i, rank_ii = out[single_pose.RANK_I], out[single_pose.RANK_II]
    if plan.output_point is not None:
        truth = TYPE_NAMES[int(rank_i <= tol) + 2 * int(rank_ii <= tol)]
        sing = Singularity(truth, [], {"rank_I": rank_i, "rank_II": rank_ii}, None,
                           POINT_OUTPUT_NOTE.format(joint=mech.output.point))
        return PoseAnalysis(posed, dof, inst, poles, None, None, sing, () if len(mech.inputs) > 1 else None,
                            grashof, angles)
    if len(mech.inputs) == 1:
        rel = _compiled_relation(sp.whole, res[5], mech.inputs[0], tol, out)
        return PoseAnalysis(posed, dof, inst, poles, rel.ratio, rel, rel.singularity, grashof=grashof, angles=angles)
    results, sub_poles, subs = [], [], []
    for t in sp.subs:
        r = single_pose.run(t, ax, tol)
        if r[5][single_pose.FALLBACK]:
            return _analyze_reference(mech, axes, tol)
        results.append(r[5])
        sub_poles.append(InstantPoles(single_pose.poles_of(t, r), mech.links))
        subs.append(SubMechanism(t.sub.input, t.sub.locked, _compiled_relation(t, r[5], t.sub.input, tol)))
    plans = [t.sub for t in sp.subs]
    measures, holds, truth_code, paper_code = single_pose.statements(plans, results, rank_i, rank_ii, tol)
    multi = _multi_result(mech, tuple(subs), all(p.applicable for p in plans), measures, holds,
                          (rank_i, rank_ii, truth_code, paper_code))
    subs_out = tuple(SubMechanismAnalysis(s, p) for s, p in zip(multi.submechanisms, sub_poles))
    return PoseAnalysis(posed, dof, inst, poles, None, None, multi.singularity, subs_out, angles=angles)


def _compiled_relation(tables: Any, res: FloatArray, input_joint: str, tol: float,
                       v: list[float] | None = None) -> SingleDofResult:
    """The SingleDofResult of a kernel's result vector (`v`: it as a list, where the caller has it)."""
    from .backends import single as o
    v = res.tolist() if v is None else v
    sub = tables.sub
    poles = {name: None if math.isnan(v[3 * t]) else res[3 * t:3 * t + 3] for t, name in enumerate(RELATION_POLES)}
    return _single_result(input_joint, v[o.M8A:o.RANK_II + 1], int(v[o.TYPE]), int(v[o.PAPER_TYPE]), sub.applicable,
                          sub.same_reference, v[o.UNDETERMINED] == 1.0, poles,
                          (v[o.RATIO], v[o.RATIO_POLES], v[o.RATIO_VELOCITY], v[o.COEF_A], v[o.COEF_B]), tol)


def _sub_analysis(mech: Mechanism, axes: FloatArray, sub: SubPlan, tol: float) -> tuple[SubArrays, InstantPoles]:
    """A sub-mechanism's kernel and poles from one velocity analysis and one construction."""
    va = velocity_analysis(mech, axes, sub.locked)
    geometric = kennedy_poles(sub.kennedy, axes)
    k = single_dof_kernel(mech, axes, sub=sub, tol=tol, geometric=geometric, svd=(va.singular_values, va.basis))
    return k, instant_poles(mech, axes, sub.locked, geometric=geometric, velocity=va)


def analyze(mech: Mechanism, inputs: Mapping[str, float] | None = None, *, tol: float = TOL,
            engine: str = "auto") -> PoseAnalysis:
    """Analyse a mechanism at its file's pose, or with inputs turned from it.

    Parameters
    ----------
    mech : Mechanism
    inputs : mapping of str to float, optional
        Input joint -> offset from the file's pose (radians); the other joints are solved
        on the assembly branch continuous with the file's pose (:func:`spherikin.solve_pose`).
    tol : float
        Tolerance of the singularity conditions.
    engine : {"auto", "compiled", "numpy"}
        As for :func:`analyze_pose` (``"numpy"``: numba is not imported, as by ``spherikin analyze``).

    Returns
    -------
    PoseAnalysis
        ``as_dict()`` is the JSON of ``spherikin analyze --json``.

    Raises
    ------
    InputError
        For an unknown input or a bad `tol`.
    spherikin.position.UnreachableInputError
        Where the inputs cannot be reached from the file's pose.

    Examples
    --------
    >>> import math
    >>> from spherikin.spec import load_mechanism
    >>> r = analyze(load_mechanism("four-bar"), {"A": math.radians(30)})
    >>> r.singularity.type
    'none'
    """
    check_arguments(mech, tol)
    check_engine(engine)
    axes = None
    if inputs:
        # a single dyad's path proved inside gives the closed form at once; the continuation
        # otherwise (and its errors)
        if engine != "numpy" and _compiled_available():
            from .backends.single_solve import solve

            axes = solve(mech, inputs)
        if axes is None:
            axes = solve_inputs(mech, inputs)
    return analyze_pose(mech, axes, tol, engine=engine)


# ---------------------------------------------------------------------- typed results
def _f(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(x: FloatArray) -> FloatArray | None:
    return None if np.isnan(x[0]) else np.asarray(x, dtype=float)


def _note_1dof(k: SubArrays, conditions: list[str], truth: str, paper: str) -> str | None:
    return _note(k.same_reference, bool(k.undetermined), conditions, truth, paper)


def _note(same_reference: bool, undetermined: bool, conditions: list[str], truth: str, paper: str) -> str | None:
    """The note of a single-dof result where the pole conditions and the rank truth differ
    (or where f = k makes 8a the discarded common factor)."""
    if truth == paper:
        if same_reference and ("8a" in conditions):
            return ("conditions 8a and 9a coincide here (f = k): P_of = P_if is the common factor that the "
                    "paper discards" + ("; no singularity by the rank truth" if truth == "none" else ""))
        return None
    parts = [f"the pole conditions give type {paper}, the rank truth of the loop equations gives {truth}"]
    if undetermined:
        parts.append("a pole of the relation is not determined (its Kennedy great circles coincide)")
    if same_reference and "8a" in conditions:
        parts.append("P_of = P_if (8a = 9a for f = k) is the paper's discarded common factor")
    elif conditions:
        parts.append(
            "condition(s) " + ", ".join(conditions) + " hold as pole coincidences in a degenerate Kennedy "
            "triple, which does not by itself lock the input or the output"
        )
    else:
        parts.append("no pole coincidence holds, yet the loop equations lose rank")
    return "; ".join(parts) + "; the rank truth decides"


def single_dof_result(k: SubArrays, input_joint: str, tol: float = TOL) -> SingleDofResult:
    """The result value of one pose from a :func:`single_dof_kernel` output (batch shape ())."""
    values = [float(k.measures[name]) for name in CONDITIONS_1DOF] + [float(k.rank_I), float(k.rank_II)]
    return _single_result(input_joint, values, int(k.type), int(k.paper_type), k.applicable, k.same_reference,
                          bool(k.undetermined), {name: _vec(k.pole(name)) for name in RELATION_POLES},
                          (k.ratio, k.ratio_poles, k.ratio_velocity, k.a, k.b), tol)


def _single_result(input_joint: str, values: Sequence[float], truth_code: int, paper_code: int, applicable: bool,
                   same_reference: bool, undetermined: bool, poles: dict[str, FloatArray | None],
                   numbers: Sequence[Any], tol: float) -> SingleDofResult:
    """The result value from the measures 8a..9b, rank_I, rank_II (`values`), the type codes,
    the six poles (None where not determined) and (ratio, ratio_poles, ratio_velocity, a, b)."""
    measures = dict(zip(CONDITIONS_1DOF, values))
    measures["rank_I"] = values[4]
    measures["rank_II"] = values[5]
    conditions = [name for name in CONDITIONS_1DOF if measures[name] <= tol]
    truth = TYPE_NAMES[truth_code]
    if not applicable:
        sing = Singularity(truth, [], {"rank_I": measures["rank_I"], "rank_II": measures["rank_II"]}, None,
                           NOT_APPLICABLE_NOTE)
    else:
        paper = TYPE_NAMES[paper_code]
        sing = Singularity(truth, conditions, measures, paper,
                           _note(same_reference, undetermined, conditions, truth, paper))
    ratio, ratio_poles, ratio_velocity, a, b = (_f(x) for x in numbers)
    return SingleDofResult(input_joint, ratio, ratio_poles, ratio_velocity, a, b, poles, sing)


def analyze_single_dof(mech: Mechanism, axes: FloatArray | None = None, input_joint: str | None = None,
                       locked: Sequence[str] = (), tol: float = TOL) -> SingleDofResult:
    """Relation and singularity of a single-dof mechanism (or sub-mechanism) at one pose.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
    input_joint : str, optional
        Default: the mechanism's first input.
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
    >>> analyze_single_dof(load_mechanism("four-bar")).singularity.type
    'none'
    """
    check_arguments(mech, tol, input_joint, locked)
    axes = mech.axes if axes is None else check_poses(mech, axes)
    input_joint = input_joint or mech.inputs[0]
    if _compiled_available() and axes.shape == (len(mech.joints), 3) and input_joint in mech.joint_index:
        from .backends import single as single_pose

        tables = single_pose.single_dof_tables(mech, _sub_of(mech, input_joint, tuple(locked)))
        out = single_pose.run(tables, np.array(axes, dtype=float, order="C"), tol)[5]
        if not out[single_pose.FALLBACK]:  # NaN axes give NaN results and fall back too
            return _compiled_relation(tables, out, input_joint, tol)
    return single_dof_result(single_dof_kernel(mech, axes, input_joint, tuple(locked), tol), input_joint, tol)


def multi_dof_result(mech: Mechanism, k: Any, tol: float = TOL) -> MultiDofResult:
    """The result value of one pose from a :func:`multi_dof_kernel` output (batch shape ())."""
    plan = analysis_plan(mech)
    subs = tuple(SubMechanism(sp.input, sp.locked, single_dof_result(s, sp.input, tol))
                 for sp, s in zip(plan.subs, k.subs))
    return _multi_result(mech, subs, all(s.applicable for s in k.subs),
                         {name: float(v) for name, v in k.measures.items()},
                         {name: bool(v) for name, v in k.holds.items()},
                         (float(k.rank_I), float(k.rank_II), int(k.type), int(k.paper_type)))


def _multi_result(mech: Mechanism, subs: tuple[SubMechanism, ...], applicable_all: bool,
                  measures_all: Mapping[str, float], holds: Mapping[str, bool],
                  truths: tuple[float, float, int, int]) -> MultiDofResult:
    """The result value from the sub-mechanisms, statements 1a..3 and (rank_I, rank_II,
    type code, paper type code)."""
    n = len(mech.inputs)
    applicable = [name for name in STATEMENTS_NDOF if not (name == "1b" and n < 3) and not (name == "3" and n < 2)]
    measures = {name: measures_all[name] for name in applicable}
    measures["rank_I"], measures["rank_II"] = truths[0], truths[1]
    conditions = [name for name in STATEMENTS_NDOF if holds[name]]
    truth, paper = TYPE_NAMES[truths[2]], TYPE_NAMES[truths[3]]
    if not applicable_all:
        return MultiDofResult(subs, Singularity(truth, [], {m: measures[m] for m in ("rank_I", "rank_II")}, None,
                                                NOT_APPLICABLE_NDOF_NOTE))
    note: str | None = None
    if truth != paper:
        note = (f"statements 1-3 give type {paper}, the rank truth of the loop equations gives {truth}; "
                + ("conditions " + ", ".join(conditions) + " hold" if conditions else "no statement holds")
                + " (see the submechanisms' notes); the rank truth decides")
    return MultiDofResult(subs, Singularity(truth, conditions, measures, paper, note))


def analyze_multi_dof(mech: Mechanism, axes: FloatArray | None = None, tol: float = TOL) -> MultiDofResult:
    """Statements 1-3 of Section 6 and the rank truth of an n-dof mechanism at one pose.

    Returns
    -------
    MultiDofResult
    """
    check_arguments(mech, tol)
    axes = mech.axes if axes is None else check_poses(mech, axes)
    return multi_dof_result(mech, multi_dof_kernel(mech, axes, tol), tol)


# ---------------------------------------------------------------------- paths
@dataclass(frozen=True)
class PathAnalysis:
    """The analysis of every step of a traced path (:func:`spherikin.trace`).

    Attributes
    ----------
    path : PathResult
        The poses of the path.
    ratio : tuple of (float or None)
        Per step; None where not reached or undefined.
    type : tuple of (str or None)
        The singularity type per step ("none", "I", "II", "III"); None where not reached.
    error : tuple of (str or None)
        Why the analysis of a reached step failed; None where it did not.
    angles : PoseAngles or None
        The joint angles, ψ and transmission angles per step (arrays of shape (n, J) and
        (n,); NaN where not reached), :mod:`spherikin.kinematics.angles`.
    points : tuple of ndarray, shape (n, 3)
        The paths of the traced points (the `points` of :func:`analyze_path`), NaN where
        not reached.
    """

    path: PathResult
    ratio: tuple[float | None, ...]
    type: tuple[str | None, ...]
    error: tuple[str | None, ...]
    angles: PoseAngles | None = None
    points: tuple[FloatArray, ...] = ()


def analyze_path(mech: Mechanism, result: PathResult, tol: float = TOL,
                 progress: Any = None, points: Sequence[tuple[str, Any]] = ()) -> PathAnalysis:
    """Analyse every reached step of a path from :func:`spherikin.position.trace_path`.

    Parameters
    ----------
    mech : Mechanism
    result : PathResult
    tol : float
    progress : callable, optional
        Called as ``progress(done, total)`` after each step.
    points : sequence of (str, 3-vector)
        Points fixed to links to follow: (link, the point at the file's pose in frame
        coordinates); :func:`spherikin.kinematics.angles.point_paths`.

    Returns
    -------
    PathAnalysis

    Raises
    ------
    InputError
        For a bad point or a link whose rotation the pose does not fix.
    """
    check_arguments(mech, tol)
    with np.errstate(invalid="ignore"):
        paths = tuple(point_paths(mech, result.axes, link, np.asarray(p, dtype=float)) for link, p in points)
        angles = pose_angles(mech, result.axes)
    ratio: list[float | None] = []
    kind: list[str | None] = []
    error: list[str | None] = []
    for k in range(len(result)):
        r: float | None = None
        t: str | None = None
        e: str | None = None
        pose: PoseAnalysis
        if result.reached[k]:
            try:
                pose = analyze_pose(mech, result.axes[k], tol=tol)
            except SpherikinError as exc:
                e = str(exc)
            else:
                r, t = pose.ratio, pose.singularity.type
        ratio.append(r)
        kind.append(t)
        error.append(e)
        if progress is not None:
            progress(k + 1, len(result))
    return PathAnalysis(result, tuple(ratio), tuple(kind), tuple(error), angles, paths)
