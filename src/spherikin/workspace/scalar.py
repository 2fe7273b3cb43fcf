"""The closed forms of dyad legs at one output, in plain floats: the signed functions the
curves are traced on.

Continuation evaluates its functions one point at a time, thousands of times per curve;
NumPy's per-call cost dominates there. These are the formulas of
:func:`spherikin.workspace.coords.tt_matrix`, :func:`spherikin.geometry.circle_intersection`
and :func:`spherikin.workspace.jacobian.leg_matrices` written for one output with the
``math`` module; ``tests/test_workspace.py`` checks that they give the batched values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .grid import Evaluator
from .jacobian import has_leg_matrices
from .legs import TOUCH

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]
NAN = math.nan


def _dot(u: Vec, v: Vec) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: Vec, v: Vec) -> Vec:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _apply(m: Mat, v: Vec) -> Vec:
    return (_dot(m[0], v), _dot(m[1], v), _dot(m[2], v))


def _det(a: Vec, b: Vec, c: Vec) -> float:
    return _dot(a, _cross(b, c))


class ScalarLegs:
    """One mechanism's dyad legs at single outputs (chart coordinates, radians)."""

    def __init__(self, ev: Evaluator) -> None:
        mech, plan = ev.mech, ev.plan
        axes = mech.axes
        self.point = plan.kind == "point"
        q = ev.frame.basis
        self.q: Mat = tuple(tuple(float(c) for c in row) for row in q)  # type: ignore[assignment]
        self.qt: Mat = tuple(tuple(float(q[j, i]) for j in range(3)) for i in range(3))  # type: ignore[assignment]
        self.torsion = ev.torsion
        self.legs: list[tuple[Vec, Vec, float, float] | None] = []
        for leg in plan.legs:
            if leg.kind != "dyad":
                self.legs.append(None)
                continue
            tip: Vec = (float(axes[leg.tip, 0]), float(axes[leg.tip, 1]), float(axes[leg.tip, 2]))
            base: Vec = (float(axes[leg.base, 0]), float(axes[leg.base, 1]), float(axes[leg.base, 2]))
            self.legs.append((base, _apply(self.qt, tip), leg.cos_base, leg.cos_tip))
        self.matrices = has_leg_matrices(mech, plan)
        self.roles: list[tuple[int, str, str]] = []  # per input, in input order: leg index, input role, others
        if self.matrices:
            order = {name: k for k, name in enumerate(mech.inputs)}
            for k, leg in sorted(enumerate(plan.legs), key=lambda kl: order[kl[1].inputs[0]]):
                x = mech.joint_index[leg.inputs[0]]
                role = "a" if x == leg.base else "m" if x == leg.middle else "t"
                self.roles.append((k, role, "".join(r for r in "amt" if r != role)))

    def target(self, radial: float, azimuth: float) -> Vec | Mat:
        """Q^T R Q (an output link, at the torsion) or p (a point output)."""
        if self.point:
            ce, se, ca, sa = math.cos(radial), math.sin(radial), math.cos(azimuth), math.sin(azimuth)
            return _apply(self.q, (ce * ca, ce * sa, se))
        phi, theta, psi = azimuth, radial, self.torsion - azimuth
        c1, s1, c2, s2, c3, s3 = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
                                  math.sin(psi))
        local: Mat = ((c1 * c2 * c3 - s1 * s3, -c1 * c2 * s3 - s1 * c3, c1 * s2),
                      (s1 * c2 * c3 + c1 * s3, -s1 * c2 * s3 + c1 * c3, s1 * s2),
                      (-s2 * c3, s2 * s3, c2))
        return local

    def solve(self, target: Vec | Mat) -> list[tuple[Vec, Vec, Vec, Vec, float] | None]:
        """Per dyad leg (a, t, m+, m-, D); m NaN where the leg does not reach."""
        out: list[tuple[Vec, Vec, Vec, Vec, float] | None] = []
        for leg in self.legs:
            if leg is None:
                out.append(None)
                continue
            a, t0q, cp, cq = leg  # t0q = Q^T t0: R t0 = Q (Q^T R Q) Q^T t0
            t: Vec = target if self.point else _apply(self.q, _apply(target, t0q))  # type: ignore[assignment,arg-type]
            g = _dot(a, t)
            den = 1.0 - g * g
            if not den > 1e-14:
                nan3 = (NAN, NAN, NAN)
                out.append((a, t, nan3, nan3, NAN))  # type: ignore[arg-type]
                continue
            alpha, beta = (cp - cq * g) / den, (cq - cp * g) / den
            disc = 1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * g
            n = _cross(a, t)
            ms = []
            for sign in (1.0, -1.0):
                if disc < -TOUCH:
                    ms.append((NAN, NAN, NAN))
                    continue
                c = sign * math.sqrt(max(disc, 0.0) / den)
                m0 = alpha * a[0] + beta * t[0] + c * n[0]
                m1 = alpha * a[1] + beta * t[1] + c * n[1]
                m2 = alpha * a[2] + beta * t[2] + c * n[2]
                norm = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
                ms.append((m0 / norm, m1 / norm, m2 / norm))
            out.append((a, t, ms[0], ms[1], disc))  # type: ignore[arg-type]
        return out

    def det_a(self, sols: Sequence[tuple[Vec, Vec, Vec, Vec, float] | None], branch: Sequence[int]) -> float:
        """det A of the mode `branch` (NaN where a leg does not reach or A is not defined)."""
        if not self.matrices:
            return NAN
        rows = []
        p: Vec | None = None
        for k, role, others in self.roles:
            sol = sols[k]
            if sol is None:
                return NAN
            a, t, mp, mm, _ = sol
            axes = {"a": a, "t": t, "m": mp if branch[k] == 1 else mm}
            if math.isnan(axes["m"][0]):
                return NAN
            if self.point:
                rows.append(axes["m"] if role == "a" else axes["a"])
                p = t
            else:
                rows.append(_cross(axes[others[0]], axes[others[1]]))
        if self.point:
            return _det(rows[0], rows[1], p)  # type: ignore[arg-type]
        return _det(rows[0], rows[1], rows[2])
