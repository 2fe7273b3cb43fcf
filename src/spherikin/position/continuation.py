"""Scalar pseudo-arclength continuation along a straight input path.

The engine of :func:`~spherikin.position.solve_pose`, :func:`~spherikin.position.trace_path`
and the scalar fallback of :func:`~spherikin.position.solve_inputs_batch`: the
one-dimensional solution curve of the loop equations (:mod:`.chain`) over the straight
input path from a solved pose to the target (unknowns: the free tree angles and the path
length lambda, in radians) is followed with a tangent predictor and a Newton corrector.

A step is halved where the corrector fails, where the tangent turns by more than 25
degrees or where a joint axis would move by more than 5 degrees. An input dead centre is
where lambda(s) turns back along the arc length s: the sign change of the lambda
component of the tangent is located by Brent's method (to about 1e-15 rad), the path
stops there and says so; it never continues onto the other branch. A *branch point*
(det dF/dq_free changes sign while lambda goes on: two solution curves cross, e.g. where
two axes of a dyad coincide, or the Agile Eye's self-motion sheet) also stops the path,
because the branch beyond it is not determined; it is bracketed by guarded bisection and
quadratic interpolation (to about 1e-9 rad: the curve's points next to it are only
determined to about eps / distance), then solved from its structure, the bordered system
of :mod:`.branch` (to about 1e-15 rad), which also gives its pose to full precision. A
target within :data:`~spherikin.tolerances.BRANCH_TOL` of a located branch point, or
within rounding (:data:`~spherikin.tolerances.FOLD_TOL`) of a located dead centre, is
*at* it: reached, with the pose located there (``method`` says so and ``dead_centre``
names it); only targets farther on are beyond it. Elsewhere, where the
closed form applies (:func:`~spherikin.position.dyad_plan`), the pose reached is taken
from it, on the branch the continuation found (at a dead centre or branch point its
square root of a vanishing discriminant would move the pose by about 1e-8 rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..tolerances import BRANCH_TOL, FOLD_TOL
from .branch import solve_branch_point
from .chain import Chain, as_dict, closure_of_axes
from .closed_form import closed_form_all, dyad_plan
from .results import DeadCentre, PoseSolution, beyond_message, describe_values

FloatArray = NDArray[np.float64]

#: Default closure tolerance: the largest |R_a a_k - R_b a_k| over the chords (dimensionless).
DEFAULT_TOL = 1e-12
#: Largest motion of any joint axis in one continuation step (radians).
MAX_AXIS_STEP = math.radians(5.0)
#: Largest turn of the curve's tangent in one continuation step (radians).
MAX_TANGENT_TURN = math.radians(25.0)
#: First, largest and smallest continuation step along the arc length (radians).
FIRST_STEP = 0.05
MAX_STEP = 0.25
MIN_STEP = 1e-11
#: Continuation steps after which a path is abandoned.
MAX_STEPS = 200_000
#: |lambda component of the unit tangent| below which a start point counts as a dead centre.
FOLD_START_TOL = 1e-9

#: Smallest singular value of dF/dq_free (relative) below which the pose at a target is
#: checked for a branch point there (:func:`_branch_at_target`).
NEAR_BRANCH = 1e-8

#: Newton corrector: residual to reach, iterations allowed.
CORRECTOR_TOL = 1e-13
CORRECTOR_ITERATIONS = 12
#: Chord |u_new - u| of the largest axis motion in one step.
AXIS_STEP_CHORD = 2.0 * math.sin(MAX_AXIS_STEP / 2.0)


@dataclass
class _Segment:
    """The straight input path v0 + lam * d (|d| = 1, 0 <= lam <= length) of one solve."""

    chain: Chain
    v0: FloatArray
    direction: FloatArray
    length: float
    iterations: int = 0

    def q_of(self, x: FloatArray) -> FloatArray:
        q = np.zeros(self.chain.n_joints)
        q[self.chain.free] = x[:-1]
        q[self.chain.inputs] = self.v0 + x[-1] * self.direction
        return q

    def values_of(self, x: FloatArray) -> FloatArray:
        return self.v0 + x[-1] * self.direction

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """F (n,), its Jacobian over (free angles, lam) (n, n + 1), and the axes (J, 3)."""
        c = self.chain
        rot = c.rotations(self.q_of(x))
        u = c.axes(rot)
        f, jac = c.square(rot, u)
        jg = np.concatenate([jac[:, c.free], (jac[:, c.inputs] @ self.direction)[:, None]], axis=1)
        return f, jg, u

    def tangent(self, jg: FloatArray, ref: FloatArray) -> FloatArray:
        """Unit tangent of the curve F = 0 at a point, oriented along `ref`."""
        a = np.vstack([jg, ref])
        b = np.zeros(len(ref))
        b[-1] = 1.0
        try:
            tau = np.linalg.solve(a, b)
        except np.linalg.LinAlgError:
            tau = np.linalg.svd(jg)[2][-1]
        out: FloatArray = np.asarray(tau / np.linalg.norm(tau), dtype=np.float64)
        return out if out @ ref >= 0 else -out

    def correct(self, x: FloatArray, row: FloatArray, target: float) -> tuple[bool, FloatArray]:
        """Newton on F(x) = 0 with the extra equation row . x = target."""
        prev = math.inf
        for it in range(CORRECTOR_ITERATIONS):
            f, jg, _ = self.evaluate(x)
            g = float(row @ x - target)
            res = max(float(np.max(np.abs(f))) if f.size else 0.0, abs(g))
            if res <= CORRECTOR_TOL:
                return True, x
            try:
                delta = np.linalg.solve(np.vstack([jg, row]), -np.append(f, g))
            except np.linalg.LinAlgError:
                return False, x
            self.iterations += 1
            size = float(np.linalg.norm(delta))
            if not math.isfinite(size) or size > 1.0 or (it >= 2 and size > 0.9 * prev):
                return False, x
            prev = size
            x = x + delta
        f, _, _ = self.evaluate(x)
        return bool(f.size == 0 or np.max(np.abs(f)) <= 1e-11), x

    def point_at(self, x0: FloatArray, tau0: FloatArray, s: float) -> tuple[bool, FloatArray]:
        """The curve's point at arc-length coordinate s from x0 along tau0 (pseudo-arclength)."""
        return self.correct(x0 + s * tau0, tau0, float(tau0 @ x0) + s)

    def jacobian(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """F (n,) and its Jacobian over (free angles, lam) (n, n + 1)."""
        f, jg, _ = self.evaluate(x)
        return f, jg

    def polish(self, x: FloatArray) -> FloatArray:
        """Newton on the free angles at fixed lam, kept only if it stays at the point."""
        c = self.chain
        if not c.n_free:
            return x
        y = x.copy()
        for _ in range(6):
            f, jg, _ = self.evaluate(y)
            if not f.size or np.max(np.abs(f)) <= 1e-16:
                break
            delta = np.linalg.lstsq(jg[:, :-1], -f, rcond=None)[0]
            self.iterations += 1
            y[:-1] += delta
            if np.linalg.norm(y - x) > 1e-8:
                return x
        return y


@dataclass
class _ContinuationResult:
    success: bool
    x: FloatArray
    tangent: FloatArray
    steps: int
    reason: str = ""
    fold: FloatArray | None = None  # x at the located dead centre
    fold_at_start: bool = False
    kind: str = "fold"


def _continue(seg: _Segment, x0: FloatArray, arrival: FloatArray | None = None) -> _ContinuationResult:
    """Pseudo-arclength continuation from x0 (lam = 0) to lam = seg.length.

    `arrival` (free-angle part of the tangent with which the start point was reached)
    orients the start where it is itself a dead centre.
    """
    n = seg.chain.n_free
    _, jg, u = seg.evaluate(x0)
    if not seg.chain.n_free:  # the inputs alone fix the pose
        tau = np.zeros(1)
        tau[-1] = 1.0
        return _ContinuationResult(True, np.array([seg.length]), tau, 1)
    _, sv, vt = np.linalg.svd(jg)
    if sv[-1] <= 1e-10 * max(1.0, sv[0]):
        return _ContinuationResult(False, x0, vt[-1], 0,
                                   "the starting pose is a singular point of the loop equations "
                                   "(more than one branch passes through it)")
    tau = vt[-1] / np.linalg.norm(vt[-1])
    at_fold = abs(tau[-1]) < FOLD_START_TOL
    if at_fold:
        if arrival is None or not np.any(arrival):
            return _ContinuationResult(False, x0, tau, 0,
                                       "the starting pose is an input dead centre: the branch beyond it "
                                       "is not determined", x0.copy(), True)
        if tau[:n] @ arrival[:n] > 0:
            tau = -tau
    elif tau[-1] < 0:
        tau = -tau
    x, h, steps = x0.copy(), min(FIRST_STEP, max(seg.length, MIN_STEP) * 2.0), 0
    det = float(np.linalg.det(jg[:, :-1]))
    while True:
        if steps >= MAX_STEPS:
            return _ContinuationResult(False, x, tau, steps, f"no convergence in {MAX_STEPS} continuation steps")
        before = seg.iterations
        ok, x_new = seg.point_at(x, tau, h)
        easy = seg.iterations - before <= 3
        tau_new = tau
        if ok:
            _, jg_new, u_new = seg.evaluate(x_new)
            tau_new = seg.tangent(jg_new, tau)
            ok = (
                float(tau_new @ tau) >= math.cos(MAX_TANGENT_TURN)
                and float(np.max(np.linalg.norm(u_new - u, axis=-1))) <= AXIS_STEP_CHORD
                and float(np.linalg.norm(x_new - (x + h * tau))) <= 0.5 * h + 1e-12
            )
        if not ok:
            h *= 0.5
            if h < MIN_STEP:
                where = describe_values(as_dict(seg.chain.mech, seg.values_of(x)), only_moving=False)
                return _ContinuationResult(False, x, tau, steps,
                                           f"the continuation stalled at {where} (steps below "
                                           f"{MIN_STEP:g} rad: a bifurcation or lock-up of the loop equations)")
            continue
        steps += 1
        if at_fold and steps == 1 and x_new[-1] <= x0[-1]:
            return _ContinuationResult(False, x0, tau, steps, "", x0.copy(), True)
        if tau_new[-1] <= 0.0 and not (at_fold and steps == 1):
            # lam(s) turned back between x and x_new: locate the fold by Brent's method
            s_fold = _brent(partial(_tangent_lam, seg, x, tau), 0.0, h)
            x_fold = _tighten(seg, seg.point_at(x, tau, s_fold)[1], tau)
            if abs(x_fold[-1] - seg.length) <= FOLD_TOL * max(1.0, float(np.max(np.abs(seg.values_of(x_fold))))):
                # the target is the fold to rounding: reached there (not farther: the pose
                # moves like the square root of the distance from a fold)
                return _ContinuationResult(True, x_fold, tau, steps, "", x_fold.copy())
            if x_fold[-1] >= seg.length:  # the target lies before the fold
                return _finish(seg, _arc_point_at_target(seg, x, tau, s_fold), tau, steps)
            return _ContinuationResult(False, x, tau, steps, "", x_fold)
        det_new = float(np.linalg.det(jg_new[:, :-1]))
        if det * det_new < 0.0:
            # det dF/dq_free changed sign while lam went on: a branch point (branches cross;
            # the loop equations with the inputs locked lose rank). Locate it and stop.
            x_b = _locate_branch(seg, x, tau, x_new, h, det, det_new)
            solved = solve_branch_point(seg.jacobian, x_b)
            if solved is not None:
                x_b = solved
            if solved is not None and abs(x_b[-1] - seg.length) <= BRANCH_TOL:
                return _at_branch(seg, x_b, tau, steps)
            if x_b[-1] >= seg.length:
                s_b = float(tau @ (x_b - x))
                return _finish(seg, _arc_point_at_target(seg, x, tau, s_b), tau, steps)
            return _ContinuationResult(False, x, tau, steps, "", x_b, kind="branch point")
        if x_new[-1] >= seg.length:
            landed = _land(seg, x, tau, u, h)
            if landed is None:
                landed = _arc_point_at_target(seg, x, tau, h)
            near = _branch_at_target(seg, landed)
            if near is not None:
                return _at_branch(seg, near, tau, steps)
            return _finish(seg, landed, tau, steps)
        x, tau, u, det = x_new, tau_new, u_new, det_new
        h = min(h * (1.6 if easy else 1.0), MAX_STEP)


def _land(seg: _Segment, x: FloatArray, tau: FloatArray, u: FloatArray, h: float) -> FloatArray | None:
    """Newton at lam = length from the linear predictor, inside an accepted fold-free step
    from x; None where its checks fail (then Brent along the arc decides)."""
    if tau[-1] <= 1e-3:
        return None
    s_lin = (seg.length - x[-1]) / tau[-1]
    if not 0.0 <= s_lin <= h * 1.5:
        return None
    row = np.zeros_like(x)
    row[-1] = 1.0
    pred = x + s_lin * tau
    ok, x_t = seg.correct(pred, row, seg.length)
    if not ok or np.linalg.norm(x_t - pred) > 0.5 * s_lin + 1e-12:
        return None
    _, jg, u_t = seg.evaluate(x_t)
    tau_t = seg.tangent(jg, tau)
    if tau_t[-1] <= 0.0 or float(np.max(np.linalg.norm(u_t - u, axis=-1))) > AXIS_STEP_CHORD:
        return None
    return x_t


def _finish(seg: _Segment, x: FloatArray, tau: FloatArray, steps: int) -> _ContinuationResult:
    if x[-1] != seg.length:
        x = x.copy()
        x[-1] = seg.length
        x = seg.polish(x)
    _, jg, _ = seg.evaluate(x)
    return _ContinuationResult(True, x, seg.tangent(jg, tau), steps)


def _tighten(seg: _Segment, x: FloatArray, row: FloatArray) -> FloatArray:
    """Newton steps on F = 0 with row . x fixed (regular at a fold) past the corrector's
    tolerance, while the residual falls: the dead centre's pose to rounding."""
    target = float(row @ x)
    f, jg, _ = seg.evaluate(x)
    res = float(np.max(np.abs(f))) if f.size else 0.0
    for _ in range(4):
        if res <= 1e-16:
            break
        try:
            y = x + np.linalg.solve(np.vstack([jg, row]), -np.append(f, float(row @ x) - target))
        except np.linalg.LinAlgError:
            break
        f_new, jg_new, _ = seg.evaluate(y)
        res_new = float(np.max(np.abs(f_new)))
        if not res_new < res:
            break
        x, f, jg, res = y, f_new, jg_new, res_new
    return x


def _at_branch(seg: _Segment, x_b: FloatArray, tau: FloatArray, steps: int) -> _ContinuationResult:
    """The target is the branch point x_b: reached there, the pose solved at x_b itself."""
    return _ContinuationResult(True, x_b, tau, steps, "", x_b.copy(), kind="branch point")


def _branch_at_target(seg: _Segment, x: FloatArray) -> FloatArray | None:
    """The branch point at the target where the pose reached there is one (to rounding):
    where dF/dq_free is nearly singular at x, the bordered system is solved from x and
    its solution kept if it lies at the target's lam."""
    _, jg, _ = seg.evaluate(x)
    sv = np.linalg.svd(jg[:, :-1], compute_uv=False)
    if not sv.size or sv[-1] > NEAR_BRANCH * max(1.0, float(sv[0])):
        return None
    x_b = solve_branch_point(seg.jacobian, x)
    if x_b is None or abs(x_b[-1] - seg.length) > BRANCH_TOL:
        return None
    return x_b


def _lam_minus_target(seg: _Segment, x0: FloatArray, tau0: FloatArray, s: float) -> float:
    return float(seg.point_at(x0, tau0, s)[1][-1] - seg.length)


def _arc_point_at_target(seg: _Segment, x0: FloatArray, tau0: FloatArray, s_max: float) -> FloatArray:
    """The point of the arc from x0 (s in [0, s_max], lam increasing) where lam = length."""
    s_t = _brent(partial(_lam_minus_target, seg, x0, tau0), 0.0, s_max)
    return seg.point_at(x0, tau0, s_t)[1]


def _locate_branch(seg: _Segment, x0: FloatArray, tau0: FloatArray, x1: FloatArray, h: float,
                   det0: float, det1: float) -> FloatArray:
    """The point of the arc x0 -> x1 (arc coordinate 0 -> h) where det dF/dq_free vanishes.

    Bisection on converged corrector points, each started from the interpolation of the
    bracket's ends (next to a branch point two curves cross and the corrector could land
    on the other one; a probe whose determinant is out of line with the bracket counts as
    failed), down to a bracket of 1e-5 h; then det and the point are interpolated
    quadratically through the last three points. Typically within 1e-9 rad: the start of
    :func:`~spherikin.position.branch.solve_branch_point`.
    """
    pts = {0.0: (x0, det0), h: (x1, det1)}
    lo, hi = 0.0, h
    base = float(tau0 @ x0)
    while hi - lo > max(1e-5 * h, 1e-12):
        (xl, dl), (xh, dh) = pts[lo], pts[hi]
        found = False
        for frac in (0.5, 0.25, 0.75, 0.375, 0.625):
            sm = lo + frac * (hi - lo)
            guess = xl + (xh - xl) * frac
            ok, xm = seg.correct(guess, tau0, base + sm)
            if not ok:
                continue
            _, jg, _ = seg.evaluate(xm)
            dm = float(np.linalg.det(jg[:, :-1]))
            if abs(dm) > 1.5 * max(abs(dl), abs(dh)):
                continue
            pts[sm] = (xm, dm)
            if dm * det0 > 0:
                lo = sm
            else:
                hi = sm
            found = True
            break
        if not found:
            break
    keys = sorted(pts, key=lambda k: min(abs(k - lo), abs(k - hi)))[:3]
    keys.sort()
    if len(keys) < 3:
        return pts[lo][0]
    ss = np.array(keys)
    dd = np.array([pts[k][1] for k in keys])
    coeff = np.polyfit(ss - lo, dd, 2)
    roots = [r.real + lo for r in np.roots(coeff) if abs(r.imag) < 1e-12 and lo - 1e-12 <= r.real + lo <= hi + 1e-12]
    s_star = min(roots, key=lambda r: abs(r - 0.5 * (lo + hi))) if roots else 0.5 * (lo + hi)
    xs = np.array([pts[k][0] for k in keys])
    weights = [np.prod([(s_star - keys[m]) / (keys[i] - keys[m]) for m in range(3) if m != i]) for i in range(3)]
    return np.asarray(sum(w * x for w, x in zip(weights, xs)), dtype=float)


def _tangent_lam(seg: _Segment, x0: FloatArray, tau0: FloatArray, s: float) -> float:
    _, x = seg.point_at(x0, tau0, s)
    _, jg, _ = seg.evaluate(x)
    return float(seg.tangent(jg, tau0)[-1])


def _brent(fun: Callable[[float], float], a: float, b: float) -> float:
    fa, fb = fun(a), fun(b)
    if fa == 0.0:
        return a
    if fb == 0.0 or fa * fb > 0:
        return b
    from scipy.optimize import brentq  # imported here: scipy.optimize costs ~0.3 s to import

    return float(brentq(fun, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def solve_from(
    mech: Mechanism,
    chain: Chain,
    q0: FloatArray,
    v0: FloatArray,
    v1: FloatArray,
    arrival: FloatArray | None,
    tol: float,
) -> PoseSolution:
    """Continue from a solved pose along the straight input path to the inputs v1.

    Parameters
    ----------
    mech : Mechanism
    chain : Chain
        ``chain_of(mech)``.
    q0 : ndarray, shape (J,)
        The solved pose's coordinates (tree joint angles, radians).
    v0, v1 : ndarray, shape (n_inputs,)
        The inputs at q0 and the target, radians from the file's pose.
    arrival : ndarray or None
        The tangent with which q0 was reached (orients a start at a dead centre).
    tol : float
        Required loop closure error.

    Returns
    -------
    PoseSolution
        With `reason` and `cause` set where v1 is not reached.
    """
    delta = v1 - v0
    length = float(np.linalg.norm(delta))
    direction = delta / length if length > 0 else np.zeros_like(delta)
    seg = _Segment(chain, v0, direction, length)
    x0 = np.append(q0[chain.free], 0.0)
    values = as_dict(mech, v1)
    if length == 0.0:
        x = seg.polish(x0)
        res = _result_pose(mech, chain, seg, x, 0, values, tol, arrival)
        return res
    out = _continue(seg, x0, arrival)
    dead = None
    if out.fold is not None:
        qf = seg.q_of(out.fold)
        rot = chain.rotations(qf)
        dead = DeadCentre(as_dict(mech, seg.values_of(out.fold)), chain.axes(rot), chain.sigma_min(qf),
                          out.kind)
    if out.success:
        return _result_pose(mech, chain, seg, out.x, out.steps, values, tol, out.tangent, dead)
    x_end = out.fold if out.fold is not None else out.x
    q_end = seg.q_of(x_end)
    rot = chain.rotations(q_end)
    if out.reason:
        reason = cause = out.reason
    else:
        reason, cause = beyond_message(values, dead, as_dict(mech, v0), out.fold_at_start)
    return PoseSolution(
        axes=chain.axes(rot),
        success=False,
        residual=float(chain.closure(rot)),
        iterations=seg.iterations,
        reason=reason,
        values=values,
        reached=as_dict(mech, seg.values_of(x_end)),
        joint_angles=chain.joint_angles(q_end, rot),
        steps=out.steps,
        dead_centre=dead,
        cause=cause,
        tangent=_full_tangent(chain, seg, out.tangent),
    )


def _full_tangent(chain: Chain, seg: _Segment, tau: FloatArray) -> FloatArray:
    return np.concatenate([tau[:-1], tau[-1] * seg.direction])


def _result_pose(mech: Mechanism, chain: Chain, seg: _Segment, x: FloatArray, steps: int,
                 values: dict[str, float], tol: float, tangent: FloatArray | None,
                 branch: DeadCentre | None = None) -> PoseSolution:
    """The solved pose at x; `branch`: the branch point x is (then the pose is kept as the
    bordered system solved it: the closed form's square root of a vanishing discriminant
    would move it by about 1e-8 rad)."""
    q = seg.q_of(x)
    rot = chain.rotations(q)
    axes = chain.axes(rot)
    residual = float(chain.closure(rot))
    method = "continuation" if branch is None else (
        "continuation, at a branch point" if branch.kind == "branch point" else "continuation, at a dead centre")
    plan = dyad_plan(mech)
    if plan is not None and branch is None:
        modes, valid, _ = closed_form_all(mech, plan, seg.values_of(x))
        if np.any(valid):
            cand = modes[valid]
            dist = np.max(np.linalg.norm(cand - axes, axis=-1), axis=-1)
            k = int(np.argmin(dist))
            if dist[k] <= 1e-6:
                axes = cand[k]
                residual = float(closure_of_axes(mech, axes))
                method = "continuation, closed form"
    success = residual <= tol
    why = "" if success else f"the loop closure error {residual:.3g} exceeds the tolerance {tol:g}"
    tangent_full = None
    if tangent is not None:
        tangent_full = _full_tangent(chain, seg, tangent) if tangent.shape[0] == chain.n_free + 1 else tangent
    return PoseSolution(
        axes=axes,
        success=success,
        residual=residual,
        iterations=seg.iterations,
        reason=why,
        values=values,
        reached=as_dict(mech, seg.values_of(x)),
        joint_angles=chain.joint_angles(q, rot),
        steps=steps,
        method=method,
        cause=why,
        tangent=tangent_full,
        dead_centre=branch,
    )
