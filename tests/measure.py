"""Measurements of a mechanism's pose written for the tests, independent of the library.

- :func:`arc` — the angle between two joint axes (numpy arccos of the dot product);
- :func:`absolute_angle` — the absolute joint angle of docs/file-format.md: for joint j
  with links (L0, L1) and axis u, r0 is the axis of the first other joint of L0 in the
  file's joint order that is not parallel to u (the frame without one: the first of
  x, y, z not parallel to u), r1 likewise on L1; the angle from r0 to r1 projected on
  the plane normal to u, right-handed about u (arctan2), in (-180, 180] degrees;
- :func:`dimensions_of` — the ``dimensions`` block that describes a mechanism's pose:
  every pair's arc on every link, the inputs' absolute angles, every joint's branch (the
  sign of its absolute angle) and every link's sides (signs of det[J1, J2, Jm]);
- :func:`dimensioned` — a file dict with those dimensions and no axes;
- :func:`fit_error` — the largest difference between two poses after the rotation
  that best takes one onto the other (scipy's Rotation.align_vectors).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

PARALLEL = 1e-9


def axes_of(mech: Any) -> dict[str, np.ndarray]:
    return {j.name: np.array(j.axis, dtype=float) for j in mech.joints}


def arc(u: np.ndarray, v: np.ndarray) -> float:
    """Degrees between two unit vectors."""
    return math.degrees(float(np.arccos(np.clip(np.dot(u, v), -1.0, 1.0))))


def _reference(mech: Any, axes: np.ndarray, j: int, link: str, first: bool) -> np.ndarray | None:
    u = axes[j]
    for i, other in enumerate(mech.joints):
        if i != j and link in other.links and np.linalg.norm(np.cross(axes[i], u)) > PARALLEL:
            return axes[i]
    if first and link == mech.frame:
        return next(e for e in np.eye(3) if np.linalg.norm(np.cross(e, u)) > PARALLEL)
    return None


def absolute_angle(mech: Any, name: str, axes: np.ndarray | None = None) -> float | None:
    """The absolute angle of joint `name`, degrees in (-180, 180] (None: undefined)."""
    axes = mech.axes if axes is None else axes
    j = [jn.name for jn in mech.joints].index(name)
    l0, l1 = mech.joints[j].links
    r0, r1 = _reference(mech, axes, j, l0, True), _reference(mech, axes, j, l1, False)
    if r0 is None or r1 is None:
        return None
    u = axes[j]
    t0, t1 = r0 - np.dot(r0, u) * u, r1 - np.dot(r1, u) * u
    a = math.degrees(math.atan2(float(np.dot(np.cross(t0, t1), u)), float(np.dot(t0, t1))))
    return 180.0 if a == -180.0 else a


def carried(mech: Any, link: str) -> list[str]:
    return [j.name for j in mech.joints if link in j.links]


def dimensions_of(mech: Any, branches: bool = True) -> dict[str, Any]:
    """The dimensions block of a mechanism's pose (degrees)."""
    ax = axes_of(mech)
    arcs = {}
    for link in mech.links:
        js = carried(mech, link)
        if len(js) >= 2:
            arcs[link] = {f"{a}-{b}": arc(ax[a], ax[b]) for k, a in enumerate(js) for b in js[k + 1:]}
    out: dict[str, Any] = {"arcs": arcs, "angles": {n: absolute_angle(mech, n) for n in mech.inputs}}
    if branches:
        signs = {}
        for j in mech.joints:
            a = absolute_angle(mech, j.name)
            if a is not None and abs(math.sin(math.radians(a))) > 1e-7:
                signs[j.name] = 1 if a > 0 else -1
        out["branches"] = signs
        sides = {}
        for link in mech.links:
            js = carried(mech, link)
            if len(js) >= 3:
                sides[link] = [int(np.sign(np.linalg.det(np.array([ax[js[0]], ax[js[1]], ax[m]])))) or 1
                               for m in js[2:]]
        out["sides"] = sides
    return out


def dimensioned(data: dict[str, Any], dimensions: dict[str, Any]) -> dict[str, Any]:
    """A copy of a file dict with `dimensions` and without its axes and slider points."""
    out = copy.deepcopy(data)
    for joint in out["joints"]:
        joint.pop("axis", None)
        joint.pop("at", None)
    out["dimensions"] = dimensions
    return out


def fit_error(reference: np.ndarray, other: np.ndarray) -> float:
    """max |R other - reference| over the joints, R the best-fit rotation."""
    rotation, _ = Rotation.align_vectors(reference, other)
    return float(np.max(np.abs(rotation.apply(other) - reference)))
