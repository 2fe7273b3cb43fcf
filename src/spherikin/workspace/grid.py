"""A grid of outputs and its working modes, computed a block of rows at a time, batched.

The grid is tilt x azimuth at one torsion for an output link (R = Q Rz(phi) Ry(theta)
Rz(sigma - phi) Q^T), elevation x azimuth for a point output. For a block of rows every
leg is solved at once: a dyad by :func:`~spherikin.workspace.legs.dyad_solutions` on
arrays, any other leg (or every leg, ``method="numeric"``) by the numeric solve of
``spherikin ik`` batched over the block's outputs
(:func:`~spherikin.workspace.numeric.solve_batch`); every working mode's pose is
assembled, and the poses of all modes are analysed together
(:func:`spherikin.backends.analyze_poses`), their output Jacobians and det A, det B
computed in batches.

A numeric leg's labels are its solutions' numbers at the file's output (1, 2, ... in the
order of their angles, as ``spherikin ik`` numbers them), carried over the grid by
continuity (:mod:`spherikin.workspace.labels`); the grid's modes take the labels 1 to K,
K the most solutions the leg has at the probe outputs (the file's output and up to 25
outputs spread over the grid, :func:`numeric_counts`). At an output where a label has no
solution, the modes with it are not reachable there.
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
from .ik import METHODS, RIGID_TOL, branch_label, parse_branch
from .jacobian import condition_numbers, leg_matrices, output_jacobian
from .labels import Labeller, anchor_path
from .legs import (
    Leg,
    LegPlan,
    dyad_solutions,
    leg_plan,
    rigid_residual,
    solving_mechanism,
    tip_axes,
    to_frame,
)
from .numeric import solve_batch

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
    method: str = "auto"
    condition_limit: float = 10.0
    home: tuple[int, ...] | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.radial.degrees), len(self.azimuth.degrees), len(self.modes))

    def as_json(self, mech: Mechanism) -> str:
        return json.dumps({
            "mechanism": mechanism_as_dict(mech),
            "axes": [[a.name, a.start, a.stop, a.step] for a in (self.radial, self.azimuth)],
            "torsion": self.torsion, "modes": [list(m) for m in self.modes], "tol": self.tol,
            "axis": None if self.axis is None else list(self.axis), "method": self.method,
            "condition_limit": self.condition_limit, "home": None if self.home is None else list(self.home),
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


def solved_numerically(leg: Leg, method: str) -> bool:
    """Whether the grid solves `leg` numerically (a numeric leg, or every leg with "numeric")."""
    return leg.kind == "numeric" or method == "numeric"


def all_modes(plan: LegPlan, counts: Sequence[int] | None = None) -> tuple[tuple[int, ...], ...]:
    """Every branch, +1 before -1 (a numeric leg: 1 to its count), the first leg slowest.

    `counts` gives per leg the number of labels of a leg solved numerically (0: its own labels)."""
    counts = counts or [0] * len(plan.legs)
    return tuple(itertools.product(*(tuple(range(1, c + 1)) if c else leg.labels for leg, c in zip(plan.legs, counts))))


def numeric_counts(mech: Mechanism, plan: LegPlan, frame: OutputFrame, radial: Axis, azimuth: Axis,
                   torsion: float, method: str) -> tuple[list[int], tuple[int, ...] | None]:
    """Per leg, the most solutions of a leg solved numerically at the probe outputs (0 for
    the others): the file's output and 5 x 5 outputs spread over the grid; and the file's
    working mode (per leg its label at the file's output; None where a label is not found)."""
    file_mode = [leg.file_branch if leg.kind == "dyad" else 0 for leg in plan.legs]
    if not any(solved_numerically(leg, method) for leg in plan.legs):
        return [0] * len(plan.legs), tuple(file_mode)
    pick_r = np.unique(np.linspace(0, len(radial.degrees) - 1, 5).round().astype(int))
    pick_a = np.unique(np.linspace(0, len(azimuth.degrees) - 1, 5).round().astype(int))
    r = np.radians(radial.degrees[pick_r])[:, None]
    a = np.radians(azimuth.degrees[pick_a])[None, :]
    r, a = (x.ravel() for x in np.broadcast_arrays(r, a))
    if plan.kind == "point":
        rotation, point = None, np.concatenate([frame.basis[:, 0][None], direction_point(frame, a, r)])
    else:
        rotation = np.concatenate([np.eye(3)[None], tt_matrix(frame, a, r, np.full(r.shape, math.radians(torsion)))])
        point = None
    counts = []
    home: list[int] | None = file_mode
    for k, leg in enumerate(plan.legs):
        if not solved_numerically(leg, method):
            counts.append(0)
            continue
        sols = solve_batch(mech, plan, leg, rotation, point, strict=False)
        counts.append(max(1, max(len(s) for s in sols)))
        own = [i for i, ax in enumerate(sols[0], start=1)
               if np.nanmax(np.abs(ax[list(leg.joints)] - mech.axes[list(leg.joints)])) < 1e-7]
        if home is not None and own:
            home[k] = own[0]
        else:
            home = None
    return counts, None if home is None else tuple(home)


def workspace_spec(mech: Mechanism, *, tilt: Sequence[float] | None = None, azimuth: Sequence[float] | None = None,
                   torsion: float | None = None, elevation: Sequence[float] | None = None, mode: str | None = None,
                   tol: float = TOL, axis: Sequence[float] | None = None, method: str = "auto",
                   condition_limit: float = 10.0) -> WorkspaceSpec:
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
    method : {"auto", "numeric"}
        "auto": dyads and rigid legs in closed form, the others numerically; "numeric":
        every leg numerically (as ``spherikin ik --numeric``).
    condition_limit : float
        The condition number above which an output counts as ill-conditioned (the summary's
        ``ill_conditioned_fraction``), > 1.

    Raises
    ------
    InputError
        Arguments that do not fit the output, ranges out of bounds, an unknown mode, too
        many samples.
    """
    if method not in METHODS:
        raise InputError(f"expected one of {', '.join(METHODS)}", "method", value=method)
    if not (math.isfinite(condition_limit) and condition_limit > 1.0):
        raise InputError("expected a finite number above 1", "condition_limit", value=condition_limit)
    plan = leg_plan(mech)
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
    given = None
    if axis is not None:
        output_frame(mech, axis)  # checks it
        given = tuple(float(c) for c in axis)
    counts, home = numeric_counts(solving_mechanism(mech), plan, output_frame(mech, given), radial, az, sigma, method)
    modes = all_modes(plan, counts)
    if mode is not None:
        chosen = parse_branch(mode, len(plan.legs))
        if chosen not in modes:
            raise InputError(f"not a working mode; the modes are {', '.join(branch_label(m) for m in modes)}",
                             "mode", value=mode)
        modes = (chosen,)
    spec = WorkspaceSpec(radial, az, sigma, modes, float(tol), given, method,  # type: ignore[arg-type]
                         float(condition_limit), home)
    if math.prod(spec.shape) > MAX_SAMPLES:
        raise InputError(f"{math.prod(spec.shape)} samples (outputs x modes) is more than {MAX_SAMPLES}; use "
                         "larger steps or one --mode", "tilt" if plan.kind == "orientation" else "elevation")
    return spec


# ---------------------------------------------------------------------- the outputs and their legs
@dataclass(frozen=True)
class Evaluator:
    """The closed forms of one mechanism's legs at outputs given by chart coordinates.

    Chart coordinates are (tilt, azimuth) in radians at the spec's torsion for an output
    link, (elevation, azimuth) for a point output. The legs are solved on `solver`
    (:func:`~spherikin.workspace.legs.solving_mechanism`: the output's reference fixed); the
    poses of :meth:`poses` are its poses, :func:`~spherikin.workspace.legs.to_frame` gives
    them in the mechanism's frame coordinates.
    """

    mech: Mechanism
    plan: LegPlan
    frame: OutputFrame
    torsion: float  # radians
    method: str = "auto"

    @property
    def solver(self) -> Mechanism:
        return solving_mechanism(self.mech)

    @classmethod
    def of(cls, mech: Mechanism, spec: WorkspaceSpec) -> Evaluator:
        return cls(mech, leg_plan(mech), output_frame(mech, spec.axis), math.radians(spec.torsion), spec.method)

    @property
    def closed_form(self) -> bool:
        """Whether every leg is solved in closed form (the curves and the free region need it)."""
        return not any(solved_numerically(leg, self.method) for leg in self.plan.legs)

    def targets(self, radial: FloatArray, azimuth: FloatArray) -> tuple[FloatArray | None, FloatArray | None]:
        """R (..., 3, 3) or p (..., 3) at chart coordinates (radians, broadcast)."""
        radial, azimuth = np.broadcast_arrays(np.asarray(radial, float), np.asarray(azimuth, float))
        if self.plan.kind == "point":
            return None, direction_point(self.frame, azimuth, radial)
        return tt_matrix(self.frame, azimuth, radial, np.full(radial.shape, self.torsion)), None

    def legs(self, rotation: FloatArray | None,
             point: FloatArray | None) -> tuple[FloatArray, list[Any], NDArray[np.bool_]]:
        """The base axes (..., J, 3), per leg (plus, minus, discriminant) (dyads), the
        residual (rigid) or the solutions (numeric: an object array (...) of lists of (axes,
        tree angles), in the order of :func:`~spherikin.workspace.numeric.solve_batch`),
        and whether the legs reach (..., bool; direct joints included; a numeric leg: with
        at least one solution)."""
        base = tip_axes(self.solver, self.plan, rotation, point)
        ok = np.ones(base.shape[:-2], dtype=bool)
        sols: list[Any] = []
        for leg in self.plan.legs:
            if solved_numerically(leg, self.method):
                shape = base.shape[:-2]
                flat_r = None if rotation is None else np.broadcast_to(rotation, (*shape, 3, 3)).reshape(-1, 3, 3)
                flat_p = None if point is None else np.broadcast_to(point, (*shape, 3)).reshape(-1, 3)
                found = solve_batch(self.solver, self.plan, leg, flat_r, flat_p, strict=False, angles=True)
                table = np.empty(len(found), dtype=object)
                for i, f in enumerate(found):
                    table[i] = f
                cells = table.reshape(shape)
                ok &= np.vectorize(len, otypes=[int])(cells) > 0 if cells.size else np.zeros(shape, dtype=bool)
                sols.append(cells)
            elif leg.kind == "dyad":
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
        """Poses (..., M, J, 3) of the modes; NaN where the legs do not reach (a numeric leg:
        the solution of each mode's label in its list, None or missing where it has none)."""
        out = np.repeat(base[..., None, :, :], len(modes), axis=-3)
        for k, branch in enumerate(modes):
            for leg, sol, label in zip(self.plan.legs, sols, branch):
                if solved_numerically(leg, self.method):
                    for idx in np.ndindex(sol.shape):
                        found = sol[idx]
                        entry = found[label - 1] if len(found) >= label else None
                        if entry is not None:
                            ax = entry[0]
                            take = np.all(np.isfinite(ax), axis=-1)
                            out[(*idx, k)][take] = ax[take]
                        else:
                            out[(*idx, k)] = np.nan
                elif leg.kind == "dyad":
                    out[..., k, leg.middle, :] = sol[0] if label == 1 else sol[1]
        out[~ok] = np.nan
        return out

    def alignments(self, base: FloatArray) -> FloatArray:
        """Per dyad leg a . t (..., L): +-1 where its tip axis meets its base axis (NaN for
        another leg). A dyad solved numerically has it too: it depends on the output only."""
        cols = [np.sum(base[..., leg.base, :] * base[..., leg.tip, :], axis=-1)
                if leg.kind == "dyad" else np.full(base.shape[:-2], np.nan) for leg in self.plan.legs]
        return np.stack(cols, axis=-1)

    def discriminants(self, base: FloatArray) -> FloatArray:
        """Per dyad leg its discriminant (..., L); NaN for another leg. It depends on the
        output only (the tip's distance from the base), so a dyad solved numerically has it
        too: its type I curves are those of the closed form."""
        cols = [dyad_solutions(leg, base)[2] if leg.kind == "dyad" else np.full(base.shape[:-2], np.nan)
                for leg in self.plan.legs]
        return np.stack(cols, axis=-1)

    def numeric_legs(self, spec: WorkspaceSpec) -> list[tuple[int, Leg, int]]:
        """The legs solved numerically: (index, leg, number of labels K), K that of every
        mode (:func:`numeric_counts`), also where the spec keeps one mode, so that the labels
        are carried the same way."""
        if not any(solved_numerically(leg, self.method) for leg in self.plan.legs):
            return []
        counts, _ = numeric_counts(self.solver, self.plan, self.frame, spec.radial, spec.azimuth, spec.torsion,
                                   self.method)
        return [(k, leg, max(1, counts[k], max(m[k] for m in spec.modes))) for k, leg in enumerate(self.plan.legs)
                if solved_numerically(leg, self.method)]

    def labeller(self, spec: WorkspaceSpec) -> Labeller | None:
        """The labels' carrier of the grid, started at its first output (None: no numeric leg)."""
        legs = self.numeric_legs(spec)
        if not legs:
            return None
        lab = Labeller(self.solver, self.plan, legs)
        end = (math.radians(spec.radial.degrees[0]), math.radians(spec.azimuth.degrees[0]))
        lab.start = lab.carry(*anchor_path(self.plan, self.frame, end, self.torsion))
        return lab

    def home_solutions(self, spec: WorkspaceSpec) -> dict[int, list[Any]]:
        """Per numeric leg its labelled solutions at home (tilt 0 at the torsion; a point's
        file direction), carried from the file's output."""
        legs = self.numeric_legs(spec)
        if not legs:
            return {}
        lab = Labeller(self.solver, self.plan, legs)
        return lab.carry(*anchor_path(self.plan, self.frame, (0.0, 0.0), self.torsion))


def variable_names(mech: Mechanism) -> list[str]:
    """The float variables of a workspace grid besides ``condition_number``."""
    return ["det_A", "det_B", *(f"measure_{m}" for m in measure_names(mech)), *(f"input_{n}" for n in mech.inputs)]


def _labelled(ev: Evaluator, labeller: Labeller | None, sols: list[Any]) -> list[Any]:
    if labeller is None:
        return sols
    sols = list(sols)
    for k, _leg, _count in labeller.legs:
        sols[k] = labeller.label(k, sols[k])
    return sols


def compute_rows(ev: Evaluator, spec: WorkspaceSpec, rows: slice,
                 labeller: Labeller | None = None) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    """The variables of rows of the grid (rows of the radial coordinate), and the data the
    curves are seeded from.

    Returns
    -------
    values : dict of str to ndarray, shape (r, n_azimuth, M)
        ``reachable``, ``type`` (int8, -1 unreachable), ``condition_number``, ``det_A``,
        ``det_B``, ``measure_<cond>``, ``input_<name>`` (degrees).
    seeds : dict of str to ndarray
        ``det_A`` (r, n_az, M), ``discriminant`` (r, n_az, L), ``reachable`` (r, n_az, M),
        ``alignment`` (r, n_az, L): a . t of each leg; with numeric legs ``numeric``: per
        leg index its labelled solutions (object (r, n_az), lists of K (axes, q) or None).

    `labeller` (:meth:`Evaluator.labeller`, fed the rows in order) labels the numeric legs;
    without it their solutions are numbered as ``spherikin ik`` numbers them at each output.
    """
    mech = ev.mech
    radial = np.radians(spec.radial.degrees[rows])
    azimuth = np.radians(spec.azimuth.degrees)
    rotation, point = ev.targets(radial[:, None], azimuth[None, :])
    base, sols, ok = ev.legs(rotation, point)
    sols = _labelled(ev, labeller, sols)
    poses = ev.poses(base, sols, ok, spec.modes)
    shape = poses.shape[:-2]
    flat = to_frame(mech, poses.reshape(-1, *poses.shape[-2:]))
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
    seeds: dict[str, Any] = {"det_A": values["det_A"], "discriminant": ev.discriminants(base),
                             "reachable": values["reachable"], "alignment": ev.alignments(base)}
    if labeller is not None:
        seeds["numeric"] = {k: sols[k] for k, _leg, _c in labeller.legs}
    return values, seeds


def seed_data(ev: Evaluator, spec: WorkspaceSpec, rows: slice, values: dict[str, NDArray[Any]],
              labeller: Labeller | None = None) -> dict[str, Any]:
    """The ``seeds`` of :func:`compute_rows` for rows already computed (`values` read back
    from the file: ``det_A``, ``reachable``); the legs' discriminants and alignments are
    computed again (no analysis), and numeric legs solved and labelled again (`labeller`)."""
    radial = np.radians(spec.radial.degrees[rows])
    azimuth = np.radians(spec.azimuth.degrees)
    rotation, point = ev.targets(radial[:, None], azimuth[None, :])
    if labeller is None:
        base = tip_axes(ev.solver, ev.plan, rotation, point)
        sols: list[Any] = []
    else:
        base, sols, _ok = ev.legs(rotation, point)
        sols = _labelled(ev, labeller, sols)
    out: dict[str, Any] = {"det_A": values["det_A"], "discriminant": ev.discriminants(base),
                           "reachable": np.asarray(values["reachable"], dtype=bool), "alignment": ev.alignments(base)}
    if labeller is not None:
        out["numeric"] = {k: sols[k] for k, _leg, _c in labeller.legs}
    return out
