"""The singularity curves of a workspace grid, traced by continuation, and the largest
singularity-free region about the home output.

Two signed functions of the output, both smooth where the legs reach:

* type II, per working mode: det A (:func:`~spherikin.workspace.jacobian.leg_matrices`),
  which changes sign across a parallel singularity;
* type I, per dyad leg: the discriminant D of its circle intersection, positive where the
  leg has two branches, zero where they meet (the leg folded or stretched, det B = 0) and
  negative beyond, where it cannot reach. It does not depend on the working mode: a type I
  curve bounds every mode's workspace at once. D is evaluated only where the other legs
  reach.

Seeds are the grid edges where a function changes sign; from each seed not yet on a
traced curve, :func:`spherikin.sweeps.curves.trace_curve` follows the curve. An output
link's curves are traced in the plane (x, y) = theta (cos phi, sin phi) of the polar map
(smooth through zero tilt), a point output's in (azimuth, elevation). A type I point is
then moved along the gradient of D onto the fold's side (-1e-13 <= D <= -1e-14, within
1e-12 of the curve), where the closed form takes the touching leg: det B is 0 there to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from ..sweeps.curves import trace_curve
from ..sweeps.locate import Unassembled
from .follow import TracedDetA, mode_states
from .grid import Evaluator, WorkspaceSpec, solved_numerically
from .jacobian import has_leg_matrices, leg_matrices
from .legs import to_frame
from .scalar import ScalarLegs

FloatArray = NDArray[np.float64]

#: The fold's side a type I point is put on: -FOLD_SIDE <= D <= -FOLD_SIDE / 10.
FOLD_SIDE = 1e-13


@dataclass(frozen=True)
class Seed:
    """A grid edge crossed by a curve: its kind, mode (-1: every mode) and leg (0: none),
    the edge's ends (chart coordinates, radians) and the function's values there."""

    kind: str
    mode: int
    leg: int
    a: tuple[float, float]
    b: tuple[float, float]
    fa: float
    fb: float
    start: Any = None  # numeric legs (type II): (q, axes) per leg index of the mode at a

    def guess(self) -> FloatArray:
        t = self.fa / (self.fa - self.fb)
        return np.asarray(self.a) + t * (np.asarray(self.b) - np.asarray(self.a))


@dataclass(frozen=True)
class Curve:
    """One traced curve: kind ``"I"`` or ``"II"``, mode index (-1: every mode), leg (0:
    none) and its points in chart coordinates (m, 2), radians."""

    kind: str
    mode: int
    leg: int
    points: FloatArray


def edge_seeds(spec: WorkspaceSpec, rows: slice, data: dict[str, FloatArray],
               previous: dict[str, FloatArray] | None) -> list[Seed]:
    """Seeds of the rows' edges (and of those to the previous block's last row).

    Parameters
    ----------
    data, previous : dict
        The ``seeds`` of :func:`~spherikin.workspace.grid.compute_rows` for the rows and
        for the block before them (None for the first).
    """
    radial = np.radians(spec.radial.degrees)
    azimuth = np.radians(spec.azimuth.degrees)
    start = rows.start
    blocks = {k: v for k, v in data.items() if k != "numeric"}
    numeric = dict(data.get("numeric", {}))
    if previous is not None:
        blocks = {k: np.concatenate([previous[k][-1:], v], axis=0) for k, v in blocks.items()}
        numeric = {k: np.concatenate([previous["numeric"][k][-1:], v], axis=0) for k, v in numeric.items()}
        start -= 1
    disc = blocks["discriminant"]
    n_legs = disc.shape[-1]
    with np.errstate(invalid="ignore"):
        legs_ok = ~np.isfinite(disc) | (disc >= -1e-12)  # NaN: not a dyad (not checked)
    out: list[Seed] = []
    for kind, values in (("II", blocks["det_A"]), ("I", disc)):
        for k in range(values.shape[-1]):
            f = values[..., k]
            if kind == "II":
                ok = blocks["reachable"][..., k] & np.isfinite(f)
            else:  # the other legs must reach
                others = [j for j in range(n_legs) if j != k]
                ok = np.all(legs_ok[..., others], axis=-1) & np.isfinite(f)
            for axis in (0, 1):
                lo: list[slice] = [slice(None), slice(None)]
                hi: list[slice] = [slice(None), slice(None)]
                lo[axis], hi[axis] = slice(0, -1), slice(1, None)
                fa, fb = f[tuple(lo)], f[tuple(hi)]
                cross = ok[tuple(lo)] & ok[tuple(hi)] & (np.sign(fa) * np.sign(fb) < 0)
                for i, j in zip(*np.nonzero(cross)):
                    i2, j2 = (i + 1, j) if axis == 0 else (i, j + 1)
                    state = None
                    if kind == "II" and numeric:
                        state = mode_states(spec, {n: cells[i, j] for n, cells in numeric.items()}, k)
                        if state is None:
                            continue
                    out.append(Seed(kind, k if kind == "II" else -1, 0 if kind == "II" else k + 1,
                                    (float(radial[start + i]), float(azimuth[j])),
                                    (float(radial[start + i2]), float(azimuth[j2])),
                                    float(fa[i, j]), float(fb[i, j]), state))
    return out


class Charts:
    """Chart coordinates <-> the tracing plane, and the signed functions on it."""

    def __init__(self, ev: Evaluator, spec: WorkspaceSpec) -> None:
        self.ev = ev
        self.spec = spec
        self.polar = ev.plan.kind == "orientation"
        r = np.radians([spec.radial.start, spec.radial.stop])
        a = np.radians([spec.azimuth.start, spec.azimuth.stop])
        self.radial_range = (float(r[0]), float(r[1]))
        self.azimuth_range = (float(a[0]), float(a[1]))
        self.full = spec.azimuth.stop - spec.azimuth.start >= 360.0 - 1e-9
        self.scalar = ScalarLegs(ev)
        if self.polar:
            self.lower = np.array([-r[1], -r[1]])
            self.upper = np.array([r[1], r[1]])
        else:
            self.lower = np.array([a[0], r[0]])
            self.upper = np.array([a[1], r[1]])

    def to_plane(self, chart: FloatArray) -> FloatArray:
        """(radial, azimuth) -> the tracing plane."""
        radial, azimuth = chart[..., 0], chart[..., 1]
        if self.polar:
            return np.stack([radial * np.cos(azimuth), radial * np.sin(azimuth)], axis=-1)
        return np.stack([azimuth, radial], axis=-1)

    def to_chart(self, plane: FloatArray) -> FloatArray:
        """The tracing plane -> (radial, azimuth), the azimuth in the grid's range where it can be."""
        if self.polar:
            radial = np.hypot(plane[..., 0], plane[..., 1])
            azimuth = np.arctan2(plane[..., 1], plane[..., 0])
            lo = self.azimuth_range[0]
            azimuth = np.where(azimuth < lo - 1e-12, azimuth + 2 * math.pi, azimuth)
            return np.stack([radial, azimuth], axis=-1)
        return np.stack([plane[..., 1], plane[..., 0]], axis=-1)

    def inside(self, chart: FloatArray) -> bool:
        r, a = float(chart[0]), float(chart[1])
        if not self.radial_range[0] - 1e-12 <= r <= self.radial_range[1] + 1e-12:
            return False
        return self.full or self.azimuth_range[0] - 1e-12 <= a <= self.azimuth_range[1] + 1e-12

    def function(self, kind: str, mode: int, leg: int) -> Callable[[FloatArray], float]:
        """The signed function g(plane point) of a curve (plain floats,
        :class:`~spherikin.workspace.scalar.ScalarLegs`); NaN outside its domain."""
        legs = self.scalar
        branch = self.spec.modes[mode] if kind == "II" else ()
        polar = self.polar
        r_lo, r_hi = self.radial_range
        a_lo, a_hi = self.azimuth_range
        full = self.full

        def g(plane: FloatArray) -> float:
            x, y = float(plane[0]), float(plane[1])
            if polar:
                radial, azimuth = math.hypot(x, y), math.atan2(y, x)
                if azimuth < a_lo - 1e-12:
                    azimuth += 2 * math.pi
            else:
                radial, azimuth = y, x
            if not r_lo - 1e-12 <= radial <= r_hi + 1e-12 or not (full or a_lo - 1e-12 <= azimuth <= a_hi + 1e-12):
                return math.nan
            sols = legs.solve(legs.target(radial, azimuth))
            if kind == "II":
                return legs.det_a(sols, branch)
            for k, sol in enumerate(sols):
                if k != leg - 1 and sol is not None and not sol[4] >= -1e-12:
                    return math.nan
            own = sols[leg - 1]
            return math.nan if own is None else own[4]
        return g


def _root_on_edge(g: Callable[[FloatArray], float], charts: Charts, seed: Seed) -> FloatArray | None:
    a, b = np.asarray(seed.a), np.asarray(seed.b)

    def along(t: float) -> float:
        v = g(charts.to_plane(a + t * (b - a)))
        if not math.isfinite(v):
            raise Unassembled
        return v

    try:
        t = brentq(along, 0.0, 1.0, xtol=1e-15, maxiter=200)
    except (ValueError, RuntimeError, Unassembled):
        return None
    return np.asarray(charts.to_plane(a + t * (b - a)))


def _to_fold_side(g: Callable[[FloatArray], float], p: FloatArray, scale: float) -> FloatArray:
    """Move a point of a type I curve so that -FOLD_SIDE <= D <= -FOLD_SIDE / 10 (Newton on D), a
    margin that the rounding of the file's degrees (about 1e-15 in D) does not cross."""
    for _ in range(8):
        d = g(p)
        if not math.isfinite(d) or -FOLD_SIDE <= d <= -0.1 * FOLD_SIDE:  # a margin for the file's rounding
            return p
        eps = 1e-7 * scale
        grad = np.array([(g(p + e) - g(p - e)) / (2 * eps) for e in (np.array([eps, 0.0]), np.array([0.0, eps]))])
        n2 = float(grad @ grad)
        if not math.isfinite(n2) or n2 == 0.0:
            return p
        p = p - (d + 0.5 * FOLD_SIDE) / n2 * grad
    return p


def trace_all(ev: Evaluator, spec: WorkspaceSpec, seeds: Sequence[Seed],
              progress: Callable[[int, int], None] | None = None) -> list[Curve]:
    """The curves through the seeds: one continuation per curve, seeds on a traced curve skipped."""
    if not has_leg_matrices(ev.mech, ev.plan):
        seeds = [s for s in seeds if s.kind == "I"]
    charts = Charts(ev, spec)
    size = float(np.max(charts.upper - charts.lower))
    grid_step = math.radians(min(spec.radial.step, spec.azimuth.step if not charts.polar else spec.radial.step))
    near = 0.75 * grid_step
    step = max(0.5 * grid_step / size, 1e-4)
    curves: list[Curve] = []
    done = 0
    for seed in seeds:
        done += 1
        if progress is not None:
            progress(done, len(seeds))
        guess = charts.to_plane(seed.guess())
        same = [c for c in curves if (c.kind, c.mode, c.leg) == (seed.kind, seed.mode, seed.leg)]
        if any(len(c.points) and _distance(guess, c.points) < near for c in same):
            continue
        refresh = None
        g: Callable[[FloatArray], float]
        if seed.kind == "II" and seed.start is not None:  # numeric legs: continued along the curve
            traced = TracedDetA(ev, spec.modes[seed.mode], charts.to_chart, charts.inside,
                                charts.to_plane(np.asarray(seed.a)),
                                *seed.start)
            g, refresh = traced, traced.refresh
        else:
            g = charts.function(seed.kind, seed.mode, seed.leg)
        start = _root_on_edge(g, charts, seed)
        if start is None or (refresh is not None and not traced.reset(start)):
            continue
        pts = trace_curve(g, start, charts.lower, charts.upper, step, refresh=refresh)
        if seed.kind == "I":
            pts = np.array([_to_fold_side(g, p, size) for p in pts]) if len(pts) else pts
        if len(pts):
            curves.append(Curve(seed.kind, seed.mode, seed.leg, np.asarray(pts)))
    return curves


def _distance(p: FloatArray, curve: FloatArray) -> float:
    if len(curve) == 1:
        return float(np.linalg.norm(curve[0] - p))
    a, b = curve[:-1], curve[1:]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(p - (a + t[:, None] * ab), axis=-1)))


def chart_points(ev: Evaluator, spec: WorkspaceSpec, curve: Curve) -> FloatArray:
    """A curve's points as (radial, azimuth), radians."""
    return np.asarray(Charts(ev, spec).to_chart(curve.points))


# ---------------------------------------------------------------------- self-motions
@dataclass(frozen=True)
class SingularPoint:
    """An isolated singular output of the grid's slice: a dyad leg whose tip axis meets its
    base axis (sign +1) or is antipodal to it (-1), where the arcs let the middle axis turn
    about them (a self-motion; the Agile Eye's six singularity curves of the orientation
    space cross a torsion slice at such points). `type` is the rank truth of a pose there."""

    leg: int
    sign: int
    chart: FloatArray
    type: str


def self_motion_candidates(spec: WorkspaceSpec, rows: slice, data: dict[str, FloatArray]) -> list[tuple[int, int, FloatArray]]:
    """Samples of the rows within two grid steps of a leg's base and tip axes meeting:
    (leg number, sign, chart point)."""
    radial = np.radians(spec.radial.degrees[rows])
    azimuth = np.radians(spec.azimuth.degrees)
    near = math.radians(2.0 * max(spec.radial.step, spec.azimuth.step))
    align = data["alignment"]
    out = []
    with np.errstate(invalid="ignore"):
        close = np.abs(align) >= math.cos(near)
    for i, j, k in zip(*np.nonzero(close)):
        out.append((int(k) + 1, int(np.sign(align[i, j, k])), np.array([radial[i], azimuth[j]])))
    return out


def self_motion_points(ev: Evaluator, spec: WorkspaceSpec, candidates: Sequence[tuple[int, int, FloatArray]],
                       tol: float) -> list[SingularPoint]:
    """The self-motion points near the candidates: t = +-a solved by least squares in the
    tracing plane (to 1e-12), where the arcs allow it and the other legs reach."""
    from scipy.optimize import least_squares

    from ..backends import analyze_poses
    from ..kinematics.singularity import TYPE_NAMES

    charts = Charts(ev, spec)
    found: list[SingularPoint] = []
    legs = {leg.number: leg for leg in ev.plan.legs}
    for number, sign, chart in candidates:
        leg = legs[number]
        if abs(leg.cos_tip - sign * leg.cos_base) > 1e-9:
            continue  # the middle axis cannot be at both arcs from one axis: unreachable there
        a = ev.mech.axes[leg.base]

        def residual(plane: FloatArray, leg: Any = leg, a: FloatArray = a, sign: int = sign) -> FloatArray:
            c = charts.to_chart(plane)
            rotation, point = ev.targets(c[0], c[1])
            t = (rotation @ ev.mech.axes[leg.tip]) if rotation is not None else point
            assert t is not None
            return np.asarray(t - sign * a)

        sol = least_squares(residual, charts.to_plane(chart), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        c = charts.to_chart(sol.x)
        if np.linalg.norm(sol.fun) > 1e-12 or not charts.inside(c):
            continue
        if any(p.leg == number and np.linalg.norm(charts.to_plane(p.chart) - sol.x) < 1e-7 for p in found):
            continue
        found.append(SingularPoint(number, sign, c, _self_motion_type(ev, spec, leg, c, tol, analyze_poses,
                                                                        TYPE_NAMES)))
    return found


def _self_motion_type(ev: Evaluator, spec: WorkspaceSpec, leg: Any, chart: FloatArray, tol: float,
                      analyze: Any, names: Sequence[str]) -> str:
    """The rank truth at a pose of the self-motion (the middle axis at its arc from a, turned
    as at a nearby output; the other legs as in the first mode)."""
    rotation, point = ev.targets(chart[0], chart[1])
    base, sols, _ok = ev.legs(rotation, point)
    a = base[leg.base]
    w = np.cross(a, np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0]))
    w /= np.linalg.norm(w)
    m = leg.cos_base * a + math.sqrt(max(0.0, 1.0 - leg.cos_base ** 2)) * w
    k = ev.plan.legs.index(leg)
    numeric = [solved_numerically(other, ev.method) for other in ev.plan.legs]
    if numeric[k]:  # a dyad solved numerically: its one solution, the middle axis at m
        ax = np.full_like(base, np.nan)
        ax[[leg.base, leg.middle, leg.tip]] = base[leg.base], m, base[leg.tip]
        sols[k] = np.empty((), dtype=object)
        sols[k][()] = [(ax, None)]
    else:
        sols[k] = (m, m, np.array(0.0))
    others = all(len(sol[()]) > 0 if numeric[i] else np.isfinite(sol[0][0])
                 for i, sol in enumerate(sols) if i != k and ev.plan.legs[i].kind == "dyad")
    if not others:
        return "none"
    first = tuple(1 if numeric[i] else label for i, label in enumerate(spec.modes[0]))
    pose = ev.poses(base, sols, np.array(True), [first])[0]
    code = int(analyze(ev.mech, to_frame(ev.mech, pose[None]), tol)["type"][0])
    return names[code] if code >= 0 else "none"


# ---------------------------------------------------------------------- the free region about home
def largest_free_radius(ev: Evaluator, spec: WorkspaceSpec, curves: Sequence[Curve],
                        points: Sequence[SingularPoint] = (), n_rays: int = 360) -> list[float]:
    """Per working mode, the largest r such that every output closer than r to home is
    reachable in the mode and on no singular curve or point (radians): the tilt at the
    spec's torsion for an output link (home: tilt 0), the arc from the file's direction for
    a point output.

    Rays from home at `n_rays` azimuths (bearings) are sampled at the grid's radial step up
    to its largest radius; on each ray the first change of the sign of det A or of a leg's D,
    or of the reach, is located by bisection (to 1e-15 rad); about each ray whose radius is
    a local minimum the bearing is refined (Brent's bounded minimisation, to 1e-12 rad); the
    smallest over the rays, over the points of the mode's traced curves and over the
    self-motion points is returned (the grid's largest radius where nothing bounds it).
    """
    polar = ev.plan.kind == "orientation"
    top = math.radians(spec.radial.stop if polar else 180.0)
    step = math.radians(spec.radial.step)
    radii = np.arange(0.0, top + 1e-12, step)
    if radii[-1] < top - 1e-12:
        radii = np.append(radii, top)
    bearings = np.linspace(-math.pi, math.pi, n_rays, endpoint=False)
    n_modes = len(spec.modes)

    def at(r: FloatArray, beta: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Signs (..., M, 1 + L) of det A and of the legs' D, and the reach (..., M)."""
        if polar:
            rotation, point = ev.targets(r, beta)
        else:
            p0, y2, z2 = ev.frame.basis.T
            d = np.cos(beta)[..., None] * y2 + np.sin(beta)[..., None] * z2
            rotation, point = None, np.cos(r)[..., None] * p0 + np.sin(r)[..., None] * d
        base, sols, ok = ev.legs(rotation, point)
        poses = ev.poses(base, sols, ok, spec.modes)
        det_a, _ = leg_matrices(ev.mech, ev.plan, poses)
        disc = np.repeat(ev.discriminants(base)[..., None, :], n_modes, axis=-2)
        signs = np.sign(np.nan_to_num(np.concatenate([det_a[..., None], disc], axis=-1), nan=0.0))
        return signs, np.repeat(np.asarray(ok)[..., None], n_modes, axis=-1)

    signs, ok = at(radii[:, None], bearings[None, :])  # (R, B, M, 1 + L), (R, B, M)
    ref = signs[0, 0]  # (M, 1 + L)
    home_bad = ~ok[0, 0] | ((ref[:, 0] == 0.0) & has_leg_matrices(ev.mech, ev.plan))
    bad = ~ok | np.any(signs != ref, axis=-1)  # (R, B, M)
    best = np.full(n_modes, top)
    hit_b, hit_m = np.nonzero(bad.any(axis=0))
    if len(hit_b):
        first = np.argmax(bad[:, hit_b, hit_m], axis=0)
        lo, hi = radii[np.maximum(first - 1, 0)], radii[first]
        beta = bearings[hit_b]
        for _ in range(56):  # bisection of every (ray, mode) at once on its first change
            mid = 0.5 * (lo + hi)
            s_mid, ok_mid = at(mid, beta)
            pick = np.arange(len(mid))
            same = ok_mid[pick, hit_m] & np.all(s_mid[pick, hit_m] == ref[hit_m], axis=-1)
            lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
        np.minimum.at(best, hit_m, lo)
        # the rays are a degree apart: refine each mode's smallest radii over the bearing
        span = 2 * math.pi / n_rays
        scalar = ScalarLegs(ev)
        for m in range(n_modes):
            radius = np.full(n_rays, top)
            radius[hit_b[hit_m == m]] = lo[hit_m == m]
            low = (radius <= np.roll(radius, 1)) & (radius <= np.roll(radius, -1)) & (radius < top)
            for k in np.flatnonzero(low & (radius <= radius.min() + span)):
                def along(b: float, m: int = m) -> float:
                    return _ray_radius(scalar, ev, spec.modes[m], ref[m], radii, b)
                found = minimize_scalar(along, bounds=(bearings[k] - span, bearings[k] + span), method="bounded",
                                        options={"xatol": 1e-12})
                best[m] = min(best[m], float(found.fun), float(radius[k]))
    best = np.asarray(bounded_by(ev, spec, [float(b) for b in best], curves, points))
    best[home_bad] = 0.0
    return [float(b) for b in best]


def bounded_by(ev: Evaluator, spec: WorkspaceSpec, radius: Sequence[float], curves: Sequence[Curve],
               points: Sequence[SingularPoint]) -> list[float]:
    """Per mode the smaller of `radius` and of the distances from home of the mode's traced
    curves (and those of every mode) and of the self-motion points (radians)."""
    best = np.array(radius, dtype=float)
    charts = Charts(ev, spec)
    for curve in curves:
        if not len(curve.points):
            continue
        r = float(np.min(_radius(ev, charts, curve.points)))
        if curve.mode == -1:
            best = np.minimum(best, r)
        else:
            best[curve.mode] = min(best[curve.mode], r)
    for p in points:
        best = np.minimum(best, float(_radius(ev, charts, charts.to_plane(p.chart)[None])[0]))
    return [float(b) for b in best]


def _ray_radius(scalar: ScalarLegs, ev: Evaluator, branch: tuple[int, ...], ref: FloatArray, radii: FloatArray,
                beta: float) -> float:
    """The radius of the first change along the ray of bearing `beta` (plain floats), by
    bisection to 1e-15 rad; the last radius where nothing changes."""
    p0, y2, z2 = (tuple(float(c) for c in col) for col in ev.frame.basis.T)

    def same(r: float) -> bool:
        if scalar.point:
            cb, sb, cr, sr = math.cos(beta), math.sin(beta), math.cos(r), math.sin(r)
            sols = scalar.solve(tuple(cr * p0[i] + sr * (cb * y2[i] + sb * z2[i]) for i in range(3)))  # type: ignore[arg-type]
        else:
            sols = scalar.solve(scalar.target(r, beta))
        if any(sol is not None and math.isnan(sol[2][0]) for sol in sols):
            return False
        det_a = scalar.det_a(sols, branch)
        signs = [0.0 if math.isnan(det_a) else math.copysign(1.0, det_a) if det_a else 0.0]
        signs += [0.0 if sol is None or math.isnan(sol[4]) else (math.copysign(1.0, sol[4]) if sol[4] else 0.0)
                  for sol in sols]
        return bool(np.all(np.asarray(signs) == ref))

    for i in range(1, len(radii)):
        if not same(float(radii[i])):
            lo, hi = float(radii[i - 1]), float(radii[i])
            for _ in range(56):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if same(mid) else (lo, mid)
            return lo
    return float(radii[-1])


def _radius(ev: Evaluator, charts: Charts, plane: FloatArray) -> FloatArray:
    """The distance from home of points of the tracing plane (tilt; a point's arc from p0)."""
    if ev.plan.kind == "orientation":
        return np.asarray(np.hypot(plane[:, 0], plane[:, 1]))
    chart = np.asarray(charts.to_chart(plane))
    p = ev.targets(chart[:, 0], chart[:, 1])[1]
    assert p is not None
    return np.asarray(np.arccos(np.clip(p @ ev.frame.basis[:, 0], -1.0, 1.0)))
