"""The numerical part of the assembly: links that no constructive step places.

Seeds are built by the constructive steps with the joint angles they lack guessed on a
grid (:data:`~spherikin.assembly.steps.SEED_ANGLES`) and with both mirror images of every
dyad; from the seeds that close best, :func:`scipy.optimize.least_squares` turns the
unplaced links (a rotation vector each) until every joint is at one point on both its
links and every input has its angle. Of the distinct closed poses, the one with the
branches given, then the most joints of branch +1, is kept.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import SpecError
from ..geometry import swing
from .shapes import cross3
from .steps import AXES, Invalid, Pose, Problem, construct, rotation, wrap

FloatArray = NDArray[np.float64]

#: A numerical solution closes every joint (and meets every input angle) to this, radians.
SOLVED = 1e-10
#: At most this many seeds are built, and least squares is run from at most this many.
MAX_SEEDS = 4096
MAX_SOLVES = 48


def _seeds(prob: Problem, fixed: Pose) -> list[Pose]:
    """Every complete seed pose (depth first over the choices, at most :data:`MAX_SEEDS`)."""
    out: list[Pose] = []
    stack: list[list[int]] = [[]]
    while stack and len(out) < MAX_SEEDS:
        prefix = stack.pop()
        taken: list[tuple[int, int]] = []

        def choose(kind: str, n: int, prefix: list[int] = prefix, taken: list[tuple[int, int]] = taken) -> int:
            k = len(taken)
            c = prefix[k] if k < len(prefix) else 0
            taken.append((c, n))
            return c

        pose: Pose | None = fixed.copy()
        try:
            construct(prob, pose, exact=False, choose=choose)  # type: ignore[arg-type]
        except Invalid:
            pose = None
        for k in range(len(prefix), len(taken)):
            base = [c for c, _ in taken[:k]]
            stack.extend(base + [alt] for alt in range(taken[k][1] - 1, 0, -1))
        if pose is not None and all(pose.placed(link) for link in prob.links):
            out.append(pose)
    return out


class _System:
    """The closure equations of the unplaced links, as a function of their rotation vectors.

    Every equation is R_a v_a = R_b v_b for two links a, b and points v fixed in them: a
    joint on both its links, and for an input, the arc of its angle on links[1] where
    links[0] carries it at the input's angle. Link L turns as R_L = rot(x_L) R_L(seed).
    """

    def __init__(self, prob: Problem, fixed: Pose, unknown: list[str]) -> None:
        self.prob, self.fixed, self.unknown = prob, fixed, unknown
        self.slot = {link: k for k, link in enumerate(unknown)}
        shape = prob.shape
        self.rows: list[tuple[str, FloatArray, str, FloatArray]] = []
        for j, (a, b) in enumerate(prob.jlinks):
            if prob.multi(a) and prob.multi(b) and (a in self.slot or b in self.slot):
                self.rows.append((a, shape[a][j], b, shape[b][j]))
        for u in prob.inputs:
            a, b = prob.jlinks[u]
            if not (prob.multi(a) and prob.multi(b) and (a in self.slot or b in self.slot)):
                continue
            r0, r1 = prob.ref(a, u), prob.ref(b, u)
            if r1 is None:
                continue  # links[1]'s joints are all coaxial with u: its angle moves nothing
            if r0 is not None:
                toward = shape[a][r0]
            elif a == prob.frame:
                pu = fixed.rot[a] @ shape[a][u]
                toward = fixed.rot[a].T @ next(e for e in AXES if np.linalg.norm(cross3(e, pu)) > 1e-9)
            else:
                continue
            carried = np.asarray(swing(shape[a][u], toward, prob.arc(b, u, r1), prob.angles[u]), dtype=float)
            self.rows.append((a, carried, b, shape[b][r1]))

    def rotations(self, seed: Pose, x: FloatArray) -> dict[str, FloatArray]:
        rot = dict(self.fixed.rot)
        for k, link in enumerate(self.unknown):
            rot[link] = rotation(x[3 * k:3 * k + 3]) @ seed.rot[link]
        return rot

    def residual(self, seed: Pose) -> Callable[[FloatArray], FloatArray]:
        def f(x: FloatArray) -> FloatArray:
            rot = self.rotations(seed, x)
            return np.concatenate([rot[a] @ va - rot[b] @ vb for a, va, b, vb in self.rows]) if self.rows \
                else np.zeros(0)

        return f

    def jacobian(self, seed: Pose) -> Callable[[FloatArray], FloatArray]:
        """d(rot(x) w)/dx = -rot(x) [w]x J_r(x), J_r the right Jacobian of the rotation vector."""
        def jac(x: FloatArray) -> FloatArray:
            out = np.zeros((3 * len(self.rows), x.size))
            blocks = {}
            for link, k in self.slot.items():
                w = x[3 * k:3 * k + 3]
                blocks[link] = (rotation(w), _right_jacobian(w), seed.rot[link])
            for r, (a, va, b, vb) in enumerate(self.rows):
                for link, v, sign in ((a, va, 1.0), (b, vb, -1.0)):
                    if link in blocks:
                        rot, jr, base = blocks[link]
                        k = self.slot[link]
                        out[3 * r:3 * r + 3, 3 * k:3 * k + 3] += -sign * rot @ _skew(base @ v) @ jr
            return out

        return jac

    def pose(self, seed: Pose, x: FloatArray) -> Pose:
        pose = Pose(self.prob)
        pose.rot = self.rotations(seed, x)
        for j, (a, b) in enumerate(self.prob.jlinks):
            link = a if a in pose.rot else b
            pose.pos[j] = pose.rot[link] @ self.prob.shape[link][j]
            pose.how[j] = "the numerical solution"
        return pose


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _right_jacobian(w: FloatArray) -> FloatArray:
    t = float(np.linalg.norm(w))
    k = _skew(w)
    if t < 1e-6:
        return np.asarray(np.eye(3) - 0.5 * k + k @ k / 6.0, dtype=float)
    return np.asarray(np.eye(3) - (1 - math.cos(t)) / t**2 * k + (t - math.sin(t)) / t**3 * (k @ k), dtype=float)


def _wanted(prob: Problem) -> dict[int, int]:
    """The branch wanted at every joint that has one (both its arcs exist): given, else +1."""
    out = {}
    for j, (a, b) in enumerate(prob.jlinks):
        has0 = prob.ref(a, j) is not None or a == prob.frame
        if has0 and prob.ref(b, j) is not None:
            out[j] = prob.branches.get(j, 1)
    return out


def _score(prob: Problem, pose: Pose, wanted: dict[int, int]) -> tuple[bool, int, int]:
    """(no given branch is contradicted, given branches met, other joints on branch +1); a
    joint on neither branch (its arcs in line) meets nothing."""
    signs = {j: pose.sign(j) for j in wanted}
    ok = all(signs.get(j, 0) in (0, s) for j, s in prob.branches.items())
    given = sum(1 for j, s in prob.branches.items() if signs.get(j, 0) == s)
    return ok, given, sum(1 for j, s in signs.items() if j not in prob.branches and s == 1)


def solve(prob: Problem, fixed: Pose) -> Pose:
    """Place the links `fixed` leaves unplaced, numerically.

    Raises
    ------
    SpecError
        Where no seed can be built, no seed closes, or no closed pose has the given branches.
    """
    from scipy.optimize import least_squares

    unknown = [link for link in prob.links if prob.multi(link) and link not in fixed.rot]
    what = f"no constructive order places link(s) {', '.join(map(repr, unknown))}"
    seeds = _seeds(prob, fixed)
    if not seeds:
        raise SpecError(f"{what}, and no start for solving them numerically could be built: at every guessed joint "
                        "angle some dyad's arcs cannot reach across their span; check the arcs of these links",
                        "dimensions")
    system = _System(prob, fixed, unknown)
    x0 = np.zeros(3 * len(unknown))
    scored = sorted(((float(np.linalg.norm(system.residual(s)(x0))), k) for k, s in enumerate(seeds)))
    found: list[Pose] = []
    best = math.inf
    for _, k in scored[:MAX_SOLVES]:
        f = system.residual(seeds[k])
        m = len(f(x0))
        fit = least_squares(f, x0, jac=system.jacobian(seeds[k]), method="lm" if m >= x0.size else "trf",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=100)
        err = float(np.max(np.abs(fit.fun))) if m else 0.0
        best = min(best, err)
        if err > SOLVED:
            continue
        pose = system.pose(seeds[k], fit.x)
        if not any(max(np.linalg.norm(pose.pos[j] - p.pos[j]) for j in pose.pos) < 1e-7 for p in found):
            found.append(pose)
    if not found:
        raise SpecError(f"{what}; solving their arcs numerically (least squares from {min(len(seeds), MAX_SOLVES)} "
                        f"starts) closed no pose: the smallest error left was {math.degrees(best):.3g} degrees; "
                        "check the arcs of these links and the input angles", "dimensions")
    return _choose(prob, found, what)


def _choose(prob: Problem, found: list[Pose], what: str) -> Pose:
    """The closed pose with the branches given, then the most other joints on branch +1,
    then nearest the guesses; an error where two are left that nothing tells apart."""
    names, wanted = prob.names, _wanted(prob)
    ranked = []
    for p in found:
        ok, given, plus = _score(prob, p, wanted)
        if ok:
            miss = sum(wrap(p.angle(j) - g) ** 2 for j, g in prob.guesses.items())
            ranked.append(((given, plus), miss, p))
    if not ranked:
        want = ", ".join(f"{names[j]} {s:+d}" for j, s in prob.branches.items())
        have = "; ".join(", ".join(f"{names[j]} {p.sign(j):+d}" for j in prob.branches) for p in found)
        raise SpecError(f"{what}; solved numerically, the dimensions close in {len(found)} pose(s), none with the "
                        f"branches given ({want}): they have {have}", "dimensions.branches")
    ranked.sort(key=lambda t: (-t[0][0], -t[0][1], t[1]))
    if len(ranked) > 1 and ranked[0][0] == ranked[1][0] and (not prob.guesses or abs(ranked[0][1] - ranked[1][1]) < 1e-12):
        a, b = ranked[0][2], ranked[1][2]
        j = max(range(len(names)), key=lambda i: abs(wrap(a.angle(i) - b.angle(i))) if a.angle(i) == a.angle(i) else -1)
        raise SpecError(f"{what}; solved numerically, the dimensions close in {len(ranked)} poses that the branches "
                        f"do not tell apart (joint {names[j]!r} is at {math.degrees(a.angle(j)):.4g} degrees in one, "
                        f"{math.degrees(b.angle(j)):.4g} in another): give guesses, the approximate absolute angle "
                        f"of a joint such as {names[j]!r}", "dimensions")
    return ranked[0][2]
