"""Boxes of inputs (tuples of (lo, hi) degrees): halving and width, for the pavings."""

from __future__ import annotations

import numpy as np

Box = tuple[tuple[float, float], ...]


def split(box: Box, side: int | None = None) -> tuple[Box, Box]:
    """Halve `box` across `side`; by default, or where that side is already narrower than
    a quarter of the widest, across the widest side."""
    widths = [hi - lo for lo, hi in box]
    k = int(np.argmax(widths))
    if side is not None and widths[side] >= 0.25 * widths[k]:
        k = side
    lo, hi = box[k]
    mid = 0.5 * (lo + hi)
    left = list(box)
    right = list(box)
    left[k] = (lo, mid)
    right[k] = (mid, hi)
    return tuple(left), tuple(right)


def width(box: Box) -> float:
    """The widest side of `box`."""
    return max(hi - lo for lo, hi in box)


__all__ = ["Box", "split", "width"]
