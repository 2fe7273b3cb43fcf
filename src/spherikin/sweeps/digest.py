"""What a sweep or map keeps of each chunk as it is written: counts, extremes, brackets.

The grid goes to the file chunk by chunk and is not read back. What the summary and the
location of singular poses need is taken from each chunk while it is in memory:

* :class:`Tally`: the counts (samples computed and assembled, per singularity type) and
  the extremes (ratio, measures, output and transmission angles) of the summary, added
  chunk by chunk;
* :class:`Digest`: the tally, and the sign changes of the signed measures on the grid's
  edges inside each chunk (the brackets of a sweep, the seeds of a map's curves). The
  edges between two chunks are taken from the last row of one and the first row of the
  next, kept until both have arrived, so chunks may come in any order (from a cluster).

The brackets and seeds come out in the order of the grid, whatever the order the chunks
came in, so that an interrupted and resumed run gives the same answer as a whole one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics.singularity import TYPE_NAMES
from .curves import Seeds, block_seeds, join_seeds
from .dataset import Layout
from .grid import SweepSpec
from .locate import Brackets, brackets_1d


def extreme_names(lay: Layout) -> list[str]:
    """The variables whose extremes the summary gives (over the grid's dims only)."""
    names = [v.name for v in lay.variables if v.dims == lay.dims and (
        v.name == "ratio" or v.name.startswith(("measure_", "transmission_")) or v.name == "output_angle")]
    return sorted(names, key=lambda n: (n != "ratio", n.startswith("output"), n))


class Tally:
    """The summary's counts and extremes, added chunk by chunk.

    Parameters
    ----------
    lay : Layout
        The file's variables (the extremes are those of :func:`extreme_names`).
    """

    def __init__(self, lay: Layout) -> None:
        self.samples = int(np.prod(lay.shape))
        self.computed = 0
        self.assembled = 0
        self.types = np.zeros(len(TYPE_NAMES), dtype=np.int64)
        self.names = extreme_names(lay)
        self.low = {n: math.inf for n in self.names}
        self.high = {n: -math.inf for n in self.names}

    def add(self, values: dict[str, NDArray[Any]]) -> None:
        """Add one computed chunk (every sample of it computed)."""
        t = np.asarray(values["type"]).ravel()
        self.computed += t.size
        self.assembled += int(np.count_nonzero(values["assembled"]))
        self.types += np.bincount(t[t >= 0].astype(np.int64), minlength=len(TYPE_NAMES))[:len(TYPE_NAMES)]
        for n in self.names:
            x = np.asarray(values[n])
            if not x.size:
                continue
            with np.errstate(invalid="ignore"):
                lo, hi = np.fmin.reduce(x, axis=None), np.fmax.reduce(x, axis=None)
            if not math.isnan(lo):  # not all NaN
                self.low[n] = min(self.low[n], float(lo))
                self.high[n] = max(self.high[n], float(hi))

    def as_dict(self) -> dict[str, Any]:
        """The counts and extremes, as :func:`~spherikin.sweeps.dataset.summary_dict`
        takes them (JSON-able; an extreme of no finite value is None)."""
        def finite(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"samples": self.samples, "computed": self.computed, "assembled": self.assembled,
                "types": {name: int(c) for name, c in zip(TYPE_NAMES, self.types)},
                "min": {n: finite(self.low[n]) for n in self.names},
                "max": {n: finite(self.high[n]) for n in self.names}}


class Digest:
    """The tally and the sign changes of a sweep's or map's chunks.

    Parameters
    ----------
    spec : SweepSpec
    lay : Layout
    signs : bool
        Keep the sign changes (a square mechanism whose singular poses are located or
        whose curves are traced); else only the tally.
    """

    def __init__(self, spec: SweepSpec, lay: Layout, signs: bool) -> None:
        self.spec = spec
        self.tally = Tally(lay)
        self.signs = signs
        d = [a.name for a in spec.axes]
        self.map = len(d) == 2
        self.names = (["assembled", "signed_I", f"signed_I_step_{d[0]}", "signed_II"]
                      + ([f"signed_I_step_{d[1]}"] if self.map else [])) if signs else []
        self.inside: dict[int, Any] = {}
        self.between: dict[int, Any] = {}
        self.first: dict[int, dict[str, NDArray[Any]]] = {}
        self.last: dict[int, dict[str, NDArray[Any]]] = {}
        self.starts: dict[int, int] = {}

    def needs(self) -> list[str]:
        """The variables :meth:`add` reads."""
        return sorted({"type", "assembled", *self.tally.names, *self.names})

    def add(self, k: int, rows: slice, values: dict[str, NDArray[Any]]) -> None:
        """Add chunk number `k` (rows `rows` of the first swept input; chunks are
        numbered in the order of the rows, with no gap)."""
        self.tally.add(values)
        if not self.signs:
            return
        v = {n: np.asarray(values[n]) for n in self.names}
        d0 = self.names[2]
        self.starts[k] = rows.start
        if self.map:
            self.inside[k] = block_seeds(self.spec, rows.start, self._block(v))
        else:
            self.inside[k] = brackets_1d(v["assembled"], v["signed_I"], v[d0], v["signed_II"]).shifted(rows.start)
        self.first[k] = {n: x[:1].copy() for n, x in v.items()}
        self.last[k] = {n: x[-1:].copy() for n, x in v.items()}
        for a, b in ((k - 1, k), (k, k + 1)):
            if a in self.last and b in self.first:
                self._join(a, b)

    def _block(self, v: dict[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
        d0, d1 = self.names[2], self.names[4]
        return {"ok": v["assembled"], "g_self": v["signed_I"], "step0": v[d0], "step1": v[d1], "f2": v["signed_II"]}

    def _join(self, a: int, b: int) -> None:
        """The edges between the last row of chunk `a` and the first of chunk `b`."""
        p, q = self.last.pop(a), self.first.pop(b)
        if self.map:
            prev = {"ok": p["assembled"], "g_self": p["signed_I"], "f2": p["signed_II"]}
            self.between[b] = block_seeds(self.spec, self.starts[b], self._block(q), prev, axes=(0,))
        else:
            both = {n: np.concatenate([p[n], q[n]]) for n in self.names}
            self.between[b] = brackets_1d(both["assembled"], both["signed_I"], both[self.names[2]],
                                          both["signed_II"]).shifted(self.starts[b] - 1)

    def _ordered(self) -> list[Any]:
        parts: list[Any] = []
        for k in sorted(self.inside):
            if k in self.between:
                parts.append(self.between[k])
            parts.append(self.inside[k])
        return parts

    def brackets(self) -> Brackets:
        """A sweep's brackets, in the order of the samples."""
        return Brackets.join(self._ordered())

    def seeds(self) -> Seeds:
        """A map's seeds, in the order of the rows."""
        return join_seeds(self._ordered())


__all__ = ["Digest", "Tally", "extreme_names"]
