"""One design's ranges: the singularity-free interval of an input about the file's pose,
the widest free intervals of its swept range (sampled, with every singular pose located),
and the widest one proved free of type II poses (:mod:`spherikin.certify`).

Used by the design grids (:mod:`spherikin.designs`, :mod:`spherikin.design_dims`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .model import Mechanism
from .sweeps import Axis, Poser, locate_1d
from .tolerances import TOL

FloatArray = NDArray[np.float64]

RESULT_FIELDS = ("free_lower", "free_upper", "free_range", "full_turn", "singular_count", "lower_type", "upper_type")
#: The widest free intervals anywhere in the swept range: of every singularity, and of
#: type II ones only (variables with an ``input`` dimension).
WIDEST_FIELDS = ("widest_free", "widest_free_ii")
#: The singularity types that bound each of :data:`WIDEST_FIELDS` (III is I and II).
WIDEST_TYPES = {"widest_free": ("I", "II", "III"), "widest_free_ii": ("II", "III")}


def widest_free(theta: FloatArray, assembled: NDArray[np.bool_], singular: Sequence[tuple[float, str]],
                periodic: bool = False) -> dict[str, float]:
    """The widest intervals of a 1-D sweep free of singular poses (radians).

    An interval is free where the mechanism is assembled throughout (between samples
    that assemble, up to a singular pose located in the gap to a sample that does not:
    the dead centre) and no singular pose of the counted types lies inside it.

    Parameters
    ----------
    theta : ndarray, shape (n,)
        The swept input's samples, radians, increasing.
    assembled : ndarray of bool, shape (n,)
    singular : sequence of (float, str)
        The located singular poses: the swept input (radians) and the type ("I", "II"
        or "III").
    periodic : bool
        The sweep is one full turn whose two ends are the same pose: an interval
        through the ends counts as one.

    Returns
    -------
    dict
        ``widest_free`` (no singular pose of any type) and ``widest_free_ii`` (no type
        II or III pose; type I poses, where the output stops, may lie inside).
    """
    n = len(theta)
    runs: list[tuple[float, float]] = []
    k = 0
    while k < n:
        if not assembled[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and assembled[j + 1]:
            j += 1
        lo, hi = float(theta[k]), float(theta[j])
        if k > 0:  # the dead centre in the gap below
            lo = min((v for v, _ in singular if theta[k - 1] <= v <= theta[k]), default=lo)
        if j < n - 1:
            hi = max((v for v, _ in singular if theta[j] <= v <= theta[j + 1]), default=hi)
        runs.append((lo, hi))
        k = j + 1
    out: dict[str, float] = {}
    for field, kinds in WIDEST_TYPES.items():
        cuts = sorted(v for v, t in singular if t in kinds)
        pieces: list[list[float]] = []
        for lo, hi in runs:
            points = [lo, *(c for c in cuts if lo < c < hi), hi]
            pieces.append([b - a for a, b in pairwise(points)])
        lengths = [x for p in pieces for x in p]
        whole = len(runs) == 1 and len(pieces[0]) == 1
        if periodic and runs and not whole and runs[0][0] == theta[0] and runs[-1][1] == theta[-1]:
            lengths.append(pieces[0][0] + pieces[-1][-1])  # through the ends
        out[field] = max(lengths, default=0.0)
    return out


def free_range(mech: Mechanism, axis: Axis, tol: float = TOL) -> dict[str, Any]:
    """:func:`swept_range` without the poses."""
    return swept_range(mech, axis, tol)[0]


def swept_range(mech: Mechanism, axis: Axis, tol: float = TOL) -> tuple[dict[str, Any], FloatArray]:
    """The singularity-free interval of one input around the file's pose (offset 0).

    The input `axis.name` is swept over `axis` (degrees; must contain 0), the other
    inputs held at the file's pose.

    Returns
    -------
    dict
        ``free_lower``, ``free_upper``, ``free_range`` (degrees), ``lower_type``,
        ``upper_type`` ("I", "II", "III" or "end"), ``full_turn`` (bool),
        ``singular_count`` (int), ``singular_ii_count`` (of them, type II or III), and
        anywhere in the swept range (not only around the file's pose) ``widest_free`` and
        ``widest_free_ii`` (degrees, :func:`widest_free`).
    ndarray, shape (samples, J, 3)
        The poses of the sweep (NaN where it does not assemble).
    """
    poser = Poser(mech)
    index = mech.inputs.index(axis.name)
    theta = axis.radians
    vec = np.zeros((len(theta), len(mech.inputs)))
    vec[:, index] = theta
    axes, _ = poser.poses(vec)
    base = np.zeros(len(mech.inputs))
    found = locate_1d(mech, poser, base, index, theta, axes, tol)
    lo, hi = math.radians(axis.start), math.radians(axis.stop)
    lower, upper, lt, ut = lo, hi, "end", "end"
    for s in found:
        v = s.values[index]
        if v <= 0.0 and v >= lower:
            lower, lt = v, s.type
        if v >= 0.0 and v <= upper:
            upper, ut = v, s.type
            break
    ok = np.all(np.isfinite(axes), axis=(-1, -2))
    # unassembled samples without a located dead centre still bound the interval
    zero = int(np.argmin(np.abs(theta)))
    if not ok[zero]:
        lower = upper = 0.0
        lt = ut = "II"
    else:
        bad_hi = np.nonzero(~ok & (theta > 0))[0]
        bad_lo = np.nonzero(~ok & (theta < 0))[0]
        if len(bad_hi) and theta[bad_hi[0]] < upper:
            upper, ut = float(theta[bad_hi[0] - 1]), "II"
        if len(bad_lo) and theta[bad_lo[-1]] > lower:
            lower, lt = float(theta[bad_lo[-1] + 1]), "II"
    full = bool(not found and ok.all() and axis.stop - axis.start >= 360.0 - 1e-9)
    turn = len(theta) > 1 and abs(theta[-1] - theta[0] - 2 * math.pi) <= 1e-9
    periodic = bool(turn and ok[0] and ok[-1] and np.allclose(axes[0], axes[-1], rtol=0.0, atol=1e-9))
    widest = widest_free(theta, ok, [(s.values[index], s.type) for s in found], periodic)
    return {
        "free_lower": math.degrees(lower), "free_upper": math.degrees(upper),
        "free_range": math.degrees(upper - lower), "full_turn": full,
        "singular_count": len(found), "lower_type": lt, "upper_type": ut,
        "singular_ii_count": sum(s.type in WIDEST_TYPES["widest_free_ii"] for s in found),
        **{k: math.degrees(v) for k, v in widest.items()},
    }, axes


#: The certified fields (:func:`certified_widest`), per input.
CERTIFIED_FIELDS = ("certified_widest_free_ii", "certified_full_turn")


def check_certify(mech: Mechanism, min_width: float) -> float:
    """`min_width` (degrees) where `mech` can be certified (:mod:`spherikin.certify`).

    Raises
    ------
    InputError
        Argument ``"certify"``: a mechanism without a closed form, a width not positive.
    """
    from .certify import check_certifiable

    w = float(min_width)
    if not math.isfinite(w) or w <= 0:
        raise InputError(f"expected a positive width in degrees, got {min_width}", "certify")
    try:
        check_certifiable(mech)
    except InputError as exc:
        raise InputError(exc.reason, "certify") from None
    return w


def certified_widest(mech: Mechanism, axis: Axis, min_width: float) -> dict[str, Any]:
    """The widest interval of one input's swept range proved free of type II (and III)
    poses, the other inputs held at the file's pose (:func:`spherikin.certify.certify`).

    The range `axis` (degrees, offsets) is paved into boxes no wider than `min_width`
    where not proved; a free box is a proof that every dyad closes on the sweeps' branch
    throughout it and that the type II measure has no zero in it. Adjacent free boxes
    join; over a range of exactly one turn, free boxes at both ends join through them
    (the closed-form branch is the same pose at both ends).

    Returns
    -------
    dict
        ``certified_widest_free_ii`` (degrees; at most the true widest interval, so at
        most the sampled ``widest_free_ii``; 0 where nothing is proved) and
        ``certified_full_turn`` (the whole turn is proved free and assembled).
    """
    from .certify import certify

    cert = certify(mech, {axis.name: (axis.start, axis.stop)}, types=("II",), min_width=min_width)
    runs: list[list[float]] = []
    for ((lo, hi),) in sorted(cert.free):
        if runs and lo <= runs[-1][1]:
            runs[-1][1] = max(runs[-1][1], hi)
        else:
            runs.append([lo, hi])
    lengths = [hi - lo for lo, hi in runs]
    turn = abs(axis.stop - axis.start - 360.0) <= 1e-9
    whole = len(runs) == 1 and runs[0][0] <= axis.start and runs[0][1] >= axis.stop
    if turn and len(runs) > 1 and runs[0][0] <= axis.start and runs[-1][1] >= axis.stop:
        lengths.append(lengths[0] + lengths[-1])
    return {"certified_widest_free_ii": float(max(lengths, default=0.0)),
            "certified_full_turn": bool(turn and whole)}


def certified_variables(dims: tuple[str, ...], per_input: tuple[int, ...]) -> dict[str, Any]:
    """The certified variables of a design Dataset (docs/json.md), nothing computed."""
    pdims = (*dims, "input")
    return {
        "certified_widest_free_ii": (pdims, np.full(per_input, np.nan), {
            "units": "deg", "long_name": "widest interval of the swept range proved free of type II (and III) "
            "poses and assembled (a lower bound of widest_free_ii)"}),
        "certified_full_turn": (pdims, np.zeros(per_input, bool), {
            "long_name": "the whole swept turn is proved free of type II (and III) poses and assembled"}),
    }


#: The default coarse workspace grid of a wrist's design measures: tilt stop, tilt step,
#: azimuth step (degrees; tilt from 0, azimuth -180 to 180, torsion 0).
WRIST_GRID = (90.0, 3.0, 10.0)
#: The per-design wrist fields (:func:`wrist_measures`).
WRIST_FIELDS = ("free_tilt", "free_tilt_lower_bound", "gci")


def is_wrist(mech: Mechanism) -> bool:
    """A wrist: three inputs and the rotation of a link as the output (no output point)."""
    return len(mech.inputs) == 3 and mech.output.point is None


def wrist_grid(value: Sequence[float] | str | None) -> tuple[float, float, float]:
    """The wrist grid (tilt stop, tilt step, azimuth step; degrees) from ``STOP:STEP:AZSTEP``
    or a triple; None gives :data:`WRIST_GRID`.

    Raises
    ------
    InputError
        Argument ``"wrist_grid"``: not three numbers, a tilt stop outside (0, 180], a step
        not positive.
    """
    if value is None:
        return WRIST_GRID
    try:
        parts = [float(v) for v in (value.split(":") if isinstance(value, str) else value)]
    except (TypeError, ValueError):
        parts = []
    if len(parts) != 3 or not all(math.isfinite(v) for v in parts):
        raise InputError("expected TILT_STOP:TILT_STEP:AZIMUTH_STEP (degrees), e.g. 90:3:10", "wrist_grid",
                         value=value)
    stop, step, az = parts
    if not 0.0 < stop <= 180.0 or step <= 0.0 or az <= 0.0:
        raise InputError("expected a tilt stop in (0, 180] and positive steps", "wrist_grid", value=value)
    return stop, step, az


def wrist_measures(mech: Mechanism, grid: Sequence[float] = WRIST_GRID, tol: float = TOL) -> dict[str, Any]:
    """A wrist's workspace measures in the file's working mode, on a coarse grid (tilt 0 to
    ``grid[0]`` in ``grid[1]``, azimuth -180 to 180 in ``grid[2]``, torsion 0; degrees), as
    :func:`spherikin.workspace.run_workspace` with its curves computes them:
    ``free_tilt`` (its ``largest_free_tilt``, degrees), ``free_tilt_lower_bound`` (nothing
    bounds it within the grid) and ``gci``. NaN (and false) where the file's pose is in no
    working mode of the grid.
    """
    import dataclasses

    from .workspace import run_workspace, summarize_workspace, workspace_spec

    stop, step, az = (float(v) for v in grid)
    spec = workspace_spec(mech, tilt=(0.0, stop, step), azimuth=(-180.0, 180.0, az), torsion=0.0, tol=tol)
    if spec.home is None or spec.home not in spec.modes:
        return {"free_tilt": math.nan, "free_tilt_lower_bound": False, "gci": math.nan}
    spec = dataclasses.replace(spec, modes=(spec.home,))
    mode = summarize_workspace(run_workspace(mech, spec, curves=True))["modes"][0]
    free, gci = mode["largest_free_tilt"], mode["gci"]
    return {"free_tilt": math.nan if free is None else float(free),
            "free_tilt_lower_bound": bool(mode["largest_free_tilt_lower_bound"]),
            "gci": math.nan if gci is None else float(gci)}


__all__ = [
    "CERTIFIED_FIELDS",
    "RESULT_FIELDS",
    "WIDEST_FIELDS",
    "WIDEST_TYPES",
    "WRIST_FIELDS",
    "WRIST_GRID",
    "certified_variables",
    "certified_widest",
    "check_certify",
    "free_range",
    "is_wrist",
    "swept_range",
    "widest_free",
    "wrist_grid",
    "wrist_measures",
]
