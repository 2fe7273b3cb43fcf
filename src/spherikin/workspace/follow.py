"""Numerically solved legs followed by continuation: the type II function of a mode along a
traced curve, and the largest singularity-free region about home by rays.

A working mode of a mechanism whose legs are solved numerically is one solution per leg
(its label, :mod:`spherikin.workspace.labels`). Between nearby outputs the mode's solution
of each such leg is **continued**: Gauss-Newton from the tree angles it has at the nearby
output (:func:`~spherikin.workspace.numeric.polish`), accepted where the residual is
below :data:`~spherikin.workspace.numeric.RESIDUAL_TOL` and no joint axis of the leg moved
more than :data:`JUMP` (else the step is halved, up to :data:`HALVINGS` times, on a ray; the solution
is lost where it does not converge: the leg folds). Dyads solved in closed form take the mode's sign.

* **Type II curves**: det A of the mode's pose at an output, the pose continued from the
  last point of the curve (or its seed, the grid sample where the curve's seed edge
  starts), is the signed function :func:`~spherikin.sweeps.curves.trace_curve` follows.
* **The free region**: 360 rays from home, each mode's solution at home (carried from the
  file's output) continued outwards in steps of :data:`MARCH_STEP`; on each ray the first
  change of the signs of det A, of the closed-form dyads' discriminants and of the numeric
  legs' closure determinants (:func:`~spherikin.workspace.numeric.leg_determinant`), or
  the loss of the solution, is located by bisection (to 1e-15 rad), each half continued
  from the side that keeps the signs; about each ray whose radius is a strict local
  minimum (up to :data:`REFINED`, within a ray's spacing of the smallest) the bearing is
  refined (brackets of 65 bearings, all at once, shrunk 32-fold 4 times, to about 5e-8
  rad: the radius, smooth at its minimum, is then within about 1e-14 of it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .grid import Evaluator, WorkspaceSpec, solved_numerically
from .ik import RIGID_TOL
from .jacobian import has_leg_matrices, leg_matrices
from .legs import dyad_solutions, rigid_residual, tip_axes
from .numeric import leg_determinant, polish

FloatArray = NDArray[np.float64]

#: A continued solution is lost where a joint axis of the leg moves more than this (the
#: sup norm of the axes' change) from the start.
JUMP = 0.5
#: A traced point the legs do not reach from the reference in one step is reached in this
#: many along the segment from it.
WALK = 8
#: The rays' continuation step, degrees (halved where a leg jumps, at most HALVINGS times).
MARCH_STEP = 2.0
HALVINGS = 20
#: The local minima over the bearing refined per mode, at most (the smallest first), and
#: the rounds of their refinement.
REFINED = 8
REFINE_ROUNDS = 4


class ModeFollower:
    """One working mode's poses at batches of outputs, its numeric legs continued from given
    tree angles."""

    def __init__(self, ev: Evaluator, branch: Sequence[int]) -> None:
        self.ev = ev
        self.branch = tuple(branch)
        self.numeric = [k for k, leg in enumerate(ev.plan.legs) if solved_numerically(leg, ev.method)]

    def targets(self, radial: FloatArray, azimuth: FloatArray) -> tuple[FloatArray | None, FloatArray | None]:
        if self.ev.plan.kind == "orientation":
            return self.ev.targets(radial, azimuth)
        p0, y2, z2 = self.ev.frame.basis.T  # a point: the arc `radial` from p0 towards bearing `azimuth`
        d = np.cos(azimuth)[..., None] * y2 + np.sin(azimuth)[..., None] * z2
        return None, np.cos(radial)[..., None] * p0 + np.sin(radial)[..., None] * d

    def at(self, rotation: FloatArray | None, point: FloatArray | None, q: dict[int, FloatArray],
           ref: dict[int, FloatArray]) -> tuple[FloatArray, dict[int, FloatArray], dict[int, FloatArray],
                                                NDArray[np.bool_]]:
        """Poses (B, J, 3) at B outputs, the numeric legs continued from q (per leg (B, n)),
        with their axes at the starts `ref` (per leg (B, J, 3)); the new q and axes per leg,
        and where the mode reaches."""
        ev = self.ev
        base = tip_axes(ev.solver, ev.plan, rotation, point)
        ok = np.ones(base.shape[0], dtype=bool)
        self.jumped = np.zeros(base.shape[0], dtype=bool)  # converged, but a leg moved more than JUMP
        out = base.copy()
        new_q, new_ax = {}, {}
        for k, leg in enumerate(ev.plan.legs):
            if k in self.numeric:
                qk, ax, good = polish(ev.solver, ev.plan, leg, rotation, point, q[k])
                js = list(leg.joints)
                with np.errstate(invalid="ignore"):
                    moved = np.max(np.abs(ax[:, js] - ref[k][:, js]), axis=(-1, -2))
                self.jumped |= good & ~(moved <= JUMP)
                good &= moved <= JUMP
                ok &= good
                new_q[k], new_ax[k] = qk, ax
                take = np.isfinite(ax[..., 0])
                out[take] = ax[take]
            elif leg.kind == "dyad":
                plus, minus, _d = dyad_solutions(leg, base)
                m = plus if self.branch[k] == 1 else minus
                ok &= np.isfinite(m[..., 0])
                out[:, leg.middle] = m
            else:
                ok &= np.abs(rigid_residual(leg, base)) <= RIGID_TOL
        if rotation is not None:
            for j in ev.plan.direct:
                u0 = ev.mech.axes[j]
                ok &= np.linalg.norm(rotation @ u0 - u0, axis=-1) <= RIGID_TOL
        out[~ok] = np.nan
        return out, new_q, new_ax, ok

    def signs(self, rotation: FloatArray | None, point: FloatArray | None, poses: FloatArray,
              q: dict[int, FloatArray], ok: NDArray[np.bool_]) -> FloatArray:
        """(B, 1 + L): the signs of det A, and per leg of its closure determinant (solved
        numerically: 0 where its solutions meet, or where it moves with the output fixed) or
        its discriminant (a dyad in closed form); 0 where undefined."""
        ev = self.ev
        det_a, _ = leg_matrices(ev.mech, ev.plan, poses)
        cols = [det_a]
        base = tip_axes(ev.solver, ev.plan, rotation, point)
        disc = ev.discriminants(base)
        for k, leg in enumerate(ev.plan.legs):
            if k in self.numeric:
                cols.append(leg_determinant(ev.solver, ev.plan, leg, rotation, point, q[k]))
            elif leg.kind == "dyad":
                cols.append(disc[:, k])
            else:
                cols.append(np.zeros(len(poses)))
        s = np.sign(np.nan_to_num(np.stack(cols, axis=-1), nan=0.0))
        s[~ok] = 0.0
        return s


def mode_states(spec: WorkspaceSpec, labelled: dict[int, list[Any]],
                mode: int) -> tuple[dict[int, FloatArray], dict[int, FloatArray]] | None:
    """The tree angles and axes (per numeric leg, (n,) and (J, 3)) of mode `mode` in
    labelled solutions (per leg index a list of K (axes, q) or None); None where a label
    has no solution."""
    q, ax = {}, {}
    for k, sols in labelled.items():
        label = spec.modes[mode][k]
        entry = sols[label - 1] if label - 1 < len(sols) else None
        if entry is None:
            return None
        ax[k], q[k] = np.asarray(entry[0]), np.asarray(entry[1])
    return q, ax


class TracedDetA:
    """det A of one mode along a traced curve (plain floats in, the tracing plane's
    points): the numeric legs continued from the reference nearest the point, the seed's
    or the last curve point's (:meth:`refresh`)."""

    def __init__(self, ev: Evaluator, branch: Sequence[int], to_chart: Callable[[FloatArray], FloatArray],
                 inside: Callable[[FloatArray], bool], plane: FloatArray, q: dict[int, FloatArray],
                 ax: dict[int, FloatArray]) -> None:
        self.follow = ModeFollower(ev, branch)
        self.to_chart, self.inside = to_chart, inside
        self.matrices = has_leg_matrices(ev.mech, ev.plan)
        self.refs = [(np.asarray(plane, float), q, ax)]  # the seed's, then the last point's

    def _nearest(self, plane: FloatArray) -> tuple[FloatArray, dict[int, FloatArray], dict[int, FloatArray]]:
        return min(self.refs, key=lambda r: float(np.linalg.norm(r[0] - plane)))

    def solve(self, plane: FloatArray) -> tuple[float, dict[int, FloatArray], dict[int, FloatArray]] | None:
        """det A at `plane` and the legs' solutions there: continued from the nearest
        reference in one step, else in :data:`WALK` steps along the segment from it."""
        start, q, ax = self._nearest(plane)
        plane = np.asarray(plane, float)
        if not self.matrices or not self.inside(self.to_chart(plane)):  # outside the grid (as the closed form)
            return None
        got = self._step(plane, q, ax)
        if got is None and float(np.linalg.norm(plane - start)) > 1e-6:
            for t in np.linspace(0.0, 1.0, WALK + 1)[1:]:
                got = self._step(start + t * (plane - start), q, ax)
                if got is None:
                    return None
                q, ax = got[1], got[2]
        return got

    def _step(self, plane: FloatArray, q: dict[int, FloatArray],
              ax: dict[int, FloatArray]) -> tuple[float, dict[int, FloatArray], dict[int, FloatArray]] | None:
        chart = self.to_chart(plane)
        rotation, point = self.follow.ev.targets(np.array([chart[0]]), np.array([chart[1]]))
        poses, nq, nax, ok = self.follow.at(rotation, point, {k: v[None] for k, v in q.items()},
                                            {k: v[None] for k, v in ax.items()})
        if not ok[0]:
            return None
        det_a, _ = leg_matrices(self.follow.ev.mech, self.follow.ev.plan, poses)
        return float(det_a[0]), {k: v[0] for k, v in nq.items()}, {k: v[0] for k, v in nax.items()}

    def __call__(self, plane: FloatArray) -> float:
        got = self.solve(plane)
        return math.nan if got is None else got[0]

    def reset(self, plane: FloatArray) -> bool:
        """Make the seed's reference the solution at `plane` (the seed's root); False where lost."""
        got = self.solve(plane)
        if got is None:
            return False
        self.refs = [(np.asarray(plane, float), got[1], got[2])]
        return True

    def refresh(self, plane: FloatArray) -> None:
        """Continue from the new curve point `plane` (kept beside the seed's reference)."""
        got = self.solve(plane)
        if got is not None:
            self.refs = [self.refs[0], (np.asarray(plane, float), got[1], got[2])]


# ---------------------------------------------------------------------- the free region by rays
def _march(follow: ModeFollower, ref_sign: FloatArray, q0: dict[int, FloatArray], ax0: dict[int, FloatArray],
           radii: FloatArray, beta: FloatArray) -> FloatArray:
    """Per ray (bearings `beta`, B) the radius of the first change (radians), by the
    continuation of the module docstring; the last radius where nothing changes."""
    n = len(beta)
    q = {k: np.repeat(v[None], n, axis=0) for k, v in q0.items()}
    ax = {k: np.repeat(v[None], n, axis=0) for k, v in ax0.items()}
    result = np.full(n, radii[-1])
    live = np.arange(n)
    lo = np.full(n, radii[0])

    def step(idx: NDArray[np.intp], r0: FloatArray, r1: FloatArray) -> tuple[NDArray[np.bool_], dict[int, FloatArray],
                                                                            dict[int, FloatArray]]:
        """Continue rays idx from radius r0 (their state) to r1; a step on which a leg's
        axes move more than JUMP is halved (up to HALVINGS times) rather than taken."""
        cq = {k: v[idx].copy() for k, v in q.items()}
        cax = {k: v[idx].copy() for k, v in ax.items()}
        cur, tgt = np.array(r0, dtype=float), np.array(r1, dtype=float)
        same = np.zeros(len(idx), dtype=bool)
        pending = np.arange(len(idx))
        for _ in range(HALVINGS):
            if not len(pending):
                break
            rotation, point = follow.targets(tgt[pending], beta[idx[pending]])
            poses, nq, nax, ok = follow.at(rotation, point, {k: v[pending] for k, v in cq.items()},
                                           {k: v[pending] for k, v in cax.items()})
            good = ok & np.all(follow.signs(rotation, point, poses, nq, ok) == ref_sign, axis=-1)
            adv = pending[good]
            for k, qk in cq.items():
                qk[adv], cax[k][adv] = nq[k][good], nax[k][good]
            cur[adv] = tgt[adv]
            arrived = adv[tgt[adv] >= r1[adv]]
            same[arrived] = True
            onward = adv[tgt[adv] < r1[adv]]
            tgt[onward] = r1[onward]
            halve = pending[~good & follow.jumped]
            tgt[halve] = 0.5 * (cur[halve] + tgt[halve])
            pending = np.concatenate([onward, halve])
        return same, cq, cax

    hits, brackets = [], []
    for r in radii[1:]:
        if not len(live):
            break
        same, nq, nax = step(live, lo[live], np.full(len(live), r))
        hits.append(live[~same])
        brackets.append(np.full(int((~same).sum()), r))
        keep = same
        for k, qk in q.items():
            qk[live[keep]], ax[k][live[keep]] = nq[k][keep], nax[k][keep]
        lo[live[keep]] = r
        live = live[keep]
    if hits and sum(len(h) for h in hits):  # bisect every bracket (lo kept, hi not) at once
        hit = np.concatenate(hits)
        a, b = lo[hit].copy(), np.concatenate(brackets)
        for _ in range(52):
            mid = 0.5 * (a + b)
            s_mid, mq, max_ = step(hit, a, mid)
            a, b = np.where(s_mid, mid, a), np.where(s_mid, b, mid)
            for k, qk in q.items():  # continue from the side kept
                qk[hit[s_mid]], ax[k][hit[s_mid]] = mq[k][s_mid], max_[k][s_mid]
        result[hit] = a
    return result


def numeric_free_radius(ev: Evaluator, spec: WorkspaceSpec, home: dict[int, list[Any]],
                        n_rays: int = 360) -> list[float]:
    """Per working mode, the radius (radians) of the largest disc about home whose outputs
    the mode reaches by continuation with no sign change (module docstring); 0 where the
    mode has no solution at home or det A is 0 there. The traced curves and self-motion
    points are not included (the caller takes the smaller)."""
    polar = ev.plan.kind == "orientation"
    top = math.radians(spec.radial.stop if polar else 180.0)
    step = math.radians(MARCH_STEP)
    radii = np.arange(0.0, top + 1e-12, step)
    if radii[-1] < top - 1e-12:
        radii = np.append(radii, top)
    bearings = np.linspace(-math.pi, math.pi, n_rays, endpoint=False)
    span = 2 * math.pi / n_rays
    out = []
    for m, branch in enumerate(spec.modes):
        state = mode_states(spec, home, m)
        follow = ModeFollower(ev, branch)
        if state is None:
            out.append(0.0)
            continue
        q0, ax0 = state
        rotation, point = follow.targets(np.zeros(1), np.zeros(1))
        poses, nq, nax, ok = follow.at(rotation, point, {k: v[None] for k, v in q0.items()},
                                       {k: v[None] for k, v in ax0.items()})
        ref = follow.signs(rotation, point, poses, nq, ok)[0]
        if not ok[0] or (ref[0] == 0.0 and has_leg_matrices(ev.mech, ev.plan)):
            out.append(0.0)
            continue
        q0, ax0 = {k: v[0] for k, v in nq.items()}, {k: v[0] for k, v in nax.items()}
        radius = _march(follow, ref, q0, ax0, radii, bearings)
        best = float(radius.min())
        left, right = np.roll(radius, 1), np.roll(radius, -1)
        low = (radius <= left) & (radius <= right) & ((radius < left) | (radius < right)) & (radius < top)
        candidates = np.flatnonzero(low & (radius <= radius.min() + span))
        picked = candidates[np.argsort(radius[candidates])][:REFINED]
        lo_b, hi_b = bearings[picked] - span, bearings[picked] + span
        for _ in range(REFINE_ROUNDS):  # every bracket at once: 65 bearings, shrunk 32-fold about the smallest
            if not len(picked):
                break
            bs = np.linspace(lo_b, hi_b, 65, axis=-1)  # (candidates, 65)
            rs = _march(follow, ref, q0, ax0, radii, bs.ravel()).reshape(bs.shape)
            i = np.argmin(rs, axis=-1)
            best = min(best, float(rs.min()))
            w = (hi_b - lo_b) / 64
            mid = bs[np.arange(len(i)), i]
            lo_b, hi_b = mid - w, mid + w
        out.append(best)
    return out
