"""The poses of the interactive report and their analysis, by the sweeps' machinery.

The report moves the inputs over grids of poses on the file's assembly branch
(:class:`FrameSet`, built by :func:`report_frames`):

* one input: a path over the input's range (what ``spherikin sweep`` computes);
* two inputs: the grid of both, every pose of the input plane (``spherikin map``);
* three or more: one path per input, the other inputs held at the file's pose.

Poses come from :class:`spherikin.sweeps.Poser` where the closed form applies (the
branch of the sweeps and maps), otherwise from the position analysis's continuation
outwards from the file's pose (:func:`spherikin.position.trace_path`). Every pose is
analysed by the batched engine (:func:`spherikin.backends.analyze_poses`); the singular
poses a path crosses are located (:func:`spherikin.sweeps.locate_1d`) and become poses of
their own, and the singularity curves of the input plane are traced
(:func:`spherikin.sweeps.trace_curves`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import analyze_poses, measure_names
from ..backends.plan import analysis_plan
from ..errors import InputError
from ..model import Mechanism
from ..position import trace_path
from ..tolerances import TOL

FloatArray = NDArray[np.float64]
#: ``progress(stage, done, total)``; stages are "poses", "locate" and "curves".
Progress = Callable[[str, int, int], None]

#: Most poses of one path (each is a slider step of the page).
MAX_PATH_POSES = 2000
#: Most poses of the input plane solved where there is no closed form (each is solved by
#: continuation from the file's pose); the grid's step is widened to stay below it.
MAX_SOLVED_GRID = 4096
#: Poses of the input plane analysed together (the progress moves chunk by chunk).
GRID_CHUNK = 8192
#: Two turns closer than this (radians) are the same pose of a path.
SAME_TURN = 1e-9


@dataclass(frozen=True)
class FrameSet:
    """Poses of a mechanism over a grid of one or two moving inputs, and their analysis.

    Attributes
    ----------
    moving : tuple of str
        The inputs that move (one for a path, two for the input plane).
    values : tuple of ndarray
        Per moving input its samples, radians from the file's pose, increasing (a path's
        include its located singular poses).
    axes : ndarray, shape (*shape, J, 3)
        The poses; NaN where not assembled on the branch.
    variables : dict of str to ndarray, each of shape `shape`
        :func:`~spherikin.backends.analyze_poses` of every pose (``type``, ``ratio``,
        ``measure_<cond>``, ...).
    conditions : tuple of str
        The paper's conditions of the mechanism (8a..9b, or 1a, 1b, 2, 3).
    holds : ndarray of bool, shape (*shape, len(conditions))
        Which conditions hold at each pose, as ``spherikin analyze`` decides them.
    located : ndarray of bool, shape `shape`
        The poses that are located singular poses (a path's).
    singular : tuple
        The located :class:`~spherikin.sweeps.SingularPose` of a path.
    curves : tuple of (str, ndarray (m, 2))
        The traced type I and II curves of the input plane, radians.
    step : float
        The grid's spacing, radians.
    note : str
        Why something is missing (no closed form, a wider step), or empty.
    inputs_index : int
        A path's input, its position in ``mech.inputs``.
    """

    moving: tuple[str, ...]
    values: tuple[FloatArray, ...]
    axes: FloatArray
    variables: dict[str, NDArray[Any]]
    conditions: tuple[str, ...]
    holds: NDArray[np.bool_]
    located: NDArray[np.bool_]
    singular: tuple[Any, ...] = ()
    curves: tuple[tuple[str, FloatArray], ...] = ()
    step: float = 0.0
    note: str = ""
    inputs_index: int = 0

    @property
    def shape(self) -> tuple[int, ...]:
        """Poses along each moving input."""
        return tuple(self.axes.shape[:-2])

    @property
    def assembled(self) -> NDArray[np.bool_]:
        """Poses that assemble on the branch."""
        return np.asarray(self.variables["type"] >= 0)

    def home(self) -> tuple[int, ...]:
        """The index of the pose nearest the file's pose (every input 0)."""
        return tuple(int(np.argmin(np.abs(v))) for v in self.values)

    def marks(self) -> list[tuple[int, Any]]:
        """The located singular poses of a path that are poses of it: (index, SingularPose)."""
        out = []
        if len(self.shape) == 1:
            values = self.values[0]
            for s in self.singular:
                t = float(s.values[self.inputs_index])
                k = int(np.argmin(np.abs(values - t)))
                if abs(values[k] - t) < SAME_TURN and bool(self.assembled[k]):
                    out.append((k, s))
        return out

    def every(self, factor: int) -> FrameSet:
        """The set with every `factor`-th sample of each moving input, the file's pose kept.

        Only for grids without located poses (the input plane): its step grows by `factor`.
        """
        if factor == 1:
            return self
        keep = []
        for v, h in zip(self.values, self.home()):
            idx = np.arange(len(v))
            keep.append(idx[(idx - h) % factor == 0])
        sel = np.ix_(*keep)
        return replace(
            self,
            values=tuple(v[k] for v, k in zip(self.values, keep)),
            axes=self.axes[sel],
            variables={k: v[sel] for k, v in self.variables.items()},
            holds=self.holds[sel],
            located=self.located[sel],
            step=self.step * factor,
        )


# ---------------------------------------------------------------------- conditions
def condition_names(mech: Mechanism) -> tuple[str, ...]:
    """The paper's conditions of a mechanism: 8a..9b (1-dof), 1a, 1b, 2, 3 (n-dof), none
    for an output point (the pole method does not apply)."""
    return tuple(m for m in measure_names(mech) if not m.startswith("rank"))


def conditions_hold(mech: Mechanism, variables: dict[str, NDArray[Any]], tol: float = TOL) -> NDArray[np.bool_]:
    """Which of :func:`condition_names` hold, from the batched analysis's measures.

    The rule of ``spherikin analyze`` (:func:`spherikin.analysis.single_dof_result`,
    :func:`spherikin.analysis.multi_dof_result`): a 1-dof condition holds where its
    measure is at most `tol`; of an n-dof mechanism's statements, 1a, 2 and 3 likewise,
    and 1b only for three inputs or more, where no a_i or b_i is 0 and 3 does not hold.
    None holds where the pole relation does not apply, nor where not assembled.

    Returns
    -------
    ndarray of bool, shape (..., len(condition_names(mech)))
    """
    names = condition_names(mech)
    shape = np.shape(variables["type"])
    plan = analysis_plan(mech)
    if not names or not all(s.applicable for s in plan.subs):
        return np.zeros((*shape, len(names)), dtype=bool)
    with np.errstate(invalid="ignore"):
        m = {n: np.asarray(variables[f"measure_{n}"], dtype=float) for n in names}
        small = {n: m[n] <= tol for n in names}
        if len(mech.inputs) > 1:
            n_in = len(mech.inputs)
            small["3"] = small["3"] & (n_in >= 2)
            small["1b"] = small["1b"] & (n_in >= 3) & (m["1a"] > tol) & (m["2"] > tol) & ~small["3"]
    assembled = np.asarray(variables["type"]) >= 0
    return np.stack([small[n] & assembled for n in names], axis=-1)


# ---------------------------------------------------------------------- samples
def samples(span: tuple[float, float], step: float | None = None, count: int | None = None,
            ends: bool = True) -> FloatArray:
    """The samples of one input over `span` (radians).

    With `step`: the multiples of `step` from the file's pose (0) inside the span, and
    (`ends`) the span's two ends; with `count`: `count` evenly spaced values from start to
    stop, and (`ends`) the file's pose where inside.

    Returns
    -------
    ndarray
        Radians, increasing.

    Raises
    ------
    InputError
        ``argument`` "frames" for fewer than 2 or more than :data:`MAX_PATH_POSES`
        samples; "step" for a step that is not positive.
    """
    lo, hi = min(span), max(span)
    if count is not None:
        if not 2 <= count <= MAX_PATH_POSES:
            raise InputError(f"expected between 2 and {MAX_PATH_POSES}", "frames", value=count)
        out = np.linspace(lo, hi, count)
        if ends and lo <= 0.0 <= hi:
            out = np.append(out, 0.0)
    else:
        if step is None or not (math.isfinite(step) and step > 0):
            raise InputError("expected a positive number of degrees", "step", value=None if step is None
                             else math.degrees(step))
        first, last = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
        if last - first + 1 > MAX_PATH_POSES:
            raise InputError(f"{last - first + 1} poses along the range; at most {MAX_PATH_POSES}: a wider step",
                             "step", value=math.degrees(step))
        out = step * np.arange(first, last + 1, dtype=float)
        if ends:
            out = np.append(out, [lo, hi])
    out = np.sort(out)
    keep = np.concatenate([[True], np.diff(out) > SAME_TURN])
    return np.asarray(out[keep], dtype=float)


# ---------------------------------------------------------------------- paths
def _sweeps() -> Any:
    try:
        from .. import sweeps
    except ImportError as exc:  # pragma: no cover - without the sweep extra
        raise InputError(f"the report needs the sweep extra ({exc}): pip install 'spherikin[sweep]'") from None
    return sweeps


def _path_poses(mech: Mechanism, poser: Any, index: int, turns: FloatArray,
                progress: Progress | None) -> FloatArray:
    """Poses of one input's turns (the others at the file's pose) on the file's branch."""
    vec = np.zeros((len(turns), len(mech.inputs)))
    vec[:, index] = turns
    if poser.closed:
        axes = np.asarray(poser.poses(vec)[0], dtype=float)
        if progress is not None:
            progress("poses", 1, 1)
        return axes
    # continuation, outwards from the file's pose in both directions
    axes = np.full((len(turns), len(mech.joints), 3), np.nan)
    zero = int(np.argmin(np.abs(turns)))
    legs = (np.arange(zero, len(turns)), np.arange(zero, -1, -1))
    total = len(legs[0]) + len(legs[1])
    done = 0
    for leg in legs:
        def tick(d: int, _t: int, base: int = done) -> None:
            if progress is not None:
                progress("poses", base + d, total)

        result = trace_path(mech, {mech.inputs[index]: turns[leg]}, progress=tick)
        axes[leg] = np.where(result.reached[:, None, None], result.axes, np.nan)
        done += len(leg)
    return axes


def path_frames(mech: Mechanism, index: int, turns: FloatArray, *, tol: float = TOL, locate: bool = True,
                step: float | None = None, progress: Progress | None = None) -> FrameSet:
    """One input's path (the others at the file's pose): poses, analysis, singular poses.

    Parameters
    ----------
    mech : Mechanism
    index : int
        The moving input's position in ``mech.inputs``.
    turns : ndarray
        Its samples, radians from the file's pose, increasing.
    tol : float
        Tolerance of the singularity conditions.
    locate : bool
        Locate the singular poses crossed (each becomes a pose of the path).
    step : float, optional
        The samples' spacing (radians) as the page states it; by default the largest
        spacing of `turns`.
    progress : callable (stage, done, total), optional

    Returns
    -------
    FrameSet
    """
    sweeps = _sweeps()
    if step is None:
        step = float(np.max(np.diff(turns))) if len(turns) > 1 else 0.0
    poser = sweeps.Poser(mech)
    turns = np.asarray(turns, dtype=float)
    axes = _path_poses(mech, poser, index, turns, progress)
    with np.errstate(invalid="ignore", divide="ignore"):
        variables = analyze_poses(mech, axes, tol, signed=True)
    w, f2 = variables.pop("W"), variables.pop("f_II")
    found: list[Any] = []
    if locate:
        found = sweeps.locate_1d(mech, poser, np.zeros(len(mech.inputs)), index, turns, axes, tol, w, f2)
        if progress is not None:
            progress("locate", 1, 1)
    extra_turns, extra_axes = [], []
    for s in found:
        t = float(s.values[index])
        if not turns[0] - SAME_TURN <= t <= turns[-1] + SAME_TURN or np.any(np.abs(turns - t) < SAME_TURN):
            continue
        pose = poser.pose(np.asarray(s.values, dtype=float))
        if pose is None and poser.closed:  # a fold, just outside by rounding: the closed form clips it
            clipped = np.asarray(poser.poses(np.asarray(s.values, dtype=float))[0], dtype=float)
            pose = clipped if np.all(np.isfinite(clipped)) else None
        if pose is not None:
            extra_turns.append(t)
            extra_axes.append(np.asarray(pose, dtype=float))
    located = np.zeros(len(turns), dtype=bool)
    if extra_turns:
        with np.errstate(invalid="ignore", divide="ignore"):
            more = analyze_poses(mech, np.stack(extra_axes), tol)
        all_turns = np.concatenate([turns, extra_turns])
        order = np.argsort(all_turns, kind="stable")
        turns = all_turns[order]
        axes = np.concatenate([axes, np.stack(extra_axes)])[order]
        variables = {k: np.concatenate([v, more[k]])[order] for k, v in variables.items() if k in more}
        located = np.concatenate([located, np.ones(len(extra_turns), dtype=bool)])[order]
    note = "" if poser.closed else "poses reached by continuation from the file's pose"
    return FrameSet((mech.inputs[index],), (turns,), axes, variables, condition_names(mech),
                    conditions_hold(mech, variables, tol), located, tuple(found), (), step, note, index)


# ---------------------------------------------------------------------- the input plane
def plane_frames(mech: Mechanism, inputs: tuple[int, int], span: tuple[float, float], step: float, *,
                 tol: float = TOL, curves: bool = True, progress: Progress | None = None) -> FrameSet:
    """Two inputs over a square grid (the others at the file's pose): poses, analysis, curves.

    Parameters
    ----------
    inputs : (int, int)
        Positions of the two moving inputs in ``mech.inputs``.
    span : (float, float)
        Range of both, radians from the file's pose.
    step : float
        The grid's spacing, radians; the grid holds the multiples of `step` from the
        file's pose. Without a closed form it is widened so that the grid has at most
        :data:`MAX_SOLVED_GRID` poses (said in ``note``).
    curves : bool
        Trace the type I and II curves.

    Returns
    -------
    FrameSet
    """
    sweeps = _sweeps()
    poser = sweeps.Poser(mech)
    note = ""
    grid = samples(span, step, ends=False)
    if not poser.closed and len(grid) ** 2 > MAX_SOLVED_GRID:
        wider = step * math.ceil(len(grid) / math.isqrt(MAX_SOLVED_GRID))
        note = (f"no closed form: the {len(grid) ** 2} poses of a {math.degrees(step):g}° grid would each be solved "
                f"by continuation; the grid's step is {math.degrees(wider):g}°")
        step = wider
        grid = samples(span, step, ends=False)
    deg = np.degrees(grid)
    names = tuple(mech.inputs[i] for i in inputs)
    spec = sweeps.SweepSpec(axes=tuple(sweeps.Axis(n, float(deg[0]), float(deg[-1]), math.degrees(step))
                                       for n in names), tol=tol)
    n = len(grid)
    rows = max(1, GRID_CHUNK // n)
    chunks = [slice(a, min(a + rows, n)) for a in range(0, n, rows)]
    axes = np.empty((n, n, len(mech.joints), 3))
    variables: dict[str, NDArray[Any]] = {}
    w = np.empty((n, n, 3, len(mech.inputs)))
    f2 = np.empty((n, n))
    for k, rs in enumerate(chunks):
        part, ax = sweeps.compute_chunk(mech, spec, poser, rs)
        axes[rs] = ax
        w[rs], f2[rs] = part.pop("W"), part.pop("f_II")
        for name, value in part.items():
            if name not in variables:
                variables[name] = np.empty((n, n), dtype=value.dtype)
            variables[name][rs] = value
        if progress is not None:
            progress("poses", k + 1, len(chunks))
    traced: list[tuple[str, FloatArray]] = []
    if curves:
        traced = sweeps.trace_curves(mech, poser, spec, axes, tol, 0.02,
                                     None if progress is None else (lambda d, t: progress("curves", d, t)), w, f2)
    variables.pop("branch", None)
    return FrameSet(names, (grid, grid), axes, variables, condition_names(mech), conditions_hold(mech, variables, tol),
                    np.zeros((n, n), dtype=bool), (), tuple((str(k), np.asarray(c, dtype=float)) for k, c in traced),
                    step, note)


# ---------------------------------------------------------------------- the report's sets
def report_frames(mech: Mechanism, span: tuple[float, float] = (-math.pi, math.pi), step: float | None = None,
                  count: int | None = None, *, tol: float = TOL, locate: bool = True,
                  extra: Sequence[float] = (), progress: Progress | None = None) -> list[FrameSet]:
    """The report's poses: one path (1 input), the input plane (2), a path per input (3+).

    Parameters
    ----------
    mech : Mechanism
    span : (float, float)
        Range of each moving input, radians from the file's pose.
    step : float, optional
        Spacing of the samples, radians (default 1 degree).
    count : int, optional
        Instead of `step`: this many evenly spaced samples of each input.
    tol : float
    locate : bool
        Locate the singular poses of paths and trace the curves of the input plane.
    extra : sequence of float
        Further turns of the first input (radians) for its path, e.g. the located poses
        of a given dataset.
    progress : callable (stage, done, total), optional

    Returns
    -------
    list of FrameSet
    """
    if count is None and step is None:
        step = math.radians(1.0)
    n_in = len(mech.inputs)
    if n_in == 2:
        if count is not None:
            samples(span, count=count)  # checks count
            step = (max(span) - min(span)) / (count - 1)
        assert step is not None
        return [plane_frames(mech, (0, 1), span, step, tol=tol, curves=locate, progress=progress)]
    sets = []
    for i in range(n_in):
        turns = samples(span, step, count)
        if i == 0 and extra:
            lo, hi = turns[0], turns[-1]
            turns = np.unique(np.concatenate([turns, [t for t in extra if lo <= t <= hi]]))
        spacing = step if count is None else (max(span) - min(span)) / (count - 1)
        sets.append(path_frames(mech, i, turns, tol=tol, locate=locate, step=spacing, progress=progress))
    return sets


def singular_turns(ds: Any, mech: Mechanism) -> list[float]:
    """Located singular poses of a dataset's sweep of the first input, as turns (radians).

    Only where every other input of the located pose is 0 (held at the file's pose).
    """
    name = mech.inputs[0]
    if ds is None or "singular" not in ds.dims or f"singular_{name}" not in ds:
        return []
    out = []
    for k in range(ds.sizes["singular"]):
        others = [float(ds[f"singular_{n}"].values[k]) for n in mech.inputs[1:] if f"singular_{n}" in ds]
        if all(abs(v) < 1e-9 for v in others):
            out.append(math.radians(float(ds[f"singular_{name}"].values[k])))
    return out


__all__ = ["FrameSet", "condition_names", "conditions_hold", "path_frames", "plane_frames", "report_frames",
           "samples", "singular_turns"]
