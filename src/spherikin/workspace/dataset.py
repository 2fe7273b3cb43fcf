"""The workspace file: computed a block of rows at a time, streamed to NetCDF, summarised.

:func:`run_workspace` writes the grid of :mod:`spherikin.workspace.grid` through
:class:`spherikin.sweeps.stream.GridFile` (a part file beside the output, every variable
chunked by rows, written and flushed per block), collects the seeds of the curves and the
sums of the summary as it goes, then traces the curves (:mod:`spherikin.workspace.curves`)
and adds them, the working modes' labels and their summary. docs/json.md lists the
variables ("Workspace files").

Summary, per working mode:

* ``reachable_fraction``: the grid's samples where the mode's legs reach, over all samples;
* ``ill_conditioned_fraction``: the part of the mode's reachable region (area-weighted as
  the GCI) whose condition number exceeds the spec's ``condition_limit`` (default 10;
  infinite at a singular sample), so near a singularity;
* ``largest_free_tilt`` (a point output: ``largest_free_radius``): the largest r such that
  every output closer than r to home is reachable and on no singularity curve
  (:func:`~spherikin.workspace.curves.largest_free_radius`), degrees; where legs are solved
  numerically, the rays continue the mode's solutions
  (:func:`~spherikin.workspace.follow.numeric_free_radius`); with
  ``largest_free_tilt_lower_bound`` true where nothing bounds it within the grid (the
  value is then the grid's extent, and the true one is at least that);
* ``gci``, the global conditioning index of Gosselin and Angeles: the mean of 1/kappa over
  the reachable part of the grid, each sample weighted by the area it stands for on the
  sphere of the platform axis's directions (sin theta; for a point output cos el), 1/kappa
  = 0 at a singular sample; ``condition_min``: the smallest kappa.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import NOT_ASSEMBLED
from ..errors import InputError
from ..model import Mechanism
from ..sweeps.dataset import Layout, Variable
from ..sweeps.grid import Axis
from ..sweeps.stream import GridFile, OutLock, add_vector
from .curves import (
    Curve,
    Seed,
    SingularPoint,
    bounded_by,
    chart_points,
    edge_seeds,
    largest_free_radius,
    self_motion_candidates,
    self_motion_points,
    trace_all,
)
from .follow import numeric_free_radius
from .grid import (
    Evaluator,
    WorkspaceSpec,
    compute_rows,
    seed_data,
    solved_numerically,
    variable_names,
)
from .ik import branch_label
from .jacobian import has_leg_matrices

FloatArray = NDArray[np.float64]

#: Outputs (rows x azimuths) per block; the block's modes are analysed together.
BLOCK_OUTPUTS = 4096
#: The same where legs are solved numerically (slower: the progress moves per block).
NUMERIC_BLOCK_OUTPUTS = 256
#: Seconds between checkpoints: ``OUT`` replaced by a copy of the part file as it is
#: (:meth:`~spherikin.sweeps.stream.GridFile.checkpoint`), so that a killed run keeps them.
CHECKPOINT_SECONDS = 10.0

_COORDS = {
    "tilt": "tilt theta of the output link (tilt and torsion, Bonev-Gosselin)",
    "elevation": "elevation of the output point from its file position",
    "azimuth": "azimuth phi (of the tilt; of a point output: from its file position)",
    "mode": "working mode (its branch: mode_label)",
}


@dataclass(frozen=True)
class WorkspaceLayout(Layout):
    """A :class:`~spherikin.sweeps.dataset.Layout` whose coordinates are output coordinates."""

    def coordinate_attrs(self, name: str) -> dict[str, Any]:
        return {"units": "1" if name == "mode" else "deg", "long_name": _COORDS.get(name, name)}


def workspace_layout(mech: Mechanism, ev: Evaluator, spec: WorkspaceSpec) -> WorkspaceLayout:
    """The variables and attributes of a workspace file (before anything is computed)."""
    dims = (spec.radial.name, "azimuth", "mode")
    f8, nan = "float64", np.nan
    v = [
        Variable("reachable", dims, "bool", False, {"long_name": "every leg of the working mode reaches the output"}),
        Variable("type", dims, "int8", NOT_ASSEMBLED, {
            "long_name": "singularity type by the rank truth", "flag_values": [-1, 0, 1, 2, 3],
            "flag_meanings": "not_reachable none I II III"}),
        Variable("condition_number", dims, f8, nan, {
            "long_name": "2-norm condition number of J (omega_out = J thetadot_in); inf at a singularity"}),
        Variable("det_A", dims, f8, nan, {"long_name": "det A of A omega_out = B thetadot_in: 0 at type II"}),
        Variable("det_B", dims, f8, nan, {"long_name": "det B: 0 at type I (a leg folded or stretched)"}),
    ]
    for name in variable_names(mech)[2:]:
        if name.startswith("measure_"):
            v.append(Variable(name, dims, f8, nan, {"long_name": f"measure of {name[8:]} (0 where it holds)"}))
        else:
            v.append(Variable(name, dims, f8, nan, {"units": "deg",
                                                     "long_name": f"input {name[6:]}: offset from the file's pose"}))
    v.append(Variable("computed", dims, "bool", False, {"long_name": "sample computed (false: an interrupted run)"}))
    home = _home(ev, spec)
    attrs = {
        "title": f"spherikin workspace of {mech.name or 'a mechanism'}",
        "kind": "workspace",
        "output": ev.plan.kind,
        "mechanism": mech.name,
        "inputs": ",".join(mech.inputs),
        "tol": spec.tol,
        "torsion": spec.torsion,
        "frame": json.dumps([[float(c) for c in col] for col in ev.frame.basis.T]),
        "modes": json.dumps([list(m) for m in spec.modes]),
        "home_mode": home,
        "legs": json.dumps([{"number": leg.number, "links": list(leg.links), "kind": leg.kind,
                             "joints": [mech.joints[j].name for j in leg.joints], "inputs": list(leg.inputs)}
                            for leg in ev.plan.legs]),
        "spec": spec.as_json(mech),
        "complete": 0,
        "angle_convention": "degrees; inputs are offsets from the file's pose",
    }
    axes = (spec.radial, spec.azimuth, Axis("mode", 0.0, float(len(spec.modes) - 1), 1.0))
    return WorkspaceLayout(dims, spec.shape, axes, tuple(v), attrs)


def _home(ev: Evaluator, spec: WorkspaceSpec) -> int:
    return spec.modes.index(spec.home) if spec.home in spec.modes else -1


class WorkspaceFile(GridFile):
    """A :class:`GridFile` that ends with variables over the working modes and the curves."""

    def finish_workspace(self, groups: dict[str, dict[str, tuple[Any, dict[str, Any]]]], attrs: dict[str, Any]) -> None:
        """Add `groups` (dim -> name -> (values, attrs); a new dim is created, ``mode``
        exists), set `attrs`, close and rename over the file."""
        nc = self.nc
        for dim, group in groups.items():
            if dim not in nc.dimensions:
                n = len(next(iter(group.values()))[0]) if group else 0
                nc.createDimension(dim, n if n else None)
            for name, (values, extra) in group.items():
                add_vector(nc, name, dim, values, extra)
        nc.setncatts(attrs)
        self.close()


class _Sums:
    """The summary's sums per mode, accumulated block by block."""

    def __init__(self, n_modes: int, limit: float) -> None:
        self.limit = limit
        self.ill = np.zeros(n_modes)
        self.samples = 0
        self.reachable = np.zeros(n_modes, dtype=np.int64)
        self.weight = np.zeros(n_modes)
        self.inverse = np.zeros(n_modes)
        self.count_weight = np.zeros(n_modes)
        self.count_inverse = np.zeros(n_modes)
        self.kappa_min = np.full(n_modes, np.inf)

    def add(self, rows: slice, values: dict[str, NDArray[Any]], weights: FloatArray) -> None:
        reach = np.asarray(values["reachable"], dtype=bool)
        kappa = values["condition_number"]
        self.samples += reach.shape[0] * reach.shape[1]
        self.reachable += reach.sum(axis=(0, 1))
        inv = np.where(reach & np.isfinite(kappa) & (kappa > 0), 1.0 / np.where(kappa > 0, kappa, 1.0), 0.0)
        w = np.broadcast_to(weights[:, None, None], reach.shape) * reach
        with np.errstate(invalid="ignore"):
            self.ill += (w * ~(kappa <= self.limit)).sum(axis=(0, 1))
        self.weight += w.sum(axis=(0, 1))
        self.inverse += (w * inv).sum(axis=(0, 1))
        self.count_weight += reach.sum(axis=(0, 1))
        self.count_inverse += (inv * reach).sum(axis=(0, 1))
        with np.errstate(invalid="ignore"):
            k = np.where(reach, kappa, np.inf)
        self.kappa_min = np.minimum(self.kappa_min, k.min(axis=(0, 1)) if k.size else np.inf)

    def ill_fraction(self) -> FloatArray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.weight > 0, self.ill / self.weight, np.nan)

    def gci(self) -> FloatArray:
        with np.errstate(invalid="ignore", divide="ignore"):
            area = self.inverse / self.weight
            plain = self.count_inverse / self.count_weight
        return np.where(self.weight > 0, area, plain)


def run_workspace(mech: Mechanism, spec: WorkspaceSpec, out: str | os.PathLike[str] | None = None, *,
                  curves: bool = True, rows_per_block: int | None = None, resume: bool = False,
                  progress: Callable[[str, int, int], None] | None = None) -> Any:
    """Compute a workspace grid, write it to `out` (NetCDF) and return it as a Dataset.

    Parameters
    ----------
    out : path, optional
        The file; without it the grid is written to a temporary file and read back.
    curves : bool
        Trace the singularity curves (where every leg is solved in closed form).
    rows_per_block : int, optional
        Rows per block (default: about :data:`BLOCK_OUTPUTS` outputs,
        :data:`NUMERIC_BLOCK_OUTPUTS` where legs are solved numerically).
    resume : bool
        Continue the file `out` of an interrupted run of the same spec: its computed blocks
        are kept (read back for the summary and the curves' seeds), the others computed.
    progress : callable (stage, done, total), optional
        Stages ``"poses"`` (outputs) and ``"curves"`` (seed points).

    Returns
    -------
    xarray.Dataset
        In memory.

    Raises
    ------
    InputError
        `out` not a file in an existing directory; with `resume`, no such file.
    ResumeError
        With `resume`, a file made with another mechanism or other arguments.
    """
    if out is None:
        if resume:
            raise InputError("resume needs the file of the interrupted run", "resume")
        with tempfile.TemporaryDirectory() as tmp:
            return run_workspace(mech, spec, os.path.join(tmp, "workspace.nc"), curves=curves,
                                 rows_per_block=rows_per_block, progress=progress)
    path = os.fspath(out)
    if os.path.isdir(path) or not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InputError("expected a file in an existing directory", "out", value=path)
    with OutLock(path):
        return _run(mech, spec, path, curves, rows_per_block, resume, progress)


def _run(mech: Mechanism, spec: WorkspaceSpec, path: str, curves: bool, rows_per_block: int | None, resume: bool,
         progress: Callable[[str, int, int], None] | None) -> Any:
    """:func:`run_workspace` on the file `path`, under its lock."""
    ev = Evaluator.of(mech, spec)
    lay = workspace_layout(mech, ev, spec)
    n_rad, n_az, n_modes = spec.shape
    per_block = BLOCK_OUTPUTS if ev.closed_form else NUMERIC_BLOCK_OUTPUTS
    rows = max(1, rows_per_block or per_block // max(1, n_az))
    blocks = [slice(lo, min(n_rad, lo + rows)) for lo in range(0, n_rad, rows)]
    grid = WorkspaceFile.resume(path, lay, rows) if resume else WorkspaceFile.create(path, lay, rows)
    assert isinstance(grid, WorkspaceFile)
    from ..sweeps.dataset import open_dataset

    if getattr(grid, "complete", False):  # a whole run made the file: nothing to do
        grid.discard()
        return open_dataset(path)
    radial = np.radians(spec.radial.degrees)
    weights = np.abs(np.sin(radial)) if ev.plan.kind == "orientation" else np.cos(radial)
    sums = _Sums(n_modes, spec.condition_limit)
    seeds: list[Seed] = []
    candidates: list[Any] = []
    trace = curves
    labeller = ev.labeller(spec)
    try:
        done = grid.computed_rows(blocks)
        previous = None
        for k, block in enumerate(blocks):
            if done[k]:
                values = grid.read(["reachable", "type", "condition_number", "det_A"], block)
                data = seed_data(ev, spec, block, values, labeller) if trace or labeller is not None else None
            else:
                values, data = compute_rows(ev, spec, block, labeller)
                grid.write(block, values)
                if k < len(blocks) - 1 and grid.due(CHECKPOINT_SECONDS):
                    grid.checkpoint()
            sums.add(block, values, weights[block])
            if trace:
                assert data is not None
                seeds += edge_seeds(spec, block, data, previous)
                candidates += self_motion_candidates(spec, block, data)
            previous = data
            if progress is not None:
                progress("poses", min(n_rad, block.stop) * n_az, n_rad * n_az)
        traced = trace_all(ev, spec, seeds, None if progress is None else (lambda d, t: progress("curves", d, t))) \
            if trace else []
        points = self_motion_points(ev, spec, candidates, spec.tol) if trace else []
        cap = spec.radial.stop if ev.plan.kind == "orientation" else 180.0
        if ev.closed_form:
            free = [math.degrees(r) for r in largest_free_radius(ev, spec, traced, points)]
        else:
            rays = numeric_free_radius(ev, spec, ev.home_solutions(spec))
            free = [math.degrees(r) for r in bounded_by(ev, spec, rays, traced, points)]
    except BaseException:
        grid.close(complete=False)
        raise
    bound = [f >= cap - 1e-9 for f in free]
    groups = {"mode": _mode_vars(ev, spec, sums, free, bound), "curve_point": _curve_vars(ev, spec, traced),
              "singular_point": _point_vars(spec, points)}
    grid.finish_workspace(groups, {"complete": 1, "curve_method": "continuation" if trace else "none",
                                   "curves_traced": json.dumps(curves_traced(ev, trace)), "free_method": "rays",
                                   "condition_limit": spec.condition_limit, "method": spec.method})
    return open_dataset(path)


def curves_traced(ev: Evaluator, trace: bool) -> dict[str, Any]:
    """Which curves are traced (the attribute ``curves_traced``): ``II`` how det A is
    followed (``"closed_form"``, ``"continuation"`` of the numeric legs' solutions, or
    ``"none"``: not traced, or A not defined), ``I`` per leg number how its type I curve
    is followed (``"discriminant"`` of a dyad, solved in closed form or not; ``"none"``
    for another leg: see docs/workspace.md)."""
    matrices = has_leg_matrices(ev.mech, ev.plan)
    kind_ii = "none" if not (trace and matrices) else "closed_form" if ev.closed_form else "continuation"
    return {"II": kind_ii,
            "I": {str(leg.number): "discriminant" if trace and leg.kind == "dyad" else "none" for leg in ev.plan.legs}}


def _mode_vars(ev: Evaluator, spec: WorkspaceSpec, sums: _Sums, free: list[float],
               bound: list[bool]) -> dict[str, Any]:
    kinds = ["numeric" if solved_numerically(leg, spec.method) else leg.kind for leg in ev.plan.legs]
    total = max(1, sums.samples)
    free_name = "largest_free_tilt" if ev.plan.kind == "orientation" else "largest_free_radius"
    out: dict[str, Any] = {
        "mode_label": (np.array([branch_label(m, kinds) for m in spec.modes], dtype=object), {
            "long_name": "the working mode's branch, one sign per leg"}),
        "reachable_fraction": (sums.reachable / total, {"long_name": "samples reachable in the mode / samples"}),
        "ill_conditioned_fraction": (sums.ill_fraction(), {
            "long_name": f"area of the mode's reachable region with condition number above {spec.condition_limit:g} "
                         "/ its reachable area"}),
        free_name: (np.asarray(free, dtype=float), {
            "units": "deg", "long_name": "largest radius about home with every output reachable and non-singular"}),
        f"{free_name}_lower_bound": (np.asarray(bound, dtype=np.int8), {
            "long_name": f"1: nothing bounds {free_name} within the grid, so it is the grid's extent, a lower bound"}),
        "gci": (sums.gci(), {"long_name": "global conditioning index: mean of 1/kappa over the reachable workspace, "
                                          "area-weighted (Gosselin-Angeles)"}),
        "condition_min": (np.where(np.isfinite(sums.kappa_min), sums.kappa_min, np.nan), {
            "long_name": "smallest condition number in the mode"}),
    }
    for k, leg in enumerate(ev.plan.legs):
        out[f"branch_leg{leg.number}"] = (np.array([m[k] for m in spec.modes], dtype=np.int32), {
            "long_name": f"the branch of leg {leg.number} ({', '.join(leg.links)})"})
    return out


def _curve_vars(ev: Evaluator, spec: WorkspaceSpec, curves: list[Curve]) -> dict[str, Any]:
    ids, kinds, modes, legs, pts = [], [], [], [], []
    for k, c in enumerate(curves):
        chart = chart_points(ev, spec, c)
        ids += [k] * len(chart)
        kinds += [c.kind] * len(chart)
        modes += [c.mode] * len(chart)
        legs += [c.leg] * len(chart)
        pts.append(chart)
    allp = np.degrees(np.concatenate(pts)) if pts else np.zeros((0, 2))
    return {
        "curve_id": (np.array(ids, dtype=np.int32), {"long_name": "the curve a point belongs to"}),
        "curve_type": (np.array(kinds, dtype=object), {"long_name": "I (a leg folded or stretched) or II"}),
        "curve_mode": (np.array(modes, dtype=np.int32), {"long_name": "index of its working mode (-1: every mode)"}),
        "curve_leg": (np.array(legs, dtype=np.int32), {"long_name": "type I: the leg that folds (0: none)"}),
        f"curve_{spec.radial.name}": (allp[:, 0], {"units": "deg"}),
        "curve_azimuth": (allp[:, 1], {"units": "deg"}),
    }


def _point_vars(spec: WorkspaceSpec, points: list[SingularPoint]) -> dict[str, Any]:
    chart = np.degrees(np.array([p.chart for p in points])) if points else np.zeros((0, 2))
    return {
        "point_type": (np.array([p.type for p in points], dtype=object), {
            "long_name": "singularity type by the rank truth at a pose of the self-motion"}),
        "point_leg": (np.array([p.leg for p in points], dtype=np.int32), {
            "long_name": "the leg whose tip axis meets its base axis"}),
        "point_sign": (np.array([p.sign for p in points], dtype=np.int32), {
            "long_name": "+1: the tip axis meets the base axis, -1: antipodal"}),
        f"point_{spec.radial.name}": (chart[:, 0], {"units": "deg"}),
        "point_azimuth": (chart[:, 1], {"units": "deg"}),
    }


def summarize_workspace(ds: Any) -> dict[str, Any]:
    """The summary of a workspace Dataset: per working mode its fractions, free radius, GCI
    and curves; counts of samples.

    Returns
    -------
    dict
        ``output``, ``torsion`` (an output link), ``samples`` (outputs of the grid),
        ``computed``, ``complete``, ``condition_limit``, ``modes`` (list: ``label``,
        ``branch``, ``home``, ``reachable_fraction``, ``ill_conditioned_fraction``,
        ``largest_free_tilt`` or ``largest_free_radius`` (degrees) and
        ``largest_free_tilt_lower_bound`` (or ``largest_free_radius_lower_bound``),
        ``gci``, ``condition_min``, ``curves`` {I, II}),
        ``singular_points`` (list: ``leg``, ``sign``, the coordinates, ``type``).
    """
    kind = str(ds.attrs.get("output", "orientation"))
    radial = "tilt" if kind == "orientation" else "elevation"
    free_name = "largest_free_tilt" if kind == "orientation" else "largest_free_radius"
    branches = json.loads(ds.attrs["modes"])
    home = int(ds.attrs.get("home_mode", -1))
    ids = np.asarray(ds["curve_id"].values) if "curve_id" in ds else np.zeros(0, dtype=int)
    types = np.asarray(ds["curve_type"].values) if "curve_type" in ds else np.zeros(0)
    cmodes = np.asarray(ds["curve_mode"].values) if "curve_mode" in ds else np.zeros(0, dtype=int)
    out: dict[str, Any] = {
        "output": kind,
        "samples": int(ds.sizes[radial] * ds.sizes["azimuth"]),
        "computed": int(np.asarray(ds["computed"].values).all(axis=-1).sum()),
        "complete": bool(int(ds.attrs.get("complete", 0))),
        "condition_limit": float(ds.attrs.get("condition_limit", json.loads(ds.attrs["spec"]).get("condition_limit",
                                                                                                  10.0))),
    }
    if kind == "orientation":
        out["torsion"] = float(ds.attrs.get("torsion", 0.0))

    def num(name: str, k: int) -> float | None:
        if name not in ds:
            return None
        x = float(ds[name].values[k])
        return x if math.isfinite(x) else None

    modes = []
    for k, branch in enumerate(branches):
        counts = {t: 0 for t in ("I", "II")}
        for cid in np.unique(ids):
            sel = ids == cid
            if int(cmodes[sel][0]) in (k, -1):
                counts[str(types[sel][0])] = counts.get(str(types[sel][0]), 0) + 1
        modes.append({
            "label": str(ds["mode_label"].values[k]) if "mode_label" in ds else str(k),
            "branch": branch,
            "home": k == home,
            "reachable_fraction": num("reachable_fraction", k),
            "ill_conditioned_fraction": num("ill_conditioned_fraction", k),
            free_name: num(free_name, k),
            f"{free_name}_lower_bound": bool(int(ds[f"{free_name}_lower_bound"].values[k]))
            if f"{free_name}_lower_bound" in ds else None,
            "gci": num("gci", k),
            "condition_min": num("condition_min", k),
            "curves": counts,
        })
    out["modes"] = modes
    n_points = ds.sizes.get("singular_point", 0)
    out["singular_points"] = [
        {"leg": int(ds["point_leg"].values[k]), "sign": int(ds["point_sign"].values[k]),
         radial: float(ds[f"point_{radial}"].values[k]), "azimuth": float(ds["point_azimuth"].values[k]),
         "type": str(ds["point_type"].values[k])} for k in range(n_points)]
    return out
