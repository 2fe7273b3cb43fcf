"""The poses of the interactive report: the first input's path from the file's pose.

Each :class:`Frame` is one pose precomputed by the position analysis along the path (on
the file's assembly branch), with its scene and its analysis; the singular poses a sweep
locates along the path become frames of their own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import PoseAnalysis, analyze_pose
from ..errors import SpherikinError
from ..model import Mechanism
from ..position import trace_path
from .scene import Scene, build_scene


@dataclass(frozen=True)
class Frame:
    """One pose along the input path.

    Attributes
    ----------
    turn : float
        Turn of the first input from the file's pose, radians.
    scene : Scene or None
        None where the mechanism does not assemble (or the path stopped before).
    note : str
        Why there is no pose, or an empty string.
    analysis : PoseAnalysis or None
        ``analyze_pose`` of the pose.
    """

    turn: float
    scene: Scene | None
    note: str
    analysis: PoseAnalysis | None


def _solve_along(mech: Mechanism, name: str, turns: np.ndarray) -> tuple[list[tuple[np.ndarray | None, str]], list[Any]]:
    """Poses for the first input's turns (others held), traced from the file's pose outwards.

    The position analysis's path tracer keeps the pose on the file's branch; beyond an
    input dead centre the steps are reported unreached, with the located dead centre.

    Returns
    -------
    poses : list of (ndarray (J, 3) or None, str)
        Per turn: the pose, or None and why not.
    dead_centres : list of DeadCentre
        Located on the way.
    """
    out: list[tuple[np.ndarray | None, str]] = [(None, "")] * len(turns)
    zero = int(np.argmin(np.abs(turns)))
    dead: list[Any] = []
    for idx in (list(range(zero, len(turns))), list(range(zero, -1, -1))):
        result = trace_path(mech, {name: turns[idx]})
        for k, i in enumerate(idx):
            out[i] = (np.asarray(result.axes[k]), "") if result.reached[k] else (None, result.reasons[k] or "not reached")
        dead.extend(result.dead_centres)
    return out, dead


def compute_frames(mech: Mechanism, span: tuple[float, float] = (-math.pi, math.pi), count: int = 73,
                   extra: list[float] | tuple[float, ...] = ()) -> list[Frame]:
    """Frames along the first input's range: pose, scene and analysis of each.

    Parameters
    ----------
    mech : Mechanism
    span : (float, float)
        Start and stop of the first input's turn from the file's pose, radians.
    count : int
        Number of evenly spaced turns (the file's pose, turn 0, is added where in range).
    extra : sequence of float
        Further turns (radians) to include, e.g. located singular poses.

    Returns
    -------
    list of Frame
        Sorted by turn.
    """
    start, stop = span
    start, stop = min(start, stop), max(start, stop)
    turns = np.linspace(start, stop, count)
    if start <= 0.0 <= stop and not np.any(np.abs(turns) < 1e-12):
        turns = np.sort(np.append(turns, 0.0))
    for t in extra:
        if start <= t <= stop and not np.any(np.abs(turns - t) < 1e-9):
            turns = np.sort(np.append(turns, float(t)))
    name = mech.inputs[0]
    poses, dead = _solve_along(mech, name, turns)
    for dc in dead:  # the located dead centres (type II) become steps of their own
        t = float(dc.values[name])
        if start <= t <= stop and not np.any(np.abs(turns - t) < 1e-9):
            k = int(np.searchsorted(turns, t))
            turns = np.insert(turns, k, t)
            poses.insert(k, (np.asarray(dc.axes), ""))
    base_view = build_scene(mech, analysed=False).view
    frames = []
    for t, (axes, note) in zip(turns, poses):
        if axes is None:
            frames.append(Frame(float(t), None, note or "not assembled", None))
            continue
        analysis = analyze_pose(mech, axes)
        inputs = {n: 0.0 for n in mech.inputs}
        inputs[name] = math.degrees(float(t))
        scene = build_scene(mech, axes, analysis, inputs=inputs, view=base_view)
        frames.append(Frame(float(t), scene, "", analysis))
    return frames


# ---------------------------------------------------------------------- the sweep along the path
def sweep_along(mech: Mechanism, span: tuple[float, float], step: float) -> tuple[Any, str]:
    """A 1-D sweep of the first input over `span` (radians), others held, by :mod:`spherikin.sweeps`.

    Returns
    -------
    dataset : xarray.Dataset or None
        None where the sweep module or xarray is not available, or the sweep failed.
    note : str
        Why there is no dataset.
    """
    try:
        from .. import sweeps
    except ImportError as exc:
        return None, f"no sweep ({exc})"
    a, b = (math.degrees(v) for v in span)
    try:
        spec = sweeps.SweepSpec(axes=(sweeps.Axis(mech.inputs[0], min(a, b), max(a, b), math.degrees(step)),))
        return sweeps.run(mech, spec), ""
    except SpherikinError as exc:
        return None, f"the sweep failed: {exc}"


def singular_turns(ds: Any, mech: Mechanism) -> list[float]:
    """Located singular poses of a 1-D sweep of the first input, as its turns (radians).

    Only where every other input of the located pose is 0 (held at the file's pose).
    """
    name = mech.inputs[0]
    if ds is None or "singular" not in ds.dims or f"singular_{name}" not in ds:
        return []
    out = []
    for k in range(ds.sizes["singular"]):
        others = [float(ds[f"singular_{n}"].values[k]) for n in mech.inputs[1:] if f"singular_{n}" in ds]
        if all(abs(v) < 1e-9 for v in others):
            out.append(math.radians(float(ds[f"singular_{name}"].values[k])))
    return out
