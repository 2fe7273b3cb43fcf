"""Position analysis: assemble a pose for given inputs, track a branch, find every assembly mode.

A pose is reached from the file's pose by turning each input joint by a given angle
(radians) and solving the loop closure for the other joints, on the assembly branch
continuous with the file's pose. The loop equations, their Jacobian and the input dead
centres (type II poses) are described in :mod:`spherikin.position.chain`.

Modules
-------
results
    The typed results (:class:`PoseSolution`, :class:`PathResult`, :class:`BatchSolution`,
    :class:`AssemblyModes`, :class:`ClosedFormModes`, :class:`DeadCentre`), the error
    :class:`UnreachableInputError`, and the wording of failures (reason and cause).
chain
    The chain kinematics: link orientations from the tree joint angles, the loop
    residuals and their Jacobians (:class:`~spherikin.position.chain.Chain`, built once
    per mechanism by :func:`~spherikin.position.chain.chain_of`), input validation.
closed_form
    The loops closed one RRR dyad at a time: :func:`dyad_plan`, :func:`closed_form_modes`;
    the discriminants' slopes (complex step) for double roots.
branch
    Branch points of the loop equations: Newton on the bordered system.
continuation
    Scalar pseudo-arclength continuation along a straight input path, locating dead
    centres and branch points.
paths
    :func:`solve_pose`, :func:`solve_inputs`, :func:`trace_path`.
batch
    :func:`solve_inputs_batch`: exact reachability for one dyad, vectorised continuation.
modes
    :func:`find_assembly_modes`, :func:`assembly_modes`: closed form or multi-start search.

Imports run one way: results <- chain <- closed_form <- continuation <- paths <- batch,
modes.

Algorithms
----------
* :func:`solve_pose` / :func:`solve_inputs`: pseudo-arclength continuation of the
  one-dimensional solution curve over the straight input path from the file's pose to
  the target, with a tangent predictor and a Newton corrector; it stops at an input dead
  centre (located by Brent's method to about 1e-15 rad) and at a branch point (where the
  branch beyond is not determined; solved by the bordered system of :mod:`.branch`, to
  about 1e-15 rad), and never continues onto the other branch. A target at a branch point
  (within 1e-12 rad) or a dead centre (to rounding) is reached there, with its pose.
* :func:`solve_inputs_batch`: the same for arrays of targets, vectorised; for a single
  dyad reachability is decided exactly and the pose is the closed form.
* :func:`trace_path`: follows a sequence of inputs, each step continued from the last
  pose reached; unreachable steps are reported (:attr:`PathResult.reasons`, grouped by
  :attr:`PathResult.causes`), not fatal.
* :func:`closed_form_modes`: the closed form for every mechanism whose loops, with the
  inputs set, can be closed one spherical RRR dyad at a time (two unknown links between
  two known joints: the middle axis lies at fixed arcs from the two known axes, a
  circle-circle intersection with 0 or 2 solutions, :func:`circle_intersection`).
  Applicability is decided from the topology (:func:`dyad_plan`): it covers the
  four-bar, the slider-crank, the 5R, and multi-loop mechanisms such as the shaper and
  the Watt six-bars.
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
>>> import numpy as np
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

Steps stopped by the same dead centre share one cause:

>>> result = trace_path(mechanism_from_dict(data), {"D": np.radians([0.0, 10.0, 20.0, 30.0])})
>>> result.reached.tolist(), result.causes[2] == result.causes[3], result.causes[0]
([True, False, False, False], True, None)
"""

from .batch import solve_inputs_batch
from .closed_form import Dyad, DyadPlan, circle_intersection, closed_form_modes, dyad_plan
from .modes import assembly_modes, find_assembly_modes
from .paths import solve_inputs, solve_pose, trace_path
from .results import (
    AssemblyModes,
    BatchSolution,
    ClosedFormModes,
    DeadCentre,
    PathResult,
    PoseSolution,
    UnreachableInputError,
)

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
