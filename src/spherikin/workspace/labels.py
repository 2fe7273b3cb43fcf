"""Working-mode labels of numerically solved legs that follow one solution over the grid.

:func:`~spherikin.workspace.numeric.solve_batch` numbers a leg's solutions at each output
in the order of their angles, so that number can pass from one solution to another between
neighbouring outputs. The grid's labels are carried by continuity instead: the file's
output keeps the numbers ``spherikin ik`` gives it (so the file's mode keeps its label);
from it a path of outputs (1 degree apart) leads to the grid's first output, and each
output of the grid takes its labels from a neighbour already labelled: the output one row
before (the same azimuth), else the one before it in its row. Each solution gets the label
of the neighbour's solution nearest to it (an assignment that minimises the sum of the
largest differences of the leg's joint axes, :func:`match`); a solution the neighbour has
no counterpart for takes the smallest label free there. A mode's label is so one solution
followed through the grid; only where the neighbour's solution is far (near a singularity,
where two solutions meet) can it fail to be.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from ..model import Mechanism
from .coords import direction_point, tt_matrix
from .legs import Leg, LegPlan
from .numeric import solve_batch

FloatArray = NDArray[np.float64]
#: A solution: (axes (J, 3) with the leg's joints set, tree angles q); a labelled output:
#: a list of K of them, None where the label has no solution there.
Labelled = list[Any]


def match(previous: Labelled, found: Sequence[Any], count: int, joints: Sequence[int]) -> Labelled:
    """Label the solutions `found` at an output from the labelled solutions `previous` of a
    neighbour (module docstring); at most `count` labels."""
    out: Labelled = [None] * count
    prev = [(k, p) for k, p in enumerate(previous) if p is not None]
    rest = list(range(len(found)))
    if prev and found:
        cost = np.array([[float(np.max(np.abs(p[0][list(joints)] - f[0][list(joints)]))) for f in found]
                         for _, p in prev])
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            out[prev[r][0]] = found[c]
        taken = {int(c) for c in cols}
        rest = [i for i in rest if i not in taken]
    free = [k for k in range(count) if out[k] is None]
    for k, i in zip(free, rest):
        out[k] = found[i]
    return out


def fresh(found: Sequence[Any], count: int) -> Labelled:
    """Labels in the order of the solutions (as ``spherikin ik`` numbers them)."""
    return [found[k] if k < len(found) else None for k in range(count)]


def anchor_path(plan: LegPlan, frame: Any, end: tuple[float, float], torsion: float,
                step: float = math.radians(1.0)) -> tuple[FloatArray | None, FloatArray | None]:
    """Outputs from the file's output (R = I; a point's file direction) to the chart point
    `end` (radial, azimuth; radians) at `torsion`: R(s) = tt(phi, s theta, s sigma), or the
    direction at (s az, s el), s from 0 to 1, at most `step` apart."""
    radial, azimuth = end
    span = max(abs(radial), abs(torsion)) if plan.kind == "orientation" else math.hypot(radial, azimuth)
    s = np.linspace(0.0, 1.0, max(2, math.ceil(span / step) + 1))
    if plan.kind == "point":
        return None, direction_point(frame, s * azimuth, s * radial)
    return tt_matrix(frame, np.full(s.shape, azimuth), s * radial, s * torsion), None


class Labeller:
    """Carries the labels of the numerically solved legs over a grid, row after row.

    Parameters
    ----------
    mech : Mechanism
        The solving mechanism.
    legs : sequence of (index, Leg, K)
        The numerically solved legs: their index in the plan and their number of labels.
    """

    def __init__(self, mech: Mechanism, plan: LegPlan, legs: Sequence[tuple[int, Leg, int]]) -> None:
        self.mech, self.plan = mech, plan
        self.legs = list(legs)
        self.previous: dict[int, list[Labelled]] = {}  # per leg index: the last row's labelled outputs
        self.start: dict[int, Labelled] = {}

    def carry(self, rotation: FloatArray | None, point: FloatArray | None) -> dict[int, Labelled]:
        """Per leg, its labelled solutions at the last output of a path (the first labelled
        as ``spherikin ik`` numbers them, each next one from the one before)."""
        out = {}
        for k, leg, count in self.legs:
            found = solve_batch(self.mech, self.plan, leg, rotation, point, strict=False, angles=True)
            cur = fresh(found[0], count)
            for f in found[1:]:
                cur = match(cur, f, count, leg.joints) if any(c is not None for c in cur) else fresh(f, count)
            out[k] = cur
        return out

    def label(self, k: int, cells: NDArray[Any]) -> NDArray[Any]:
        """The labelled solutions (r, n_az) of leg index k for the next rows' raw solutions
        `cells` (r, n_az; lists of (axes, q)). Needs :attr:`start` for the first rows."""
        leg, count = next((leg, c) for i, leg, c in self.legs if i == k)
        out = np.empty(cells.shape, dtype=object)
        prev = self.previous.get(k)
        for i in range(cells.shape[0]):
            row: list[Labelled] = []
            for j in range(cells.shape[1]):
                found = cells[i, j]
                if prev is not None and any(p is not None for p in prev[j]):
                    near = prev[j]
                elif j and any(p is not None for p in row[j - 1]):
                    near = row[j - 1]
                elif prev is None and j == 0:
                    near = self.start[k]
                else:
                    near = []
                row.append(match(near, found, count, leg.joints) if near else fresh(found, count))
                out[i, j] = row[-1]
            prev = row
        self.previous[k] = prev if prev is not None else []
        return out
