"""The Dataset of a sweep or a map: its layout, its results, NetCDF in and out, a summary.

The layout is described in :mod:`spherikin.sweeps`. :func:`write_dataset` and
:func:`open_dataset` also serve the design sweeps (:mod:`spherikin.designs`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import NOT_ASSEMBLED, measure_names
from ..backends.angles import angles_compiled
from ..backends.jit import HAVE_NUMBA
from ..errors import InputError
from ..interrupts import deferred_interrupts
from ..kinematics.angles import angle_plan, point_paths, pose_angles, wrap
from ..kinematics.singularity import TYPE_NAMES
from ..kinematics.velocity import is_square
from ..model import Mechanism
from .grid import SweepSpec
from .locate import SingularPose
from .poser import Poser

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Variable:
    """One variable of the layout: its dims, dtype, fill (the value of a sample not yet
    computed) and attributes."""

    name: str
    dims: tuple[str, ...]
    dtype: str
    fill: Any
    attrs: dict[str, Any]


@dataclass(frozen=True)
class Layout:
    """The variables and attributes of a sweep or map, before any sample is computed.

    Attributes
    ----------
    dims : tuple of str
        The swept inputs.
    shape : tuple of int
        Their numbers of samples.
    axes : tuple of Axis
        The swept inputs' samples (the coordinates).
    variables : tuple of Variable
        Over the swept inputs (and ``xyz`` for the traced points).
    attrs : dict
        The Dataset's attributes.
    """

    dims: tuple[str, ...]
    shape: tuple[int, ...]
    axes: tuple[Any, ...]
    variables: tuple[Variable, ...]
    attrs: dict[str, Any]

    def coordinate_attrs(self, name: str) -> dict[str, Any]:
        """The attributes of a swept input's coordinate."""
        return {"units": "deg", "long_name": f"input {name} (offset from the file's pose)"}


def layout(mech: Mechanism, spec: SweepSpec, poser: Poser) -> Layout:
    """The layout of the Dataset of a sweep or map (see :mod:`spherikin.sweeps`).

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    poser : Poser
        The branch (attributes ``branch``, ``branch_method``).

    Returns
    -------
    Layout
    """
    dims = tuple(a.name for a in spec.axes)
    shape = spec.shape
    f8, nan = "float64", np.nan
    v: list[Variable] = [
        Variable("ratio", dims, f8, nan, {"long_name": "output rate / input rate (NaN where undefined)"}),
        Variable("type", dims, "int8", NOT_ASSEMBLED, {
            "long_name": "singularity type", "flag_values": [-1, 0, 1, 2, 3],
            "flag_meanings": "not_assembled none I II III"}),
        Variable("paper_type", dims, "int8", NOT_ASSEMBLED, {
            "long_name": "type from the paper's pole conditions (-1: not assembled or not applicable)"}),
        Variable("assembled", dims, "bool", False, {}),
        Variable("branch", dims, "int32", -1, {"long_name": "assembly branch (-1: not assembled)"}),
        Variable("computed", dims, "bool", False, {"long_name": "sample computed (false: an interrupted run)"}),
    ]
    if len(mech.inputs) > 1 and mech.output.point is None:
        v += [Variable(f"ratio_{n}", dims, f8, nan, {"long_name": f"ratio of the sub-mechanism driven by {n}"})
              for n in mech.inputs]
    v += [Variable(f"measure_{m}", dims, f8, nan, {"long_name": f"measure of condition {m} (0 where it holds)"})
          for m in measure_names(mech)]
    v += [Variable(name, dims, f8, nan, attrs) for name, (_, _, attrs) in angle_vars(mech, dims, (0,) * len(dims)).items()]
    if is_square(mech):
        v.append(Variable("signed_II", dims, f8, nan, {"long_name": "det([C; E]): changes sign across type II"}))
        v.append(Variable("signed_I", dims, f8, nan, {
            "long_name": "det(W^T W) of the output velocities W: zero at type I"}))
        for d in dims:
            v.append(Variable(f"signed_I_step_{d}", dims, f8, nan, {
                "long_name": f"det(W_prev^T W) with the previous sample along {d}: negative where type I lies between"}))
    for k, (link, p) in enumerate(spec.points, start=1):
        v.append(Variable(f"point_{k}", (*dims, "xyz"), f8, nan, {
            "long_name": f"path of a point fixed to link {link} (unit vector, frame coordinates)",
            "link": link, "at_file": list(p)}))
    attrs = {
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
    }
    return Layout(dims, shape, tuple(spec.axes), tuple(v), attrs)


def empty_dataset(mech: Mechanism, spec: SweepSpec, poser: Poser) -> Any:
    """A Dataset in memory with the layout of a sweep or map and nothing computed yet.

    Returns
    -------
    xarray.Dataset
        The layout of :mod:`spherikin.sweeps`, ``computed`` false everywhere, attribute
        ``complete`` 0.
    """
    import xarray as xr

    lay = layout(mech, spec, poser)
    coords: dict[str, Any] = {a.name: (a.name, a.degrees, lay.coordinate_attrs(a.name)) for a in spec.axes}
    data: dict[str, Any] = {}
    for var in lay.variables:
        shape = tuple(3 if d == "xyz" else lay.shape[lay.dims.index(d)] for d in var.dims)
        data[var.name] = (var.dims, np.full(shape, var.fill, dtype=var.dtype), var.attrs)
    ds = xr.Dataset(data, coords=coords)
    if spec.points:
        ds = ds.assign_coords(xyz=("xyz", ["x", "y", "z"]))
    ds = ds.assign(singular_vars(mech, []))
    ds = ds.assign(curve_vars(spec, []))
    ds.attrs.update(lay.attrs)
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


def angle_values(mech: Mechanism, axes: FloatArray,
                 points: Sequence[tuple[str, Any]] = ()) -> dict[str, FloatArray]:
    """The values of :func:`angle_vars` (degrees) at poses (..., J, 3), and ``point_<k>``
    (..., 3) of the points fixed to links `points` (``(link, point)``, numbered from 1).

    Computed by the compiled kernel (:func:`spherikin.backends.angles.angles_compiled`,
    one pass over the poses) where numba is installed, else by the reference
    (:func:`~spherikin.kinematics.angles.pose_angles`,
    :func:`~spherikin.kinematics.angles.point_paths`); each variable is a contiguous array.
    """
    names = [f"angle_{j.name}" for j in mech.joints]
    trans = [f"transmission_{mech.joints[j].name}" for j in angle_plan(mech).transmission]
    one = len(mech.inputs) == 1
    if HAVE_NUMBA:
        k = angles_compiled(mech, axes, points, degrees=True, output_angle=one)
        out = dict(zip(names, k.absolute))
        if k.output_angle is not None:
            out["output_angle"] = k.output_angle
        out.update(zip(trans, k.transmission))
        out.update({f"point_{i}": p for i, p in enumerate(k.points, start=1)})
        return out
    a = pose_angles(mech, axes)
    out = {name: np.degrees(a.absolute[..., j]) for j, name in enumerate(names)}
    if a.output_angle is not None and one:
        out["output_angle"] = np.degrees(a.output_angle)
    out.update({name: np.degrees(v) for name, v in zip(trans, a.transmission.values())})
    for i, (link, p) in enumerate(points, start=1):
        out[f"point_{i}"] = point_paths(mech, axes, link, np.asarray(p))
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


class WriteError(InputError):
    """The file could not be written (a full disk, an I/O error); its argument is
    ``"out"``."""


def write_error(path: str, exc: BaseException) -> WriteError:
    """The WriteError of `exc` (an OSError or netCDF's RuntimeError) writing `path`.

    netCDF says only "HDF error" where the disk is full: the free space of the file's
    directory is looked at then, to say so.
    """
    reason = os.strerror(exc.errno) if isinstance(exc, OSError) and exc.errno else str(exc)
    if not isinstance(exc, OSError) or not exc.errno:
        try:
            st = os.statvfs(os.path.dirname(os.path.abspath(path)))
            if st.f_bavail * st.f_frsize < (1 << 20):
                reason = f"{os.strerror(28)} ({reason})"  # ENOSPC
        except OSError:
            pass
    return WriteError(f"cannot write {path!r}: {reason}", "out", value=path)


def write_dataset(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write a Dataset to NetCDF atomically, so that the file on disk is always complete.

    Parameters
    ----------
    ds : xarray.Dataset
    path : path
        Written through a temporary file beside it, then renamed over it. Interrupts
        are held back meanwhile (:func:`spherikin.interrupts.deferred_interrupts`).

    Raises
    ------
    InputError
        (argument ``"out"``) where the file cannot be written (a full disk, say).
    """
    path = os.fspath(path)
    tmp = f"{path}.part-{os.getpid()}"
    with deferred_interrupts():
        try:
            ds.to_netcdf(tmp, engine="netcdf4")
            os.replace(tmp, path)
        except (OSError, RuntimeError) as exc:
            raise write_error(path, exc) from None
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)


def open_dataset(path: str | os.PathLike[str], lazy: bool = False) -> Any:
    """Read a sweep, map or design file.

    Parameters
    ----------
    path : path
    lazy : bool
        Open it lazily: variables are dask arrays in the file's own chunks, read as they
        are used (a file larger than memory can be summarised and sliced); otherwise
        read fully into memory and close the file.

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
        if lazy:
            return xr.open_dataset(os.fspath(path), engine="netcdf4", chunks={})
        with xr.open_dataset(os.fspath(path), engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"{os.fspath(path)}: not a readable NetCDF file ({exc})") from None


def summarize(ds: Any, stored: bool = True) -> dict[str, Any]:
    """Counts and extremes of a sweep or map Dataset, for the summary table.

    Parameters
    ----------
    ds : xarray.Dataset
    stored : bool
        Take the counts and extremes from the attribute ``summary`` that a run writes
        (taken from each chunk as it was computed) where the file has it; otherwise, or
        with False, compute them from the variables (one pass over the file).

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
    if stored and "summary" in ds.attrs:
        counts = json.loads(str(ds.attrs["summary"]))
    else:
        counts = _counted(ds)
    inputs = [n for n in str(ds.attrs.get("inputs", "")).split(",") if n]
    at_file = {n: float(ds[f"angle_{n}"].attrs.get("at_file", np.nan)) for n in inputs if f"angle_{n}" in ds}
    singular = {str(v): np.asarray(ds[v].values) for v in ds.data_vars if ds[v].dims == ("singular",)}
    ids = np.asarray(ds["curve_id"].values) if "curve_id" in ds else np.zeros(0, dtype=np.int32)
    kinds = np.asarray(ds["curve_type"].values) if "curve_type" in ds else np.zeros(0, dtype=str)
    return summary_dict(counts, ds.attrs, at_file, singular, ids, kinds)


def _counted(ds: Any) -> dict[str, Any]:
    """The counts and extremes of a Dataset's variables (see
    :meth:`spherikin.sweeps.digest.Tally.as_dict`), every reduction in one pass over the
    file (dask) or the arrays (in memory)."""
    exprs: dict[str, Any] = {
        "samples": ds["type"].size,
        "computed": ds["computed"].sum(),
        "assembled": ds["assembled"].sum(),
    }
    for code, name in enumerate(TYPE_NAMES):
        exprs[f"type_{name}"] = (ds["type"] == code).sum()
    extremes = [str(v) for v in ds.data_vars if ds[v].dims == ds["type"].dims and (
        str(v) == "ratio" or str(v) == "output_angle" or str(v).startswith(("measure_", "transmission_")))]
    for v in extremes:
        exprs[f"{v}__min"] = ds[v].min(skipna=True)
        exprs[f"{v}__max"] = ds[v].max(skipna=True)
    values = _compute(exprs)

    def finite_or_none(x: Any) -> float | None:
        x = float(x)
        return x if math.isfinite(x) else None

    return {"samples": int(values["samples"]), "computed": int(values["computed"]),
            "assembled": int(values["assembled"]),
            "types": {name: int(values[f"type_{name}"]) for name in TYPE_NAMES},
            "min": {v: finite_or_none(values[f"{v}__min"]) for v in extremes},
            "max": {v: finite_or_none(values[f"{v}__max"]) for v in extremes}}


def summary_dict(counts: dict[str, Any], attrs: dict[str, Any], at_file: dict[str, float],
                 singular: dict[str, NDArray[Any]], curve_id: NDArray[Any], curve_type: NDArray[Any]) -> dict[str, Any]:
    """The summary of :func:`summarize`, from its parts.

    Parameters
    ----------
    counts : dict
        ``samples``, ``computed``, ``assembled``, ``types`` (name -> count), ``min`` and
        ``max`` (variable -> extreme or None).
    attrs : dict
        The file's attributes (``complete``, ``inputs``).
    at_file : dict
        Each input's absolute angle at the file's pose (degrees).
    singular : dict of ndarray
        The variables of dim ``singular``.
    curve_id, curve_type : ndarray
        The variables of dim ``curve_point``.
    """
    lo, hi = counts["min"], counts["max"]
    out: dict[str, Any] = {
        "samples": int(counts["samples"]),
        "computed": int(counts["computed"]),
        "assembled": int(counts["assembled"]),
        "complete": bool(int(attrs.get("complete", 0))),
    }
    for name in TYPE_NAMES:
        out[f"type_{name}"] = int(counts["types"][name])
    out["ratio_min"], out["ratio_max"] = lo.get("ratio"), hi.get("ratio")
    for v in sorted(lo):
        if v.startswith("measure_"):
            out[v] = lo[v]
    if "output_angle" in lo:
        out["output_angle_min"], out["output_angle_max"] = lo["output_angle"], hi["output_angle"]
    for v in sorted(lo):
        if v.startswith("transmission_"):
            out[f"{v}_min"], out[f"{v}_max"] = lo[v], hi[v]
    inputs = [n for n in str(attrs.get("inputs", "")).split(",") if n]
    sing = []
    n_sing = len(singular.get("singular_type", ()))
    for k in range(n_sing):
        offsets = {n: float(singular[f"singular_{n}"][k]) for n in inputs if f"singular_{n}" in singular}
        absolute = {n: float(np.degrees(wrap(np.radians(v + at_file[n])))) for n, v in offsets.items()
                    if math.isfinite(at_file.get(n, np.nan))}
        sing.append({
            **offsets,
            "absolute": absolute,
            "type": str(singular["singular_type"][k]),
            "conditions": str(singular["singular_conditions"][k]),
        })
    out["singular"] = sing
    curves: dict[str, int] = {}
    for cid in np.unique(curve_id):
        kind = str(curve_type[curve_id == cid][0])
        curves[kind] = curves.get(kind, 0) + 1
    out["curves"] = curves
    return out


def _compute(exprs: dict[str, Any]) -> dict[str, Any]:
    """Values of xarray reductions, computed together where they are lazy (dask)."""
    import warnings

    lazy = {k: v for k, v in exprs.items() if getattr(getattr(v, "data", None), "dask", None) is not None}
    out = {k: (v.values if hasattr(v, "values") else v) for k, v in exprs.items() if k not in lazy}
    if lazy:
        import dask

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices
            got = dask.compute(*(v.data for v in lazy.values()))
        out.update(dict(zip(lazy, got)))
    return out


__all__ = [
    "Layout",
    "Variable",
    "WriteError",
    "angle_values",
    "angle_vars",
    "curve_vars",
    "empty_dataset",
    "layout",
    "open_dataset",
    "singular_vars",
    "summarize",
    "summary_dict",
    "write_dataset",
    "write_error",
]
