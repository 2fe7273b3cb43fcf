"""The report's poses as compact data for the page: what moves is stored, once.

The page draws every pose itself (:mod:`spherikin.plot.report_script`): it joins the
joints' points by great-circle arcs, draws the sliders' guides and the poles, and builds
the Kennedy great circles from the poles, so a pose needs only

* the joints' points, the sliders' block points and the secondary poles (the primary
  ones are joint axes), each a unit vector stored as three 16-bit integers (1/32767 of
  the radius, :func:`quantize`), and each stored only along the inputs it changes with
  (a joint of the frame once, a crank's joint once per value of its input);
* one byte of status per pose: the type and the conditions that hold (run-length coded);
* for a single-dof mechanism, the ratio.

The drawing conventions are those of :mod:`spherikin.plot.scene` (a link through its
joints in the file's order, a slider as its guide and the block's point on it, poles at
the end of their axis facing the first view); the secondary poles are those of the
Kennedy construction (:func:`spherikin.kinematics.poles.kennedy_poles`), where
:func:`~spherikin.kinematics.poles.instant_poles` would fall back on the velocity
analysis, the one-pose analysis gives them.
"""

from __future__ import annotations

import base64
import math
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kinematics.poles import instant_poles, kennedy_poles, mechanism_kennedy_plan
from ..kinematics.singularity import TYPE_NAMES
from ..model import Mechanism
from .frames import FrameSet
from .scene import pole_label
from .style import TYPE_COLORS, link_color

FloatArray = NDArray[np.float64]

#: Scale of the stored unit vectors (int16).
QUANT = 32767
#: A stored vector that does not exist (not assembled, undetermined).
MISSING = -32768
#: A quantity that changes by less than this along an input is stored once along it.
CONSTANT_TOL = 1e-6


# ---------------------------------------------------------------------- encodings
def quantize(v: FloatArray) -> NDArray[np.int16]:
    """Unit-vector coordinates as int16 (``round(QUANT * c)``), :data:`MISSING` for NaN."""
    v = np.asarray(v, dtype=float)
    q = np.where(np.isfinite(v), np.round(np.clip(np.nan_to_num(v), -1.0, 1.0) * QUANT), MISSING)
    return q.astype("<i2")


def dequantize(q: NDArray[np.int16]) -> FloatArray:
    """The inverse of :func:`quantize` (NaN for :data:`MISSING`)."""
    q = np.asarray(q)
    return np.where(q == MISSING, np.nan, q / QUANT)


def b64(a: NDArray[Any]) -> str:
    """The bytes of an array, base64."""
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def run_lengths(codes: NDArray[np.uint8]) -> list[int]:
    """``[value, count, value, count, ...]`` of a flat array of bytes."""
    flat = np.asarray(codes, dtype=np.uint8).ravel()
    if not flat.size:
        return []
    starts = np.concatenate([[0], np.nonzero(np.diff(flat))[0] + 1])
    counts = np.diff(np.concatenate([starts, [flat.size]]))
    return [int(x) for pair in zip(flat[starts], counts) for x in pair]


def stored(values: FloatArray, assembled: NDArray[np.bool_] | None = None) -> dict[str, Any]:
    """Vectors over the grid, ``(*shape, 3)``, stored only along the inputs they change with.

    A vector changes along an input where its value does, or where it exists at some
    assembled poses of the line and not at others; poses not `assembled` do not count.

    Returns
    -------
    dict
        ``vary`` (per grid dimension, whether the vector changes along it) and ``q``
        (base64 int16 of the reduced array, C order, :data:`MISSING` where it does not
        exist).
    """
    values = np.array(values, dtype=float)
    nd = values.ndim - 1
    care = np.ones(values.shape[:-1], dtype=bool) if assembled is None else np.asarray(assembled, dtype=bool)
    values[~care] = np.nan
    missing = np.isnan(values[..., 0]) & care
    present = care & ~missing
    vary = []
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # lines without a value
        for d in range(nd):
            spread = np.nanmax(np.abs(values - np.nanmean(values, axis=d, keepdims=True)), initial=0.0)
            mixed = bool(np.any(np.any(missing, axis=d) & np.any(present, axis=d)))
            vary.append(mixed or bool(np.isfinite(spread) and spread > CONSTANT_TOL))
        reduced = values
        for d in range(nd):
            if not vary[d]:
                reduced = np.nanmean(reduced, axis=d, keepdims=True)
    return {"vary": vary, "q": b64(quantize(reduced))}


def status_codes(fs: FrameSet) -> NDArray[np.uint8]:
    """One byte per pose: ``type + 1`` in bits 0-2 (0: not assembled), then one bit per
    condition that holds (in the order of ``fs.conditions``)."""
    code = (np.asarray(fs.variables["type"], dtype=np.int16) + 1).astype(np.uint8)
    for k in range(len(fs.conditions)):
        code |= (fs.holds[..., k].astype(np.uint8) << (3 + k)).astype(np.uint8)
    return code


# ---------------------------------------------------------------------- what is drawn
def block_points(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """The block's point on each slider's guide at every pose, ``(*shape, S, 3)``.

    As :func:`spherikin.plot.scene.build_scene` places it: the file's ``at`` carried by
    the block's rotation from the file's pose (fitted to the block's joint axes, Kabsch,
    here by a batched SVD), or where the file gives none, the mean of the block's other
    joints projected onto the guide's plane.
    """
    axes = np.asarray(axes, dtype=float)
    shape = axes.shape[:-2]
    sliders = [k for k, j in enumerate(mech.joints) if j.type == "slider"]
    out = np.full((*shape, len(sliders), 3), np.nan)
    index = mech.link_index
    members: list[list[int]] = [[] for _ in mech.links]
    for k, j in enumerate(mech.joints):
        for name in j.links:
            members[index[name]].append(k)
    base = mech.axes
    for s, k in enumerate(sliders):
        j = mech.joints[k]
        with np.errstate(invalid="ignore", divide="ignore"):
            axis = axes[..., k, :] / np.linalg.norm(axes[..., k, :], axis=-1, keepdims=True)
        block = members[index[j.links[1]]]
        if j.at is not None:
            h = np.einsum("mi,...mj->...ij", base[block], axes[..., block, :])
            with np.errstate(invalid="ignore"):
                ok = np.all(np.isfinite(h), axis=(-1, -2))
                u, _, vt = np.linalg.svd(np.where(ok[..., None, None], h, np.eye(3)))
                v = np.swapaxes(vt, -1, -2)
                d = np.sign(np.linalg.det(v @ np.swapaxes(u, -1, -2)))
                fix = np.ones((*shape, 3))
                fix[..., 2] = np.where(d == 0, 1.0, d)
                rot = (v * fix[..., None, :]) @ np.swapaxes(u, -1, -2)
                at = rot @ np.asarray(j.at, dtype=float)
                at = np.where(ok[..., None], at, np.nan)
        else:
            others = [m for m in block if m != k]
            ref = np.mean(axes[..., others, :], axis=-2) if others else np.broadcast_to(
                np.cross(axes[..., k, :], [0.3, 0.5, 0.8]), (*shape, 3))
            at = ref - np.sum(ref * axis, axis=-1, keepdims=True) * axis
        with np.errstate(invalid="ignore", divide="ignore"):
            out[..., s, :] = at / np.linalg.norm(at, axis=-1, keepdims=True)
    return out


def pole_list(mech: Mechanism) -> list[dict[str, Any]]:
    """Every pair of links (the later link first, the order of ``analyze``): its label, link
    names and numbers, and the joint whose axis it is (None for a secondary pole)."""
    joined: dict[tuple[int, int], int] = {}
    for k, j in enumerate(mech.joints):
        a, b = sorted(mech.link_index[n] for n in j.links)
        joined.setdefault((a, b), k)
    out = []
    for b in range(1, len(mech.links)):
        for a in range(b):
            out.append({"label": pole_label((b, a)), "links": [mech.links[b], mech.links[a]], "numbers": [b, a],
                        "joint": joined.get((a, b))})
    return out


def secondary_poles(mech: Mechanism, axes: FloatArray, located: NDArray[np.bool_]) -> FloatArray:
    """The secondary poles at every pose, ``(*shape, P, 3)`` in the order of :func:`pole_list`
    (NaN for primary poles, undetermined ones, and where not assembled).

    By the batched Kennedy construction; at the located singular poses, and wherever a
    single-dof mechanism's construction leaves a pole undetermined, by
    :func:`~spherikin.kinematics.poles.instant_poles` (which also asks the velocity
    analysis), as ``spherikin analyze`` gives them.
    """
    axes = np.asarray(axes, dtype=float)
    shape = axes.shape[:-2]
    poles = pole_list(mech)
    plan, classes = mechanism_kennedy_plan(mech)
    out = np.full((*shape, len(poles), 3), np.nan)
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    if not ok.any():
        return out
    geo = np.full((*shape, plan.n_nodes, plan.n_nodes, 3), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        geo[ok] = kennedy_poles(plan, axes[ok])
    second = [(p, pole) for p, pole in enumerate(poles) if pole["joint"] is None]
    for p, pole in second:
        b, a = pole["numbers"]
        if classes[a] != classes[b]:
            out[..., p, :] = geo[..., classes[b], classes[a], :]
    redo = np.asarray(located, dtype=bool) & ok
    if mech.gruebler_dof == 1 and second:
        redo |= ok & np.any(np.isnan(out[..., [p for p, _ in second], 0]), axis=-1)
    for idx in zip(*np.nonzero(redo)):
        found = instant_poles(mech, axes[idx])
        for p, _ in second:
            q = found.poles[p]
            out[idx + (p,)] = np.nan if q.point is None or not q.determined else q.point
    return out


# ---------------------------------------------------------------------- the page's data
def structure(mech: Mechanism, view: FloatArray) -> dict[str, Any]:
    """What every pose shares: links (joints in order, colour), joints, sliders, poles, view."""
    index = mech.link_index
    members: list[list[int]] = [[] for _ in mech.links]
    for k, j in enumerate(mech.joints):
        for name in j.links:
            members[index[name]].append(k)
    frame = index[mech.frame]
    links = []
    for number, name in enumerate(mech.links):
        idx = members[number]
        if number == frame:  # the frame is drawn through its pivots; its guides as guides
            idx = [m for m in idx if mech.joints[m].type != "slider"]
        links.append({"name": name, "number": number, "joints": idx, "closed": len(idx) >= 3,
                      "frame": number == frame, "color": link_color(number, number == frame)})
    sliders = [k for k, j in enumerate(mech.joints) if j.type == "slider"]
    return {
        "name": mech.name or "mechanism",
        "inputs": list(mech.inputs),
        "absolute_at_file": {n: _at_file_deg(mech, n) for n in mech.inputs},
        "links": links,
        "joints": [{"name": j.name, "type": j.type, "links": [index[n] for n in j.links]} for j in mech.joints],
        "sliders": sliders,
        "poles": pole_list(mech),
        "view": [float(c) for c in view],
        "types": list(TYPE_NAMES),
        "colors": TYPE_COLORS,
        "single": len(mech.inputs) == 1 and mech.output.point is None,
    }


def set_data(mech: Mechanism, fs: FrameSet) -> dict[str, Any]:
    """One FrameSet as the page stores it (see the module's docstring)."""
    shape = fs.shape
    axes = fs.axes
    axes = np.where(fs.assembled[..., None, None], axes, np.nan)
    ok = fs.assembled
    joints = [stored(axes[..., k, :], ok) for k in range(len(mech.joints))]
    blocks = block_points(mech, axes)
    at = [stored(blocks[..., s, :], ok) for s in range(blocks.shape[-2])]
    second = secondary_poles(mech, axes, fs.located)
    poles = [None if p["joint"] is not None else stored(second[..., k, :], ok)
             for k, p in enumerate(pole_list(mech))]
    ratio = None
    if len(mech.inputs) == 1 and "ratio" in fs.variables:
        r = np.asarray(fs.variables["ratio"], dtype=float).ravel()
        ratio = [None if not math.isfinite(x) else float(f"{x:.6g}") for x in r]
    held = [n for n in mech.inputs if n not in fs.moving]
    return {
        "moving": list(fs.moving),
        "held": held,
        "values": [[round(math.degrees(float(x)), 9) for x in v] for v in fs.values],
        "shape": list(shape),
        "home": list(fs.home()),
        "step": math.degrees(fs.step),
        "conditions": list(fs.conditions),
        "code": run_lengths(status_codes(fs)),
        "ratio": ratio,
        "located": [[k, s.type, s.conditions] for k, s in fs.marks()],
        "joints": joints,
        "at": at,
        "poles": poles,
        "note": fs.note,
    }


def shade(fs: FrameSet) -> tuple[NDArray[np.uint8], float, float]:
    """The input plane's shading, as the map of ``spherikin plot map.nc`` shades it: log10 of
    the smallest measure over four decades at most, 0 (dark) to 254; 255 where not assembled.

    Returns
    -------
    levels : ndarray of uint8, shape `fs.shape`
    lo, hi : float
        The log10 values of levels 0 and 254.
    """
    names = [k for k in fs.variables if k.startswith("measure_")]
    stack = np.stack([np.asarray(fs.variables[k], dtype=float) for k in names])
    with np.errstate(invalid="ignore", divide="ignore"):
        smallest = np.nanmin(np.where(np.isnan(stack), np.inf, stack), axis=0)
        logs = np.where(fs.assembled & (smallest > 0) & np.isfinite(smallest), np.log10(smallest), np.nan)
    finite = logs[np.isfinite(logs)]
    hi = float(finite.max()) if finite.size else 0.0
    lo = max(float(np.percentile(finite, 2)), hi - 4.0) if finite.size else -4.0
    hi = max(hi, lo + 1e-9)
    level = np.clip((np.nan_to_num(logs, nan=lo) - lo) / (hi - lo), 0.0, 1.0)
    out = np.round(level * 254).astype(np.uint8)
    return np.where(fs.assembled, out, 255).astype(np.uint8), lo, hi


__all__ = ["MISSING", "QUANT", "b64", "block_points", "dequantize", "pole_list", "quantize", "run_lengths",
           "secondary_poles", "set_data", "shade", "status_codes", "stored", "structure"]


def _at_file_deg(mech: Mechanism, name: str) -> float | None:
    """An input's absolute joint angle at the file's pose, degrees (None: undefined)."""
    import math

    from ..kinematics.angles import absolute_at_file

    a0 = absolute_at_file(mech, name)
    return math.degrees(a0) if math.isfinite(a0) else None
