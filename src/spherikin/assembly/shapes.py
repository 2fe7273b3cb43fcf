"""The shape of one link from the arcs between its joints, in a frame of the link's own.

Two joints are laid out by their arc; each further joint from two laid-out, non-parallel
joints by circle intersection (or as the reverse or the same of a joint at 180 or 0
degrees), checked against its arcs to every other laid-out joint. Every mirror choice
that the arcs leave is followed; of the shapes found, the *side* picks one: the sign of
det[J1, J2, Jm] for the link's joints Jm from the third on, J1 and J2 the link's first two
joints in the file's joint order (where J1 and J2 are parallel, the first two that are
not). A single sign is that of the first joint off the great circle J1-J2; a list gives
one sign per joint from the third on.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SpecError
from ..geometry import circle_intersection

FloatArray = NDArray[np.float64]

#: Joints whose arc has a sine below this are parallel.
PARALLEL = 1e-9
#: Arcs of one link must agree with each other to this many degrees.
ARC_TOL_DEG = 1e-6


def _deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


def cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b of two 3-vectors (without the overhead of :func:`numpy.cross` for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _arc(p: FloatArray, q: FloatArray) -> float:
    return math.atan2(float(np.linalg.norm(cross3(p, q))), float(np.dot(p, q)))


class _Dead(Exception):
    """A partial layout that cannot be completed (its message says why)."""


def link_shape(link: str, joints: Sequence[int], arcs: dict[tuple[int, int], float], names: Sequence[str],
               side: Any, where: str) -> dict[int, FloatArray]:
    """The joints of `link` in a frame of its own, from its arcs (radians).

    Parameters
    ----------
    link : str
    joints : sequence of int
        The joints the link carries, in the file's joint order.
    arcs : dict
        (i, j) with i < j -> the arc between joints i and j, radians.
    names : sequence of str
        Every joint's name (for messages).
    side : int or list of int
        The side sign (see the module's text).
    where : str
        The field path for errors.

    Returns
    -------
    dict
        Joint index -> unit vector.

    Raises
    ------
    SpecError
        Where the arcs do not make the link rigid, do not agree, or leave the side open.
    """
    js = list(joints)
    if len(js) == 1:
        return {js[0]: np.array([1.0, 0.0, 0.0])}

    def arc(i: int, j: int) -> float | None:
        return arcs.get((min(i, j), max(i, j)))

    given = ", ".join(f"{names[i]}-{names[j]}" for i, j in sorted(arcs)) or "none"
    seed = next(((i, j) for p, i in enumerate(js) for j in js[p + 1:]
                 if (a := arc(i, j)) is not None and math.sin(a) > PARALLEL), None)
    if seed is None:
        if len(js) == 2 and (a := arc(js[0], js[1])) is not None:  # two coaxial joints
            return {js[0]: np.array([1.0, 0.0, 0.0]), js[1]: np.array([math.cos(a), 0.0, 0.0])}
        raise SpecError(f"the arcs of link {link!r} ({given}) do not make it rigid: it needs an arc between two of "
                        f"its joints ({', '.join(names[j] for j in js)}) that is neither 0 nor 180 degrees", where)
    i, j = seed
    a = arcs[(min(i, j), max(i, j))]
    start = {i: np.array([1.0, 0.0, 0.0]), j: np.array([math.cos(a), math.sin(a), 0.0])}
    partial: list[dict[int, FloatArray]] = [start]
    done: list[dict[int, FloatArray]] = []
    errors: list[str] = []
    while partial:
        s = partial.pop()
        if len(s) == len(js):
            done.append(s)
            continue
        try:
            for cand in _next(link, js, s, arc, names, given):
                partial.append({**s, **cand})
        except _Dead as exc:
            errors.append(str(exc))
    if not done:
        raise SpecError(errors[0], where)
    unique: list[dict[int, FloatArray]] = []
    for s in done:
        if not any(max(_arc(s[k], t[k]) for k in js) < 1e-9 for t in unique):
            unique.append(s)
    return _pick_side(link, js, unique, side, names, where)


def _next(link: str, js: list[int], s: dict[int, FloatArray], arc: Any, names: Sequence[str],
          given: str) -> list[dict[int, FloatArray]]:
    """The layouts of the next joint that two laid-out joints fix (one or two mirror images)."""
    for x in js:
        if x in s:
            continue
        known = [(p, a) for p in js if p in s and (a := arc(x, p)) is not None]
        cands: list[FloatArray] = []
        par = next(((p, a) for p, a in known if math.sin(a) <= PARALLEL), None)
        pair = next(((p, ap, q, aq) for k, (p, ap) in enumerate(known) for q, aq in known[k + 1:]
                     if np.linalg.norm(cross3(s[p], s[q])) > PARALLEL), None)
        if par is not None:
            cands = [s[par[0]] * math.cos(par[1])]
        elif pair is not None:
            p, ap, q, aq = pair
            for sign in (1.0, -1.0):
                m, _ = circle_intersection(s[p], s[q], math.cos(ap), math.cos(aq), sign, atol=1e-14)
                if not np.isnan(m[0]):
                    cands.append(np.asarray(m, dtype=float))
            if not cands:
                span = _arc(s[p], s[q])
                raise _Dead(f"the arcs of link {link!r} do not close: joint {names[x]!r} cannot be {_deg(ap)} degrees "
                            f"from {names[p]!r} and {_deg(aq)} from {names[q]!r}, which are {_deg(span)} apart "
                            "(the three arcs of a triangle satisfy |a - b| <= c <= a + b and a + b + c <= 360)")
            if len(cands) == 2 and _arc(cands[0], cands[1]) < 1e-12:
                cands = cands[:1]
        else:
            continue
        ok: list[dict[int, FloatArray]] = []
        misses: list[tuple[FloatArray, int, float]] = []
        for c in cands:
            bad = next(((p, a) for p, a in known if abs(math.degrees(_arc(c, s[p]) - a)) > ARC_TOL_DEG), None)
            if bad is None:
                ok.append({x: c})
            else:
                misses.append((c, *bad))
        if not ok:
            c, p, a = misses[0]
            raise _Dead(f"the arcs of link {link!r} do not agree: its other arcs put {names[x]!r} "
                        f"{_deg(_arc(c, s[p]))} degrees from {names[p]!r}, but the arc {names[x]}-{names[p]} is "
                        f"{_deg(a)}")
        return ok
    left = [x for x in js if x not in s]
    x = left[0]
    have = [f"{names[x]}-{names[p]}" for p in js if p in s and arc(x, p) is not None]
    raise _Dead(f"the arcs of link {link!r} ({given}) do not make it rigid: joint {names[x]!r} has an arc to "
                f"{'only ' + have[0] if have else 'none'} of the joints already fixed by the others "
                f"({', '.join(names[p] for p in js if p in s)}); a link of {len(js)} joints needs the arc of every "
                f"pair, or 2k - 3 = {2 * len(js) - 3} arcs that build it triangle by triangle")


def _signs(js: list[int], s: dict[int, FloatArray]) -> list[int]:
    """det[J1, J2, Jm] signs for m from the third joint on (0 where on the great circle J1-J2)."""
    pair = next(((i, j) for p, i in enumerate(js) for j in js[p + 1:]
                 if np.linalg.norm(cross3(s[i], s[j])) > PARALLEL), None)
    if pair is None:
        return [0] * (len(js) - 2)
    a, b = pair
    out = []
    for m in js[2:]:
        d = float(np.dot(cross3(s[a], s[b]), s[m]))
        out.append(0 if abs(d) <= PARALLEL else (1 if d > 0 else -1))
    return out


def _pick_side(link: str, js: list[int], shapes: list[dict[int, FloatArray]], side: Any, names: Sequence[str],
               where: str) -> dict[int, FloatArray]:
    if len(js) < 3:
        return shapes[0]
    rest = js[2:]
    kept = []
    for s in shapes:
        signs = _signs(js, s)
        if isinstance(side, list):
            good = all(g == 0 or g == w for g, w in zip(signs, side))
        else:
            first = next((g for g in signs if g != 0), 0)
            good = first in (0, side)
        if good:
            kept.append((s, signs))
    if len(kept) == 1:
        return kept[0][0]
    found = ", ".join("[" + ", ".join(f"{g:+d}" for g in sg) + "]" for _, sg in ((s, _signs(js, s)) for s in shapes))
    if not kept:
        raise SpecError(f"no shape of link {link!r} has the sides {side}; its arcs give the sides {found} "
                        f"(one sign per joint from the third on: {', '.join(names[m] for m in rest)})",
                        where.replace("arcs", "sides"))
    open_ = [names[m] for k, m in enumerate(rest) if len({sg[k] for _, sg in kept}) > 1]
    raise SpecError(f"the arcs of link {link!r} leave the side of joint(s) {', '.join(map(repr, open_))} open: give "
                    f"sides: {{{link}: [...]}} with one sign per joint from the third on "
                    f"({', '.join(names[m] for m in rest)}), or the arcs that fix them", where.replace("arcs", "sides"))
