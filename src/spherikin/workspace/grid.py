"""A grid of outputs and its working modes, computed a block of rows at a time, batched.

The grid is tilt x azimuth at one torsion for an output link (R = Q Rz(phi) Ry(theta)
Rz(sigma - phi) Q^T), elevation x azimuth for a point output. For a block of rows every
leg is solved at once (:func:`~spherikin.workspace.legs.dyad_solutions` on arrays), every
working mode's pose is assembled, and the poses of all modes are analysed together
(:func:`spherikin.backends.analyze_poses`), their output Jacobians and det A, det B
computed in batches.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import analyze_poses, measure_names
from ..errors import InputError
from ..kinematics.angles import pose_angles
from ..model import Mechanism
from ..spec import mechanism_as_dict
from ..sweeps.grid import Axis
from ..tolerances import TOL
from .coords import OutputFrame, direction_point, output_frame, tt_matrix
from .ik import RIGID_TOL, branch_label, parse_branch
from .jacobian import condition_numbers, leg_matrices, output_jacobian
from .legs import LegPlan, dyad_solutions, leg_plan, rigid_residual, tip_axes

FloatArray = NDArray[np.float64]

#: Most samples (outputs x modes) of one grid.
MAX_SAMPLES = 50_000_000


@dataclass(frozen=True)
class WorkspaceSpec:
    """What a workspace grid computes (stored in the file as the attribute ``spec``).

    Attributes
    ----------
    radial : Axis
        ``tilt`` (an output link) or ``elevation`` (a point output), degrees.
    azimuth : Axis
        ``azimuth``, degrees.
    torsion : float
        The torsion sigma, degrees (an output link; 0 for a point).
    modes : tuple of tuple of int
        The working modes computed (branches, one label per leg).
    tol : float
    axis : tuple of 3 float or None
        The tilt axis (or pole) given, else None (the default of
        :func:`~spherikin.workspace.coords.output_frame`).
    """

    radial: Axis
    azimuth: Axis
    torsion: float
    modes: tuple[tuple[int, ...], ...]
    tol: float = TOL
    axis: tuple[float, float, float] | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.radial.degrees), len(self.azimuth.degrees), len(self.modes))

    def as_json(self, mech: Mechanism) -> str:
        return json.dumps({
            "mechanism": mechanism_as_dict(mech),
            "axes": [[a.name, a.start, a.stop, a.step] for a in (self.radial, self.azimuth)],
            "torsion": self.torsion, "modes": [list(m) for m in self.modes], "tol": self.tol,
            "axis": None if self.axis is None else list(self.axis),
        }, sort_keys=True)


def _axis(name: str, r: Sequence[float], lo: float, hi: float) -> Axis:
    try:
        start, stop, step = (float(v) for v in r)
    except (TypeError, ValueError):
        raise InputError("expected START:STOP:STEP in degrees", name, value=r) from None
    if not all(math.isfinite(v) for v in (start, stop, step)) or step <= 0 or stop < start:
        raise InputError("expected finite START <= STOP and STEP > 0 (degrees)", name, value=f"{start:g}:{stop:g}:{step:g}")
    if start < lo - 1e-9 or stop > hi + 1e-9:
        raise InputError(f"expected a range within {lo:g} to {hi:g} degrees", name, value=f"{start:g}:{stop:g}:{step:g}")
    return Axis(name, start, stop, step)


def all_modes(plan: LegPlan) -> tuple[tuple[int, ...], ...]:
    """Every branch of a mechanism of dyad and rigid legs, +1 before -1, the first leg slowest."""
    return tuple(itertools.product(*(leg.labels for leg in plan.legs)))


def workspace_spec(mech: Mechanism, *, tilt: Sequence[float] | None = None, azimuth: Sequence[float] | None = None,
                   torsion: float | None = None, elevation: Sequence[float] | None = None, mode: str | None = None,
                   tol: float = TOL, axis: Sequence[float] | None = None) -> WorkspaceSpec:
    """Check the arguments of a workspace grid (degrees) and make its spec.

    Parameters
    ----------
    tilt : (start, stop, step), optional
        An output link: the tilt, within [0, 180] (default 0:90:1).
    azimuth : (start, stop, step), optional
        Default -180:180:2.
    torsion : float, optional
        An output link: the torsion (default 0).
    elevation : (start, stop, step), optional
        A point output: the elevation, within [-90, 90] (default -90:90:1).
    mode : str, optional
        One working mode (``+-+``, ``+1,-1,+1``); default every one.

    Raises
    ------
    InputError
        Arguments that do not fit the output, ranges out of bounds, an unknown mode, too
        many samples, or legs that need the numerical solution.
    """
    plan = leg_plan(mech)
    numeric = [leg for leg in plan.legs if leg.kind == "numeric"]
    if numeric:
        raise InputError(f"the workspace grid solves legs in closed form (dyads, rigid legs); "
                         f"{numeric[0].describe(mech)} is not one: solve single orientations with `spherikin ik`")
    az = _axis("azimuth", azimuth if azimuth is not None else (-180.0, 180.0, 2.0), -1e6, 1e6)
    if plan.kind == "point":
        if tilt is not None or torsion is not None:
            raise InputError(f"the output is the point {mech.output.point}: give --elevation and --azimuth, "
                             "not a tilt or torsion", "tilt" if tilt is not None else "torsion")
        radial = _axis("elevation", elevation if elevation is not None else (-90.0, 90.0, 1.0), -90.0, 90.0)
        sigma = 0.0
    else:
        if elevation is not None:
            raise InputError(f"the output is the link {mech.output.link}: give --tilt (and --torsion), not an "
                             "elevation", "elevation")
        radial = _axis("tilt", tilt if tilt is not None else (0.0, 90.0, 1.0), 0.0, 180.0)
        sigma = 0.0 if torsion is None else float(torsion)
        if not math.isfinite(sigma):
            raise InputError("expected a finite number of degrees", "torsion", value=torsion)
    modes = all_modes(plan)
    if mode is not None:
        chosen = parse_branch(mode, len(plan.legs))
        if chosen not in modes:
            raise InputError(f"not a working mode; the modes are {', '.join(branch_label(m) for m in modes)}",
                             "mode", value=mode)
        modes = (chosen,)
    given = None
    if axis is not None:
        output_frame(mech, axis)  # checks it
        given = tuple(float(c) for c in axis)
    spec = WorkspaceSpec(radial, az, sigma, modes, float(tol), given)  # type: ignore[arg-type]
    if math.prod(spec.shape) > MAX_SAMPLES:
        raise InputError(f"{math.prod(spec.shape)} samples (outputs x modes) is more than {MAX_SAMPLES}; use "
                         "larger steps or one --mode", "tilt" if plan.kind == "orientation" else "elevation")
    return spec


# ---------------------------------------------------------------------- the outputs and their legs
@dataclass(frozen=True)
class Evaluator:
    """The closed forms of one mechanism's legs at outputs given by chart coordinates.

    Chart coordinates are (tilt, azimuth) in radians at the spec's torsion for an output
    link, (elevation, azimuth) for a point output.
    """

    mech: Mechanism
    plan: LegPlan
    frame: OutputFrame
    torsion: float  # radians

    @classmethod
    def of(cls, mech: Mechanism, spec: WorkspaceSpec) -> Evaluator:
        return cls(mech, leg_plan(mech), output_frame(mech, spec.axis), math.radians(spec.torsion))

    def targets(self, radial: FloatArray, azimuth: FloatArray) -> tuple[FloatArray | None, FloatArray | None]:
        """R (..., 3, 3) or p (..., 3) at chart coordinates (radians, broadcast)."""
        radial, azimuth = np.broadcast_arrays(np.asarray(radial, float), np.asarray(azimuth, float))
        if self.plan.kind == "point":
            return None, direction_point(self.frame, azimuth, radial)
        return tt_matrix(self.frame, azimuth, radial, np.full(radial.shape, self.torsion)), None

    def legs(self, rotation: FloatArray | None,
             point: FloatArray | None) -> tuple[FloatArray, list[Any], NDArray[np.bool_]]:
        """The base axes (..., J, 3), per leg (plus, minus, discriminant) (dyads) or the
        residual (rigid), and whether the legs reach (..., bool; direct joints included)."""
        base = tip_axes(self.mech, self.plan, rotation, point)
        ok = np.ones(base.shape[:-2], dtype=bool)
        sols: list[Any] = []
        for leg in self.plan.legs:
            if leg.kind == "dyad":
                plus, minus, disc = dyad_solutions(leg, base)
                ok &= np.isfinite(plus[..., 0])
                sols.append((plus, minus, disc))
            else:
                res = rigid_residual(leg, base)
                ok &= np.abs(res) <= RIGID_TOL
                sols.append(res)
        if rotation is not None:
            for j in self.plan.direct:
                u0 = self.mech.axes[j]
                ok &= np.linalg.norm(rotation @ u0 - u0, axis=-1) <= RIGID_TOL
        return base, sols, ok

    def poses(self, base: FloatArray, sols: list[Any], ok: NDArray[np.bool_],
              modes: Sequence[tuple[int, ...]]) -> FloatArray:
        """Poses (..., M, J, 3) of the modes; NaN where the legs do not reach."""
        out = np.repeat(base[..., None, :, :], len(modes), axis=-3)
        for k, branch in enumerate(modes):
            for leg, sol, label in zip(self.plan.legs, sols, branch):
                if leg.kind == "dyad":
                    out[..., k, leg.middle, :] = sol[0] if label == 1 else sol[1]
        out[~ok] = np.nan
        return out

    def alignments(self, base: FloatArray) -> FloatArray:
        """Per dyad leg a . t (..., L): +-1 where its tip axis meets its base axis (NaN for a rigid leg)."""
        cols = [np.sum(base[..., leg.base, :] * base[..., leg.tip, :], axis=-1) if leg.kind == "dyad"
                else np.full(base.shape[:-2], np.nan) for leg in self.plan.legs]
        return np.stack(cols, axis=-1)

    def discriminants(self, sols: list[Any]) -> FloatArray:
        """Per dyad leg its discriminant (..., L); NaN for a rigid leg."""
        cols = [sol[2] if leg.kind == "dyad" else np.full(np.shape(sol), np.nan) for leg, sol in zip(self.plan.legs, sols)]
        return np.stack(cols, axis=-1)


def variable_names(mech: Mechanism) -> list[str]:
    """The float variables of a workspace grid besides ``condition_number``."""
    return ["det_A", "det_B", *(f"measure_{m}" for m in measure_names(mech)), *(f"input_{n}" for n in mech.inputs)]


def compute_rows(ev: Evaluator, spec: WorkspaceSpec, rows: slice) -> tuple[dict[str, NDArray[Any]], dict[str, FloatArray]]:
    """The variables of rows of the grid (rows of the radial coordinate), and the data the
    curves are seeded from.

    Returns
    -------
    values : dict of str to ndarray, shape (r, n_azimuth, M)
        ``reachable``, ``type`` (int8, -1 unreachable), ``condition_number``, ``det_A``,
        ``det_B``, ``measure_<cond>``, ``input_<name>`` (degrees).
    seeds : dict of str to ndarray
        ``det_A`` (r, n_az, M), ``discriminant`` (r, n_az, L), ``reachable`` (r, n_az, M),
        ``alignment`` (r, n_az, L): a . t of each leg.
    """
    mech = ev.mech
    radial = np.radians(spec.radial.degrees[rows])
    azimuth = np.radians(spec.azimuth.degrees)
    rotation, point = ev.targets(radial[:, None], azimuth[None, :])
    base, sols, ok = ev.legs(rotation, point)
    poses = ev.poses(base, sols, ok, spec.modes)
    shape = poses.shape[:-2]
    flat = poses.reshape(-1, *poses.shape[-2:])
    with np.errstate(invalid="ignore", divide="ignore"):
        analysis = analyze_poses(mech, flat, spec.tol)
        kappa = condition_numbers(output_jacobian(mech, flat))
        det_a, det_b = leg_matrices(mech, ev.plan, flat)
        offsets = np.degrees(pose_angles(mech, flat).offset)
    reach = np.all(np.isfinite(flat), axis=(-1, -2))
    values: dict[str, NDArray[Any]] = {
        "reachable": reach.reshape(shape),
        "type": np.asarray(analysis["type"], dtype=np.int8).reshape(shape),
        "condition_number": np.where(reach, kappa, np.nan).reshape(shape),
        "det_A": det_a.reshape(shape),
        "det_B": det_b.reshape(shape),
    }
    for m in measure_names(mech):
        values[f"measure_{m}"] = np.asarray(analysis[f"measure_{m}"]).reshape(shape)
    for n in mech.inputs:
        values[f"input_{n}"] = offsets[:, mech.joint_index[n]].reshape(shape)
    seeds = {"det_A": values["det_A"], "discriminant": ev.discriminants(sols), "reachable": values["reachable"],
             "alignment": ev.alignments(base)}
    return values, seeds
