"""Optimisation of a family's dimensions: differential evolution, each generation's
designs evaluated on dask.distributed.

The designs are those of :mod:`spherikin.design_dims` (a family, the dimensions varied
within bounds, the others held), each evaluated by :func:`spherikin.design_dims.evaluate`.
The objective is maximised:

- ``widest_free_ii``: the widest type-II-free interval of the swept range (degrees; the
  smallest over the inputs where there are several; 360 for a full turn);
- ``widest_free``: the widest singularity-free interval (likewise);
- ``min_transmission``: the smallest distance of the output link's transmission angles
  from a dead centre over the swept range (degrees, 90 best);
- ``conditioning``: 1 / the condition number of the output Jacobian at the design's file
  pose (1 isotropic: the Agile Eye at home); with no constraint no input is swept;
- ``free_tilt``, ``gci`` (wrists only: three inputs, a link's rotation the output): the
  largest singularity-free tilt about home (degrees) and the global conditioning index of
  the file's working mode, on the coarse workspace grid ``wrist_grid``
  (:func:`spherikin.design_range.wrist_measures`); with no constraint no input is swept.
  Both are of the torsion-0 slice about home: a dimension that moves only the home pose (a
  3-RRR's twist with equal cones and 90-degree arcs turns the Agile Eye about its platform
  axis) chooses the slice, and the GCI's optimum need not be the isotropic home.

A constraint ``full_turn`` asks every input to turn 360 degrees with no type II pose.

The widest intervals cannot exceed the swept range: every design whose inputs all turn
through the whole range has the same ``widest_free_ii`` (360 for a full turn), and under
``full_turn`` every feasible design does. Such a design's ties are broken by its
``min_transmission`` (:func:`tie_break`: degrees, 0 to 90, the distance of the output
link's transmission angles from a dead centre over the sweep; for a four-bar the angle at
C between coupler and rocker, 0 or 180 exactly at a type II pose, so its margin from one):
it scores the range *plus* that margin. The order is lexicographic, not a weighting: a
design that reaches the range beats every one that does not, and among those the larger
margin wins.

:func:`scipy.optimize.differential_evolution` minimises ``-(objective + tie_break)`` for
a feasible design (the tie break 0 where it does not apply); an infeasible one scores
``INFEASIBLE - objective`` and one that does not assemble ``INVALID`` (both above every
feasible score), so that the search keeps to designs that assemble and meet the
constraints. It runs vectorised (``updating =
"deferred"``, no polishing): each generation is one batch of designs, cut into chunks that
are tasks of a dask.distributed cluster (``scheduler``: an address, a Client, None for a
LocalCluster, ``"inline"`` for this process). With a fixed ``seed`` the result does not
depend on where the designs are evaluated.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import design_dims as dd
from . import designs
from .design_range import is_wrist
from .design_range import wrist_grid as wrist_grid_of
from .errors import InputError
from .sweeps import runner
from .tolerances import TOL

OBJECTIVES = ("widest_free_ii", "widest_free", "min_transmission", "conditioning", "free_tilt", "gci")
#: The objectives that need a wrist's workspace measures.
WRIST_OBJECTIVES = ("free_tilt", "gci")
CONSTRAINTS = ("full_turn",)
#: The scores of an infeasible design (minus its objective) and of one that does not assemble.
INFEASIBLE = 1000.0
INVALID = 10000.0


@dataclass(frozen=True)
class Problem:
    """An optimisation over a family's dimensions.

    Attributes
    ----------
    spec : FamilySpec
        The family, the varied dimensions (each Axis from its lower to its upper bound),
        the held ones, the swept inputs, the tolerance.
    objective : str
        One of :data:`OBJECTIVES`.
    constraints : tuple of str
        Of :data:`CONSTRAINTS`.
    """

    spec: dd.FamilySpec
    objective: str
    constraints: tuple[str, ...] = ()

    @property
    def family(self) -> str:
        return self.spec.family

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.spec.dims)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(a.start, a.stop) for a in self.spec.dims]


def problem(family: str, dims: Sequence[str] | Mapping[str, Sequence[float]], fixed: Sequence[str] | None = None,
            objective: str = "widest_free_ii", constraints: Sequence[str] = (),
            inputs: Mapping[str, tuple[float, float, float]] | None = None, tol: float = TOL,
            wrist_grid: Sequence[float] | str | None = None) -> Problem:
    """A :class:`Problem` from texts (``NAME=LO:HI``, ``NAME=DEG``) or a mapping name -> (lo, hi).

    `wrist_grid` (``STOP:STEP:AZSTEP`` or a triple, degrees; default
    :data:`spherikin.design_range.WRIST_GRID`) is the workspace grid of the objectives
    ``free_tilt`` and ``gci``.

    Raises
    ------
    InputError
        Arguments ``"dim"``, ``"set"``, ``"objective"``, ``"constraint"``, ``"inputs"``,
        ``"wrist_grid"`` (also given with another objective); ``"objective"`` for
        ``free_tilt`` or ``gci`` of a family that is not a wrist.
    """
    if objective not in OBJECTIVES:
        raise InputError(f"expected one of {', '.join(OBJECTIVES)}", "objective", value=objective)
    for c in constraints:
        if c not in CONSTRAINTS:
            raise InputError(f"expected one of {', '.join(CONSTRAINTS)}", "constraint", value=c)
    texts = [f"{k}={v[0]}:{v[1]}" for k, v in dims.items()] if isinstance(dims, Mapping) else list(dims)
    fam = dd.family_name(family)
    if fam is None:
        raise InputError(f"unknown family {family!r}; families are {', '.join(dd.FUNCTIONS)}", "family")
    bounds = [dd.parse_dim(fam, t, bounds=True) for t in texts]
    # a grid of the two ends of each bound: family_spec checks the names and finds a mechanism
    grid = [f"{n}={lo}:{hi}:{hi - lo}" for n, lo, hi in bounds]  # type: ignore[misc]
    if wrist_grid is not None and objective not in WRIST_OBJECTIVES:
        raise InputError(f"a wrist grid is that of the objectives {' and '.join(WRIST_OBJECTIVES)}, not of "
                         f"{objective}", "wrist_grid", value=wrist_grid)
    wrist = wrist_grid_of(wrist_grid) if objective in WRIST_OBJECTIVES else None
    spec, mech = dd.family_spec(fam, grid, fixed, inputs, tol)
    if wrist is not None:
        if not is_wrist(mech):
            raise InputError(f"{objective} is a wrist's objective; the {fam} family is not a wrist (three inputs "
                             "and a link's rotation as the output)", "objective", value=objective)
        spec = dd.FamilySpec(spec.family, spec.dims, spec.fixed, spec.inputs, spec.tol, spec.certify, wrist)
    if objective in ("conditioning", *WRIST_OBJECTIVES) and not constraints and not inputs:  # nothing needs a sweep
        spec = dd.FamilySpec(spec.family, spec.dims, spec.fixed, (), spec.tol, None, spec.wrist)
    return Problem(spec, objective, tuple(dict.fromkeys(constraints)))


def objective_value(prob: Problem, row: Mapping[str, Any]) -> tuple[float, bool]:
    """The objective of one evaluated design (NaN where not valid) and whether it is feasible."""
    if not row["valid"]:
        return math.nan, False
    names = [a.name for a in prob.spec.inputs]
    if prob.objective == "min_transmission":
        v = float(row["min_transmission"])
    elif prob.objective == "conditioning":
        v = float(row["inverse_condition"])
    elif prob.objective in WRIST_OBJECTIVES:
        v = float(row.get(prob.objective, math.nan))
    else:
        v = min(float(row[f"{prob.objective}_{n}"]) for n in names)
    feasible = all(row[f"full_turn_{n}"] for n in names) if "full_turn" in prob.constraints else True
    return v, feasible


def tie_break(prob: Problem, row: Mapping[str, Any]) -> float:
    """The tie break of a widest-interval objective (module docstring): the design's
    ``min_transmission`` (0 where it has none) where its objective is the largest it can
    be (every swept range whole), NaN where it does not apply."""
    v, _ = objective_value(prob, row)
    if prob.objective not in ("widest_free_ii", "widest_free") or math.isnan(v) or not prob.spec.inputs:
        return math.nan
    top = min(a.stop - a.start for a in prob.spec.inputs)
    if v < top - dd.FULL_TURN_TOL:
        return math.nan
    m = float(row.get("min_transmission", math.nan))
    return 0.0 if math.isnan(m) else m


def score(prob: Problem, row: Mapping[str, Any]) -> float:
    """What differential evolution minimises (module docstring)."""
    v, feasible = objective_value(prob, row)
    if not row["valid"]:
        return INVALID
    v = 0.0 if math.isnan(v) else v
    if not feasible:
        return INFEASIBLE - v
    t = tie_break(prob, row)
    return -(v + (0.0 if math.isnan(t) else t))


@dataclass
class Result:
    """The optimum and every design evaluated, in order of evaluation."""

    problem: Problem
    points: list[tuple[float, ...]] = field(default_factory=list)
    rows: list[dict[str, Any]] = field(default_factory=list)
    scores: list[float] = field(default_factory=list)
    generation: list[int] = field(default_factory=list)
    generations: int = 0
    message: str = ""
    #: The best design's certified ranges (:func:`certify_best`) per input, or None.
    certified: dict[str, dict[str, Any]] | None = None

    @property
    def best_index(self) -> int:
        return int(np.argmin(self.scores))

    @property
    def best(self) -> dict[str, float]:
        return dict(zip(self.problem.names, self.points[self.best_index]))

    def summary(self) -> dict[str, Any]:
        """``best`` (dimension -> degrees), ``objective`` (null where no design assembled),
        ``tie_break`` (null where it does not apply), ``feasible``, ``grashof_class``, ``pose``
        (the file pose's input angles), ``evaluations``, ``generations``, ``message``, and
        ``certified`` where the best design was certified."""
        row = self.rows[self.best_index]
        v, feasible = objective_value(self.problem, row)
        t = tie_break(self.problem, row)
        out = {"family": self.problem.family, "objective_name": self.problem.objective,
                "constraints": list(self.problem.constraints), "best": self.best,
                "objective": None if math.isnan(v) else v, "tie_break": None if math.isnan(t) else t,
                "feasible": bool(feasible and row["valid"]),
                "valid": bool(row["valid"]), "grashof_class": row.get("grashof_class", ""),
                "pose": row.get("pose", {}), "evaluations": len(self.points), "generations": max(0, self.generations - 1),
                "message": self.message}
        if self.certified is not None:
            out["certified"] = self.certified
        return out


def _evaluator(prob: Problem, scheduler: Any, chunk: int) -> tuple[Callable[[list[list[float]]], list[dict[str, Any]]],
                                                                    Callable[[], None]]:
    text = prob.spec.as_json()
    if scheduler == "inline":
        return (lambda pts: dd.evaluate_points(text, pts)), (lambda: None)
    client, close = runner.dask_client(scheduler)

    def run(pts: list[list[float]]) -> list[dict[str, Any]]:
        parts = [pts[s:s + chunk] for s in range(0, len(pts), chunk)]
        futures = client.map(dd.evaluate_points, [text] * len(parts), parts, pure=False)
        return [r for rows in client.gather(futures) for r in rows]

    return run, close


def optimize(prob: Problem, *, seed: int = 0, maxiter: int = 30, popsize: int = 8, scheduler: Any = None,
             chunk: int = 4, progress: Callable[[int, float], None] | None = None,
             certify: float | None = None) -> Result:
    """Maximise `prob`'s objective by differential evolution.

    Parameters
    ----------
    seed : int
        The optimiser's seed: the same seed gives the same designs and result.
    maxiter, popsize : int
        Generations and the population per dimension (scipy's meaning).
    scheduler : str, distributed.Client, None or "inline"
        Where each generation's designs are evaluated (module docstring).
    chunk : int
        Designs per task.
    progress : callable (generation, best objective), optional
        Called after each generation (0: the initial population) with the objective of the
        best feasible design so far (NaN where none is feasible).
    certify : float, optional
        Certify the best design's ranges at the end (:func:`certify_best`, boxes down to
        this width, degrees): ``Result.certified``.

    Returns
    -------
    Result

    Raises
    ------
    InputError
        Bad `maxiter` or `popsize`; with `certify`, a family without a closed form
        (argument ``"certify"``) or no input swept.
    """
    from scipy.optimize import differential_evolution

    if maxiter < 1 or popsize < 1:
        raise InputError("expected maxiter and popsize of at least 1", "maxiter", value=(maxiter, popsize))
    if certify is not None:
        if not prob.spec.inputs:
            raise InputError("nothing to certify: the objective sweeps no input; give --input", "certify")
        certify = designs.check_certify(dd.probe(prob.spec), certify)
    run, close = _evaluator(prob, scheduler, max(1, chunk))
    result = Result(prob)

    def f(x: np.ndarray) -> np.ndarray:
        pts = [[float(v) for v in col] for col in np.atleast_2d(x.T)]
        rows = run(pts)
        gen = result.generations
        out = np.array([score(prob, r) for r in rows])
        result.points.extend(tuple(p) for p in pts)
        result.rows.extend(rows)
        result.scores.extend(float(s) for s in out)
        result.generation.extend([gen] * len(pts))
        result.generations += 1
        if progress is not None:
            k = result.best_index
            progress(result.generations, objective_value(prob, result.rows[k])[0] if result.scores[k] <= 0 else math.nan)
        return out

    try:
        de = differential_evolution(f, prob.bounds, rng=seed, maxiter=maxiter, popsize=popsize, polish=False,
                                    vectorized=True, updating="deferred", tol=0.0, atol=0.0)
    finally:
        close()
    result.message = str(de.message)
    if certify is not None:
        result.certified = certify_best(prob, result, certify)
    return result


def certify_best(prob: Problem, result: Result, min_width: float) -> dict[str, dict[str, Any]] | None:
    """The best design's inputs, each range certified (:func:`spherikin.designs.certified_widest`):
    input -> ``certified_widest_free_ii``, ``certified_full_turn``; None where it does not
    assemble."""
    row = result.rows[result.best_index]
    if not row["valid"]:
        return None
    mech, _ = dd.build(prob.family, {**prob.spec.fixed, **result.best, **row["pose"]})
    return {a.name: designs.certified_widest(mech, a, min_width) for a in prob.spec.inputs}


def best_file(prob: Problem, result: Result, suffix: str = ".yaml") -> str:
    """The mechanism file of the best design (the family's layout, :func:`spherikin.families.dump_text`).

    Raises
    ------
    InputError
        Where no design evaluated assembles.
    """
    from .families import dump_text

    row = result.rows[result.best_index]
    if not row["valid"]:
        raise InputError("no design in the bounds assembles; widen the bounds or change --set", "dim")
    data = dd.family_data(prob.family, {**prob.spec.fixed, **result.best, **row["pose"]})
    return dump_text(data, suffix)


def history_dataset(prob: Problem, result: Result) -> Any:
    """Every design evaluated (docs/json.md, the optimize history) as an xarray Dataset."""
    import xarray as xr

    n = len(result.points)
    inputs = [a.name for a in prob.spec.inputs]
    pts = np.array(result.points, float).reshape(n, len(prob.names))
    data: dict[str, Any] = {
        name: ("evaluation", pts[:, k], {"units": "deg", "long_name": f"the family's {name}"})
        for k, name in enumerate(prob.names)}
    obj, feas = zip(*(objective_value(prob, r) for r in result.rows)) if n else ((), ())
    data["objective"] = ("evaluation", np.array(obj, float), {"long_name": f"{prob.objective} (NaN: not valid)"})
    data["tie_break"] = ("evaluation", np.array([tie_break(prob, r) for r in result.rows], float), {
        "units": "deg", "long_name": "min_transmission where the objective is the whole swept range (NaN: not applied)"})
    data["score"] = ("evaluation", np.array(result.scores, float), {"long_name": "what the optimiser minimised"})
    data["feasible"] = ("evaluation", np.array(feas, bool))
    data["valid"] = ("evaluation", np.array([r["valid"] for r in result.rows], bool))
    data["generation"] = ("evaluation", np.array(result.generation, np.int32))
    data["grashof_class"] = ("evaluation", np.array([r.get("grashof_class", "") for r in result.rows], dtype="<U14"))
    for f in ("widest_free_ii", "widest_free"):
        data[f] = (("evaluation", "input"), np.array(
            [[r.get(f"{f}_{x}", math.nan) for x in inputs] for r in result.rows], float).reshape(n, len(inputs)),
            {"units": "deg"})
    data["full_turn"] = (("evaluation", "input"), np.array(
        [[bool(r.get(f"full_turn_{x}", False)) for x in inputs] for r in result.rows], bool).reshape(n, len(inputs)))
    data["min_transmission"] = ("evaluation", np.array([r.get("min_transmission", math.nan) for r in result.rows],
                                                       float), {"units": "deg"})
    data["inverse_condition"] = ("evaluation", np.array([r.get("inverse_condition", math.nan) for r in result.rows],
                                                        float))
    if prob.spec.wrist is not None:
        data["free_tilt"] = ("evaluation", np.array([r.get("free_tilt", math.nan) for r in result.rows], float),
                             {"units": "deg"})
        data["free_tilt_lower_bound"] = ("evaluation", np.array(
            [bool(r.get("free_tilt_lower_bound", False)) for r in result.rows], bool))
        data["gci"] = ("evaluation", np.array([r.get("gci", math.nan) for r in result.rows], float))
    ds = xr.Dataset(data, coords={"evaluation": np.arange(n), "input": np.array(inputs, dtype=str)})
    ds.attrs.update({"title": f"spherikin optimize of the {prob.family} family", "kind": "optimize",
                     "family": prob.family, "objective": prob.objective, "constraints": ",".join(prob.constraints),
                     "parameters": ",".join(prob.names), "spec": prob.spec.as_json(),
                     "best": json.dumps(result.summary(), sort_keys=True)})
    if prob.spec.wrist is not None:
        ds.attrs["wrist_grid"] = ":".join(f"{v:g}" for v in prob.spec.wrist)
    return ds


__all__ = ["CONSTRAINTS", "OBJECTIVES", "WRIST_OBJECTIVES", "Problem", "Result", "best_file", "certify_best", "history_dataset",
           "objective_value", "optimize", "problem", "score", "tie_break"]
