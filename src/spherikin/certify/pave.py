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
tolerance plays no part in one. A mechanism without a closed form is paved by
:func:`spherikin.certify.continued.pave_loop` instead (the loop closure's Krawczyk test,
the branch continued box to box; no box is proved unassembled there).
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

from ..errors import InputError
from ..model import Mechanism
from ..position.closed_form import dyad_plan
from ..sweeps.poser import Poser
from .boxes import split as _split
from .boxes import width as _width
from .continued import LoopPruner, around_loop, check_loop, pave_loop
from .enclose import check_certifiable, enclose
from .witness import Searcher

FloatArray = NDArray[np.float64]
Box = tuple[tuple[float, float], ...]
TYPES = ("I", "II")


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
    held : dict of str to float
        Degrees of the inputs held (those named by ``held``; the others are at 0).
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
    held: dict[str, float] = field(default_factory=dict)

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
            "held": dict(self.held),
        }


class _Decided:
    """Calls `report` with the share of `whole`'s volume decided, a box at a time."""

    def __init__(self, whole: Box, report: Callable[[float], None]) -> None:
        self.whole, self.report, self.share = whole, report, 0.0

    def __call__(self, b: Box) -> None:
        self.share += _volume_share([b], self.whole)
        self.report(min(self.share, 1.0))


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
        self.search = Searcher(mech, self.poser, self.base, self.index, types)

    def full(self, box: Box) -> list[tuple[float, float]]:
        out = [(float(v), float(v)) for v in self.base]
        for k, iv in zip(self.index, box):
            out[k] = iv
        return out

    def classify(self, box: Box) -> tuple[str, int | None]:
        """``free``, ``unassembled`` or ``open`` (not decided at this width), and for an open
        box the side to split (in box order; None: the widest)."""
        enc = enclose(self.mech, self.plan, self.full(box), self.poser.signs, self.types)
        if enc.assembled == "no":
            return "unassembled", None
        if enc.assembled == "yes" and all(enc.excludes_zero(t) for t in self.types):
            return "free", None
        side = None if enc.split is None else self.index.index(enc.split) if enc.split in self.index else None
        return "open", side

    def witnesses(self, boxes: Sequence[Box]) -> list[dict[str, float] | None]:
        """A pose in each box that the rank truth calls singular (of a requested type), or None."""
        return [None if w is None else {n: float(v) for n, v in zip(self.names, w)}
                for w in self.search.witnesses(boxes)]

    def witness(self, box: Box) -> dict[str, float] | None:
        """:meth:`witnesses` of one box."""
        return self.witnesses([box])[0]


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


def _pave(pr: _Pruner, boxes: Sequence[Box], width: float,
          tick: Callable[[Box], None] | None = None) -> tuple[list[Box], list[Box], list[Box]]:
    """Branch and prune `boxes`: the free, the unassembled and the open boxes no wider
    than `width` (depth first, so that the stack stays short); `tick` is called with
    each box as it is decided."""
    free: list[Box] = []
    unassembled: list[Box] = []
    narrow: list[Box] = []
    stack = list(reversed(boxes))
    while stack:
        b = stack.pop()
        halves = _visit(pr, b, width, free, unassembled, narrow)
        if halves is not None:
            stack += [halves[1], halves[0]]
        elif tick is not None:
            tick(b)
    return free, unassembled, narrow


def _visit(pr: _Pruner, b: Box, width: float, free: list[Box], unassembled: list[Box],
           narrow: list[Box]) -> tuple[Box, Box] | None:
    """Classify box `b` into `free`, `unassembled` or (no wider than `width`) `narrow`;
    else its two halves, to be visited."""
    kind, side = pr.classify(b)
    if kind == "free":
        free.append(b)
    elif kind == "unassembled":
        unassembled.append(b)
    elif _width(b) > width:
        return _split(b, side)
    else:
        narrow.append(b)
    return None


#: the pruner of a process pool's workers (inherited by fork; never pickled)
_WORKER: dict[str, Any] = {}


def _pave_part(boxes: list[Box]) -> tuple[list[Box], list[Box], list[Box]]:
    return _pave(_WORKER["pruner"], boxes, _WORKER["width"])


def _pave_parallel(pr: _Pruner, whole: Box, width: float, jobs: int,
                   tick: Callable[[Box], None] | None = None) -> tuple[list[Box], list[Box], list[Box]]:
    """:func:`_pave` with the box queue shared by `jobs` processes.

    The box is first split breadth first here until there are enough open boxes to share
    (8 per process); these are handed out in small lots to a pool of forked processes,
    each of which branches and prunes its lot as :func:`_pave` does. Every box is
    classified by the same :meth:`_Pruner.classify`, so the paving is the same as with
    one process. Falls back to one process where fork is not available.
    """
    import multiprocessing as mp
    from collections import deque
    from concurrent.futures import ProcessPoolExecutor

    free: list[Box] = []
    unassembled: list[Box] = []
    narrow: list[Box] = []
    queue: deque[Box] = deque([whole])
    while queue and len(queue) < 8 * jobs:
        b = queue.popleft()
        halves = _visit(pr, b, width, free, unassembled, narrow)
        if halves is not None:
            queue.extend(halves)
        elif tick is not None:
            tick(b)
    if len(queue) < 2 or "fork" not in mp.get_all_start_methods():
        parts = [_pave(pr, list(queue), width, tick)]
    else:
        lots = [lot for lot in (list(queue)[k::4 * jobs] for k in range(4 * jobs)) if lot]
        _WORKER.update(pruner=pr, width=width)
        parts = []
        try:
            with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
                for lot, part in zip(lots, pool.map(_pave_part, lots)):  # in order, as they finish
                    parts.append(part)
                    if tick is not None:
                        for b in lot:
                            tick(b)
        finally:
            _WORKER.clear()
    for f, u, n in parts:
        free += f
        unassembled += u
        narrow += n
    return free, unassembled, narrow


def _check_jobs(jobs: int | None) -> int:
    if jobs is None:
        return 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise InputError(f"expected a number of processes >= 0 (0: one per core), got {jobs!r}", "jobs")
    if jobs == 0:
        import os

        return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
    return jobs


def certify(mech: Mechanism, box: Mapping[str, Sequence[float]], *, types: Sequence[str] = ("II",),
            min_width: float = 0.5, held: Mapping[str, float] | None = None,
            branch: int | None = None, jobs: int | None = 1,
            progress: Callable[[str, float], None] | None = None) -> Certificate:
    """Pave a box of inputs into free, singular, undecided and unassembled boxes.

    Parameters
    ----------
    mech : Mechanism
        With the spherical Gruebler count; with a closed form
        (:func:`spherikin.position.dyad_plan`) or else on the loop closure.
    box : mapping of str to (lo, hi)
        Input -> interval, degrees (offsets from the file's pose); one to three inputs.
    types : sequence of {"I", "II"}
    min_width : float
        Degrees; boxes are split until no wider.
    held : mapping of str to float, optional
        Degrees of the inputs not in `box` (default 0).
    branch : int, optional
        Closed-form assembly mode (default the file's, as the sweeps).
    jobs : int, optional
        Processes that share the box queue (default 1; 0: one per core). The paving
        does not depend on it. (One process without a closed form.)
    progress : callable (stage, fraction), optional
        Called with ``"paving"`` and the share of the box's volume decided (free,
        unassembled, or left open no wider than `min_width`) as boxes are decided, then
        with ``"witnesses"`` and the share of the open boxes searched for a witness.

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
    n_jobs = _check_jobs(jobs)
    names, whole = _check_box(mech, box, "inputs")
    cert = Certificate(names, whole, kinds, width, held={k: float(v) for k, v in (held or {}).items()})
    tick = None if progress is None else _Decided(whole, lambda f: progress("paving", f))
    pr: _Pruner | LoopPruner
    if dyad_plan(mech) is None:  # no closed form: the loop closure, the branch continued box to box
        check_loop(mech, branch)
        pr = LoopPruner(mech, names, held or {}, kinds)
        free, narrow, joined_not = pave_loop(pr, whole, width, tick)
        cert.undecided += joined_not
        unassembled: list[Box] = []
    else:
        pr = _Pruner(mech, names, held or {}, kinds, branch)
        if n_jobs > 1:
            free, unassembled, narrow = _pave_parallel(pr, whole, width, n_jobs, tick)
        else:
            free, unassembled, narrow = _pave(pr, [whole], width, tick)
    cert.free, cert.unassembled = free, unassembled
    found: list[dict[str, float] | None] = []
    for k in range(0, len(narrow), 64):  # in lots, to say how far the search is
        if progress is not None:
            progress("witnesses", k / len(narrow))
        found += pr.witnesses(narrow[k:k + 64])
    for b, w in zip(narrow, found):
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
    if dyad_plan(mech) is None:  # no closed form: the loop closure, the branch continued box to box
        check_loop(mech, branch)
        lp = LoopPruner(mech, names, held or {}, kinds)
        radius, limit, witness, bound = around_loop(lp, point, r_max, width)
        return Around(names, {n: float(v) for n, v in zip(names, point)}, float(radius), witness, limit,
                      kinds, width, time.perf_counter() - start, bound)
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
        kind, side = pr.classify(b)
        if kind == "free":
            continue
        if kind == "open" and _width(b) > width:
            for child in _split(b, side):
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
                branch: int | None = None, jobs: int | None = 1,
                progress: Callable[[str, float], None] | None = None) -> Certificate | Around:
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
    return certify(mech, box, types=types, min_width=width, held=hold, branch=branch, jobs=jobs, progress=progress)


__all__ = ["TYPES", "Around", "Certificate", "certify", "certify_any", "certify_around", "check_types"]
