"""The largest certified singularity-free tilt of a wrist, in output coordinates.

For a mechanism whose output link is moved relative to the frame by legs that are each a
spherical RRR dyad (:mod:`spherikin.workspace.legs`: base joint a on the frame, middle m,
tip t on the output link), the pose is in closed form as a function of the output's
orientation: R from the tilt-and-torsion angles (:func:`spherikin.workspace.coords.tt_matrix`,
R = Q Rz(phi) Ry(theta) Rz(sigma - phi) Q^T), each tip t = R t0, each middle axis the
circle-circle intersection about a and t on the working mode's side (the sign of
det[a, t, m]). Here the same formulas are evaluated in Arb balls (with the mean-value form
of :mod:`spherikin.certify.dual`) over boxes of tilt theta and azimuth phi at one torsion:
a box is **free** where every leg's discriminant is proved positive (the leg reaches, off
its fold: no type I of the leg) and the requested measures of the whole pose
(det([C; E]), det(W^T W): those of :func:`spherikin.certify.enclose.enclose`) are proved
nonzero. The radius is found best first, the boxes nearest tilt 0 first; it is the tilt
below which every box was proved free.

Witnesses are float poses (the workspace's own closed forms) that the rank truth calls
singular; no proof rests on them.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..model import Mechanism
from ..workspace.coords import output_frame, tt_matrix
from ..workspace.legs import dyad_solutions, leg_plan, tip_axes
from .dual import Dual, tight, value
from .enclose import _cross, _dot, _flint, _measures, _sq, _unit_axes, degree_ball
from .witness import Searcher

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]


def orientation_plan(mech: Mechanism) -> Any:
    """The leg plan, where the tilt can be certified; an InputError saying why not."""
    label = mech.name or "the mechanism"
    if mech.output.point is not None:
        raise InputError(f"certifies an output link's orientation; {label}'s output is the "
                         f"point {mech.output.point} (use --around in its inputs)", "around_orientation")
    if mech.output.reference != mech.frame:
        raise InputError(f"needs the output measured on the frame; {label}'s is relative to "
                         f"{mech.output.reference}", "around_orientation")
    plan = leg_plan(mech)
    if plan.direct:
        raise InputError(f"{label} has joints between the frame and the output link (no legs to solve)",
                         "around_orientation")
    bad = [leg for leg in plan.legs if leg.kind != "dyad"]
    if bad:
        raise InputError(f"needs every leg in closed form (an RRR dyad); "
                         f"{bad[0].describe(mech)} is {bad[0].kind}", "around_orientation")
    covered = {j for leg in plan.legs for j in (leg.base, leg.middle, leg.tip)}
    if covered != set(range(len(mech.joints))):
        raise InputError(f"the legs of {label} do not hold every joint", "around_orientation")
    return plan


def _rot_z(c: Any, s: Any) -> list[list[Any]]:
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def _rot_y(c: Any, s: Any) -> list[list[Any]]:
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def _mul(a: list[list[Any]], b: list[list[Any]]) -> list[list[Any]]:
    out = []
    for r in range(3):
        row = []
        for c in range(3):
            terms = [a[r][k] * b[k][c] for k in range(3)
                     if not (isinstance(a[r][k], int) and a[r][k] == 0) and not (isinstance(b[k][c], int) and b[k][c] == 0)]
            e: Any = terms[0] if terms else 0
            for t in terms[1:]:
                e = e + t
            row.append(tight(e))
        out.append(row)
    return out


class _Chart:
    """Arb enclosures of a wrist's pose over boxes (tilt, azimuth) at one torsion."""

    def __init__(self, mech: Mechanism, torsion: float, mode: Sequence[int], kinds: tuple[str, ...]) -> None:
        self.mech = mech
        self.plan = orientation_plan(mech)
        self.frame = output_frame(mech)
        self.torsion = float(torsion)
        self.mode = tuple(int(m) for m in mode)
        self.kinds = kinds
        arb = _flint().arb
        # Q: Gram-Schmidt in Arb of the float frame's columns, so that the chart proved is that
        # of an exactly orthonormal frame (within rounding of the workspace's float Q)
        basis = np.asarray(self.frame.basis, dtype=float)
        z = [arb(float(x)) for x in basis[:, 2]]
        z = [x / (_sq(z[0]) + _sq(z[1]) + _sq(z[2])).sqrt() for x in z]
        x0 = [arb(float(x)) for x in basis[:, 0]]
        dz = _dot(x0, z)
        xv = [x0[i] - dz * z[i] for i in range(3)]
        xv = [v / (_sq(xv[0]) + _sq(xv[1]) + _sq(xv[2])).sqrt() for v in xv]
        yv = _cross(z, xv)
        self.q = [[xv[r], yv[r], z[r]] for r in range(3)]
        self.unit = [list(v) for v in _unit_axes(mech)]
        u = self.unit
        # the legs' arcs from the file's axes, in Arb
        self.cos = {leg.number: (_dot(u[leg.base], u[leg.middle]), _dot(u[leg.middle], u[leg.tip]))
                    for leg in self.plan.legs}

    def enclose(self, box: Box) -> str:
        """``free``, ``unassembled`` (some leg proved not to reach anywhere in the box) or ``open``."""
        arb = _flint().arb
        (t0, t1), (p0, p1) = box
        theta, phi = degree_ball(t0, t1), degree_ball(p0, p1)
        ct, cp = degree_ball(0.5 * (t0 + t1), 0.5 * (t0 + t1)), degree_ball(0.5 * (p0 + p1), 0.5 * (p0 + p1))
        d = [theta - ct, phi - cp]
        th = Dual(theta, [arb(1), arb(0)], ct, d)
        ph = Dual(phi, [arb(0), arb(1)], cp, d)
        sig = degree_ball(self.torsion, self.torsion)
        sp, cph = ph.sin_cos()
        st, cth = th.sin_cos()
        rest = Dual(sig - phi, [arb(0), arb(-1)], sig - cp, d)  # sigma - phi
        sr, cr = rest.sin_cos()
        local = _mul(_mul(_rot_z(tight(cph), tight(sp)), _rot_y(tight(cth), tight(st))), _rot_z(tight(cr), tight(sr)))
        q = self.q
        qt = [[q[c][r] for c in range(3)] for r in range(3)]
        rot = _mul(_mul(q, local), qt)
        axes: list[Any] = [None] * len(self.mech.joints)
        for j, jt in enumerate(self.mech.joints):
            if self.mech.frame in jt.links:
                axes[j] = self.unit[j]
        for j in self.plan.tips:
            u = self.unit[j]
            axes[j] = [tight(rot[r][0] * u[0] + rot[r][1] * u[1] + rot[r][2] * u[2]) for r in range(3)]
        for leg, label in zip(self.plan.legs, self.mode):
            a, t = axes[leg.base], axes[leg.tip]
            c_a, c_t = self.cos[leg.number]
            g = tight(_dot(a, t))
            den = tight(1 - _sq(g))
            if not den > 0:
                return "open"  # the tip may meet the base (a self-motion of the leg)
            ca = tight((c_a - c_t * g) / den)
            cb = tight((c_t - c_a * g) / den)
            disc = tight(1 - _sq(ca) - _sq(cb) - 2 * ca * cb * g)
            if disc < 0:
                return "unassembled"
            if not disc > 0:
                return "open"
            c = tight(float(label) * (disc / den).sqrt())
            at = [tight(x) for x in _cross(a, t)]
            axes[leg.middle] = [tight(ca * a[i] + cb * t[i] + c * at[i]) for i in range(3)]
        axes = [[tight(x) for x in v] for v in axes]
        f_i, f_ii = _measures(self.mech, axes, self.kinds)
        for f in (f_i, f_ii):
            if f is not None:
                v = value(tight(f))
                if not (v > 0 or v < 0):
                    return "open"
        return "free"

    # ------------------------------------------------------------ floats, for the witnesses
    def poses(self, points: FloatArray) -> FloatArray:
        """Float poses (N, J, 3) at (tilt, azimuth) points in degrees; NaN where a leg does not reach."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        rot = tt_matrix(self.frame, np.radians(pts[:, 1]), np.radians(pts[:, 0]),
                        np.full(len(pts), math.radians(self.torsion)))
        axes = tip_axes(self.mech, self.plan, rot, None)
        for leg, label in zip(self.plan.legs, self.mode):
            plus, minus, _ = dyad_solutions(leg, axes)
            axes[:, leg.middle, :] = plus if label == 1 else minus
        return np.asarray(axes)


class _ChartSearcher(Searcher):
    """The witness search of :class:`Searcher` over (tilt, azimuth) points."""

    def __init__(self, chart: _Chart, types: tuple[str, ...]) -> None:
        super().__init__(chart.mech, None, np.zeros(2), [0, 1], types)  # type: ignore[arg-type]
        self.chart = chart

    def axes(self, points: FloatArray) -> FloatArray:
        points = np.asarray(points, dtype=float)
        ax = self.chart.poses(points.reshape(-1, 2))
        return ax.reshape(*points.shape[:-1], *ax.shape[-2:])


@dataclass
class AroundOrientation:
    """The largest certified free tilt at one torsion, in one working mode (degrees).

    Attributes
    ----------
    torsion : float
    mode : tuple of int
        One sign per leg (the side of det[a, t, m]).
    radius : float
        Every orientation of tilt below this (any azimuth) lies in a free box.
    witness : dict or None
        ``{"tilt": deg, "azimuth": deg}`` of the nearest singular witness found.
    limit : str
        ``singular``, ``undecided``, ``unassembled`` or ``search``.
    bound : tuple of (float, float) or None
        The (tilt, azimuth) box that bounds the radius.
    types : tuple of str
    min_width : float
    seconds : float
    """

    torsion: float
    mode: tuple[int, ...]
    radius: float
    witness: dict[str, float] | None
    limit: str
    bound: Box | None
    types: tuple[str, ...]
    min_width: float
    seconds: float

    def as_dict(self) -> dict[str, Any]:
        """The JSON of ``spherikin certify --around-orientation --json`` (docs/json.md)."""
        bound = None if self.bound is None else {"tilt": list(self.bound[0]), "azimuth": list(self.bound[1])}
        return {"around_orientation": {"tilt": 0.0, "torsion": self.torsion}, "mode": list(self.mode),
                "types": list(self.types), "min_width_deg": self.min_width, "radius": self.radius,
                "witness": self.witness, "limit": self.limit, "bound": bound, "seconds": self.seconds}


def certify_orientation(mech: Mechanism, *, torsion: float = 0.0, mode: Sequence[int] | None = None,
                        types: Sequence[str] = ("II",), min_width: float = 0.05,
                        max_tilt: float = 90.0) -> AroundOrientation:
    """The largest tilt r (degrees) such that every orientation of tilt below r, at this
    torsion and in this working mode, is certified free.

    Parameters
    ----------
    mech : Mechanism
        Output link relative to the frame, every leg an RRR dyad.
    torsion : float
        Degrees (the home orientation is tilt 0 at this torsion).
    mode : sequence of int, optional
        One sign per leg (default the file's working mode).
    types : sequence of {"I", "II"}
    min_width : float
        Degrees; boxes are split until no wider.
    max_tilt : float
        Degrees; the search stops there.

    Raises
    ------
    InputError
        Where the mechanism is not of this kind, or for bad numbers.
    """
    from .pave import _check_width, _split, _width, check_types

    start = time.perf_counter()
    kinds = check_types(types)
    width = _check_width(min_width)
    if not (math.isfinite(float(torsion)) and math.isfinite(float(max_tilt)) and 0 < float(max_tilt) <= 180):
        raise InputError(f"expected a finite torsion and a tilt bound in (0, 180], got {torsion}, {max_tilt}",
                         "around_orientation")
    plan = orientation_plan(mech)
    if mode is None:
        mode = tuple(leg.file_branch or 1 for leg in plan.legs)
    mode = tuple(int(m) for m in mode)
    if len(mode) != len(plan.legs) or any(m not in (1, -1) for m in mode):
        raise InputError(f"expected one sign (+1 or -1) per leg, {len(plan.legs)} of them, got {list(mode)}", "mode")
    chart = _Chart(mech, float(torsion), mode, kinds)
    search = _ChartSearcher(chart, kinds)
    counter = itertools.count()
    whole: Box = ((0.0, float(max_tilt)), (-180.0, 180.0))
    heap: list[tuple[float, int, Box]] = [(0.0, next(counter), whole)]
    radius, limit, witness, bound = float(max_tilt), "search", None, None
    looked = 0
    while heap:
        dist, _, b = heapq.heappop(heap)
        if limit != "search" and (witness is not None or looked > 50 or dist > radius + 5 * width):
            break  # the radius is set; only the nearest boxes beyond it are searched for a witness
        kind = chart.enclose(b)
        if kind == "free":
            continue
        if kind == "open" and _width(b) > width:
            for child in _split(b):
                heapq.heappush(heap, (child[0][0], next(counter), child))
            continue
        found = search.witnesses([b])[0] if kind == "open" else None
        if limit == "search":
            radius, bound = dist, b
            limit = "singular" if found is not None else ("unassembled" if kind == "unassembled" else "undecided")
        if found is not None and witness is None:
            witness = {"tilt": float(found[0]), "azimuth": float(found[1])}
        looked += 1
    return AroundOrientation(float(torsion), mode, float(radius), witness, limit, bound, kinds, width,
                             time.perf_counter() - start)


__all__ = ["AroundOrientation", "certify_orientation", "orientation_plan"]
