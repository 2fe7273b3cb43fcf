"""Design sweeps: vary a mechanism's geometry over a grid and record, per design, the
singularity-free range of each input; on dask.distributed, chunked.

A design parameter moves one joint axis of the file's pose: ``B.polar`` is the angle of
joint B's axis from +z, ``B.azimuth`` its angle from +x about +z (degrees, frame
coordinates). Link shapes are defined by the axes they carry, so moving an axis
changes the arcs of the links that carry it: every grid point is a design.

For each design and each input X (the other inputs held at the file's pose), the input
is swept over ``-180:180`` degrees (or the range given) from the design's file pose on
its closed-form branch (:mod:`spherikin.sweeps`), every singularity crossed and every
dead centre is located to 1e-12 rad, and the singularity-free interval containing the
file's pose (offset 0) is recorded: ``free_lower_X``, ``free_upper_X`` (degrees; the
sweep's end where nothing bounds it), ``free_range_X``, the types that bound it
(``lower_type_X``, ``upper_type_X``: "I", "II", "III" or "end"), ``full_turn_X`` (a full
turn with no singularity and no dead centre) and ``singular_count_X``.

With ``DesignSpec.certify`` (a box width, degrees) each input's range is also certified
(:func:`certified_widest`, :mod:`spherikin.certify`): ``certified_widest_free_ii`` and
``certified_full_turn``, a proof where the other variables are samples.

The grid is cut into chunks of designs; each chunk is one task of a dask.distributed
cluster (``scheduler``: an address, a :class:`distributed.Client`, ``None`` for a
:class:`distributed.LocalCluster` on this machine, or ``"inline"`` to run in this
process). The chunks run through the resumable runner of the sweeps
(:mod:`spherikin.sweeps.runner`): interrupted runs keep the designs computed
(``computed``) in the NetCDF file and ``resume`` completes them.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .design_range import (
    CERTIFIED_FIELDS,
    RESULT_FIELDS,
    WIDEST_FIELDS,
    certified_variables,
    certified_widest,
    check_certify,
    free_range,
    widest_free,
)
from .errors import InputError, SpherikinError
from .model import Mechanism
from .spec import mechanism_as_dict, mechanism_from_dict
from .sweeps import Axis, runner
from .tolerances import TOL

FloatArray = NDArray[np.float64]

PARAMETER_KINDS = ("polar", "azimuth")


@dataclass(frozen=True)
class Parameter:
    """One design parameter: a joint's axis coordinate over a range (degrees)."""

    joint: str
    kind: str
    axis: Axis

    @property
    def name(self) -> str:
        return f"{self.joint}.{self.kind}"


@dataclass(frozen=True)
class DesignSpec:
    """A design sweep: parameters, the input ranges swept per design, tolerance."""

    parameters: tuple[Parameter, ...]
    inputs: tuple[Axis, ...]
    tol: float = TOL
    #: With a value (degrees, the smallest box): each input's range is also certified
    #: (:func:`certified_widest`); None: sampled only.
    certify: float | None = None

    def as_json(self, mech: Mechanism) -> str:
        data: dict[str, Any] = {
            "mechanism": mechanism_as_dict(mech),
            "parameters": [[p.joint, p.kind, p.axis.start, p.axis.stop, p.axis.step] for p in self.parameters],
            "inputs": [[a.name, a.start, a.stop, a.step] for a in self.inputs],
            "tol": self.tol,
        }
        if self.certify is not None:
            data["certify"] = self.certify
        return json.dumps(data, sort_keys=True)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(p.axis.degrees) for p in self.parameters)


def parse_parameter(text: str, mech: Mechanism) -> Parameter:
    """``JOINT.polar=START:STOP:STEP`` or ``JOINT.azimuth=...`` (degrees).

    Parameters
    ----------
    text : str
        The parameter, e.g. ``"B.polar=10:20:5"``.
    mech : Mechanism
        Whose joint it names.

    Returns
    -------
    Parameter

    Raises
    ------
    InputError
        Argument ``"parameters"``, the text as value.
    """
    name, sep, rng = text.partition("=")
    joint, dot, kind = name.strip().rpartition(".")
    parts = rng.split(":")
    if not sep or not dot or len(parts) != 3:
        raise InputError("expected JOINT.polar=START:STOP:STEP or JOINT.azimuth=..., in degrees", "parameters", value=text)
    if joint not in mech.joint_index:
        raise InputError(f"{joint!r} is not a joint; joints are {', '.join(mech.joint_index)}", "parameters", value=text)
    if kind not in PARAMETER_KINDS:
        raise InputError(f"expected .polar or .azimuth after the joint name, got .{kind}", "parameters", value=text)
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise InputError("START, STOP and STEP must be numbers of degrees", "parameters", value=text) from None
    if not all(math.isfinite(v) for v in (start, stop, step)) or step <= 0 or stop < start:
        raise InputError("expected finite START <= STOP and STEP > 0", "parameters", value=text)
    if max(abs(start), abs(stop)) > 360.0:
        raise InputError(f"expected angles within +-360 degrees, got {start:g}:{stop:g}", "parameters", value=text)
    if (stop - start) / step > 100_000:
        raise InputError("more than 100,000 values", "parameters", value=text)
    return Parameter(joint, kind, Axis(f"{joint}.{kind}", start, stop, step))


def _spherical(axis: Sequence[float]) -> tuple[float, float]:
    x, y, z = axis
    return math.degrees(math.acos(max(-1.0, min(1.0, z)))), math.degrees(math.atan2(y, x))


def design_axes(mech: Mechanism, parameters: Sequence[Parameter], values: Sequence[float]) -> FloatArray:
    """The file pose of one design: the joint axes with the parameters applied.

    Parameters
    ----------
    values : sequence of float
        One value per parameter, degrees.

    Returns
    -------
    ndarray, shape (J, 3)
    """
    axes = mech.axes.copy()
    coords = {j: list(_spherical(axes[k])) for k, j in enumerate(mech.joint_index)}
    for p, v in zip(parameters, values):
        coords[p.joint][0 if p.kind == "polar" else 1] = float(v)
    for p in parameters:
        polar, az = (math.radians(c) for c in coords[p.joint])
        k = mech.joint_index[p.joint]
        axes[k] = [math.sin(polar) * math.cos(az), math.sin(polar) * math.sin(az), math.cos(polar)]
    return axes


def evaluate_designs(mech_dict: dict[str, Any], spec_json: str, indices: Sequence[int]) -> list[dict[str, Any]]:
    """Evaluate designs by flat grid index (a dask task; plain data in and out).

    Returns
    -------
    list of dict
        One per index: ``index``, ``valid`` and, per input X, ``<field>_X``.
    """
    mech = mechanism_from_dict(mech_dict)
    spec = _spec_from_json(mech, spec_json)
    grids = [p.axis.degrees for p in spec.parameters]
    out = []
    for flat in indices:
        where = np.unravel_index(int(flat), spec.shape)
        values = [float(g[i]) for g, i in zip(grids, where)]
        row: dict[str, Any] = {"index": int(flat), "valid": True}
        try:
            design = mech.with_axes(design_axes(mech, spec.parameters, values))
            with np.errstate(invalid="ignore", divide="ignore"):
                for a in spec.inputs:
                    found = free_range(design, a, spec.tol)
                    if spec.certify is not None:
                        found.update(certified_widest(design, a, spec.certify))
                    for k, v in found.items():
                        row[f"{k}_{a.name}"] = v
        except SpherikinError:
            row["valid"] = False
        out.append(row)
    return out


def _spec_from_json(mech: Mechanism, text: str) -> DesignSpec:
    data = json.loads(text)
    params = tuple(Parameter(j, k, Axis(f"{j}.{k}", s, e, st)) for j, k, s, e, st in data["parameters"])
    return DesignSpec(params, tuple(Axis(*a) for a in data["inputs"]), float(data["tol"]), data.get("certify"))


def empty_design_dataset(mech: Mechanism, spec: DesignSpec) -> Any:
    """The design Dataset with nothing computed."""
    import xarray as xr

    dims = tuple(p.name for p in spec.parameters)
    shape = spec.shape
    coords: dict[str, Any] = {
        p.name: (p.name, p.axis.degrees, {"units": "deg", "long_name": f"{p.kind} angle of joint {p.joint}'s axis"})
        for p in spec.parameters}
    coords["input"] = ("input", np.array([a.name for a in spec.inputs], dtype=str), {"long_name": "the swept input"})
    per_input = (*shape, len(spec.inputs))
    data: dict[str, Any] = {
        "computed": (dims, np.zeros(shape, bool)),
        "valid": (dims, np.zeros(shape, bool), {"long_name": "the design is a valid mechanism"}),
    }
    for a in spec.inputs:
        n = a.name
        data[f"free_lower_{n}"] = (dims, np.full(shape, np.nan), {"units": "deg"})
        data[f"free_upper_{n}"] = (dims, np.full(shape, np.nan), {"units": "deg"})
        data[f"free_range_{n}"] = (dims, np.full(shape, np.nan), {"units": "deg",
                                   "long_name": f"singularity-free range of {n} around the design's file pose"})
        data[f"full_turn_{n}"] = (dims, np.zeros(shape, bool))
        data[f"singular_count_{n}"] = (dims, np.full(shape, -1, np.int32))
        data[f"lower_type_{n}"] = (dims, np.full(shape, "", dtype=object).astype("<U3"))
        data[f"upper_type_{n}"] = (dims, np.full(shape, "", dtype=object).astype("<U3"))
    data["widest_free"] = ((*dims, "input"), np.full(per_input, np.nan), {
        "units": "deg", "long_name": "widest interval of the swept range with no singular pose (type I, II or "
        "III) and no dead centre, the other inputs held at the design's file pose"})
    data["widest_free_ii"] = ((*dims, "input"), np.full(per_input, np.nan), {
        "units": "deg", "long_name": "widest interval of the swept range with no type II or III singular pose "
        "and no dead centre (type I poses, where the output stops, may lie inside)"})
    if spec.certify is not None:
        data.update(certified_variables(dims, per_input))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": f"spherikin design sweep of {mech.name or 'a mechanism'}",
        "kind": "design",
        "mechanism": mech.name,
        "parameters": ",".join(dims),
        "inputs": ",".join(a.name for a in spec.inputs),
        "tol": spec.tol,
        "spec": spec.as_json(mech),
        "complete": 0,
    })
    if spec.certify is not None:
        ds.attrs["certify_min_width"] = spec.certify
    return ds


def _store(ds: Any, spec: DesignSpec, rows: list[dict[str, Any]]) -> None:
    for row in rows:
        where = np.unravel_index(row["index"], spec.shape)
        ds["computed"].values[where] = True
        ds["valid"].values[where] = row["valid"]
        if not row["valid"]:
            continue
        for i, a in enumerate(spec.inputs):
            for f in RESULT_FIELDS:
                ds[f"{f}_{a.name}"].values[where] = row[f"{f}_{a.name}"]
            for f in WIDEST_FIELDS + CERTIFIED_FIELDS:
                if f in ds:
                    ds[f].values[(*where, i)] = row[f"{f}_{a.name}"]


def run_design(
    mech: Mechanism,
    spec: DesignSpec,
    out: str | os.PathLike[str] | None = None,
    *,
    scheduler: Any = None,
    chunk: int = 8,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
) -> Any:
    """Run a design sweep and write it to NetCDF.

    Parameters
    ----------
    mech : Mechanism
    spec : DesignSpec
    out : path, optional
        Written atomically every `checkpoint_seconds`, at the end and after an
        interruption (then with ``complete`` 0 and the designs computed so far).
    scheduler : str, distributed.Client, None or "inline"
        A scheduler address, a client, None (a LocalCluster on this machine) or
        ``"inline"`` (no cluster: the chunks run in this process, in order).
    chunk : int
        Designs per task.
    resume : bool
        Complete the file `out` (made with the same mechanism and arguments).
    progress : callable (done, total), optional
        Called with the number of designs done and of all designs: once at the start
        (with those an earlier run did), then as chunks finish; may raise to interrupt.
    checkpoint_seconds : float
        Seconds between writes of `out` while computing.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        For bad arguments (``"parameters"``, ``"inputs"``, ``"out"``, ``"resume"``,
        ``"scheduler"``); ResumeError where `out` was made by another design sweep.
    """
    _check(mech, spec)

    def check(ds: Any) -> None:
        if any(f not in ds for f in WIDEST_FIELDS):
            raise runner.ResumeError(f"{os.fspath(out or '')} has no {' or '.join(WIDEST_FIELDS)} (an older "
                                     "spherikin made it); run again without --resume")

    def keep(ds: Any, flats: Sequence[int], rows: list[dict[str, Any]]) -> None:
        _store(ds, spec, rows)

    text = spec.as_json(mech)
    return run_grid(out, text, lambda: empty_design_dataset(mech, spec), evaluate_designs,
                    (mechanism_as_dict(mech), text), lambda flats: list(flats), keep, scheduler=scheduler,
                    chunk=chunk, resume=resume, progress=progress, checkpoint_seconds=checkpoint_seconds,
                    check=check)


def run_grid(
    out: str | os.PathLike[str] | None,
    text: str,
    empty: Callable[[], Any],
    evaluate: Callable[..., list[dict[str, Any]]],
    args: Sequence[Any],
    task: Callable[[Sequence[int]], Any],
    keep: Callable[[Any, Sequence[int], list[dict[str, Any]]], None],
    *,
    scheduler: Any = None,
    chunk: int = 8,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    check: Callable[[Any], None] | None = None,
) -> Any:
    """A grid of designs, chunked, through the resumable runner (:func:`run_design` and
    :func:`spherikin.design_dims.run_family_design` are this with their own evaluation).

    Parameters
    ----------
    out, scheduler, chunk, resume, progress, checkpoint_seconds
        As :func:`run_design`.
    text : str
        The run's arguments as canonical JSON (the file's attribute ``spec``, checked on
        resuming).
    empty : callable () -> Dataset
        The Dataset with nothing computed; its variable ``computed`` spans the grid.
    evaluate : callable (*args, payload) -> list of dict
        A module-level function (a dask task): one row per design of the payload.
    args : sequence
        Its first arguments, the same for every chunk (sent to a cluster's workers once).
    task : callable (flat indices) -> payload
        What a chunk of designs (flat grid indices) is sent as.
    keep : callable (Dataset, flat indices, rows) -> None
        Stores a chunk's rows.
    check : callable (Dataset) -> None, optional
        Called on the Dataset to fill (a resumed file's) before any work.

    Returns
    -------
    xarray.Dataset
    """
    if out is not None:
        runner.check_out(out)
    ds = runner.start(out, text, empty, resume)
    if check is not None:
        check(ds)
    size = max(1, chunk)
    todo = [int(i) for i in np.nonzero(~ds["computed"].values.reshape(-1))[0]]
    chunks = [todo[s:s + size] for s in range(0, len(todo), size)]

    # the cluster is reached before any work, so that one that cannot be reached leaves
    # no file behind (dask_client refuses it)
    cluster = runner.dask_client(scheduler) if scheduler != "inline" and chunks else None

    def compute(ks: Sequence[int]) -> Iterator[tuple[int, list[dict[str, Any]]]]:
        if cluster is None:
            for k in ks:
                yield k, evaluate(*args, task(chunks[k]))
        elif ks:
            yield from _on_cluster(cluster[0], evaluate, args, {k: task(chunks[k]) for k in ks})

    def store(ds: Any, k: int, rows: list[dict[str, Any]]) -> None:
        keep(ds, chunks[k], rows)

    def finish(ds: Any) -> Any:
        ds.attrs["complete"] = int(bool(ds["computed"].values.all()))
        return ds

    try:
        return runner.run_chunks(ds, out, range(len(chunks)), compute, store, total=int(ds["computed"].size),
                                 progress=progress, checkpoint_seconds=checkpoint_seconds, finish=finish,
                                 size=lambda k: len(chunks[k]))
    finally:
        if cluster is not None:
            cluster[1]()


def _on_cluster(client: Any, evaluate: Callable[..., list[dict[str, Any]]], args: Sequence[Any],
                chunks: Mapping[int, Any]) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    """Evaluate chunks of designs as tasks of the dask.distributed `client`'s cluster,
    yielding each chunk's number and rows as it finishes; outstanding tasks are cancelled
    when closed."""
    from distributed import as_completed

    futures: dict[Any, int] = {}
    try:
        shared = client.scatter(list(args), broadcast=True)
        futures = {client.submit(evaluate, *shared, c, pure=False): k for k, c in chunks.items()}
        for fut in as_completed(list(futures)):
            yield futures[fut], fut.result()
    finally:
        for f in futures:
            if not f.done():
                f.cancel()


def _check(mech: Mechanism, spec: DesignSpec) -> None:
    """Raise InputError (argument ``"parameters"`` or ``"inputs"``) for a bad DesignSpec."""
    if not spec.parameters:
        raise InputError("expected at least one JOINT.polar=... or JOINT.azimuth=...", "parameters")
    names = [p.name for p in spec.parameters]
    if len(set(names)) != len(names):
        raise InputError("a design parameter is given twice", "parameters")
    for a in spec.inputs:
        if a.name not in mech.inputs:
            raise InputError(f"not an input joint; inputs are {', '.join(mech.inputs)}", "inputs", key=a.name)
        if not a.start <= 0.0 <= a.stop:
            raise InputError("the range must contain 0 (the design's file pose)", "inputs", key=a.name)
    if spec.certify is not None:
        check_certify(mech, spec.certify)


def default_inputs(mech: Mechanism, given: Mapping[str, Axis] | None = None, step: float = 2.0) -> tuple[Axis, ...]:
    """Every input swept over -180:180 (``step`` degrees) unless given."""
    given = dict(given or {})
    return tuple(given.get(n, Axis(n, -180.0, 180.0, step)) for n in mech.inputs)


def summarize_design(ds: Any) -> dict[str, Any]:
    """Counts and the best designs per input.

    Returns
    -------
    dict
        ``designs``, ``computed``, ``valid``, ``complete`` and ``best``: per input,
        ``free_range`` and ``design`` (the widest singularity-free range around the
        file's pose and the design that has it), ``full_turns`` (designs that turn
        fully), and for each of ``widest_free`` and ``widest_free_ii`` an object
        ``{"value": degrees, "design": {...}}`` (the largest over the designs), or null
        where no design was computed; with certification also
        ``certified_widest_free_ii`` (the same form) and ``certified_full_turns``.
    """
    out: dict[str, Any] = {
        "designs": int(ds["computed"].size),
        "computed": int(ds["computed"].values.sum()),
        "valid": int(ds["valid"].values.sum()),
        "complete": bool(int(ds.attrs.get("complete", 0))),
        "best": {},
    }
    dims = list(ds["computed"].dims)
    for n in str(ds.attrs.get("inputs", "")).split(","):
        if not n or f"free_range_{n}" not in ds:
            continue
        r = ds[f"free_range_{n}"].values
        if not np.isfinite(r).any():
            continue
        k = int(np.nanargmax(r))
        where = np.unravel_index(k, r.shape)
        out["best"][n] = {
            "free_range": float(r[where]),
            "full_turns": int(ds[f"full_turn_{n}"].values.sum()),
            "design": {d: float(ds[d].values[i]) for d, i in zip(dims, where)},
        }
        for f in WIDEST_FIELDS:
            out["best"][n][f] = _best(ds, f, n, dims) if f in ds else None
        if "certified_widest_free_ii" in ds:
            out["best"][n]["certified_widest_free_ii"] = _best(ds, "certified_widest_free_ii", n, dims)
            out["best"][n]["certified_full_turns"] = int(ds["certified_full_turn"].sel(input=n).values.sum())
    return out


def _best(ds: Any, field: str, name: str, dims: list[str]) -> dict[str, Any] | None:
    """The largest `field` of input `name` over the designs, and the design that has it."""
    v = ds[field].sel(input=name).values
    if not np.isfinite(v).any():
        return None
    where = np.unravel_index(int(np.nanargmax(v)), v.shape)
    return {"value": float(v[where]), "design": {d: float(ds[d].values[i]) for d, i in zip(dims, where)}}


def design_grid(spec: DesignSpec) -> list[tuple[float, ...]]:
    """Every design's parameter values (degrees), in flat index order."""
    return list(product(*(p.axis.degrees for p in spec.parameters)))


__all__ = [
    "CERTIFIED_FIELDS",
    "DesignSpec",
    "Parameter",
    "certified_variables",
    "certified_widest",
    "check_certify",
    "default_inputs",
    "design_axes",
    "design_grid",
    "empty_design_dataset",
    "evaluate_designs",
    "free_range",
    "parse_parameter",
    "run_design",
    "run_grid",
    "summarize_design",
    "widest_free",
]
