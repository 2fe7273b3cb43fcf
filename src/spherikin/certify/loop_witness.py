"""Singular witnesses of a mechanism without a closed form: float poses on the loop
closure, confirmed by the rank truth.

In a narrow box the branch is followed in floats (Newton on the chain's loop closure,
:class:`spherikin.certify.loop.LoopSystem`, started from the nearest proved box's
solution) at the box's centre and corners. Between two solved points where
``det([C; E])`` changes sign the crossing is bracketed by bisection; between a solved
point and one where Newton fails along the segment (the branch ends: the fold of the
forward kinematics, a type II pose) the fold is bracketed, then solved exactly as the
minimally extended system ``F(q, x(s)) = 0, dF/dq v = 0, v0 . v = 1`` (Newton). A
candidate is a witness only where the rank truth
(:func:`spherikin.backends.batch.analyze_poses`, the NumPy reference) calls its pose
singular of a requested type. Floats only look for witnesses; no proof rests on them.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..backends.batch import analyze_poses
from ..kinematics.velocity import type_ii_measure
from .loop import LoopSystem
from .witness import CODES

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]


class LoopSearcher:
    """Witnesses in narrow boxes (degrees of the varied inputs, in box order).

    Parameters
    ----------
    sys : LoopSystem
    base : ndarray
        Degrees of every input (the held ones).
    index : sequence of int
        The varied inputs.
    types : tuple of str
    start : callable (x degrees, every input) -> (x0, q0)
        A solved pose on the branch near x (the nearest proved box's centre): the
        branch is followed from there.
    """

    def __init__(self, sys: LoopSystem, base: FloatArray, index: Sequence[int], types: tuple[str, ...],
                 start: Callable[[FloatArray], tuple[FloatArray, FloatArray]]) -> None:
        self.sys = sys
        self.base = np.asarray(base, dtype=float)
        self.index = list(index)
        self.types = types
        self.start = start

    def _x(self, point: FloatArray) -> FloatArray:
        x = self.base.copy()
        x[self.index] = point
        return x

    def axes(self, x_deg: FloatArray, q_free: FloatArray) -> FloatArray:
        """The pose (J, 3) of inputs x (degrees, every input) and free angles q."""
        chain = self.sys.chain
        q = np.zeros(len(self.sys.unit))
        q[self.sys.inputs] = np.radians(x_deg)
        q[self.sys.free] = q_free
        return np.asarray(chain.axes(chain.rotations(q)))

    def _measure(self, x: FloatArray, q: FloatArray) -> float:
        return float(type_ii_measure(self.sys.mech, self.axes(x, q)))

    def _step(self, x0: FloatArray, q0: FloatArray, x: FloatArray) -> FloatArray | None:
        """Newton at x (degrees) from the solution q0 at x0, refused where it jumps (to
        another branch, or across a fold): None."""
        q = self.sys.newton(np.radians(x), q0)
        if q is None or np.max(np.abs(q - q0)) > 20.0 * np.max(np.abs(np.radians(x - x0))) + 1e-9:
            return None
        return q

    def _bisect(self, a: FloatArray, qa: FloatArray, b: FloatArray,
                same: Callable[[FloatArray, FloatArray], bool]) -> tuple[float, FloatArray, bool]:
        """Follow the branch from a (solved, qa) towards b: the last parameter s reached
        where `same` holds, its solution, and whether the whole segment was."""
        s, q = 0.0, qa
        hi = 1.0
        for k in range(1, 17):  # march
            t = k / 16
            nq = self._step(a + s * (b - a), q, a + t * (b - a))
            if nq is None or not same(a + t * (b - a), nq):
                hi = t
                break
            s, q = t, nq
        else:
            return 1.0, q, True
        for _ in range(40):  # then bisect to ~1e-12 of the segment
            mid = 0.5 * (s + hi)
            nq = self._step(a + s * (b - a), q, a + mid * (b - a))
            if nq is None or not same(a + mid * (b - a), nq):
                hi = mid
            else:
                s, q = mid, nq
        return s, q, False

    def _fold(self, a: FloatArray, qa: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """Where the branch from a towards b (degrees) ends or turns: (x, q) or None."""
        s, q, through = self._bisect(a, qa, b, lambda x, q: True)
        if through:
            return None
        found = self._extended(a, b, s, q)
        return found if found is not None else (a + s * (b - a), q)

    def _extended(self, a: FloatArray, b: FloatArray, s0: float, q0: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """Newton on F(q, x(s)) = 0, dF/dq v = 0, v0 . v = 1 (finite-difference Jacobian)."""
        n = self.sys.n_free
        d = np.radians(b - a)
        v0 = np.linalg.svd(self.sys.jacobian(np.radians(a + s0 * (b - a)), q0))[2][-1]

        def g(z: FloatArray) -> FloatArray:
            q, s, v = z[:n], z[n], z[n + 1:]
            x = np.radians(a) + s * d
            chain = self.sys.chain
            full = np.zeros(len(self.sys.unit))
            full[self.sys.inputs] = x
            full[self.sys.free] = q
            rot = chain.rotations(full)
            f, jac = chain.square(rot, chain.axes(rot))
            return np.concatenate([f, jac[:, self.sys.free] @ v, [v0 @ v - 1.0]])

        z = np.concatenate([q0, [s0], v0])
        for _ in range(30):
            r = g(z)
            if np.max(np.abs(r)) < 1e-13:
                break
            h = 1e-7
            jac = np.empty((len(r), len(z)))
            for i in range(len(z)):
                dz = np.zeros(len(z))
                dz[i] = h
                jac[:, i] = (g(z + dz) - g(z - dz)) / (2 * h)
            try:
                z = z - np.linalg.lstsq(jac, r, rcond=None)[0]
            except np.linalg.LinAlgError:
                return None
        if np.max(np.abs(g(z))) > 1e-10 or not -0.01 <= z[n] <= 1.01:
            return None
        return a + z[n] * (b - a), z[:n]

    def witnesses(self, boxes: Sequence[Box]) -> list[FloatArray | None]:
        """A witness (degrees of the varied inputs, in box order) or None, for each box."""
        out: list[FloatArray | None] = []
        allowed = [c for t in self.types for c in CODES[t]]
        for box in boxes:
            lo = np.array([iv[0] for iv in box])
            hi = np.array([iv[1] for iv in box])
            centre = self._x(0.5 * (lo + hi))
            xn, qn = self.start(centre)
            cands: list[tuple[FloatArray, FloatArray]] = []
            s, qc, through = self._bisect(xn, qn, centre, lambda x, q: True)
            if not through:
                found = self._extended(xn, centre, s, qc)
                cands.append(found if found is not None else (xn + s * (centre - xn), qc))
            else:
                for u in itertools.product((0.0, 1.0), repeat=len(box)):
                    corner = self._x(lo + np.array(u) * (hi - lo))
                    found = self._fold(centre, qc, corner)
                    if found is not None:
                        cands.append(found)
                    if "II" in self.types:
                        found = self._crossing(centre, qc, corner)
                        if found is not None:
                            cands.append(found)
            hit = None
            if cands:
                axes = np.stack([self.axes(x, q) for x, q in cands])
                codes = np.asarray(analyze_poses(self.sys.mech, axes, engine="numpy")["type"]).astype(int)
                for (x, _), c in zip(cands, codes):
                    v = x[self.index]
                    if c in allowed and np.all(v >= lo - 1e-9) and np.all(v <= hi + 1e-9):
                        hit = np.clip(v, lo, hi)
                        break
            out.append(hit)
        return out

    def _crossing(self, a: FloatArray, qa: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """A sign change of det([C; E]) on the branch from a towards b, bisected."""
        sa = np.sign(self._measure(a, qa))
        s, q, through = self._bisect(a, qa, b, lambda x, q: bool(np.sign(self._measure(x, q)) == sa))
        if through:
            return None
        found = self._extended(a, b, s, q)
        return found if found is not None else (a + s * (b - a), q)


__all__ = ["LoopSearcher"]
