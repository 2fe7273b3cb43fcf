"""The numeric solution of a leg that is not a dyad, batched over outputs.

A leg's unknowns are the angles q of its tree joints (a spanning tree grown from the
frame and the output link, parents first); its equations are the closures of its other
joints (each chord joint's axis carried by both its links, or by its link and the output
point, must agree). Each tree joint k turns every link beyond it about its current axis
w_k, so the Jacobian of a carried axis R_L u is ``s_k w_k x (R_L u)`` for each tree joint
k on the path to L: it is exact, not differenced.

**The solve** (one path for ``spherikin ik`` and ``spherikin workspace``): rounds of
starts, the first the zero angles (the file's pose) and 16 random ones, each later round
16 more (one random stream, seed 0, so every output sees the same starts). Every start of
every output runs Levenberg-Marquardt at once (NumPy, the damping per start). A converged
start (residual below :data:`RESIDUAL_TOL`) is a solution unless its axes are within
:data:`SAME_TOL` of one found before. An output stops after three rounds that find nothing
new (or past 64 solutions, or 40 rounds). Its solutions are numbered 1, 2, ... in the
order of their angles (wrapped to [-pi, pi), rounded to 1e-9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..model import Mechanism
from .legs import Leg, LegPlan

FloatArray = NDArray[np.float64]

#: A numeric leg's solution is kept where its residual is below this.
RESIDUAL_TOL = 1e-11
#: Numeric solutions whose axes differ by less than this are one.
SAME_TOL = 1e-7
#: Starts per round, rounds at most, quiet rounds that end an output's search.
STARTS, ROUNDS, QUIET = 16, 40, 3
#: Levenberg-Marquardt iterations per start.
ITERATIONS = 200
#: Gauss-Newton iterations of :func:`polish` (from a nearby solution).
POLISH_ITERATIONS = 12


@dataclass(frozen=True)
class Tree:
    """A numeric leg's unknowns: tree joints (joint, parent link, child link, sign), parents
    first; the tree joints on the path to each link; its closure constraints (chords)."""

    order: tuple[tuple[int, str, str, float], ...]
    chords: tuple[int, ...]
    path: dict[str, tuple[int, ...]]


def leg_tree(mech: Mechanism, leg: Leg, kind: str) -> Tree:
    """The spanning tree of a leg grown from the frame (and the output link)."""
    known = {mech.frame} | ({mech.output.link} if kind == "orientation" else set())
    reached = set(known)
    path: dict[str, tuple[int, ...]] = {name: () for name in known}
    order: list[tuple[int, str, str, float]] = []
    used: set[int] = set()
    grew = True
    while grew:
        grew = False
        for j in leg.joints:
            if j in used:
                continue
            l0, l1 = mech.joints[j].links
            if l0 in reached and l1 not in reached and l1 in leg.links:
                order.append((j, l0, l1, 1.0))
            elif l1 in reached and l0 not in reached and l0 in leg.links:
                order.append((j, l1, l0, -1.0))
            else:
                continue
            used.add(j)
            par, child = order[-1][1], order[-1][2]
            path[child] = (*path[par], len(order) - 1)
            reached.add(child)
            grew = True
    return Tree(tuple(order), tuple(j for j in leg.joints if j not in used), path)


class _Problem:
    """The residual and Jacobian of one leg at M outputs, one start each: arrays (M, ...)."""

    def __init__(self, mech: Mechanism, plan: LegPlan, leg: Leg, tree: Tree, rotation: FloatArray | None,
                 point: FloatArray | None) -> None:
        self.mech, self.plan, self.leg, self.tree = mech, plan, leg, tree
        self.rotation, self.point = rotation, point
        self.axes0 = mech.axes
        self.n = len(tree.order)

    def subset(self, idx: NDArray[np.intp]) -> _Problem:
        return _Problem(self.mech, self.plan, self.leg, self.tree, None if self.rotation is None else self.rotation[idx],
                        None if self.point is None else self.point[idx])

    def rotations(self, q: FloatArray) -> dict[str, FloatArray]:
        """Each reached link's rotation (M, 3, 3) at angles q (M, n)."""
        shape = q.shape[:-1]
        eye = np.broadcast_to(np.eye(3), (*shape, 3, 3))
        rot: dict[str, FloatArray] = {self.mech.frame: eye}
        if self.rotation is not None:
            rot[self.mech.output.link] = self.rotation
        for k, (j, par, child, sign) in enumerate(self.tree.order):
            w = rot[par] @ self.axes0[j]
            rot[child] = _rodrigues(w, sign * q[..., k]) @ rot[par]
        return rot

    def residual(self, q: FloatArray, jacobian: bool = True) -> tuple[FloatArray, FloatArray | None]:
        """r (M, m) and dr/dq (M, m, n)."""
        rot = self.rotations(q)
        axes0, tree = self.axes0, self.tree
        axes = {}  # current axis of each tree joint (the turn of what lies beyond it)
        for k, (j, par, _child, _sign) in enumerate(tree.order):
            axes[k] = rot[par] @ axes0[j]
        res, jac = [], []
        for j in tree.chords:
            carried = [(name, rot[name] @ axes0[j]) for name in self.mech.joints[j].links if name in rot]
            if self.point is not None and j in self.plan.tips:
                carried.append(("", self.point))
            first_name, first = carried[0]
            for name, other in carried[1:]:
                res.append(first - other)
                if jacobian:
                    cols = np.zeros((*q.shape[:-1], 3, self.n))
                    for link, vec, s in ((first_name, first, 1.0), (name, other, -1.0)):
                        for k in tree.path.get(link, ()):
                            cols[..., k] += s * tree.order[k][3] * np.cross(axes[k], vec)
                    jac.append(cols)
        if not res:
            return np.zeros((*q.shape[:-1], 0)), np.zeros((*q.shape[:-1], 0, self.n)) if jacobian else None
        return np.concatenate(res, axis=-1), (np.concatenate(jac, axis=-2) if jacobian else None)

    def leg_axes(self, q: FloatArray) -> FloatArray:
        """The axes (..., J, 3) of the leg's joints at angles q (the others NaN)."""
        rot = self.rotations(q)
        out = np.full((*q.shape[:-1], len(self.mech.joints), 3), np.nan)
        for j in self.leg.joints:
            if self.point is not None and j in self.plan.tips:
                out[..., j, :] = self.point
                continue
            name = next(n for n in self.mech.joints[j].links if n in rot)
            out[..., j, :] = rot[name] @ self.axes0[j]
        return out


def _rodrigues(w: FloatArray, angle: FloatArray) -> FloatArray:
    """Rotations (..., 3, 3) by `angle` about unit axes w (..., 3)."""
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    kx = np.zeros((*w.shape[:-1], 3, 3))
    kx[..., 0, 1], kx[..., 0, 2], kx[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    kx[..., 1, 0], kx[..., 2, 0], kx[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return np.asarray(c * np.eye(3) + s * kx + (1.0 - c) * (w[..., :, None] * w[..., None, :]))


def _levenberg_marquardt(problem: _Problem, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Levenberg-Marquardt from starts q (M, n), every start at once with its own damping.

    Returns
    -------
    q, cost, jac : the angles, |r|^2 (M,) and dr/dq (M, m, n) at the end.
    """
    r, jac = problem.residual(q)
    assert jac is not None
    cost = np.sum(r * r, axis=-1)
    lam = np.full(cost.shape, 1e-3)
    eye = np.eye(problem.n)
    active = np.flatnonzero(cost > 1e-32)
    for _ in range(ITERATIONS):
        if not len(active):
            break
        ja, ra = jac[active], r[active]
        jtj = np.swapaxes(ja, -1, -2) @ ja
        grad = np.einsum("kmn,km->kn", ja, ra)
        scale = np.maximum(np.diagonal(jtj, axis1=-2, axis2=-1), 1e-12)
        lhs = jtj + lam[active][:, None, None] * eye * scale[:, None, :]
        try:
            step = -np.linalg.solve(lhs, grad[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = -(np.linalg.pinv(lhs) @ grad[..., None])[..., 0]
        trial = q[active] + step
        rt, jt = problem.subset(active).residual(trial)
        assert jt is not None
        ct = np.sum(rt * rt, axis=-1)
        better = ct < cost[active]
        take = active[better]
        q[take], r[take], jac[take], cost[take] = trial[better], rt[better], jt[better], ct[better]
        lam[active] = np.where(better, np.maximum(lam[active] / 3.0, 1e-12), lam[active] * 4.0)
        small = np.max(np.abs(step), axis=-1) <= 1e-15 * (1.0 + np.max(np.abs(trial), axis=-1))
        done = (cost[active] <= 1e-32) | small | (lam[active] > 1e16)
        active = active[~done]
    return q, cost, jac


def solve_batch(mech: Mechanism, plan: LegPlan, leg: Leg, rotation: FloatArray | None, point: FloatArray | None,
                seed: int = 0, strict: bool = True, angles: bool = False) -> list[list[Any]]:
    """Every pose of a numeric leg at each of B outputs (module docstring).

    Parameters
    ----------
    rotation : ndarray, shape (B, 3, 3), or None
    point : ndarray, shape (B, 3), or None
    strict : bool
        Raise where the output does not fix the leg; otherwise (the grid) keep the poses
        found where the leg is fixed, or where it is fixed at none of them (a self-motion of
        the leg: a singular output, as the rank truth says) the first one found.
    angles : bool
        Give each solution as (axes, q), q its tree angles (:func:`polish` continues it).

    Returns
    -------
    list (B) of list of ndarray, shape (J, 3)
        Per output the axes of the leg's joints (the others NaN), ordered by their tree angles
        (with `angles`, pairs (axes, q)).

    Raises
    ------
    InputError
        Where the output does not fix the leg (its solutions form a continuum).
    """
    target = rotation if rotation is not None else point
    assert target is not None
    n_out = len(target)
    tree = leg_tree(mech, leg, plan.kind)
    whole = _Problem(mech, plan, leg, tree, rotation, point)
    n = whole.n
    if n == 0:
        q0 = np.zeros((n_out, 0))
        r, _ = whole.residual(q0, jacobian=False)
        ax = whole.leg_axes(q0)
        return [[(ax[b], q0[b]) if angles else ax[b]] if np.linalg.norm(r[b]) <= 1e-9 else [] for b in range(n_out)]
    rng = np.random.default_rng(seed)
    found: list[list[tuple[FloatArray, FloatArray]]] = [[] for _ in range(n_out)]
    free: list[list[int]] = [[] for _ in range(n_out)]
    quiet = np.zeros(n_out, dtype=int)
    active = np.ones(n_out, dtype=bool)
    for rnd in range(ROUNDS):
        starts = rng.uniform(-math.pi, math.pi, size=(STARTS, n))
        if rnd == 0:
            starts = np.concatenate([np.zeros((1, n)), starts])
        who = np.flatnonzero(active)
        if not len(who):
            break
        n_s = len(starts)
        elements = np.repeat(who, n_s)  # output of each (output, start) element
        q = np.tile(starts, (len(who), 1))
        q, cost, jac = _levenberg_marquardt(whole.subset(elements), q)
        ok = (np.sqrt(cost) <= RESIDUAL_TOL).reshape(len(who), n_s)
        axes = whole.subset(elements).leg_axes(q).reshape(len(who), n_s, len(mech.joints), 3)
        wrapped = (np.mod(q + math.pi, 2 * math.pi) - math.pi).reshape(len(who), n_s, n)
        jac = jac.reshape(len(who), n_s, *jac.shape[1:])
        for i, b in enumerate(who):
            new = 0
            for s in np.flatnonzero(ok[i]):
                ax = axes[i, s]
                if all(np.nanmax(np.abs(ax - other)) > SAME_TOL for other, _ in found[b]):
                    found[b].append((ax, wrapped[i, s]))
                    free[b].append(n - int(np.linalg.matrix_rank(jac[i, s], tol=1e-6)))
                    new += 1
            quiet[b] = quiet[b] + 1 if new == 0 else 0
            if quiet[b] >= QUIET or len(found[b]) > 64:
                active[b] = False
    out = []
    for o in range(n_out):
        if strict and found[o] and min(free[o]) > 0:
            raise InputError(f"{leg.describe(mech)} is not fixed by the output: it keeps {min(free[o])} degree(s) "
                             "of freedom")
        if not strict and found[o]:  # a continuum's samples are no solutions of their own: one stands for it
            fixed = [item for item, f in zip(found[o], free[o]) if f == 0]
            found[o] = fixed if fixed else found[o][:1]
        found[o].sort(key=lambda item: tuple(np.round(item[1], 9)))
        out.append([(ax, q) if angles else ax for ax, q in found[o]])
    return out


def numeric_solutions(mech: Mechanism, plan: LegPlan, leg: Leg, rotation: FloatArray | None,
                      point: FloatArray | None, seed: int = 0) -> list[FloatArray]:
    """Every pose of a numeric leg at one output (:func:`solve_batch` of one).

    Returns
    -------
    list of ndarray, shape (J, 3)
    """
    return solve_batch(mech, plan, leg, None if rotation is None else np.asarray(rotation, float)[None],
                       None if point is None else np.asarray(point, float)[None], seed)[0]


def polish(mech: Mechanism, plan: LegPlan, leg: Leg, rotation: FloatArray | None, point: FloatArray | None,
           q0: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Continue solutions of a numeric leg: Gauss-Newton (the pseudo-inverse of the exact
    Jacobian) from the tree angles q0 (B, n) at B outputs, at most
    :data:`POLISH_ITERATIONS` steps, until the residual is below 1 % of
    :data:`RESIDUAL_TOL` or the step below 1e-15.

    Returns
    -------
    q : ndarray, shape (B, n)
    axes : ndarray, shape (B, J, 3)
        The leg's axes (the others NaN).
    ok : ndarray of bool, shape (B,)
        The residual is below :data:`RESIDUAL_TOL`.
    """
    tree = leg_tree(mech, leg, plan.kind)
    problem = _Problem(mech, plan, leg, tree, rotation, point)
    q = np.array(q0, dtype=float, copy=True).reshape(-1, problem.n)
    r, jac = problem.residual(q)
    cost = np.sum(r * r, axis=-1)
    active = np.flatnonzero(np.isfinite(cost) & (cost > (0.01 * RESIDUAL_TOL) ** 2)) if problem.n else np.zeros(0, int)
    for _ in range(POLISH_ITERATIONS):  # Gauss-Newton (least squares by the pseudo-inverse)
        if not len(active):
            break
        assert jac is not None
        step = -(np.linalg.pinv(jac[active]) @ r[active][..., None])[..., 0]
        q[active] += step
        rt, jt = problem.subset(active).residual(q[active])
        assert jt is not None
        r[active], jac[active] = rt, jt
        cost[active] = np.sum(rt * rt, axis=-1)
        active = active[np.isfinite(cost[active]) & (cost[active] > (0.01 * RESIDUAL_TOL) ** 2)
                        & (np.max(np.abs(step), axis=-1) > 1e-15)]
    return q, problem.leg_axes(q), np.sqrt(cost) <= RESIDUAL_TOL


def leg_determinant(mech: Mechanism, plan: LegPlan, leg: Leg, rotation: FloatArray | None, point: FloatArray | None,
                    q: FloatArray) -> FloatArray:
    """The signed determinant of a numeric leg's closure Jacobian at its solutions q (B, n):
    each closure u_1 - u_2 of two unit vectors is read in a right-handed tangent basis at
    u_1 (two rows; the determinant does not depend on the basis chosen), and the rows of
    every closure stacked give a square matrix where the output fixes the leg. It is 0
    where the leg's solutions merge (its type I singularity); NaN where not square."""
    tree = leg_tree(mech, leg, plan.kind)
    problem = _Problem(mech, plan, leg, tree, rotation, point)
    q = np.asarray(q, dtype=float).reshape(-1, problem.n)
    r, jac = problem.residual(q)
    assert jac is not None
    m = r.shape[-1] // 3
    if 2 * m != problem.n or m == 0:
        return np.full(len(q), np.nan)
    rows: list[FloatArray] = []
    rot = problem.rotations(q)
    for j in tree.chords:
        carried = [rot[name] @ problem.axes0[j] for name in mech.joints[j].links if name in rot]
        if point is not None and j in plan.tips:
            carried.append(point)
        u = carried[0]
        for _other in carried[1:]:
            k = len(rows) // 2
            c = np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
            e1 = np.cross(u, c)
            e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
            e2 = np.cross(u, e1)
            block = jac[:, 3 * k:3 * k + 3, :]
            rows += [np.einsum("bi,bin->bn", e1, block), np.einsum("bi,bin->bn", e2, block)]
    return np.asarray(np.linalg.det(np.stack(rows, axis=-2)))
