"""Branch and prune over a box of inputs: free, singular, undecided and unassembled boxes.

Each box is enclosed in Arb (:func:`spherikin.certify.enclose.enclose`) on the branch of
:class:`spherikin.sweeps.Poser` (the file's closed-form assembly mode, the sweeps'):

- every dyad proved to close and every requested measure's enclosure proved nonzero:
  **free** (a proof);
- some dyad proved not to close anywhere in the box: **unassembled**;
- otherwise the box is split at the middle of its widest side, until it is no wider
  than ``min_width``; such a box is **singular** where a float search finds a witness
  pose in it that the rank truth confirms (a sign change of ``det([C; E])`` or of
  ``det(W_c^T W)`` between the box's centre and corners, bracketed along the segment; or
  the fold of a dyad, the edge of the assembled part), else **undecided**.

Floats only look for witnesses; a proof of freedom never rests on them, and the rank
tolerance plays no part in one.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends.batch import analyze_poses
from ..errors import InputError
from ..kinematics.velocity import output_velocities
from ..model import Mechanism
from ..sweeps.measures import signed_measures, type_i_crossing
from ..sweeps.poser import Poser
from .enclose import check_certifiable, enclose

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]
TYPES = ("I", "II")
#: rank-truth type codes that count as a witness of each type
_CODES = {"I": (1, 3), "II": (2, 3)}


@dataclass
class Certificate:
    """The paving of a box of inputs (degrees, offsets from the file's pose).

    Attributes
    ----------
    names : tuple of str
        The inputs varied, in the order of each box's intervals.
    box : tuple of (float, float)
    types : tuple of str
    min_width : float
    free, undecided, unassembled : list of boxes
    singular : list of (box, witness)
        The witness: degrees per input name.
    seconds : float
    """

    names: tuple[str, ...]
    box: Box
    types: tuple[str, ...]
    min_width: float
    free: list[Box] = field(default_factory=list)
    singular: list[tuple[Box, dict[str, float]]] = field(default_factory=list)
    undecided: list[Box] = field(default_factory=list)
    unassembled: list[Box] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def verdict(self) -> str:
        """``free`` where free boxes cover the box, ``singular`` where a witness exists,
        else ``undecided``."""
        if self.singular:
            return "singular"
        if not self.undecided and not self.unassembled:
            return "free"
        return "undecided"

    @property
    def free_fraction(self) -> float:
        """The free boxes' share of the box's volume."""
        return _volume_share(self.free, self.box)

    def as_dict(self) -> dict[str, Any]:
        """The JSON of ``spherikin certify --json`` (docs/json.md)."""

        def named(b: Box) -> dict[str, list[float]]:
            return {n: [float(lo), float(hi)] for n, (lo, hi) in zip(self.names, b)}

        return {
            "verdict": self.verdict,
            "inputs": named(self.box),
            "types": list(self.types),
            "min_width_deg": self.min_width,
            "free": [named(b) for b in self.free],
            "singular": [{"box": named(b), "witness": w} for b, w in self.singular],
            "undecided": [named(b) for b in self.undecided],
            "unassembled": [named(b) for b in self.unassembled],
            "free_fraction": self.free_fraction,
            "seconds": self.seconds,
        }


def _volume_share(boxes: Sequence[Box], whole: Box) -> float:
    total = float(np.prod([hi - lo for lo, hi in whole]))
    if total <= 0:
        return 1.0 if boxes else 0.0
    return float(sum(np.prod([hi - lo for lo, hi in b]) for b in boxes) / total)


def check_types(types: Sequence[str]) -> tuple[str, ...]:
    """Validate the singularity types to certify ("I", "II")."""
    out = tuple(dict.fromkeys(str(t).strip().upper() for t in types))
    if not out or any(t not in TYPES for t in out):
        raise InputError(f"expected types I, II or I,II, got {','.join(map(str, types)) or 'none'}", "types")
    return out


class _Pruner:
    """One mechanism's branch, the box evaluation and the witness search."""

    def __init__(self, mech: Mechanism, names: Sequence[str], held: Mapping[str, float],
                 types: tuple[str, ...], branch: int | None) -> None:
        self.plan = check_certifiable(mech)
        self.mech = mech
        self.poser = Poser(mech, branch)
        self.names = tuple(names)
        self.types = types
        self.index = [mech.inputs.index(n) for n in names]
        self.base = np.array([float(held.get(n, 0.0)) for n in mech.inputs])

    def full(self, box: Box) -> list[tuple[float, float]]:
        out = [(float(v), float(v)) for v in self.base]
        for k, iv in zip(self.index, box):
            out[k] = iv
        return out

    def vector(self, point: Sequence[float]) -> FloatArray:
        v = self.base.copy()
        v[self.index] = point
        return v

    def classify(self, box: Box) -> str:
        """``free``, ``unassembled`` or ``open`` (not decided at this width)."""
        enc = enclose(self.mech, self.plan, self.full(box), self.poser.signs, self.types)
        if enc.assembled == "no":
            return "unassembled"
        if enc.assembled == "yes" and all(enc.excludes_zero(t) for t in self.types):
            return "free"
        return "open"

    # ------------------------------------------------------------ witnesses (floats)
    def _axes(self, points: FloatArray) -> FloatArray:
        return self.poser.poses(np.radians(np.array([self.vector(p) for p in points])))[0]

    def _confirmed(self, point: FloatArray) -> bool:
        axes = self._axes(point[None])
        if not np.all(np.isfinite(axes)):
            return False
        code = int(analyze_poses(self.mech, axes, engine="numpy")["type"][0])
        return any(code in _CODES[t] for t in self.types)

    def _bisect(self, a: FloatArray, b: FloatArray, same_as_a: Callable[[FloatArray], NDArray[np.bool_]]) -> FloatArray:
        """The last point of segment a-b, from a, where `same_as_a` (batched) still holds."""
        t = np.linspace(0.0, 1.0, 33)
        for _ in range(9):
            pts = a[None] + t[:, None] * (b - a)[None]
            same = same_as_a(pts)
            k = int(np.argmin(same)) if not same.all() else len(t) - 1
            k = max(k, 1)
            a, b = pts[k - 1], pts[k]
            if np.array_equal(a, b):
                break
        return a

    def witness(self, box: Box) -> dict[str, float] | None:
        """A pose in the box that the rank truth calls singular (of a requested type)."""
        centre = np.array([0.5 * (lo + hi) for lo, hi in box])
        corners = np.array(list(itertools.product(*box)), dtype=float)
        points = np.vstack([centre[None], corners])
        axes = self._axes(points)
        ok = np.all(np.isfinite(axes), axis=(-1, -2))
        candidates: list[FloatArray] = []

        def assembled(p: FloatArray) -> NDArray[np.bool_]:
            return np.all(np.isfinite(self._axes(p)), axis=(-1, -2))

        # the fold of a dyad: the edge of the assembled part
        if ok.any() and not ok.all():
            candidates.append(self._bisect(points[np.flatnonzero(ok)[0]], points[np.flatnonzero(~ok)[0]], assembled))
        if ok.any():
            good = points[ok]
            f_ii = signed_measures(self.mech, axes[ok])[1]
            if "II" in self.types:
                pos, neg = good[f_ii > 0], good[f_ii < 0]
                if len(pos) and len(neg):
                    def sign_ii(p: FloatArray) -> NDArray[np.bool_]:
                        ax = self._axes(p)
                        with np.errstate(invalid="ignore"):
                            return np.asarray(signed_measures(self.mech, ax)[1] > 0)
                    candidates.append(self._bisect(pos[0], neg[0], sign_ii))
            if "I" in self.types:
                w = output_velocities(self.mech, axes[ok])
                g = type_i_crossing(w[:1], w)
                neg_i = np.flatnonzero(g < 0)
                if len(neg_i):
                    ref = w[:1]

                    def sign_i(p: FloatArray) -> NDArray[np.bool_]:
                        with np.errstate(invalid="ignore"):
                            return np.asarray(type_i_crossing(ref, output_velocities(self.mech, self._axes(p))) > 0)
                    candidates.append(self._bisect(good[0], good[neg_i[0]], sign_i))
        for c in candidates:
            if self._confirmed(c):
                return {n: float(v) for n, v in zip(self.names, c)}
        return None


def _split(box: Box) -> tuple[Box, Box]:
    k = int(np.argmax([hi - lo for lo, hi in box]))
    lo, hi = box[k]
    mid = 0.5 * (lo + hi)
    left = list(box)
    right = list(box)
    left[k] = (lo, mid)
    right[k] = (mid, hi)
    return tuple(left), tuple(right)


def _width(box: Box) -> float:
    return max(hi - lo for lo, hi in box)


def _check_box(mech: Mechanism, box: Mapping[str, Sequence[float]], argument: str) -> tuple[tuple[str, ...], Box]:
    if not box:
        raise InputError("expected at least one input range NAME=LO:HI", argument)
    if len(box) > 3:
        raise InputError(f"expected at most 3 inputs to certify, got {len(box)}", argument)
    names, out = [], []
    for name, iv in box.items():
        if name not in mech.inputs:
            raise InputError(f"{name!r} is not an input joint; inputs are {', '.join(mech.inputs)}", argument, key=name)
        lo, hi = (float(x) for x in iv)
        if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
            raise InputError(f"expected LO < HI, finite degrees, got {lo:g}:{hi:g}", argument, key=name)
        names.append(name)
        out.append((lo, hi))
    return tuple(names), tuple(out)


def _check_width(min_width: float) -> float:
    w = float(min_width)
    if not np.isfinite(w) or w <= 0:
        raise InputError(f"expected a positive width in degrees, got {min_width}", "min_width")
    return w


def certify(mech: Mechanism, box: Mapping[str, Sequence[float]], *, types: Sequence[str] = ("II",),
            min_width: float = 0.5, held: Mapping[str, float] | None = None,
            branch: int | None = None) -> Certificate:
    """Pave a box of inputs into free, singular, undecided and unassembled boxes.

    Parameters
    ----------
    mech : Mechanism
        With a closed form (:func:`spherikin.position.dyad_plan`) and the spherical
        Gruebler count.
    box : mapping of str to (lo, hi)
        Input -> interval, degrees (offsets from the file's pose); one to three inputs.
    types : sequence of {"I", "II"}
    min_width : float
        Degrees; boxes are split until no wider.
    held : mapping of str to float, optional
        Degrees of the inputs not in `box` (default 0).
    branch : int, optional
        Closed-form assembly mode (default the file's, as the sweeps).

    Returns
    -------
    Certificate

    Raises
    ------
    InputError
        For a mechanism without a closed form, an unknown input, an empty interval.
    """
    start = time.perf_counter()
    kinds = check_types(types)
    width = _check_width(min_width)
    names, whole = _check_box(mech, box, "inputs")
    pr = _Pruner(mech, names, held or {}, kinds, branch)
    cert = Certificate(names, whole, kinds, width)
    stack = [whole]
    while stack:
        b = stack.pop()
        kind = pr.classify(b)
        if kind == "free":
            cert.free.append(b)
        elif kind == "unassembled":
            cert.unassembled.append(b)
        elif _width(b) > width:
            left, right = _split(b)
            stack += [right, left]
        else:
            w = pr.witness(b)
            if w is None:
                cert.undecided.append(b)
            else:
                cert.singular.append((b, w))
    for lst in (cert.free, cert.undecided, cert.unassembled):
        lst.sort()
    cert.singular.sort(key=lambda item: item[0])
    cert.seconds = time.perf_counter() - start
    return cert


@dataclass
class Around:
    """The largest certified free box about a pose (degrees).

    Attributes
    ----------
    names : tuple of str
    centre : dict of str to float
    radius : float
        Every pose within this max-norm distance of the centre lies in a free box.
    witness : dict of str to float, or None
        The nearest singular witness found just outside.
    limit : str
        What bounds the radius: ``singular``, ``undecided``, ``unassembled`` or
        ``search`` (the search box's edge, ``max_radius``).
    types : tuple of str
    min_width : float
    seconds : float
    bound : tuple of (float, float), or None
        The box that bounds the radius (None where the search box's edge does).
    """

    names: tuple[str, ...]
    centre: dict[str, float]
    radius: float
    witness: dict[str, float] | None
    limit: str
    types: tuple[str, ...]
    min_width: float
    seconds: float
    bound: Box | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON of ``spherikin certify --around --json`` (docs/json.md)."""
        bound = None if self.bound is None else {n: [lo, hi] for n, (lo, hi) in zip(self.names, self.bound)}
        return {"around": self.centre, "types": list(self.types), "min_width_deg": self.min_width,
                "radius": self.radius, "witness": self.witness, "limit": self.limit, "bound": bound,
                "seconds": self.seconds}


def _distance(point: FloatArray, box: Box) -> float:
    lo = np.array([b[0] for b in box])
    hi = np.array([b[1] for b in box])
    return float(np.max(np.maximum(np.maximum(lo - point, point - hi), 0.0)))


def certify_around(mech: Mechanism, centre: Mapping[str, float], *, types: Sequence[str] = ("II",),
                   min_width: float = 0.01, max_radius: float = 180.0, held: Mapping[str, float] | None = None,
                   branch: int | None = None) -> Around:
    """The largest radius r such that the box of half-width r about a pose is certified free.

    Best first: boxes of the search box (``centre`` +- ``max_radius``) are taken in order
    of their max-norm distance from the centre; the first that is not free and cannot be
    split further (no wider than `min_width`, or proved unassembled) bounds the radius.
    Every box nearer was proved free.

    Parameters
    ----------
    mech : Mechanism
    centre : mapping of str to float
        Input -> degrees (offsets), one to three inputs.
    types, min_width, held, branch
        As :func:`certify`.
    max_radius : float
        Degrees; the search stops there.

    Returns
    -------
    Around
    """
    start = time.perf_counter()
    kinds = check_types(types)
    width = _check_width(min_width)
    if not centre:
        raise InputError("expected at least one input NAME=DEG", "around")
    names, _ = _check_box(mech, {n: (float(v), float(v) + 1.0) for n, v in centre.items()}, "around")
    point = np.array([float(centre[n]) for n in names])
    r_max = float(max_radius)
    pr = _Pruner(mech, names, held or {}, kinds, branch)
    whole: Box = tuple((float(p - r_max), float(p + r_max)) for p in point)
    counter = itertools.count()
    heap: list[tuple[float, int, Box]] = [(0.0, next(counter), whole)]
    radius, limit, witness, bound = r_max, "search", None, None
    looked = 0
    while heap:
        dist, _, b = heapq.heappop(heap)
        if limit != "search" and (witness is not None or looked > 400):
            break
        kind = pr.classify(b)
        if kind == "free":
            continue
        if kind == "open" and _width(b) > width:
            for child in _split(b):
                heapq.heappush(heap, (_distance(point, child), next(counter), child))
            continue
        w = pr.witness(b) if kind == "open" else None
        if limit == "search":
            radius, bound = dist, b
            limit = "singular" if w is not None else ("unassembled" if kind == "unassembled" else "undecided")
        if w is not None:
            witness = w
        looked += 1
    return Around(names, {n: float(v) for n, v in zip(names, point)}, float(radius), witness, limit,
                  kinds, width, time.perf_counter() - start, bound)


def certify_any(mech: Mechanism, inputs: Mapping[str, Sequence[float]] | None = None, *,
                around: Mapping[str, float] | None = None, types: Sequence[str] = ("II",),
                min_width: float | None = None, degrees: bool = False, held: Mapping[str, float] | None = None,
                branch: int | None = None) -> Certificate | Around:
    """:func:`spherikin.certify`: a box (`inputs`) or a pose (`around`), radians unless `degrees`."""

    def deg(x: float) -> float:
        return float(x) if degrees else math.degrees(float(x))

    hold = {k: deg(v) for k, v in (held or {}).items()}
    if (inputs is None) == (around is None):
        raise InputError("give either input ranges or a pose to certify around", "inputs")
    if around is not None:
        width = 0.01 if min_width is None else deg(min_width)
        return certify_around(mech, {k: deg(v) for k, v in around.items()}, types=types, min_width=width,
                              held=hold, branch=branch)
    assert inputs is not None
    width = 0.5 if min_width is None else deg(min_width)
    box = {k: tuple(deg(x) for x in v) for k, v in inputs.items()}
    return certify(mech, box, types=types, min_width=width, held=hold, branch=branch)


__all__ = ["TYPES", "Around", "Certificate", "certify", "certify_any", "certify_around", "check_types"]
