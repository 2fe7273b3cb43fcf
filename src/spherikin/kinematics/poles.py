"""Instant poles of every pair of links: primary, by Kennedy's construction, by velocity.

A pole P_ab is the axis (unit vector on the positive shell) about which link a rotates
relative to link b at the instant. *Primary* poles are joint axes. *Secondary* poles come
from the spherical Aronhold-Kennedy theorem (Section 3): the poles of any three links lie
on one great circle, so P_ab is the intersection of the great circle through P_ac, P_cb
with the one through P_ad, P_db. Repeating the construction until nothing new is found
gives every pole of a determinate linkage; in an indeterminate linkage (e.g. the double
butterfly) the rest come from the velocity analysis and are marked so.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from .. import geometry
from ..errors import UnknownNameError
from ..model import Mechanism
from ..tolerances import KENNEDY_TOL, RANK_TOL
from .velocity import VelocityAnalysis, velocity_analysis

FloatArray = NDArray[np.float64]



# ---------------------------------------------------------------------- Kennedy plan
@dataclass(frozen=True)
class KennedyStep:
    """One secondary pole and the third links whose great circles can give it.

    For each candidate c the circle passes through P_ac and P_cb; the construction takes
    the best-conditioned pair of candidate circles.
    """

    pair: tuple[int, int]
    candidates: tuple[int, ...]
    retry: bool = False
    """Second pass: applied only where the first left the pole undetermined."""


@dataclass(frozen=True)
class KennedyPlan:
    """Order of construction of the secondary poles (pose-independent).

    Attributes
    ----------
    n_nodes : int
        Number of rigid bodies (links, or classes of links joined by locked joints).
    primary : dict[(int, int), int]
        Node pair -> joint index giving its primary pole.
    steps : tuple of KennedyStep
        In dependency order.
    unknown : tuple of (int, int)
        Pairs the construction cannot reach (indeterminate linkage).
    """

    n_nodes: int
    primary: dict[tuple[int, int], int]
    steps: tuple[KennedyStep, ...]
    unknown: tuple[tuple[int, int], ...]


def _key(a: int, b: int) -> tuple[int, int]:
    return (a, b) if a < b else (b, a)


def kennedy_plan(n_nodes: int, joint_pairs: Sequence[tuple[int, int] | None]) -> KennedyPlan:
    """Plan the repeated Kennedy construction from the pairs joined by joints.

    Parameters
    ----------
    n_nodes : int
    joint_pairs : sequence of (int, int) or None
        For each joint, the two nodes it joins (None for a joint inside a rigid body).
    """
    primary: dict[tuple[int, int], int] = {}
    for j, pair in enumerate(joint_pairs):
        if pair is not None and pair[0] != pair[1]:
            primary.setdefault(_key(*pair), j)
    known = set(primary)
    # the nodes whose pole with each node is known: a pair's candidates are the common ones
    # (ascending, as a scan of every node would give them), found by a set intersection
    near: list[set[int]] = [set() for _ in range(n_nodes)]
    for a, b in known:
        near[a].add(b)
        near[b].add(a)

    def candidates(a: int, b: int) -> tuple[int, ...]:
        return tuple(sorted(near[a] & near[b]))

    steps: list[KennedyStep] = []
    while True:
        new: list[KennedyStep] = []
        for a, b in combinations(range(n_nodes), 2):
            if (a, b) in known:
                continue
            cands = candidates(a, b)
            if len(cands) >= 2:
                new.append(KennedyStep((a, b), cands))
        if not new:
            break
        steps.extend(new)
        known.update(s.pair for s in new)
        for s in new:
            near[s.pair[0]].add(s.pair[1])
            near[s.pair[1]].add(s.pair[0])
    unknown = tuple(p for p in combinations(range(n_nodes), 2) if p not in known)
    # Retries: a pole planned in an early round may meet, at some pose, two coincident
    # circles; third links whose poles became known in later rounds can still give it.
    # A second pass over the steps with every candidate fills such gaps (only where the
    # first pass left NaN).
    retries = []
    for step in steps:
        a, b = step.pair
        cands = candidates(a, b)
        if len(cands) > len(step.candidates):
            retries.append(KennedyStep(step.pair, cands, retry=True))
    return KennedyPlan(n_nodes, primary, tuple(steps) + tuple(retries), unknown)


def kennedy_poles(plan: KennedyPlan, axes: FloatArray, tol: float = KENNEDY_TOL) -> FloatArray:
    """Evaluate a Kennedy plan: every pole reachable by the construction.

    Parameters
    ----------
    plan : KennedyPlan
    axes : ndarray, shape (..., J, 3)
        Joint axes (any sense).
    tol : float
        Circles whose normals have sine below `tol` count as the same circle; points
        closer than `tol` (sine) leave their circle undetermined.

    Returns
    -------
    ndarray, shape (..., n_nodes, n_nodes, 3)
        Pole of each node pair on the positive shell (symmetric); NaN where the
        construction does not determine it (degenerate circles, or unreachable pairs).
    """
    axes = np.asarray(axes, dtype=float)
    batch = axes.shape[:-2]
    n = plan.n_nodes
    poles = np.full((*batch, n, n, 3), np.nan)
    weight_of = np.zeros((*batch, n, n))  # conditioning of each constructed pole
    for (a, b), j in plan.primary.items():
        p = geometry.to_positive_shell(axes[..., j, :])
        poles[..., a, b, :] = p
        poles[..., b, a, :] = p
        weight_of[..., a, b] = weight_of[..., b, a] = 1.0
    for step in plan.steps:
        a, b = step.pair
        raw = np.stack(
            [np.cross(poles[..., a, c, :], poles[..., c, b, :]) for c in step.candidates], axis=-2
        )  # (..., m, 3)
        normals = geometry.normalize_or_nan(raw, tol)
        # Conditioning, propagated (a pole's error ~ eps / weight, joint axes weigh 1): a
        # circle's normal is as good as the sine of its two poles times the worse of their
        # weights; an intersection as the sine of its two circles times the worse circle.
        circle_weight = np.nan_to_num(np.linalg.norm(raw, axis=-1), nan=0.0)  # (..., m)
        circle_weight = circle_weight * np.stack(
            [np.minimum(weight_of[..., a, c], weight_of[..., c, b]) for c in step.candidates], axis=-1
        )
        best = np.full((*batch, 3), np.nan)
        best_quality = np.zeros(batch)
        best_weight = np.zeros(batch)
        for u, v in combinations(range(len(step.candidates)), 2):
            x = np.cross(normals[..., u, :], normals[..., v, :])
            quality = np.nan_to_num(np.linalg.norm(x, axis=-1), nan=0.0)
            weight = quality * np.minimum(circle_weight[..., u], circle_weight[..., v])
            better = weight > best_weight
            best = np.where(better[..., None], x, best)
            best_quality = np.where(better, quality, best_quality)
            best_weight = np.where(better, weight, best_weight)
        ok = best_quality > tol
        point = geometry.to_positive_shell(np.where(ok[..., None], best, 1.0) / np.where(ok, best_quality, 1.0)[..., None])
        point = np.where(ok[..., None], point, np.nan)
        weight = np.where(ok, best_weight, 0.0)
        if step.retry:
            # keep the first pass's point unless the retry is better conditioned (or the
            # first left it undetermined)
            keep = ~np.isnan(poles[..., a, b, 0]) & (weight_of[..., a, b] >= weight)
            point = np.where(keep[..., None], poles[..., a, b, :], point)
            weight = np.where(keep, weight_of[..., a, b], weight)
        poles[..., a, b, :] = point
        poles[..., b, a, :] = point
        weight_of[..., a, b] = weight_of[..., b, a] = weight
    return poles


# ---------------------------------------------------------------------- results
@dataclass(frozen=True)
class Pole:
    """The instant pole of two links (an unordered pair).

    Attributes
    ----------
    links : (str, str)
        Link names, the later link of the file first (the paper's P_10, P_31, ...).
    point : ndarray, shape (3,), or None
        Unit vector on the positive shell; None where not determined.
    primary : bool
        A joint joins the two links: the pole is its axis.
    determined : bool
        Whether the pose fixes the pole (False where its Kennedy circles coincide and the
        velocity analysis leaves its direction free, or where the links move as one).
    source : str
        ``"joint"``, ``"kennedy"`` (the geometric construction), ``"velocity"`` (the
        construction cannot reach it: indeterminate linkage), ``"locked"`` (the links are
        one body through a locked joint) or ``"none"``.
    kennedy : ndarray, shape (3,), or None
        The geometric construction's point, where it gives one.
    velocity : ndarray, shape (3,), or None
        The velocity analysis's point, where the relative motion fixes one.
    discrepancy : float or None
        Angle (radians) between the two, where both exist (cross-check).
    """

    links: tuple[str, str]
    point: FloatArray | None
    primary: bool
    determined: bool
    source: str
    kennedy: FloatArray | None = None
    velocity: FloatArray | None = None
    discrepancy: float | None = None

    def as_dict(self) -> dict:
        """JSON form (docs/json.md): links, point, primary, determined, source."""
        return {
            "links": list(self.links),
            "point": None if self.point is None else [float(c) for c in self.point],
            "primary": self.primary,
            "determined": self.determined,
            "source": self.source,
        }


@dataclass(frozen=True)
class InstantPoles:
    """Every pole of every pair of links at one pose."""

    poles: tuple[Pole, ...]
    link_names: tuple[str, ...]

    def get(self, a: str, b: str) -> Pole:
        """The pole of links a and b (either order).

        Raises
        ------
        spherikin.errors.UnknownNameError
            (a KeyError and a ValueError) naming the links known.
        """
        for p in self.poles:
            if set(p.links) == {a, b} and a != b:
                return p
        raise UnknownNameError(f"no pole of links {a!r} and {b!r}; links are {list(self.link_names)}"
                               + ("" if a != b else " (a pole joins two different links)"), "links")

    def point(self, a: str, b: str) -> FloatArray | None:
        """P_ab as a unit vector on the positive shell, or None where not determined."""
        return self.get(a, b).point

    @property
    def max_discrepancy(self) -> float:
        """Largest angle between geometric and velocity poles (0 if none compared)."""
        return max((p.discrepancy for p in self.poles if p.discrepancy is not None), default=0.0)

    def as_list(self) -> list[dict]:
        """The ``poles`` list of ``analyze --json`` (docs/json.md)."""
        return [p.as_dict() for p in self.poles]


def rigid_classes(links: Sequence[str], joint_links: Sequence[tuple[str, str]],
                  locked: Sequence[int] = ()) -> list[int]:
    """Class index of each link when `locked` joints weld their two links into one body."""
    index = {name: k for k, name in enumerate(links)}
    parent = list(range(len(links)))

    def find(x: int) -> int:
        while parent[x] != x:
            x = parent[x]
        return x

    for j in locked:
        a, b = (index[n] for n in joint_links[j])
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = sorted({find(k) for k in range(len(links))})
    return [roots.index(find(k)) for k in range(len(links))]


def mechanism_kennedy_plan(mech: Mechanism, locked: Sequence[str] = ()) -> tuple[KennedyPlan, tuple[int, ...]]:
    """Kennedy plan over the rigid bodies of `mech` with `locked` joints welded (cached)."""
    return _kennedy_plan_of(mech.links, tuple(j.links for j in mech.joints),
                            tuple(sorted({mech.joint_index[n] for n in locked})))


@lru_cache(maxsize=256)
def _kennedy_plan_of(links: tuple[str, ...], joint_links: tuple[tuple[str, str], ...],
                     locked: tuple[int, ...]) -> tuple[KennedyPlan, tuple[int, ...]]:
    classes = rigid_classes(links, joint_links, locked)
    pairs = []
    index = {name: k for k, name in enumerate(links)}
    for ab in joint_links:
        a, b = (classes[index[n]] for n in ab)
        pairs.append(None if a == b else (a, b))
    return kennedy_plan(max(classes) + 1, pairs), tuple(classes)


def instant_poles(
    mech: Mechanism,
    axes: FloatArray | None = None,
    locked: Sequence[str] = (),
    tol: float = RANK_TOL,
    *,
    geometric: FloatArray | None = None,
    velocity: VelocityAnalysis | None = None,
) -> InstantPoles:
    """Every instant pole of every unordered pair of links at one pose.

    Primary poles are the joint axes; secondary poles come from the repeated spherical
    Aronhold-Kennedy construction, and, where it cannot reach them, from the velocity
    analysis. Both are computed wherever possible and compared (``discrepancy``).

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
        The pose; the mechanism's own by default.
    locked : sequence of str
        Joints held fixed (the paper's locked inputs: Section 6's single-dof mechanisms).
    tol : float
        Rank tolerance of the velocity analysis.
    geometric : ndarray, shape (n_nodes, n_nodes, 3), optional
        :func:`kennedy_poles` of the plan, where the caller has computed it.
    velocity : VelocityAnalysis, optional
        ``velocity_analysis(mech, axes, locked, tol)``, where the caller has it.

    Returns
    -------
    InstantPoles

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> poles = instant_poles(load_mechanism("four-bar"))
    >>> poles.get("coupler", "ground").source
    'kennedy'
    """
    axes = mech.axes if axes is None else np.asarray(axes, dtype=float)
    plan, classes = mechanism_kennedy_plan(mech, locked)
    if geometric is None:
        geometric = kennedy_poles(plan, axes)
    va = velocity_analysis(mech, axes, locked, tol) if velocity is None else velocity
    scale = max(1.0, float(np.abs(va.link_map).max()))
    joined: dict[tuple[int, int], int] = {}
    for k, j in enumerate(mech.joints):
        joined.setdefault(_key(*(mech.link_index[n] for n in j.links)), k)
    locked_idx = {mech.joint_index[n] for n in locked}
    poles: list[Pole] = []
    n = len(mech.links)
    for b in range(1, n):
        for a in range(b):
            names = (mech.links[b], mech.links[a])
            jk = joined.get((a, b))
            primary = jk is not None
            ca, cb = classes[a], classes[b]
            if ca == cb:
                poles.append(Pole(names, None, primary, False, "locked" if primary or locked_idx else "none"))
                continue
            if primary and jk not in locked_idx:
                p = geometry.to_positive_shell(axes[jk])
                poles.append(Pole(names, p, True, True, "joint", kennedy=p))
                continue
            g = geometric[ca, cb]
            g_point = None if np.isnan(g[0]) else g
            v_point = None
            free = False
            omega = va.relative(b, a)
            if omega.shape[1]:
                # rank 1: the pose fixes the axis; rank 2+: it depends on the input rates
                u, s_rel, _ = np.linalg.svd(omega)
                free = len(s_rel) > 1 and s_rel[1] > tol * max(s_rel[0], 1.0)
                if s_rel[0] > tol * scale and not free:
                    v_point = geometry.to_positive_shell(u[:, 0])
            if free:
                poles.append(Pole(names, None, primary, False, "none", kennedy=g_point))
            elif g_point is not None:
                disc = None if v_point is None else float(geometry.axis_angle(g_point, v_point))
                poles.append(Pole(names, g_point, primary, True, "kennedy", g_point, v_point, disc))
            elif v_point is not None:
                poles.append(Pole(names, v_point, primary, True, "velocity", None, v_point))
            else:
                poles.append(Pole(names, None, primary, False, "none"))
    return InstantPoles(tuple(poles), mech.links)
