"""Certification without a closed form: branch and prune on the loop closure, the branch
continued from the file's pose box to box.

Each box X of inputs is tested by :func:`spherikin.certify.loop.krawczyk`: where the test
succeeds, for every x in X there is exactly one solution q_X(x) of the loop closure in
the tube T_X(x) (q_X continuous on X, and inside T_X(x)'s interior), every pose of it
is proved not of type II (the interval Jacobian is regular) and, for ``--types I``, the
type I measure is proved nonzero on it.

That solution is the file's branch by this argument. At the file's inputs (x = 0) the
file's pose is q = 0, exactly. Call a proved box *on the branch* when it is joined to it:

- the first such box contains x = 0 and q = 0 lies in its tube at 0 (then q_X(0) = 0);
- a box X touching (or overlapping) an on-branch box X' is on the branch where, at one
  point x* of X n X', a tight enclosure E of a solution (a Krawczyk test at x* alone,
  one solution in E) lies in both tubes: then q_X(x*) = q_X'(x*). The set of x in the
  intersection where q_X = q_X' is closed, and open (where they agree, q_X' stays in the
  interior of T_X near x*, so it is the one solution of T_X there); the intersection is
  convex, hence connected, so q_X = q_X' on all of it and the two glue into one
  continuous solution on X u X'.

Every pair of touching on-branch boxes is checked so (a box that disagrees with one of
its on-branch neighbours is not accepted), so the on-branch boxes carry one continuous
solution through q = 0 at x = 0: the branch continued from the file's pose along any
path in their union. Where the box to certify does not contain x = 0, the segment from
0 to the box's nearest point is covered first by proved boxes joined the same way. A
box proved regular but never joined (beyond a singular curve, say) is undecided, never
free; a box that is not proved is split until it is narrower than ``min_width``, then
searched for a singular witness that the rank truth confirms
(:class:`spherikin.certify.loop_witness.LoopSearcher`: the branch followed in floats
from the nearest on-branch box). No part is proved unassembled here:
where the mechanism does not close, the boxes are undecided or singular (the fold of the
forward kinematics is of type II).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..kinematics.velocity import is_square
from ..model import Mechanism
from .boxes import split
from .enclose import _flint, degree_ball
from .loop import LoopSystem, Proof, krawczyk, loop_system, measures
from .loop_witness import LoopSearcher

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]


@dataclass
class _Node:
    """A proved box on the branch (every input, degrees) and its proof."""

    lo: FloatArray
    hi: FloatArray
    proof: Proof


class LoopPruner:
    """Box tests and the branch's bookkeeping for one mechanism without a closed form.

    Parameters
    ----------
    mech : Mechanism
    names : sequence of str
        The inputs varied, in box order.
    held : mapping of str to float
        Degrees of the other inputs (default 0).
    types : tuple of str
    """

    def __init__(self, mech: Mechanism, names: Sequence[str], held: Mapping[str, float],
                 types: tuple[str, ...]) -> None:
        self.mech = mech
        self.sys: LoopSystem = loop_system(mech)
        self.names = tuple(names)
        self.types = types
        self.index = [mech.inputs.index(n) for n in names]
        self.base = np.array([float(held.get(n, 0.0)) for n in mech.inputs])
        self.search = LoopSearcher(self.sys, self.base, self.index, types, self.nearest)
        self.nodes: list[_Node] = []
        self.tests = 0

    # ------------------------------------------------------------------ boxes
    def full(self, box: Box) -> tuple[FloatArray, FloatArray]:
        """A box of the varied inputs as (lo, hi) of every input (degrees)."""
        lo, hi = self.base.copy(), self.base.copy()
        for k, (a, b) in zip(self.index, box):
            lo[k], hi[k] = a, b
        return lo, hi

    def _test(self, lo: FloatArray, hi: FloatArray, guess: FloatArray, measure: bool = True) -> Proof | None:
        """The Krawczyk test over [lo, hi] (degrees, every input), with the requested
        measures unless `measure` is False (the path to the box needs only the branch)."""
        self.tests += 1
        mid = 0.5 * (lo + hi)
        x_mid = np.radians(mid)
        centre = self.sys.newton(x_mid, guess)
        if centre is None:
            return None
        balls = [degree_ball(a, b) for a, b in zip(lo, hi)]
        proof = krawczyk(self.sys, balls, x_mid, centre)
        if proof is None or not proof.regular:
            return None
        if measure and "I" in self.types:
            f_i, _ = measures(self.sys, proof, balls, ("I",))
            if f_i is None or not (f_i > 0 or f_i < 0):
                return None
        return proof

    def _point(self, x: FloatArray, guess: FloatArray) -> tuple[list[object], list[object]] | None:
        """A tight enclosure of one solution at the point x (degrees, every input): the
        input balls and the enclosure, or None."""
        balls = [degree_ball(v, v) for v in x]
        centre = self.sys.newton(np.radians(x), guess)
        if centre is None:
            return None
        proof = krawczyk(self.sys, balls, np.radians(x), centre)
        if proof is None:
            return None
        return balls, proof.enclosure(balls)

    def _agree(self, a: _Node, lo: FloatArray, hi: FloatArray, proof: Proof) -> bool | None:
        """Whether the proof's solution is a's where the boxes meet (None: they do not meet)."""
        mlo, mhi = np.maximum(a.lo, lo), np.minimum(a.hi, hi)
        if np.any(mlo > mhi):
            return None
        point = self._point(0.5 * (mlo + mhi), proof.centre)
        if point is None:
            return False
        balls, enc = point
        return a.proof.holds(balls, enc) and proof.holds(balls, enc)

    def join(self, lo: FloatArray, hi: FloatArray, proof: Proof) -> bool | None:
        """Accept the proved box where it is joined to the branch and agrees with every
        on-branch box it meets: True (accepted), False (it disagrees with one), None (it
        meets none and does not hold the file's pose)."""
        met = False
        for node in self.nodes:
            ok = self._agree(node, lo, hi, proof)
            if ok is None:
                continue
            if not ok:
                return False
            met = True
        if not met:
            if not (np.all(lo <= 0.0) and np.all(hi >= 0.0)):
                return None
            arb = _flint().arb
            zero = [arb(0)] * len(lo)
            if not proof.holds(zero, [arb(0)] * self.sys.n_free):
                return False
        self.nodes.append(_Node(lo.copy(), hi.copy(), proof))
        return True

    def nearest(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The centre (degrees, every input) and float solution of the on-branch box
        nearest x; the file's pose where there is none."""
        if not self.nodes:
            return np.zeros(len(x)), np.zeros(self.sys.n_free)
        d = [float(np.max(np.abs(0.5 * (n.lo + n.hi) - x))) for n in self.nodes]
        node = self.nodes[int(np.argmin(d))]
        return 0.5 * (node.lo + node.hi), node.proof.centre

    def guess(self, x: FloatArray) -> FloatArray:
        """A float start for Newton at x (degrees): the nearest on-branch box's solution."""
        return self.nearest(x)[1]

    def witnesses(self, boxes: Sequence[Box]) -> list[dict[str, float] | None]:
        """A pose in each box that the rank truth calls singular (of a requested type), or None."""
        return [None if w is None else {n: float(v) for n, v in zip(self.names, w)}
                for w in self.search.witnesses(boxes)]

    # ------------------------------------------------------------------ the path to the box
    def anchor(self, box: Box, min_width: float) -> bool:
        """Cover the segment from the file's inputs (0) to the box's nearest point with
        on-branch boxes; False where it could not be done."""
        lo, hi = self.full(box)
        target = np.clip(np.zeros(len(lo)), lo, hi)
        length = float(np.max(np.abs(target)))
        if length == 0.0:
            return True
        t0, step = 0.0, min(1.0, 2.0 / length)
        floor = min(1.0, 0.05 * min_width / length)
        while t0 < 1.0:
            t1 = min(1.0, t0 + step)
            a, b = t0 * target, t1 * target
            plo, phi = np.minimum(a, b), np.maximum(a, b)
            proof = self._test(plo, phi, self.guess(0.5 * (a + b)), measure=False)
            if proof is not None and self.join(plo, phi, proof):
                t0, step = t1, step * 1.5
                continue
            step *= 0.5
            if step < floor:
                return False
        return True


def check_loop(mech: Mechanism, branch: int | None = None) -> None:
    """An InputError where the loop closure cannot be certified (no square system)."""
    label = mech.name or "the mechanism"
    if branch not in (None, 0):
        raise InputError(f"{label} has no closed form; only its file's branch (0) can be certified", "branch")
    chain = loop_system(mech).chain
    if not is_square(mech) or 2 * len(chain.chords) != chain.n_free or not chain.n_free:
        raise InputError(f"certification needs the spherical Gruebler count (a square loop closure); {label} "
                         "does not have it")


def pave_loop(pr: LoopPruner, whole: Box, width: float,
              tick: Callable[[Box], None] | None = None) -> tuple[list[Box], list[Box], list[Box]]:
    """Branch and prune `whole` best first from the file's pose: the free (on-branch,
    proved) boxes, the narrow boxes left open and the proved boxes never joined; `tick`
    is called with each box as it is decided (free, open or proved)."""
    free: list[Box] = []
    narrow: list[Box] = []
    pending: list[tuple[Box, Proof]] = []
    if not pr.anchor(whole, width):
        return free, [], [whole]
    lo0, hi0 = pr.full(whole)
    start = np.clip(np.zeros(len(lo0)), lo0, hi0)[pr.index]
    counter = itertools.count()

    def dist(b: Box) -> float:
        return float(max(max(lo - p, p - hi, 0.0) for (lo, hi), p in zip(b, start)))

    heap: list[tuple[float, int, Box]] = [(0.0, next(counter), whole)]
    while heap:
        _, _, b = heapq.heappop(heap)
        lo, hi = pr.full(b)
        proof = pr._test(lo, hi, pr.guess(0.5 * (lo + hi)))
        joined = None if proof is None else pr.join(lo, hi, proof)
        if joined:
            free.append(b)
            narrow += _rejoin(pr, pending, free)
        elif joined is None and proof is not None:
            pending.append((b, proof))
        elif max(h - lo_ for lo_, h in b) > width:
            for child in split(b):
                heapq.heappush(heap, (dist(child), next(counter), child))
            continue
        else:
            narrow.append(b)
        if tick is not None:
            tick(b)
    return free, narrow, [b for b, _ in pending]


def around_loop(pr: LoopPruner, point: FloatArray, r_max: float, width: float
                ) -> tuple[float, str, dict[str, float] | None, Box | None]:
    """The largest r such that every box nearer than r (max-norm, degrees) to `point` (the
    varied inputs) was proved free and joined to the branch, best first as
    :func:`spherikin.certify.pave.certify_around`; (radius, limit, witness, bound).

    A proved box that is never joined bounds the radius as an undecided one does."""
    whole: Box = tuple((float(p - r_max), float(p + r_max)) for p in point)
    centre: Box = tuple((float(p), float(p)) for p in point)
    if not pr.anchor(centre, width):
        return 0.0, "undecided", None, centre
    counter = itertools.count()

    def dist(b: Box) -> float:
        return float(max(max(lo - p, p - hi, 0.0) for (lo, hi), p in zip(b, point)))

    heap: list[tuple[float, int, Box]] = [(0.0, next(counter), whole)]
    pending: list[tuple[Box, Proof]] = []
    radius, limit, witness, bound = r_max, "search", None, None
    looked = 0
    while heap:
        d, _, b = heapq.heappop(heap)
        if limit != "search" and (witness is not None or looked > 50 or d > radius + 5 * width):
            break
        lo, hi = pr.full(b)
        proof = pr._test(lo, hi, pr.guess(0.5 * (lo + hi)))
        joined = None if proof is None else pr.join(lo, hi, proof)
        if joined:
            _rejoin(pr, pending, [])
            continue
        if joined is None and proof is not None:
            pending.append((b, proof))
            continue
        if max(h - lo_ for lo_, h in b) > width:
            for child in split(b):
                heapq.heappush(heap, (dist(child), next(counter), child))
            continue
        found = pr.witnesses([b])[0]
        if limit == "search":
            radius, bound = d, b
            limit = "singular" if found is not None else "undecided"
        if found is not None and witness is None:
            witness = found
        looked += 1
    for b, _ in pending:  # proved but never joined: not free
        if dist(b) < radius:
            radius, bound, limit = dist(b), b, "undecided"
    return radius, limit, witness, bound


def _rejoin(pr: LoopPruner, pending: list[tuple[Box, Proof]], free: list[Box]) -> list[Box]:
    """Join the pending proved boxes that now meet the branch (repeatedly); those that
    meet it and disagree are returned (left open)."""
    rejected: list[Box] = []
    changed = True
    while changed and pending:
        changed = False
        for item in list(pending):
            b, proof = item
            lo, hi = pr.full(b)
            if any(np.all(np.maximum(n.lo, lo) <= np.minimum(n.hi, hi)) for n in pr.nodes):
                pending.remove(item)
                if pr.join(lo, hi, proof):
                    free.append(b)
                    changed = True
                else:
                    rejected.append(b)
    return rejected


__all__ = ["LoopPruner", "around_loop", "check_loop", "pave_loop"]
