"""The Dataset of a sweep or a map: its layout, its results, NetCDF in and out, a summary.

The layout is described in :mod:`spherikin.sweeps`. :func:`write_dataset` and
:func:`open_dataset` also serve the design sweeps (:mod:`spherikin.designs`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import NOT_ASSEMBLED, measure_names
from ..errors import InputError
from ..kinematics.angles import angle_plan, pose_angles, wrap
from ..kinematics.singularity import TYPE_NAMES
from ..model import Mechanism
from .grid import SweepSpec
from .locate import LOCATE_XTOL, SingularPose
from .poser import Poser

FloatArray = NDArray[np.float64]


def empty_dataset(mech: Mechanism, spec: SweepSpec, poser: Poser) -> Any:
    """A Dataset with the layout of a sweep or map and nothing computed yet.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    poser : Poser
        The branch (attributes ``branch``, ``branch_method``).

    Returns
    -------
    xarray.Dataset
        The layout of :mod:`spherikin.sweeps`, ``computed`` false everywhere, attribute
        ``complete`` 0.
    """
    import xarray as xr

    dims = tuple(a.name for a in spec.axes)
    coords = {a.name: (a.name, a.degrees, {"units": "deg", "long_name": f"input {a.name} (offset from the file's pose)"})
              for a in spec.axes}
    shape = tuple(len(a.degrees) for a in spec.axes)
    data: dict[str, Any] = {
        "ratio": (dims, np.full(shape, np.nan), {"long_name": "output rate / input rate (NaN where undefined)"}),
        "type": (dims, np.full(shape, NOT_ASSEMBLED, np.int8),
                 {"long_name": "singularity type", "flag_values": [-1, 0, 1, 2, 3],
                  "flag_meanings": "not_assembled none I II III"}),
        "paper_type": (dims, np.full(shape, NOT_ASSEMBLED, np.int8),
                       {"long_name": "type from the paper's pole conditions (-1: not assembled or not applicable)"}),
        "assembled": (dims, np.zeros(shape, bool)),
        "branch": (dims, np.full(shape, -1, np.int32), {"long_name": "assembly branch (-1: not assembled)"}),
        "computed": (dims, np.zeros(shape, bool), {"long_name": "sample computed (false: an interrupted run)"}),
    }
    if len(mech.inputs) > 1 and mech.output.point is None:
        for n in mech.inputs:
            data[f"ratio_{n}"] = (dims, np.full(shape, np.nan), {"long_name": f"ratio of the sub-mechanism driven by {n}"})
    for m in measure_names(mech):
        data[f"measure_{m}"] = (dims, np.full(shape, np.nan), {"long_name": f"measure of condition {m} (0 where it holds)"})
    data.update(angle_vars(mech, dims, shape))
    for k, (link, p) in enumerate(spec.points, start=1):
        data[f"point_{k}"] = ((*dims, "xyz"), np.full((*shape, 3), np.nan),
                              {"long_name": f"path of a point fixed to link {link} (unit vector, frame coordinates)",
                               "link": link, "at_file": list(p)})
    ds = xr.Dataset(data, coords=coords)
    if spec.points:
        ds = ds.assign_coords(xyz=("xyz", ["x", "y", "z"]))
    ds = ds.assign(singular_vars(mech, []))
    ds = ds.assign(curve_vars(spec, []))
    ds.attrs.update({
        "title": f"spherikin {'map' if len(dims) == 2 else 'sweep'} of {mech.name or 'a mechanism'}",
        "kind": "map" if len(dims) == 2 else "sweep",
        "mechanism": mech.name,
        "inputs": ",".join(mech.inputs),
        "swept": ",".join(dims),
        "held": json.dumps({k: float(v) for k, v in spec.held.items()}),
        "tol": spec.tol,
        "branch": poser.branch,
        "branch_method": poser.describe(),
        "spec": spec.as_json(mech),
        "complete": 0,
        "input_convention": "offsets from the file's pose, degrees",
    })
    return ds


def angle_vars(mech: Mechanism, dims: tuple[str, ...], shape: tuple[int, ...]) -> dict[str, Any]:
    """The joint-angle variables of the layout, NaN-filled: ``angle_<joint>`` (absolute,
    degrees, attribute ``at_file``: its value at the file's pose), ``output_angle`` (ψ,
    1-dof with a joint between output and reference) and ``transmission_<joint>``."""
    plan = angle_plan(mech)
    out: dict[str, Any] = {}
    for j, joint in enumerate(mech.joints):
        a0 = float(np.degrees(plan.at_file[j]))
        out[f"angle_{joint.name}"] = (dims, np.full(shape, np.nan), {
            "units": "deg", "long_name": f"absolute angle of joint {joint.name} (between its arcs)",
            "at_file": a0 if math.isfinite(a0) else np.nan})
    if plan.output_joint >= 0 and len(mech.inputs) == 1:
        out["output_angle"] = (dims, np.full(shape, np.nan), {
            "units": "deg", "long_name": f"output angle psi ({mech.output.link} relative to {mech.output.reference})"})
    for j in plan.transmission:
        name = mech.joints[j].name
        out[f"transmission_{name}"] = (dims, np.full(shape, np.nan), {
            "units": "deg", "long_name": f"transmission angle at {name} (0 or 180: dead centre)"})
    return out


def angle_values(mech: Mechanism, axes: FloatArray) -> dict[str, FloatArray]:
    """The values of :func:`angle_vars` (degrees) at poses (..., J, 3)."""
    a = pose_angles(mech, axes)
    out = {f"angle_{name}": np.degrees(a.absolute[..., j]) for j, name in enumerate(a.joints)}
    if a.output_angle is not None and len(mech.inputs) == 1:
        out["output_angle"] = np.degrees(a.output_angle)
    out.update({f"transmission_{name}": np.degrees(v) for name, v in a.transmission.items()})
    return out


def singular_vars(mech: Mechanism, found: Sequence[SingularPose]) -> dict[str, Any]:
    """The variables of dim ``singular``: the located poses (degrees), types, conditions."""
    out: dict[str, Any] = {}
    for i, n in enumerate(mech.inputs):
        out[f"singular_{n}"] = ("singular", np.array([math.degrees(s.values[i]) for s in found], dtype=float),
                                {"units": "deg"})
    out["singular_type"] = ("singular", np.array([s.type for s in found], dtype=object).astype(str))
    out["singular_conditions"] = ("singular", np.array([s.conditions for s in found], dtype=object).astype(str))
    return out


def curve_vars(spec: SweepSpec, curves: Sequence[tuple[str, FloatArray]]) -> dict[str, Any]:
    """The variables of dim ``curve_point``: the traced curves (radians in, degrees out)."""
    ids, types, pts = [], [], []
    for k, (kind, points) in enumerate(curves):
        ids.extend([k] * len(points))
        types.extend([kind] * len(points))
        pts.append(points)
    allp = np.concatenate(pts, axis=0) if pts else np.zeros((0, len(spec.axes)))
    out: dict[str, Any] = {"curve_id": ("curve_point", np.array(ids, dtype=np.int32))}
    for i, a in enumerate(spec.axes):
        out[f"curve_{a.name}"] = ("curve_point", np.degrees(allp[:, i]) if len(allp) else np.zeros(0), {"units": "deg"})
    out["curve_type"] = ("curve_point", np.array(types, dtype=object).astype(str))
    return out


def with_results(mech: Mechanism, spec: SweepSpec, ds: Any, found: Sequence[SingularPose],
                 traced: Sequence[tuple[str, FloatArray]], closed: bool) -> Any:
    """The Dataset with the located poses and the traced curves, marked complete.

    Parameters
    ----------
    found : sequence of SingularPose
        The located singular poses (a sweep).
    traced : sequence of (str, ndarray of shape (m, 2))
        The traced curves (a map), radians.
    closed : bool
        Whether the poses came from the closed form (attribute ``curve_method``).

    Returns
    -------
    xarray.Dataset
        A new Dataset (`ds` is left as it was).
    """
    old = [v for v in ds.data_vars if str(v).startswith(("singular_", "curve_"))]
    ds = ds.drop_vars(old).assign(singular_vars(mech, found)).assign(curve_vars(spec, traced))
    ds.attrs["complete"] = 1
    ds.attrs["curve_method"] = "continuation" if closed else "grid edges"
    ds.attrs["locate_xtol_rad"] = LOCATE_XTOL
    return ds


def write_dataset(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write a Dataset to NetCDF atomically, so that the file on disk is always complete.

    Parameters
    ----------
    ds : xarray.Dataset
    path : path
        Written through a temporary file beside it, then renamed over it.
    """
    path = os.fspath(path)
    tmp = f"{path}.part-{os.getpid()}"
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def open_dataset(path: str | os.PathLike[str]) -> Any:
    """Read a sweep, map or design file fully into memory (the file is closed).

    Parameters
    ----------
    path : path

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        Where the file cannot be read as NetCDF.
    """
    import xarray as xr

    try:
        with xr.open_dataset(os.fspath(path), engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"{os.fspath(path)}: not a readable NetCDF file ({exc})") from None


def summarize(ds: Any) -> dict[str, Any]:
    """Counts and extremes of a sweep or map Dataset, for the summary table.

    Returns
    -------
    dict
        ``samples``, ``computed``, ``assembled``, per type name the number of samples,
        ``ratio_min``/``ratio_max``, per measure its minimum, ``output_angle_min``/``_max``
        and ``transmission_<joint>_min``/``_max`` (degrees) where present, ``singular``
        (list of dicts of the located poses: the inputs' offsets, ``absolute`` (the inputs'
        absolute angles), ``type``, ``conditions``), ``curves`` (number per type),
        ``complete``.
    """
    t = ds["type"].values
    comp = ds["computed"].values
    out: dict[str, Any] = {
        "samples": int(t.size),
        "computed": int(comp.sum()),
        "assembled": int(ds["assembled"].values.sum()),
        "complete": bool(int(ds.attrs.get("complete", 0))),
    }
    for code, name in enumerate(TYPE_NAMES):
        out[f"type_{name}"] = int(np.sum(t == code))
    r = ds["ratio"].values
    out["ratio_min"] = float(np.nanmin(r)) if np.isfinite(r).any() else None
    out["ratio_max"] = float(np.nanmax(r)) if np.isfinite(r).any() else None
    for v in ds.data_vars:
        if str(v).startswith("measure_"):
            m = ds[v].values
            out[str(v)] = float(np.nanmin(m)) if np.isfinite(m).any() else None
    if "output_angle" in ds:
        psi = ds["output_angle"].values
        out["output_angle_min"] = float(np.nanmin(psi)) if np.isfinite(psi).any() else None
        out["output_angle_max"] = float(np.nanmax(psi)) if np.isfinite(psi).any() else None
    for v in ds.data_vars:
        if str(v).startswith("transmission_"):
            mu = ds[v].values
            out[f"{v}_min"] = float(np.nanmin(mu)) if np.isfinite(mu).any() else None
            out[f"{v}_max"] = float(np.nanmax(mu)) if np.isfinite(mu).any() else None
    inputs = str(ds.attrs.get("inputs", "")).split(",")
    at_file = {n: float(ds[f"angle_{n}"].attrs.get("at_file", np.nan)) for n in inputs if f"angle_{n}" in ds}
    sing = []
    n_sing = ds.sizes.get("singular", 0)
    for k in range(n_sing):
        offsets = {n: float(ds[f"singular_{n}"].values[k]) for n in inputs if f"singular_{n}" in ds}
        absolute = {n: float(np.degrees(wrap(np.radians(v + at_file[n])))) for n, v in offsets.items()
                    if math.isfinite(at_file.get(n, np.nan))}
        sing.append({
            **offsets,
            "absolute": absolute,
            "type": str(ds["singular_type"].values[k]),
            "conditions": str(ds["singular_conditions"].values[k]),
        })
    out["singular"] = sing
    ids = ds["curve_id"].values if "curve_id" in ds else np.zeros(0)
    kinds = ds["curve_type"].values if "curve_type" in ds else np.zeros(0)
    curves: dict[str, int] = {}
    for cid in np.unique(ids):
        kind = str(kinds[ids == cid][0])
        curves[kind] = curves.get(kind, 0) + 1
    out["curves"] = curves
    return out


__all__ = ["angle_values", "angle_vars", "curve_vars", "empty_dataset", "open_dataset", "singular_vars", "summarize", "with_results",
           "write_dataset"]
