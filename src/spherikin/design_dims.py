"""Design grids in a family's dimensions: the arcs and cones of ``spherikin new FAMILY``.

A family (:data:`spherikin.families.FAMILIES`) is a design space: its dimensions are the
float arguments of its function in :mod:`spherikin.families` (the options of ``spherikin
new FAMILY``: ``crank``, ``base_cone``, ...; a dash may stand for an underscore). A design
is one value (degrees) per dimension: those varied (``dims``), those given (``fixed``),
else the family's default (:data:`DEFAULTS`, or the function's own default). The sign
options (``branch``, ``ground_side``, ...) may be given in ``fixed`` as +1 or -1.

The input angles (``input_angle``, ``input_angle1``, ...) fix only the design's file
pose. Where they are neither varied nor given, the design takes the first angle of
:func:`pose_candidates` at which its loop closes: a design is *not valid* only where it
closes at none of them (or its family refuses the dimensions: an arc outside (0, 180)).
A design that is not valid is recorded (``valid`` false), never an error.

Every valid design is evaluated as :func:`spherikin.designs.free_range` does (each input
swept over its range from the design's file pose, the others held there; every singular
pose located), and recorded per design:

- ``widest_free_ii``, ``widest_free`` (per input, degrees): the widest type-II-free and
  singularity-free intervals of the swept range;
- ``full_turn`` (per input): the swept range is a full turn and the input turns through
  it with no type II (or III) pose located and no dead centre (``widest_free_ii`` = 360);
  never for a four-bar at a Grashof change point (by its class, s + l = p + q): at the
  input angle 0 or 180 from the link before it the four axes lie on one great circle, a
  type III pose that a full turn passes though a sampled sweep may not see it;
- with ``certify`` (a box width, degrees), ``certified_widest_free_ii`` and
  ``certified_full_turn`` (per input): the widest interval proved free of type II
  (:func:`spherikin.designs.certified_widest`);
- ``grashof_class``: a four-bar's spherical Grashof class
  (:func:`spherikin.kinematics.grashof.four_bar_grashof`), "" for other mechanisms;
- ``transmission_<joint>_min``, ``_mean``, ``_max``: the transmission angle at each joint
  that has one (:mod:`spherikin.kinematics.angles`) over the assembled samples of the
  sweeps (degrees, in [0, 180]);
- ``min_transmission``: the smallest distance from a dead centre, min(mu, 180 - mu), of the
  transmission angles at the joints of the output link (of every joint that has one where
  the output link has none) over the samples (degrees; 90 best, 0 a dead centre): for a
  four-bar the angle at C between coupler and rocker;
- ``inverse_condition``: 1 / the condition number of the output Jacobian at the design's
  file pose (a wrist's home pose; :mod:`spherikin.workspace.jacobian`), for mechanisms of
  several inputs;
- with ``wrist`` (a coarse workspace grid, :func:`spherikin.design_range.wrist_grid`), for a
  wrist (:func:`spherikin.design_range.is_wrist`: three inputs, a link's rotation the
  output) ``free_tilt`` (degrees), ``free_tilt_lower_bound`` and ``gci`` in the file's
  working mode (:func:`spherikin.design_range.wrist_measures`; about a second a design).

With no input to sweep (``inputs`` empty) only the pose, the Grashof class and
``inverse_condition`` are computed.
"""

from __future__ import annotations

import inspect
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import designs
from .design_range import is_wrist, swept_range, wrist_measures
from .design_space import (
    DEFAULTS,
    FUNCTIONS,
    SIGNS,
    dimensions,
    family_function,
    family_name,
    parse_dim,
    parse_set,
    pose_candidates,
    pose_dimensions,
)
from .errors import InputError, SpherikinError
from .model import Mechanism
from .spec import mechanism_from_dict
from .sweeps import Axis
from .tolerances import TOL

#: A full turn, degrees: ``full_turn`` needs ``widest_free_ii`` within this of 360.
FULL_TURN_TOL = 1e-6


@dataclass(frozen=True)
class FamilySpec:
    """A design grid over a family's dimensions.

    Attributes
    ----------
    family : str
    dims : tuple of Axis
        The varied dimensions (each Axis named by its dimension, degrees).
    fixed : dict
        Dimensions held at a value (degrees) and signs (+1, -1).
    inputs : tuple of Axis
        The range swept per design and input (offsets from the file pose; contains 0).
    tol : float
    certify : float or None
        With a value (degrees, the smallest box of the paving), each input's swept
        range is also certified (:func:`spherikin.designs.certified_widest`).
    wrist : (tilt stop, tilt step, azimuth step) or None
        With a value (degrees), a wrist's workspace measures on that grid.
    """

    family: str
    dims: tuple[Axis, ...]
    fixed: Mapping[str, float]
    inputs: tuple[Axis, ...]
    tol: float = TOL
    certify: float | None = None
    wrist: tuple[float, float, float] | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.degrees) for a in self.dims)

    def as_json(self) -> str:
        data: dict[str, Any] = {
            "family": self.family, "dim": [[a.name, a.start, a.stop, a.step] for a in self.dims],
            "fixed": dict(self.fixed), "inputs": [[a.name, a.start, a.stop, a.step] for a in self.inputs],
            "tol": self.tol}
        if self.certify is not None:
            data["certify"] = self.certify
        if self.wrist is not None:
            data["wrist"] = list(self.wrist)
        return json.dumps(data, sort_keys=True)

    @staticmethod
    def from_json(text: str) -> FamilySpec:
        d = json.loads(text)
        return FamilySpec(d["family"], tuple(Axis(*a) for a in d["dim"]), dict(d["fixed"]),
                          tuple(Axis(*a) for a in d["inputs"]), float(d["tol"]), d.get("certify"),
                          None if d.get("wrist") is None else tuple(d["wrist"]))

    def point(self, flat: int) -> tuple[float, ...]:
        where = np.unravel_index(int(flat), self.shape)
        return tuple(float(a.degrees[i]) for a, i in zip(self.dims, where))


def build(family: str, values: Mapping[str, float]) -> tuple[Mechanism, dict[str, float]]:
    """The mechanism of one design and the input angles of its file pose (degrees).

    Parameters
    ----------
    values : mapping
        Dimensions in degrees (and signs); the input angles not given are searched
        (:func:`pose_candidates`), the other dimensions not given take their default.

    Raises
    ------
    InputError
        Where the family refuses the dimensions or the loop closes at no candidate pose;
        a dimension with no default not given (argument ``"set"``).
    """
    fn = family_function(family)
    sig = inspect.signature(fn)
    kwargs: dict[str, Any] = {}
    defaults = DEFAULTS.get(family, {})
    missing = []
    for n, p in sig.parameters.items():
        if n == "name" or n.startswith("input_angle"):
            continue
        if n in values:
            kwargs[n] = int(values[n]) if n in SIGNS else math.radians(values[n])
        elif n in defaults:
            kwargs[n] = math.radians(defaults[n])
        elif p.default is inspect.Parameter.empty:
            missing.append(n)
    if missing:
        raise InputError(f"{family}: give {', '.join(m.replace('_', '-') for m in missing)} with --dim or --set "
                         "(no default)", "set")
    poses = pose_dimensions(family)
    given = {n: values[n] for n in poses if n in values}
    free = [n for n in poses if n not in given]
    last: InputError | None = None
    for cand in pose_candidates(len(free), [90.0] * len(free)) if free else [()]:
        angles = {**given, **dict(zip(free, cand))}
        try:
            data = fn(**kwargs, **{n: math.radians(v) for n, v in angles.items()})
        except InputError as exc:
            last = exc
            continue
        return mechanism_from_dict(data, source=f"{family} family"), angles
    assert last is not None
    raise last


def family_data(family: str, values: Mapping[str, float]) -> dict[str, Any]:
    """The file form of one design (:func:`build`'s mechanism, as the family writes it)."""
    _, angles = build(family, values)
    fn = family_function(family)
    sig = inspect.signature(fn)
    defaults = DEFAULTS.get(family, {})
    kwargs: dict[str, Any] = {}
    for n in sig.parameters:
        v = angles.get(n, values.get(n, defaults.get(n)))
        if n == "name" or v is None:
            continue
        kwargs[n] = int(v) if n in SIGNS else math.radians(v)
    return fn(**kwargs)  # type: ignore[no-any-return]


def transmission_stats(mech: Mechanism, axes: np.ndarray) -> dict[str, float]:
    """``transmission_<joint>_min``, ``_mean``, ``_max`` (degrees) over the assembled poses
    `axes` (..., J, 3) and ``min_transmission`` (min(mu, 180 - mu) over them)."""
    from .kinematics.angles import pose_angles

    with np.errstate(invalid="ignore"):
        trans = pose_angles(mech, axes).transmission
    counted = set(output_transmission(mech))
    out: dict[str, float] = {}
    worst = math.nan
    for name, mu in trans.items():
        v = np.degrees(np.asarray(mu, float).reshape(-1))
        v = v[np.isfinite(v)]
        if not len(v):
            out.update({f"transmission_{name}_{s}": math.nan for s in ("min", "mean", "max")})
            continue
        out[f"transmission_{name}_min"] = float(v.min())
        out[f"transmission_{name}_mean"] = float(v.mean())
        out[f"transmission_{name}_max"] = float(v.max())
        if name not in counted:
            continue
        m = float(np.minimum(v, 180.0 - v).min())
        worst = m if math.isnan(worst) else min(worst, m)
    out["min_transmission"] = worst
    return out


def inverse_condition(mech: Mechanism) -> float:
    """1 / the 2-norm condition number of the output Jacobian at the file pose
    (:func:`spherikin.workspace.jacobian.condition_numbers`; 1 isotropic, 0 singular),
    NaN for a mechanism of one input (a single column is always conditioned 1)."""
    from .workspace.jacobian import condition_numbers, output_jacobian

    if len(mech.inputs) < 2:
        return math.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = float(condition_numbers(output_jacobian(mech, mech.axes)))
    return 0.0 if not math.isfinite(kappa) else 1.0 / kappa


def evaluate(spec: FamilySpec, point: Sequence[float]) -> dict[str, Any]:
    """One design: ``valid``, and where valid ``grashof_class``, per input X
    ``widest_free_X``, ``widest_free_ii_X``, ``full_turn_X``, the transmission fields
    and the input angles of the file pose (``pose``)."""
    from .kinematics.grashof import four_bar_grashof

    values = {**spec.fixed, **{a.name: float(v) for a, v in zip(spec.dims, point)}}
    try:
        mech, angles = build(spec.family, values)
        row: dict[str, Any] = {"valid": True, "pose": angles}
        poses = []
        with np.errstate(invalid="ignore", divide="ignore"):
            for a in spec.inputs:
                r, axes = swept_range(mech, a, spec.tol)
                poses.append(axes)
                turn = a.stop - a.start >= 360.0 - 1e-9
                row[f"widest_free_{a.name}"] = r["widest_free"]
                row[f"widest_free_ii_{a.name}"] = r["widest_free_ii"]
                # one type II pose in a turn leaves an open interval of 360 degrees: none may be located
                row[f"full_turn_{a.name}"] = bool(turn and r["widest_free_ii"] >= 360.0 - FULL_TURN_TOL
                                                  and r["singular_ii_count"] == 0)
                if spec.certify is not None:
                    for k, v in designs.certified_widest(mech, a, spec.certify).items():
                        row[f"{k}_{a.name}"] = v
        row.update(transmission_stats(mech, np.concatenate(poses) if poses else mech.axes[None]))
        row["inverse_condition"] = inverse_condition(mech)
        if spec.wrist is not None and is_wrist(mech):
            row.update(wrist_measures(mech, spec.wrist, spec.tol))
        g = four_bar_grashof(mech)
        row["grashof_class"] = "" if g is None else g.kind
        if g is not None and g.kind == "change point":
            # s + l = p + q: at the input angle 0 or 180 (relative to the link before it)
            # the four axes lie on one great circle, a type III pose where the branches meet;
            # a full turn passes it, though a sampled sweep need not see the measure touch zero
            for a in spec.inputs:
                row[f"full_turn_{a.name}"] = False
    except SpherikinError:
        return {"valid": False}
    return row


def evaluate_points(spec_json: str, points: Sequence[Sequence[float]]) -> list[dict[str, Any]]:
    """Evaluate designs given by their dimension values (a dask task; plain data)."""
    spec = FamilySpec.from_json(spec_json)
    return [evaluate(spec, p) for p in points]


def probe(spec: FamilySpec, limit: int = 2000) -> Mechanism:
    """A mechanism of the family (for its inputs and joints): the first design of the grid
    that builds, else the family's defaults with `spec.fixed`.

    Raises
    ------
    InputError
        Where none of them builds.
    """
    total = int(np.prod(spec.shape)) if spec.dims else 0
    first: InputError | None = None
    for flat in [*range(min(total, limit))]:
        values = {**spec.fixed, **{a.name: float(v) for a, v in zip(spec.dims, spec.point(flat))}}
        try:
            return build(spec.family, values)[0]
        except InputError as exc:
            if "no default" in exc.reason:
                raise
            first = first or exc
    try:
        return build(spec.family, dict(spec.fixed))[0]
    except InputError as exc:
        raise InputError(f"no design of {spec.family} in the grid assembles ({(first or exc).reason})",
                         "dim") from None


def family_spec(family: str, dims: Sequence[str], fixed: Sequence[str] | None = None,
                inputs: Mapping[str, tuple[float, float, float]] | None = None, tol: float = TOL,
                step: float = 2.0, certify: float | None = None,
                wrist: tuple[float, float, float] | None = None) -> tuple[FamilySpec, Mechanism]:
    """A :class:`FamilySpec` from the command line's texts, and a mechanism of it.

    Parameters
    ----------
    dims : sequence of str
        ``NAME=START:STOP:STEP`` (degrees).
    fixed : sequence of str
        ``NAME=DEG``.
    inputs : mapping name -> (start, stop, step), degrees
        The range swept per design (default -180:180 in `step`).
    certify : float, optional
        Certify each range too, boxes down to this width (degrees).
    wrist : (tilt stop, tilt step, azimuth step), optional
        Record a wrist's workspace measures on this grid (degrees).

    Raises
    ------
    InputError
        Arguments ``"family"``, ``"dim"``, ``"set"``, ``"inputs"``, ``"certify"`` (a family
        that cannot be certified: one without a closed form), ``"wrist"`` (not a wrist).
    """
    fam = family_name(family)
    if fam is None:
        raise InputError(f"unknown family {family!r}; families are {', '.join(FUNCTIONS)}", "family")
    axes = tuple(parse_dim(fam, d) for d in dims)
    grid = tuple(a for a in axes if isinstance(a, Axis))
    if not grid:
        raise InputError("expected at least one --dim NAME=START:STOP:STEP", "dim")
    names = [a.name for a in grid]
    if len(set(names)) != len(names):
        raise InputError("a dimension is varied twice", "dim")
    held = parse_set(fam, fixed)
    both = sorted(set(names) & set(held))
    if both:
        raise InputError(f"{', '.join(both)} is both varied and set", "set")
    spec = FamilySpec(fam, grid, held, (), tol)
    mech = probe(spec)
    given = {n: Axis(n, *r) for n, r in (inputs or {}).items()}
    for n, a in given.items():
        if n not in mech.inputs:
            raise InputError(f"not an input joint; inputs are {', '.join(mech.inputs)}", "inputs", key=n)
        if not a.start <= 0.0 <= a.stop:
            raise InputError("the range must contain 0 (the design's file pose)", "inputs", key=n)
    if certify is not None:
        certify = designs.check_certify(mech, certify)
    if wrist is not None and not is_wrist(mech):
        raise InputError(f"the {fam} family is not a wrist (three inputs and a link's rotation as the output)",
                         "wrist")
    spec = FamilySpec(fam, grid, held, designs.default_inputs(mech, given, step), tol, certify,
                      None if wrist is None else tuple(float(v) for v in wrist))  # type: ignore[arg-type]
    return spec, mech


def transmission_joints(mech: Mechanism) -> list[str]:
    """The joints with a transmission angle (:mod:`spherikin.kinematics.angles`)."""
    from .kinematics.angles import angle_plan

    return [mech.joints[j].name for j in angle_plan(mech).transmission]


def output_transmission(mech: Mechanism) -> list[str]:
    """The joints counted by ``min_transmission``: those of :func:`transmission_joints` on
    the output link, or all of them where the output link has none."""
    names = transmission_joints(mech)
    out = mech.output.link
    on = [n for n in names if out in mech.joints[mech.joint_index[n]].links]
    return on or names


def empty_dataset(spec: FamilySpec, mech: Mechanism) -> Any:
    """The family design Dataset with nothing computed (docs/json.md)."""
    import xarray as xr

    dims = tuple(a.name for a in spec.dims)
    shape = spec.shape
    per_input = (*shape, len(spec.inputs))
    pdims = (*dims, "input")
    coords: dict[str, Any] = {a.name: (a.name, a.degrees, {"units": "deg", "long_name": f"the family's {a.name}"})
                              for a in spec.dims}
    coords["input"] = ("input", np.array([a.name for a in spec.inputs], dtype=str), {"long_name": "the swept input"})
    deg = {"units": "deg"}
    data: dict[str, Any] = {
        "computed": (dims, np.zeros(shape, bool)),
        "valid": (dims, np.zeros(shape, bool), {"long_name": "the design assembles"}),
        "grashof_class": (dims, np.full(shape, "", dtype="<U14"), {"long_name": "spherical Grashof class"}),
        "full_turn": (pdims, np.zeros(per_input, bool), {
            "long_name": "the input turns 360 degrees with no type II (or III) pose and no dead centre"}),
        "widest_free_ii": (pdims, np.full(per_input, np.nan), {**deg, "long_name": "widest type II-free interval"}),
        "widest_free": (pdims, np.full(per_input, np.nan), {**deg, "long_name": "widest singularity-free interval"}),
        "min_transmission": (dims, np.full(shape, np.nan), {
            **deg, "long_name": "smallest distance of a transmission angle from a dead centre"}),
        "inverse_condition": (dims, np.full(shape, np.nan), {
            "long_name": "1 / condition number of the output Jacobian at the file pose"}),
    }
    for n in pose_dimensions(spec.family):
        if n not in dims and n not in spec.fixed:
            data[f"pose_{n}"] = (dims, np.full(shape, np.nan), {**deg, "long_name": f"{n} of the file pose"})
    for j in transmission_joints(mech):
        for s in ("min", "mean", "max"):
            data[f"transmission_{j}_{s}"] = (dims, np.full(shape, np.nan), {
                **deg, "long_name": f"{s} transmission angle at {j} over the swept range"})
    if spec.certify is not None:
        data.update(designs.certified_variables(dims, per_input))
    if spec.wrist is not None:
        data["free_tilt"] = (dims, np.full(shape, np.nan), {
            **deg, "long_name": "largest singularity-free tilt about home in the file's working mode"})
        data["free_tilt_lower_bound"] = (dims, np.zeros(shape, bool), {
            "long_name": "nothing bounds free_tilt within the wrist grid: it is the grid's tilt stop, a lower bound"})
        data["gci"] = (dims, np.full(shape, np.nan), {
            "long_name": "global conditioning index of the file's working mode on the wrist grid"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": f"spherikin design of the {spec.family} family", "kind": "design", "family": spec.family,
        "mechanism": spec.family, "parameters": ",".join(dims), "inputs": ",".join(a.name for a in spec.inputs),
        "fixed": json.dumps(dict(spec.fixed), sort_keys=True), "tol": spec.tol, "spec": spec.as_json(),
        "complete": 0,
    })
    if spec.certify is not None:
        ds.attrs["certify_min_width"] = spec.certify
    if spec.wrist is not None:
        ds.attrs["wrist_grid"] = ":".join(f"{v:g}" for v in spec.wrist)
    return ds


def store(ds: Any, spec: FamilySpec, flat: int, row: Mapping[str, Any]) -> None:
    """Write one design's row into `ds`."""
    where = np.unravel_index(int(flat), spec.shape)
    ds["computed"].values[where] = True
    ds["valid"].values[where] = row["valid"]
    if not row["valid"]:
        return
    ds["grashof_class"].values[where] = row["grashof_class"]
    for i, a in enumerate(spec.inputs):
        for f in ("full_turn", "widest_free_ii", "widest_free", *designs.CERTIFIED_FIELDS):
            if f in ds:
                ds[f].values[(*where, i)] = row[f"{f}_{a.name}"]
    for k, v in row["pose"].items():
        if f"pose_{k}" in ds:
            ds[f"pose_{k}"].values[where] = v
    for k, v in row.items():
        if (k.startswith("transmission_") or k in ("min_transmission", "inverse_condition", "free_tilt",
                                                    "free_tilt_lower_bound", "gci")) and k in ds:
            ds[k].values[where] = v


def run_family_design(
    spec: FamilySpec,
    mech: Mechanism,
    out: str | os.PathLike[str] | None = None,
    *,
    scheduler: Any = None,
    chunk: int = 8,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
) -> Any:
    """Run a family design grid, chunked over dask.distributed, and write it to NetCDF.

    The arguments are those of :func:`spherikin.designs.run_design` (`mech`: a mechanism
    of the family, from :func:`family_spec`).

    Returns
    -------
    xarray.Dataset
    """
    text = spec.as_json()

    def keep(ds: Any, flats: Sequence[int], rows: list[dict[str, Any]]) -> None:
        for flat, row in zip(flats, rows):
            store(ds, spec, flat, row)

    return designs.run_grid(out, text, lambda: empty_dataset(spec, mech), evaluate_points, (text,),
                            lambda flats: [list(spec.point(i)) for i in flats], keep, scheduler=scheduler,
                            chunk=chunk, resume=resume, progress=progress, checkpoint_seconds=checkpoint_seconds)


def summarize(ds: Any) -> dict[str, Any]:
    """Counts, the designs of each Grashof class, and per input the best design by
    ``widest_free_ii`` (with ``full_turns``; with certification also by
    ``certified_widest_free_ii``, with ``certified_full_turns``) and overall by
    ``min_transmission`` (and ``free_tilt``, ``gci`` where recorded)."""
    dims = list(ds["computed"].dims)
    valid = ds["valid"].values

    def at(where: tuple[int, ...]) -> dict[str, float]:
        return {d: float(ds[d].values[i]) for d, i in zip(dims, where)}

    out: dict[str, Any] = {"designs": int(ds["computed"].size), "computed": int(ds["computed"].values.sum()),
                           "valid": int(valid.sum()), "complete": bool(int(ds.attrs.get("complete", 0))),
                           "classes": {}, "best": {}}
    for c in sorted(set(ds["grashof_class"].values[valid].tolist()) - {""}):
        out["classes"][c] = int((ds["grashof_class"].values == c).sum())
    for i, n in enumerate(ds["input"].values.tolist()):
        best: dict[str, Any] = {"full_turns": int(ds["full_turn"].values[..., i].sum())}
        for f in ("widest_free_ii", "certified_widest_free_ii"):
            v = ds[f].values[..., i] if f in ds else np.array([np.nan])
            if np.isfinite(v).any():
                w = np.unravel_index(int(np.nanargmax(v)), v.shape)
                best[f] = {"value": float(v[w]), "design": at(tuple(int(x) for x in w))}
        if "certified_full_turn" in ds:
            best["certified_full_turns"] = int(ds["certified_full_turn"].values[..., i].sum())
        out["best"][str(n)] = best
    for f in ("min_transmission", "free_tilt", "gci"):
        m = ds[f].values if f in ds else np.array([np.nan])
        if np.isfinite(m).any():
            w = np.unravel_index(int(np.nanargmax(m)), m.shape)
            out[f] = {"value": float(m[w]), "design": at(tuple(int(x) for x in w))}
    return out


__all__ = [
    "DEFAULTS",
    "FUNCTIONS",
    "FamilySpec",
    "build",
    "dimensions",
    "empty_dataset",
    "evaluate",
    "evaluate_points",
    "family_data",
    "family_name",
    "family_spec",
    "parse_dim",
    "parse_set",
    "pose_candidates",
    "run_family_design",
    "summarize",
    "transmission_stats",
]
