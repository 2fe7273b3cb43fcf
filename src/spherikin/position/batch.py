"""Poses for arrays of inputs: exact reachability for one dyad, vectorised continuation.

:func:`solve_inputs_batch` gives for every element what
:func:`~spherikin.position.solve_pose` gives for it, computed for all elements at once.
For a single dyad (the four-bar, slider-crank, 5R) reachability is decided exactly from
the arc between the dyad's known axes sampled along the path with a Lipschitz bound
(:func:`_fast_reachability`), and the pose is the closed form; otherwise (and for
undecided elements) vectorised natural-parameter continuation with per-element adaptive
steps, a step being refused where the sign of det dF/dq_free changes (the two branches
of a fold meet there) or the tangent turns; elements near a branch point or stalled next
to their target are finished by the scalar solver.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import rodrigues_terms
from ..model import Mechanism
from .chain import Chain, chain_of, input_values, solve_stack
from .closed_form import DyadPlan, closed_form_all, closed_form_links, dyad_plan, file_signs
from .continuation import (
    AXIS_STEP_CHORD,
    CORRECTOR_ITERATIONS,
    CORRECTOR_TOL,
    DEFAULT_TOL,
    FIRST_STEP,
    MAX_STEP,
    MAX_TANGENT_TURN,
    solve_from,
)
from .results import BatchSolution

FloatArray = NDArray[np.float64]


def solve_inputs_batch(
    mech: Mechanism,
    values: Mapping[str, ArrayLike],
    *,
    tol: float = DEFAULT_TOL,
    chunk: int = 8192,
) -> BatchSolution:
    """Poses for arrays of inputs, each reached from the file's pose on its branch.

    Each element is what :func:`solve_pose` gives for it (the straight input path from
    the file's pose, stopping at dead centres and branch points), computed for all
    elements at once. For a single RRR dyad (four-bar, slider-crank, 5R driven at the
    frame) the path is decided from the dyad's arc |p q|, which must stay inside
    [|alpha_1 - alpha_2|, alpha_1 + alpha_2]: sampled along the path with a Lipschitz
    bound it proves a path inside or blocked, and the pose is the closed form on the
    file's branch. Other mechanisms, and paths the samples leave undecided (within
    1e-7 rad of a fold), go through natural-parameter continuation with a tangent
    predictor, a vectorised Newton corrector and per-element adaptive steps; a step is
    refused where a joint axis would move by more than 5 degrees, where the tangent turns
    by more than 25 degrees or where det dF/dq_free changes sign (the two branches of a
    fold), so no element changes branch. Elements next to a branch point, or stalled
    within 1e-6 rad of their target, are finished by :func:`solve_pose`. Where the
    closed form applies, the poses are taken from it on the branch found.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to array_like
        Input joint name -> radians from the file's pose; the arrays broadcast to one
        batch shape (...); inputs not named stay at 0.
    tol : float
        Required loop closure error.
    chunk : int
        Elements solved together (bounds the memory).

    Returns
    -------
    BatchSolution
        ``axes`` of shape (..., J, 3), NaN where not reached; ``success`` (...).

    Raises
    ------
    InputError

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> out = solve_inputs_batch(load_mechanism("four-bar"), {"A": np.linspace(0, np.pi, 5)})
    >>> out.axes.shape, bool(out.success.all())
    ((5, 4, 3), True)
    """
    vec, shape = input_values(mech, values)
    chain = chain_of(mech)
    flat = vec.reshape(-1, chain.n_inputs)
    total = flat.shape[0]
    step = max(1, int(chunk))
    rot = np.full((total, chain.n_links, 3, 3), np.nan)
    ok = np.zeros(total, dtype=bool)
    todo = np.ones(total, dtype=bool)
    plan = dyad_plan(mech)
    fast = fast_dyad_data(mech)
    if fast is not None and plan is not None:
        signs = fast[-1]
        for start in range(0, total, max(1, step // 4)):
            sl = np.arange(start, min(total, start + max(1, step // 4)))
            status = _fast_reachability(fast, flat[sl])
            todo[sl] = status == 0
            hit = sl[status == 1]
            if len(hit):
                rot[hit] = closed_form_links(mech, plan, flat[hit], signs)[2]
                ok[hit] = True
    rest = np.nonzero(todo)[0]
    for start in range(0, len(rest), step):
        idx = rest[start:start + step]
        q, good = _continue_batch(mech, chain, flat[idx], tol)
        rot[idx[good]] = chain.rotations(q[good])
        ok[idx[good]] = True
    safe = np.where(ok[:, None, None, None], rot, np.eye(3))
    axes = chain.axes(safe)
    residual = chain.closure(safe)
    if plan is not None and len(rest) and ok[rest].any():
        idx = rest[ok[rest]]
        modes, valid, _ = closed_form_all(mech, plan, flat[idx])
        dist = np.max(np.linalg.norm(modes - axes[idx, None], axis=-1), axis=-1)
        dist = np.where(valid, dist, np.inf)
        best = np.argmin(dist, axis=-1)
        near = dist[np.arange(len(idx)), best] <= 1e-6
        axes[idx[near]] = modes[np.arange(len(idx)), best][near]
    angles = chain.relative_angles(safe, np.arange(chain.n_joints))
    angles[:, chain.inputs] = flat
    ok &= residual <= tol
    axes[~ok] = np.nan
    residual = np.where(ok, residual, np.nan)
    angles[~ok] = np.nan
    return BatchSolution(
        axes=axes.reshape(*shape, chain.n_joints, 3),
        success=ok.reshape(shape),
        residual=residual.reshape(shape),
        joint_angles=angles.reshape(*shape, chain.n_joints),
    )


#: Largest change of the dyad arc |p q| between two samples of the fast batch check (radians).
_FAST_SAMPLE_ARC = 0.05


@lru_cache(maxsize=64)
def fast_dyad_data(mech: Mechanism) -> tuple[Any, ...] | None:
    """What the exact reachability of a single dyad needs (built once per mechanism):
    ``((V_p, input of p), (V_q, input of q), lo, hi, file signs)`` as
    :func:`_fast_reachability` reads it, or None where it does not apply."""
    return _fast_dyad_data(mech, dyad_plan(mech))


def _fast_dyad_data(mech: Mechanism, plan: DyadPlan | None) -> tuple[Any, ...] | None:
    """What the closed-form batch path needs, or None where it does not apply.

    It applies to a single dyad whose two links carry no input joint between them
    (arcs alpha_1 = |p m|, alpha_2 = |m q| fixed), whose known axes p and q are each
    turned by at most one input, and a file pose off the dyad's fold: the four-bar,
    slider-crank and 5R driven at their frame joints.
    """
    if plan is None or len(plan.dyads) != 1:
        return None
    d = plan.dyads[0]
    body = plan.body_of_link
    if sum(1 for b in body if b == d.x) != 1 or sum(1 for b in body if b == d.y) != 1:
        return None
    signs = file_signs(mech, plan)
    if signs is None:
        return None
    a = mech.axes
    jl = mech.topology.joint_links
    alpha1 = math.acos(float(np.clip(a[d.p] @ a[d.m], -1, 1)))
    alpha2 = math.acos(float(np.clip(a[d.m] @ a[d.q], -1, 1)))
    lo, hi = abs(alpha1 - alpha2), min(alpha1 + alpha2, 2 * math.pi - alpha1 - alpha2)
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    parent = {child: (j, par, sign) for j, par, child, sign in plan.inner}

    def chain_to(link: int) -> list[tuple[int, float]]:
        out = []  # (input position, sign), innermost first
        while link in parent:
            j, par, sign = parent[link]
            out.append((pos[j], sign))
            link = par
        return out

    def known_link(j: int, unknown_body: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == unknown_body else int(jl[j, 0])

    chain_p, chain_q = chain_to(known_link(d.p, d.x)), chain_to(known_link(d.q, d.y))
    if len(chain_p) > 1 or len(chain_q) > 1:
        return None
    joints = mech.input_indices
    return (_harmonic(a[d.p], chain_p, a, joints), _harmonic(a[d.q], chain_q, a, joints), lo, hi, signs)


def _harmonic(v: FloatArray, steps: list[tuple[int, float]], axes: FloatArray,
              joints: tuple[int, ...]) -> tuple[FloatArray, int | None]:
    """v carried by at most one input rotation, as v(theta) = V0 + V1 cos(theta) + V2 sin(theta).

    Rodrigues' formula (:func:`spherikin.geometry.rodrigues`) applied to v and sorted by
    harmonics: V0 = k k^T v, V1 = v - V0, V2 = s [k]x v (k the input's axis, s its sign).

    Returns the (3, 3) rows V0, V1, V2 and the input's position (None: v is fixed).
    """
    if not steps:
        return np.stack([v, np.zeros(3), np.zeros(3)]), None
    (k, sign), = steps
    kx, outer = rodrigues_terms(axes[joints[k]])
    along = outer @ v
    return np.stack([along, v - along, sign * (kx @ v)]), k


def _fast_reachability(data: tuple[Any, ...], targets: FloatArray) -> NDArray[np.int8]:
    """Decide the straight paths 0 -> target of a single dyad by the arc |p(t) q(t)|.

    The dyad closes iff lo <= |p q| <= hi (lo = |alpha_1 - alpha_2|, hi =
    min(alpha_1 + alpha_2, 2 pi - alpha_1 - alpha_2)), and the arc changes at most at
    rate L = |input of p| + |input of q| (unit vectors turned about unit axes). Samples
    with margins m_i, m_{i+1} > 0 and m_i + m_{i+1} > L dt prove the interval between
    them inside (reached: 1); a negative margin at a sample proves the path blocked (-1);
    anything else (margins within 1e-7 rad) is left to the numeric continuation (0).
    Undecided paths are sampled four times finer, down to L dt <= 0.003. p . q is
    evaluated from its harmonic expansion (each of p, q turns about one input axis).

    Returns
    -------
    ndarray of int8, shape (B,)
    """
    (vp, kp), (vq, kq), lo, hi = data[0], data[1], data[2], data[3]
    coeff = vp @ vq.T  # coeff[i, j] = Vp_i . Vq_j
    b = targets.shape[0]
    ap = targets[:, kp] if kp is not None else np.zeros(b)
    aq = targets[:, kq] if kq is not None else np.zeros(b)
    speed = np.abs(ap) + np.abs(aq)
    out = np.zeros(b, dtype=np.int8)
    open_ = np.arange(b)
    n = 9
    while len(open_) and n <= 4097:
        t = np.linspace(0.0, 1.0, n)
        thp, thq = t * ap[open_, None], t * aq[open_, None]
        fp = (1.0, np.cos(thp), np.sin(thp))
        fq = (1.0, np.cos(thq), np.sin(thq))
        g = sum(coeff[i, j] * fp[i] * fq[j] for i in range(3) for j in range(3))
        arc = np.arccos(np.clip(g, -1.0, 1.0))  # within 1e-8 rad near 0 and pi: below the margins used
        margin = np.minimum(arc - lo, hi - arc)
        bound = speed[open_, None] / (n - 1) * (1 + 1e-9) + 1e-7
        blocked = np.any(margin < -1e-7, axis=-1)
        inside = np.all(margin > 1e-7, axis=-1) & np.all(margin[:, 1:] + margin[:, :-1] > bound, axis=-1)
        out[open_] = np.where(inside, 1, np.where(blocked, -1, 0))
        # refine the undecided paths while their samples are coarser than the sample arc
        coarse = speed[open_] / (n - 1) > _FAST_SAMPLE_ARC / 16
        open_ = open_[(out[open_] == 0) & coarse]
        n = 4 * (n - 1) + 1
    return out


def _continue_batch(
    mech: Mechanism, chain: Chain, targets: FloatArray, tol: float
) -> tuple[FloatArray, NDArray[np.bool_]]:
    m = targets.shape[0]
    n_j = chain.n_joints
    free, inputs = chain.free, chain.inputs
    q = np.zeros((m, n_j))
    length = np.linalg.norm(targets, axis=-1)
    done = length == 0.0
    failed = np.zeros(m, dtype=bool)
    if not chain.n_free:
        q[:, inputs] = targets
        return q, np.ones(m, dtype=bool)
    t = np.zeros(m)
    h = np.minimum(1.0, FIRST_STEP / np.maximum(length, 1e-300))
    rot0 = chain.rotations(np.zeros(n_j))
    _, jac0 = chain.square(rot0, chain.axes(rot0))
    det0 = np.linalg.det(jac0[:, free])
    if abs(det0) <= 1e-12:  # the file's pose is itself at a dead centre: decide one by one
        failed[:] = ~done
        t[:] = 0.0
    sign0 = np.sign(det0)
    suspect = np.zeros(m, dtype=bool)
    active = ~done & ~failed
    rounds = 0
    while active.any() and rounds < 100_000:
        rounds += 1
        idx = np.nonzero(active)[0]
        qa, ta, ha, d = q[idx], t[idx], h[idx], targets[idx]
        rot = chain.rotations(qa)
        u0 = chain.axes(rot)
        _, jac = chain.square(rot, u0)
        rate = -solve_stack(jac[..., free], np.einsum("kij,kj->ki", jac[..., inputs], d))
        # near a singular pose that is not a fold (dq/dlam bounded, the locked loop equations
        # nearly rank-deficient: a branch point) the scalar solver decides
        la = length[idx]
        tau_lam = 1.0 / np.sqrt(1.0 + np.sum((rate / la[:, None]) ** 2, axis=-1))
        sigma = np.linalg.svd(jac[..., free], compute_uv=False)[:, -1]
        near_branch = (sigma < 1e-3) & (tau_lam > 0.2)
        if near_branch.any():
            suspect[idx[near_branch]] = True
            active = ~done & ~failed & ~suspect
            continue
        tn = np.minimum(ta + ha, 1.0)
        qp = qa.copy()
        qp[:, free] += (tn - ta)[:, None] * rate
        qp[:, inputs] = tn[:, None] * d
        qc = qp.copy()
        conv = np.zeros(len(idx), dtype=bool)
        bad = np.zeros(len(idx), dtype=bool)
        prev = np.full(len(idx), np.inf)
        for it in range(CORRECTOR_ITERATIONS):
            r = chain.rotations(qc)
            f, jc = chain.square(r, chain.axes(r))
            res = np.max(np.abs(f), axis=-1)
            conv |= res <= CORRECTOR_TOL
            work = ~conv & ~bad
            if not work.any():
                break
            delta = -solve_stack(jc[work][:, :, free], f[work])
            size = np.linalg.norm(delta, axis=-1)
            diverge = ~np.isfinite(size) | (size > 1.0) | ((it >= 2) & (size > 0.9 * prev[work]))
            widx = np.nonzero(work)[0]
            bad[widx[diverge]] = True
            keep = widx[~diverge]
            qc[np.ix_(keep, free)] += delta[~diverge]
            prev[keep] = size[~diverge]
        r = chain.rotations(qc)
        uc = chain.axes(r)
        f, jc = chain.square(r, uc)
        res = np.max(np.abs(f), axis=-1)
        conv = ~bad & (res <= 1e-11)
        same_side = np.sign(np.linalg.det(jc[..., free])) == sign0
        small_jump = np.max(np.linalg.norm(uc - u0, axis=-1), axis=-1) <= AXIS_STEP_CHORD
        moved = np.linalg.norm(qp[:, free] - qa[:, free], axis=-1)
        predicted = np.linalg.norm(qc[:, free] - qp[:, free], axis=-1) <= 0.5 * moved + 1e-9
        rate_new = -solve_stack(jc[..., free], np.einsum("kij,kj->ki", jc[..., inputs], d))
        t_old = np.concatenate([rate / la[:, None], np.ones((len(idx), 1))], axis=-1)
        t_new = np.concatenate([rate_new / la[:, None], np.ones((len(idx), 1))], axis=-1)
        turn = np.sum(t_old * t_new, axis=-1) / (np.linalg.norm(t_old, axis=-1) * np.linalg.norm(t_new, axis=-1))
        smooth = turn >= math.cos(MAX_TANGENT_TURN)
        accept = conv & same_side & small_jump & predicted & smooth
        acc = idx[accept]
        q[acc] = qc[accept]
        t[acc] = tn[accept]
        h[acc] = np.minimum(h[acc] * 1.6, MAX_STEP / np.maximum(length[acc], 1e-300))
        rej = idx[~accept]
        h[rej] *= 0.5
        finished = t[idx] >= 1.0
        done[idx[finished]] = True
        failed[rej[h[rej] * length[rej] < 1e-9]] = True
        active = ~done & ~failed & ~suspect
    failed |= active | suspect
    # finish one by one the elements that stalled close to their target, that met a
    # suspected branch point, or all where the start is a fold
    for k in np.nonzero(failed)[0]:
        if abs(det0) > 1e-12 and (1.0 - t[k]) * length[k] > 1e-6 and not suspect[k]:
            continue
        sol = solve_from(mech, chain, np.zeros(n_j), np.zeros(chain.n_inputs), targets[k], None, tol)
        if sol.success:
            q[k] = chain.tree_angles(sol.joint_angles)
            failed[k] = False
    q[failed] = np.nan
    return q, ~failed
