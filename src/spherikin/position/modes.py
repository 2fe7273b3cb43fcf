"""Every assembly mode for given inputs: the closed form, or a multi-start numeric search.

:func:`find_assembly_modes` uses the closed form where it applies
(:func:`~spherikin.position.dyad_plan`, exact), otherwise rounds of random starts over
the free tree angles, each through Levenberg-Marquardt on the full closure residual and
a Gauss-Newton polish, modes de-duplicated by their joint axes; rounds continue until
three rounds in a row find nothing new. :func:`mode_mechanism` makes one mode the pose
of a mechanism (to write it as a file).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..model import Mechanism
from .chain import Chain, as_dict, chain_of, closure_of_axes, input_values, solve_stack
from .closed_form import closed_form_all, dyad_plan
from .continuation import DEFAULT_TOL
from .paths import solve_pose
from .results import AssemblyModes

FloatArray = NDArray[np.float64]

#: Two poses are the same assembly mode when no joint axis differs by more than this.
MODE_ATOL = 1e-7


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
    mech: Mechanism, chain: Chain, vec: FloatArray, tol: float, seed: int | None,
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


def _levenberg_marquardt(chain: Chain, q: FloatArray, iterations: int = 120) -> FloatArray:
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
        delta = -solve_stack(a, g)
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


def _gauss_newton(chain: Chain, q: FloatArray, iterations: int = 8) -> FloatArray:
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
    3-RRR (see the module docstring of :mod:`spherikin.position`).

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> len(find_assembly_modes(load_mechanism("four-bar"), {"A": 0.3}))
    2
    """
    vec, shape = input_values(mech, values)
    if shape != ():
        raise InputError(f"expected one value per input, got arrays of shape {shape}", "values")
    chain = chain_of(mech)
    plan = dyad_plan(mech)
    if method == "closed form" and plan is None:
        raise InputError("the closed form does not apply: the loops cannot be closed one RRR dyad at a time",
                         "method", value=method)
    if method not in ("auto", "closed form", "numeric"):
        raise InputError("expected 'auto', 'closed form' or 'numeric'", "method", value=method)
    starts = 0
    if plan is not None and method != "numeric":
        axes, valid, _ = closed_form_all(mech, plan, vec)
        axes = axes[valid]
        axes = axes[_distinct(axes)]
        label = "closed form"
    else:
        axes, starts = _multistart(mech, chain, vec, tol, seed)
        label = "multi-start"
    axes = _sorted_from_file(mech, axes)
    residual = np.array([closure_of_axes(mech, a) for a in axes])
    branch, why = None, ""
    if mark_branch and len(axes):
        sol = solve_pose(mech, as_dict(mech, vec), tol=tol)
        if sol.success:
            dist = np.max(np.linalg.norm(axes - sol.axes, axis=-1), axis=-1)
            k = int(np.argmin(dist))
            if dist[k] <= 1e-6:
                branch = k
            else:
                why = "the pose continued from the file's pose is not among the modes found"
        else:
            why = sol.reason
    return AssemblyModes(axes, residual, label, as_dict(mech, vec), branch, starts, why)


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


def mode_mechanism(mech: Mechanism, modes: AssemblyModes, index: int) -> Mechanism:
    """The mechanism at one of its assembly modes: that mode becomes its pose.

    Parameters
    ----------
    mech : Mechanism
        The mechanism the modes were found for.
    modes : AssemblyModes
        From :func:`find_assembly_modes`.
    index : int
        Which mode, 0-based as in ``modes.axes`` (``modes.branch`` counts the same way).

    Returns
    -------
    Mechanism
        The same links, joints, inputs and output, its joint axes those of the mode;
        :func:`spherikin.spec.mechanism_as_dict` of it is the mode's mechanism file.

    Raises
    ------
    InputError
        If `index` is not a mode's index.

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> mech = load_mechanism("four-bar")
    >>> modes = find_assembly_modes(mech, {"A": 0.3})
    >>> bool(np.allclose(mode_mechanism(mech, modes, 1).axes, modes.axes[1], rtol=0, atol=1e-15))
    True
    """
    count = len(modes)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < count:
        raise InputError(f"expected a mode from 0 to {count - 1}" if count else "there is no assembly mode",
                         "index", value=index)
    if modes.axes.shape[1:] != mech.axes.shape:
        raise InputError(f"the modes have {modes.axes.shape[1]} joint axes, the mechanism {len(mech.joints)} joints",
                         "modes")
    return mech.with_axes(modes.axes[int(index)])
