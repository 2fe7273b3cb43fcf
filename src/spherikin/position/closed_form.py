"""Closed forms: the loops closed one spherical RRR dyad at a time.

With the inputs set, links joined by input joints form rigid bodies. Where two unknown
bodies X and Y are joined by one joint m, X to the known bodies by one joint p only and Y
by one joint q only, the axis of m lies at fixed arcs from the known axes of p and q: a
circle-circle (cone) intersection (:func:`spherikin.geometry.circle_intersection`) with 0
or 2 solutions, labelled by the side of the great circle p-q on which m lies. Whether a
mechanism can be closed this way is decided from its topology alone (:func:`dyad_plan`):
the four-bar, the slider-crank and the 5R are one dyad, the shaper and the Watt six-bars
two; the 3-RRR and 3-RRP are not decomposable.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import circle_intersection, cross, orthonormal_frame, rodrigues, rodrigues_terms
from ..model import Mechanism
from .chain import input_values
from .results import ClosedFormModes

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Dyad:
    """One spherical RRR dyad of a :class:`DyadPlan`.

    Two unknown bodies X and Y, joined by the middle joint m; X is joined to the known
    bodies by the joint p only, Y by the joint q only. With the axes of p and q known,
    the axis of m lies at a fixed arc from each: a circle-circle intersection.

    Attributes
    ----------
    p, m, q : int
        Joint indices.
    x, y : int
        Body indices (see :class:`DyadPlan`).
    """

    p: int
    m: int
    q: int
    x: int
    y: int


@dataclass(frozen=True)
class DyadPlan:
    """How to close a mechanism's loops one RRR dyad at a time (pose-independent).

    Attributes
    ----------
    body_of_link : tuple of int
        Links joined by input joints form one rigid body once the inputs are set; body 0
        holds the frame.
    roots : tuple of int
        The link whose orientation stands for each body.
    inner : tuple of (int, int, int, float)
        Input joints inside bodies in breadth-first order: (joint, parent link, child
        link, sign).
    dyads : tuple of Dyad
        In the order they are solved.
    """

    body_of_link: tuple[int, ...]
    roots: tuple[int, ...]
    inner: tuple[tuple[int, int, int, float], ...]
    dyads: tuple[Dyad, ...]


@lru_cache(maxsize=64)
def dyad_plan(mech: Mechanism) -> DyadPlan | None:
    """The dyad decomposition of a mechanism, or None where it has none.

    Decided from the topology alone: with the input joints locked, links joined by
    inputs form bodies; the frame's body is known; repeatedly, two unknown bodies X, Y
    joined by exactly one joint m, where X has exactly one joint p and Y exactly one
    joint q to known bodies, are solved and become known. Where every body becomes
    known the closed form applies. (The four-bar, slider-crank and 5R are single loops,
    one dyad; the shaper and Watt six-bars are two dyads; the 3-RRR and 3-RRP are not
    decomposable.) Also None where a dyad link carries p and m (or m and q) on one axis.

    Returns
    -------
    DyadPlan or None
    """
    return _build_dyad_plan(mech)


def _build_dyad_plan(mech: Mechanism) -> DyadPlan | None:
    jl = mech.topology.joint_links
    n_links = len(mech.links)
    inputs = set(mech.input_indices)
    frame = mech.link_index[mech.frame]
    # bodies: components of links joined by input joints
    body = [-1] * n_links
    roots: list[int] = []
    inner: list[tuple[int, int, int, float]] = []
    for start in [frame] + [k for k in range(n_links) if k != frame]:
        if body[start] >= 0:
            continue
        b = len(roots)
        roots.append(start)
        body[start] = b
        queue = [start]
        while queue:
            here = queue.pop(0)
            for j in sorted(inputs):
                a, c = int(jl[j, 0]), int(jl[j, 1])
                for this, other, sign in ((a, c, 1.0), (c, a, -1.0)):
                    if this == here and body[other] < 0:
                        body[other] = b
                        inner.append((j, here, other, sign))
                        queue.append(other)
    n_bodies = len(roots)
    edges = []  # (joint, body, body) for non-input joints
    for j in range(len(mech.joints)):
        if j in inputs:
            continue
        ba, bb = body[int(jl[j, 0])], body[int(jl[j, 1])]
        if ba == bb:
            return None  # a joint inside a rigid body: overconstrained here
        edges.append((j, ba, bb))
    known = {0}
    dyads: list[Dyad] = []
    while len(known) < n_bodies:
        found = None
        for j, ba, bb in edges:
            if ba in known or bb in known:
                continue
            for x, y in ((ba, bb), (bb, ba)):
                between = [e for e in edges if {e[1], e[2]} == {x, y}]
                px = [e[0] for e in edges if (e[1] == x and e[2] in known) or (e[2] == x and e[1] in known)]
                qy = [e[0] for e in edges if (e[1] == y and e[2] in known) or (e[2] == y and e[1] in known)]
                if len(between) == 1 and len(px) == 1 and len(qy) == 1:
                    found = Dyad(px[0], j, qy[0], x, y)
                    break
            if found:
                break
        if found is None:
            return None
        dyads.append(found)
        known |= {found.x, found.y}
    plan = DyadPlan(tuple(body), tuple(roots), tuple(inner), tuple(dyads))
    # non-degenerate at the file's pose: each dyad link's two axes apart
    file_axes = mech.axes
    for d in plan.dyads:
        for j1, j2 in ((d.p, d.m), (d.m, d.q)):
            if np.linalg.norm(cross(file_axes[j1], file_axes[j2])) < 1e-9:
                return None
    return plan


def _inner_rotations(mech: Mechanism, plan: DyadPlan, vec: FloatArray) -> FloatArray:
    """Orientation of each link relative to its body's root, shape (..., L, 3, 3)."""
    terms = _axis_terms(mech)
    batch = vec.shape[:-1]
    rel = np.broadcast_to(np.eye(3), (*batch, len(mech.links), 3, 3)).copy()
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    for j, parent, child, sign in plan.inner:
        rel[..., child, :, :] = rel[..., parent, :, :] @ rodrigues((terms[0][j], terms[1][j]), sign * vec[..., pos[j]])
    return rel


@lru_cache(maxsize=64)
def _axis_terms(mech: Mechanism) -> tuple[FloatArray, FloatArray]:
    """Rodrigues terms of the file's axes, (J, 3, 3) each (built once per mechanism)."""
    return rodrigues_terms(mech.axes)


def _cones(d: Any, rb: NDArray[Any], rel: NDArray[Any], a: NDArray[Any], jl: NDArray[Any],
           body: Any) -> tuple[NDArray[Any], ...]:
    """The two cones of dyad `d` with the bodies placed so far (rotations `rb` of the
    bodies, `rel` of each link in its body): the axes p and q its ends turn about (frame
    coordinates), and p, m on the first body and q, m on the second in the bodies' own
    coordinates (px, mx, qy, my; the arcs p-m and q-m are the cones' radii)."""
    def side(j: int, b: int) -> int:
        return int(jl[j, 0]) if body[int(jl[j, 0])] == b else int(jl[j, 1])

    def other(j: int, b: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == b else int(jl[j, 0])

    kp, kq = other(d.p, d.x), other(d.q, d.y)
    p = np.einsum("...ab,b->...a", rb[..., body[kp], :, :] @ rel[..., kp, :, :], a[d.p])
    q = np.einsum("...ab,b->...a", rb[..., body[kq], :, :] @ rel[..., kq, :, :], a[d.q])
    px = np.einsum("...ab,b->...a", rel[..., side(d.p, d.x), :, :], a[d.p])
    mx = np.einsum("...ab,b->...a", rel[..., side(d.m, d.x), :, :], a[d.m])
    qy = np.einsum("...ab,b->...a", rel[..., side(d.q, d.y), :, :], a[d.q])
    my = np.einsum("...ab,b->...a", rel[..., side(d.m, d.y), :, :], a[d.m])
    return p, q, px, mx, qy, my


def closed_form_links(
    mech: Mechanism, plan: DyadPlan, vec: FloatArray, signs: tuple[float, ...], flat: int | None = None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The closed-form mode with the given dyad signs, for inputs `vec` (..., n_inputs).

    `flat`: a dyad whose discriminant is taken as 0 (its m on the great circle p-q, where
    the two circles touch): the pose at a located fold or double root of that dyad, where
    the square root of a discriminant of rounding size (about 1e-16) would move m by
    about 1e-8.

    Returns
    -------
    axes : ndarray, shape (..., J, 3)
        NaN where a dyad does not close.
    discriminants : ndarray, shape (..., n_dyads)
        Of each dyad's circle intersection.
    links : ndarray, shape (..., L, 3, 3)
        The link orientations.
    """
    a = mech.axes
    jl = mech.topology.joint_links
    batch = vec.shape[:-1]
    rel = _inner_rotations(mech, plan, vec)
    n_bodies = len(plan.roots)
    rb = np.full((*batch, n_bodies, 3, 3), np.nan)
    rb[..., 0, :, :] = np.eye(3)
    body = plan.body_of_link
    discs = []

    for i, (d, sign) in enumerate(zip(plan.dyads, signs)):
        p, q, px, mx, qy, my = _cones(d, rb, rel, a, jl, body)
        cp, cq = np.sum(px * mx, axis=-1), np.sum(qy * my, axis=-1)
        m, disc = circle_intersection(p, q, cp, cq, np.full(batch, sign))
        if i == flat:
            m = _touching(p, q, cp, cq)
        discs.append(disc)
        rb[..., d.x, :, :] = orthonormal_frame(p, m) @ np.swapaxes(orthonormal_frame(px, mx), -1, -2)
        rb[..., d.y, :, :] = orthonormal_frame(q, m) @ np.swapaxes(orthonormal_frame(qy, my), -1, -2)
    links = rb[..., list(body), :, :] @ rel
    axes = np.einsum("...jab,jb->...ja", links[..., mech.topology.carrier, :, :], a)
    return axes, np.stack(discs, axis=-1) if discs else np.zeros((*batch, 0)), links


def _touching(p: FloatArray, q: FloatArray, cp: FloatArray, cq: FloatArray) -> FloatArray:
    """m = a p + b q normalised: the point where the two circles touch (discriminant 0)."""
    g = np.sum(p * q, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        den = 1.0 - g * g
        a = ((cp - cq * g) / den)[..., None]
        b = ((cq - cp * g) / den)[..., None]
        m = a * p + b * q
        return np.asarray(m / np.linalg.norm(m, axis=-1, keepdims=True), dtype=float)


#: Imaginary step of :func:`discriminant_slopes` (complex-step differentiation).
COMPLEX_STEP = 1e-30


def discriminant_slopes(mech: Mechanism, plan: DyadPlan, vec: FloatArray, signs: tuple[float, ...],
                        index: int) -> tuple[FloatArray, FloatArray]:
    """Each dyad's discriminant and its derivative along input `index`, for inputs `vec`.

    The closed form of :func:`closed_form_links` evaluated in complex arithmetic at
    ``vec + i h e_index`` (h = :data:`COMPLEX_STEP`): every step is analytic (Rodrigues'
    formula, the cone intersection, frames normalised by sqrt(v . v)), so the imaginary
    part over h is the derivative to rounding, with no cancellation. Where a
    discriminant touches zero (a double root) its slope changes sign there as a simple
    root, so the double root is located to rounding, which the discriminant itself
    (known only to about 1e-16 near zero, i.e. its root to 1e-8) cannot give.

    Parameters
    ----------
    vec : ndarray, shape (..., n_inputs)
        Radians from the file's pose.
    signs : tuple of float
        The mode's dyad signs.
    index : int
        The input differentiated along (position in ``mech.inputs``).

    Returns
    -------
    disc, slope : ndarray, shape (..., n_dyads)
        NaN where an earlier dyad does not close.
    """
    a = mech.axes.astype(complex)
    jl = mech.topology.joint_links
    zvec = np.asarray(vec, dtype=float).astype(complex)
    zvec[..., index] += 1j * COMPLEX_STEP
    batch = zvec.shape[:-1]
    kx, outer = _axis_terms(mech)
    eye = np.eye(3)
    rel = np.broadcast_to(eye.astype(complex), (*batch, len(mech.links), 3, 3)).copy()
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    for j, parent, child, sign in plan.inner:
        t = sign * zvec[..., pos[j]]
        c, s = np.cos(t)[..., None, None], np.sin(t)[..., None, None]
        rel[..., child, :, :] = rel[..., parent, :, :] @ (c * eye + s * kx[j] + (1.0 - c) * outer[j])
    rb = np.full((*batch, len(plan.roots), 3, 3), np.nan, dtype=complex)
    rb[..., 0, :, :] = eye
    body = plan.body_of_link

    def unit(v: NDArray[np.complex128]) -> NDArray[np.complex128]:
        return v / np.sqrt(np.sum(v * v, axis=-1, keepdims=True))

    def zcross(u: NDArray[np.complex128], v: NDArray[np.complex128]) -> NDArray[np.complex128]:
        return np.stack([u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1], u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
                         u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]], axis=-1)

    def frame(p: NDArray[np.complex128], m: NDArray[np.complex128]) -> NDArray[np.complex128]:
        e2 = unit(m - np.sum(m * p, axis=-1, keepdims=True) * p)
        return np.stack([p, e2, zcross(p, e2)], axis=-1)

    discs, slopes = [], []
    with np.errstate(invalid="ignore", divide="ignore"):
        for d, sign in zip(plan.dyads, signs):
            p, q, px, mx, qy, my = _cones(d, rb, rel, a, jl, body)
            cp, cq = np.sum(px * mx, axis=-1), np.sum(qy * my, axis=-1)
            g = np.sum(p * q, axis=-1)
            den = 1.0 - g * g
            ca = (cp - cq * g) / den
            cb = (cq - cp * g) / den
            disc = 1.0 - ca * ca - cb * cb - 2.0 * ca * cb * g
            discs.append(disc.real)
            slopes.append(disc.imag / COMPLEX_STEP)
            cc = sign * np.sqrt(disc / den)
            m = unit(ca[..., None] * p + cb[..., None] * q + cc[..., None] * zcross(p, q))
            m = np.where((disc.real < -1e-12)[..., None], np.nan, m)
            rb[..., d.x, :, :] = frame(p, m) @ np.swapaxes(frame(px, mx), -1, -2)
            rb[..., d.y, :, :] = frame(q, m) @ np.swapaxes(frame(qy, my), -1, -2)
    if not discs:
        return np.zeros((*batch, 0)), np.zeros((*batch, 0))
    return np.stack(discs, axis=-1), np.stack(slopes, axis=-1)


def closed_form_all(
    mech: Mechanism, plan: DyadPlan, vec: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_], FloatArray]:
    """Every sign pattern: axes (..., M, J, 3), valid (..., M), signs (M, n_dyads)."""
    axes, _, valid, signs = _every_mode(plan, mech, vec)
    return axes, valid, signs


def _every_mode(plan: DyadPlan, mech: Mechanism,
                vec: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_], FloatArray]:
    """Axes (..., M, J, 3), discriminants (..., M, n_dyads), valid (..., M), signs (M, n_dyads)."""
    patterns = list(product((1.0, -1.0), repeat=len(plan.dyads)))
    outs = [closed_form_links(mech, plan, vec, s) for s in patterns]
    axes = np.stack([o[0] for o in outs], axis=-3)
    disc = np.stack([o[1] for o in outs], axis=-2)
    valid = np.all(np.isfinite(axes), axis=(-1, -2))
    return axes, disc, valid, np.array(patterns).reshape(len(patterns), len(plan.dyads))


def closed_form_modes(mech: Mechanism, values: Mapping[str, ArrayLike]) -> ClosedFormModes | None:
    """All assembly modes in closed form, batched; None where no dyad plan exists.

    Parameters
    ----------
    mech : Mechanism
    values : mapping of str to array_like
        Input joint name -> radians from the file's pose (arrays broadcast).

    Returns
    -------
    ClosedFormModes or None
        ``axes`` of shape (..., 2**n_dyads, J, 3).

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> modes = closed_form_modes(load_mechanism("four-bar"), {"A": [0.0, 0.5]})
    >>> modes.axes.shape, modes.valid.tolist()
    ((2, 2, 4, 3), [[True, True], [True, True]])
    """
    plan = dyad_plan(mech)
    if plan is None:
        return None
    vec, _ = input_values(mech, values)
    axes, disc, valid, signs = _every_mode(plan, mech, vec)
    file = file_signs(mech, plan)
    file_mode = [tuple(row) for row in signs.tolist()].index(file) if file is not None else None
    return ClosedFormModes(axes, valid, disc, signs, file_mode)


def file_signs(mech: Mechanism, plan: DyadPlan) -> tuple[float, ...] | None:
    """Dyad signs det[p, q, m] at the file's pose (inputs 0: every orientation the identity)."""
    a = mech.axes
    out = []
    for d in plan.dyads:
        det = float(np.linalg.det(np.stack([a[d.p], a[d.q], a[d.m]])))
        if abs(det) < 1e-12:
            return None
        out.append(1.0 if det > 0 else -1.0)
    return tuple(out)

