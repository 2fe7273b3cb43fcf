"""The scalar solvers: one pose on the file's branch, and a path of inputs step by step.

:func:`solve_pose` and :func:`solve_inputs` continue along the straight input path from
the file's pose (every input 0) to the target (:mod:`.continuation`); :func:`trace_path`
follows a sequence of inputs, each step continued from the last pose reached, and
reports the unreachable steps (with the dead centre that stopped them) instead of
failing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..model import Mechanism
from .chain import as_dict, chain_of, input_values
from .continuation import DEFAULT_TOL, solve_from
from .results import DeadCentre, PathResult, PoseSolution, UnreachableInputError, beyond_message

FloatArray = NDArray[np.float64]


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
    vec, shape = input_values(mech, values)
    if shape != ():
        raise InputError(f"expected one value per input, got arrays of shape {shape}; use solve_inputs_batch",
                         "values")
    chain = chain_of(mech)
    return solve_from(mech, chain, np.zeros(chain.n_joints), np.zeros(chain.n_inputs), vec, None, tol)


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
    return UnreachableInputError(name, sol.values.get(name, 0.0), sol.reason, sol.values, sol.dead_centre,
                                 sol.cause)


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
    back is reached again, on the same branch. A step at a branch point (within
    :data:`~spherikin.tolerances.BRANCH_TOL`) or at a dead centre (to rounding) is
    reached, with the pose located there, and listed among the dead centres; the next
    step is continued from the pose before it.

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
    vec, shape = input_values(mech, path, "path")
    if len(shape) > 1:
        raise InputError(f"expected one-dimensional input paths, got shape {shape}", "path")
    vec = vec.reshape(-1, len(mech.inputs))
    n = vec.shape[0]
    chain = chain_of(mech)
    n_j = chain.n_joints
    axes = np.full((n, n_j, 3), np.nan)
    reached = np.zeros(n, dtype=bool)
    residual = np.full(n, np.nan)
    angles = np.full((n, n_j), np.nan)
    reasons: list[str] = []
    causes: list[str | None] = []
    dead: list[DeadCentre] = []
    dead_steps: list[int] = []
    q_anchor = np.zeros(n_j)
    v_anchor = np.zeros(chain.n_inputs)
    arrival: FloatArray | None = None
    blocked: tuple[FloatArray, float, DeadCentre] | None = None  # direction, distance, dead centre
    for k in range(n):
        target = vec[k]
        if blocked is not None:
            d = target - v_anchor
            dist = float(np.linalg.norm(d))
            if dist > blocked[1] and dist > 0 and np.allclose(d / dist, blocked[0], atol=1e-12, rtol=0):
                reason, cause = beyond_message(as_dict(mech, target), blocked[2], as_dict(mech, v_anchor), False)
                reasons.append(reason)
                causes.append(cause)
                if progress is not None:
                    progress(k + 1, n)
                continue
        sol = solve_from(mech, chain, q_anchor, v_anchor, target, arrival, tol)
        if sol.success:
            axes[k] = sol.axes
            reached[k] = True
            residual[k] = sol.residual
            angles[k] = sol.joint_angles
            reasons.append("")
            causes.append(None)
            dc = sol.dead_centre
            if dc is None:
                q_anchor = chain.tree_angles(sol.joint_angles)
                v_anchor = target.copy()
                arrival = sol.tangent
                blocked = None
            else:  # at a branch point: reached, but the path goes on from the pose before it
                if not any(_same_values(dc.values, other.values) for other in dead):
                    dead.append(dc)
                    dead_steps.append(k)
        else:
            reasons.append(sol.reason)
            causes.append(sol.cause)
            if sol.dead_centre is not None:
                dc = sol.dead_centre
                if not any(_same_values(dc.values, other.values) for other in dead):
                    dead.append(dc)
                    dead_steps.append(k)
                d = target - v_anchor
                dist = float(np.linalg.norm(d))
                dvec = np.array([dc.values[name] for name in mech.inputs]) - v_anchor
                if dist > 0:
                    blocked = (d / dist, float(np.linalg.norm(dvec)), dc)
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
        causes=tuple(causes),
    )


def _same_values(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return all(abs(a[k] - b[k]) <= 1e-9 for k in a)
