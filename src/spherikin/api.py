"""The public entry points of spherikin, one per task a user has.

Everything here is re-exported by :mod:`spherikin` (``import spherikin``): load a
mechanism, analyse one pose, solve a pose, trace a path, list the assembly modes, sweep
one input, map two, and run a design grid. Angles are radians unless a keyword says
otherwise (``degrees=True``); the NetCDF datasets keep degrees in their coordinates, as
the command line does.

Examples
--------
>>> import math, spherikin
>>> mech = spherikin.load_mechanism("four-bar")
>>> spherikin.analyze(mech, {"A": math.radians(30)}).singularity.type
'none'
>>> path = spherikin.trace(mech, {"A": [0.0, 0.1, 0.2]})
>>> path.type
('none', 'none', 'none')
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from numpy.typing import ArrayLike

from .analysis import PathAnalysis, analyze_path, check_tol
from .checks import check_arguments, check_mechanism
from .designs import DesignSpec, default_inputs, parse_parameter, run_design
from .errors import InputError
from .model import Mechanism
from .position import AssemblyModes, find_assembly_modes, trace_path
from .sweeps import Axis, run, spec_from_ranges
from .tolerances import TOL

Range = tuple[float, float, float]


def trace(mech: Mechanism, path: Mapping[str, ArrayLike], *, tol: float = TOL,
          progress: Callable[[int, int], None] | None = None,
          points: Sequence[tuple[str, Sequence[float]]] = ()) -> PathAnalysis:
    """Follow a path of inputs on the branch of the file's pose and analyse every step.

    Parameters
    ----------
    mech : Mechanism
    path : mapping of str to array_like, shape (n,)
        Input joint -> offsets from the file's pose per step (radians); inputs not named
        stay at 0.
    tol : float
        Tolerance of the singularity conditions.
    progress : callable (done, total), optional
        Called as the path is followed, then as the steps are analysed.
    points : sequence of (link, (x, y, z))
        Points fixed to links (given at the file's pose, frame coordinates) whose paths on
        the sphere, the spherical coupler curves, are returned in ``points``.

    Returns
    -------
    PathAnalysis
        ``path`` (the poses: :class:`~spherikin.position.PathResult`, with the dead
        centres met), and per step ``ratio``, ``type`` and ``error``; ``angles`` (joint
        angles, ψ, transmission angles, radians) and ``points``.
    """
    check_arguments(mech, tol)
    for link, _ in points:
        if link not in mech.link_index:
            raise InputError(f"no such link; links are {', '.join(mech.links)}", "trace_point", key=link)
    return analyze_path(mech, trace_path(mech, path, progress=progress), tol, progress=progress, points=points)


def modes(mech: Mechanism, inputs: Mapping[str, float] | None = None, *, method: str = "auto",
          seed: int | None = 0) -> AssemblyModes:
    """Every assembly mode (pose) of the mechanism for given inputs.

    Parameters
    ----------
    mech : Mechanism
    inputs : mapping of str to float, optional
        Input joint -> offset from the file's pose (radians); default the file's inputs.
    method : {"auto", "closed form", "numeric"}
    seed : int or None
        Seed of the numeric multi-start search.

    Returns
    -------
    AssemblyModes
    """
    check_mechanism(mech)
    if inputs is not None and not isinstance(inputs, Mapping):
        raise InputError(f"expected a mapping of input names to radians, got {type(inputs).__name__}", "inputs")
    return find_assembly_modes(mech, dict(inputs or {}), method=method, seed=seed)  # type: ignore[arg-type]


def _degrees(ranges: Mapping[str, Sequence[float]], degrees: bool, argument: str) -> dict[str, Range]:
    out: dict[str, Range] = {}
    for name, r in ranges.items():
        values = tuple(float(v) for v in r)
        if len(values) != 3:
            raise InputError(f"expected (start, stop, step), got {tuple(r)!r}", argument, key=name)
        out[name] = values if degrees else tuple(math.degrees(v) for v in values)  # type: ignore[assignment]
    return out


def sweep(mech: Mechanism, ranges: Mapping[str, Sequence[float]], *, held: Mapping[str, float] | None = None,
          degrees: bool = False, branch: int | None = None, tol: float = TOL,
          out: str | os.PathLike[str] | None = None, resume: bool = False, curves: bool = True,
          progress: Callable[[str, int, int], None] | None = None,
          points: Sequence[tuple[str, Sequence[float]]] = ()) -> Any:
    """Sweep one input (or map two) on one assembly branch and locate every singularity.

    Parameters
    ----------
    mech : Mechanism
    ranges : mapping of str to (start, stop, step)
        The swept inputs, one (a sweep) or two (a map), as offsets from the file's pose;
        the stop is included.
    held : mapping of str to float, optional
        Offsets of the other inputs.
    degrees : bool
        `ranges` and `held` are in degrees (default radians).
    branch : int, optional
        Closed-form assembly mode (default: the file's).
    tol : float
    out : path, optional
        Also write the dataset there (NetCDF), with checkpoints; see `resume`.
    resume : bool
        Complete an interrupted `out`.
    curves : bool
        Trace the singularity curves of a map.
    progress : callable (stage, done, total), optional
    points : sequence of (link, (x, y, z))
        Points fixed to links (at the file's pose, frame coordinates) whose paths, the
        spherical coupler curves, are stored as ``point_1``, ``point_2``, ...

    Returns
    -------
    xarray.Dataset
        The layout of docs/json.md, "Sweep, map and design files", with the joint angles
        (``angle_<joint>``), ``output_angle`` (ψ) and ``transmission_<joint>`` in degrees.

    Examples
    --------
    >>> import spherikin
    >>> ds = spherikin.sweep(spherikin.load_mechanism("four-bar"), {"A": (-180, 180, 10)}, degrees=True)
    >>> ds["ratio"].shape
    (37,)
    """
    check_arguments(mech, tol)
    deg = _degrees(ranges, degrees, "ranges")
    hold = {k: (float(v) if degrees else math.degrees(float(v))) for k, v in (held or {}).items()}
    return run(mech, spec_from_ranges(deg, hold, tol, branch, points), out, resume=resume, progress=progress,
               curves=curves)


def map(mech: Mechanism, ranges: Mapping[str, Sequence[float]], **options: Any) -> Any:
    """The singularity map of two inputs: :func:`sweep` with two ranges (and its options).

    Raises
    ------
    InputError
        Unless exactly two inputs are swept.
    """
    if len(ranges) != 2:
        raise InputError(f"a map sweeps two inputs, got {len(ranges)}", "ranges")
    return sweep(mech, ranges, **options)


def design(mech: Mechanism | str, parameters: Mapping[str, Sequence[float]] | None = None,
           inputs: Mapping[str, Sequence[float]] | None = None, *, degrees: bool = False, tol: float = TOL,
           step: float | None = None, out: str | os.PathLike[str] | None = None, scheduler: Any = "inline",
           chunk: int = 8, resume: bool = False, progress: Callable[[int, int], None] | None = None,
           dims: Mapping[str, Sequence[float]] | None = None, fixed: Mapping[str, float] | None = None,
           certify: float | None = None, wrist: bool = False, wrist_grid: Sequence[float] | None = None) -> Any:
    """A design grid: for every combination of joint-axis angles (or of a family's
    dimensions), the singularity-free range of each input (dask.distributed where a
    scheduler is given).

    Parameters
    ----------
    mech : Mechanism or str
        A mechanism, or with `dims` a family of ``spherikin new`` (``"four-bar"``, ...).
    parameters : mapping of str to (start, stop, step)
        ``"JOINT.polar"`` or ``"JOINT.azimuth"`` -> the range of that spherical angle of
        the joint's axis in the file's pose.
    dims : mapping of str to (start, stop, step), optional
        With a family: its dimensions (:mod:`spherikin.design_dims`) and their ranges;
        the Dataset is then that of docs/json.md, "design in a family's dimensions".
    fixed : mapping of str to float, optional
        With a family: dimensions held at a value (signs such as ``branch``: +1 or -1).
    inputs : mapping of str to (start, stop, step), optional
        The range swept per design (it must contain 0); default every input over a full
        turn in steps of `step`.
    degrees : bool
        Angles in degrees (default radians).
    tol : float
    step : float, optional
        Step of the default input ranges (default 2 degrees).
    out : path, optional
    scheduler : str, distributed.Client, None or "inline"
        ``"inline"`` (default) runs here; None starts a LocalCluster; an address or a
        client uses that cluster.
    chunk : int
        Designs per task.
    resume : bool
    progress : callable (done, total), optional
    certify : float, optional
        Also prove each design's widest type II-free interval (``certified_widest_free_ii``,
        ``certified_full_turn``; :func:`spherikin.certify`), boxes down to this width
        (radians, degrees with `degrees`).
    wrist : bool
        With a wrist family (three inputs, a link's rotation the output: ``"3-rrr"``,
        ``"3-rrp"``), also record each design's ``free_tilt`` (the largest singularity-free
        tilt about home, degrees), ``free_tilt_lower_bound`` and ``gci`` (the global
        conditioning index) in the file's working mode, on the workspace grid `wrist_grid`
        (``spherikin design --wrist``).
    wrist_grid : (tilt stop, tilt step, azimuth step), optional
        With `wrist`: the workspace grid of each design (tilt from 0, azimuth from -180 to
        180 degrees, torsion 0), radians (degrees with `degrees`); default 90, 3 and 10
        degrees (``--wrist-grid``).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        ``"wrist"`` without `dims` or for a family that is not a wrist; ``"wrist_grid"``
        without `wrist`, or not three angles (a tilt stop in (0, 180] degrees, positive
        steps).
    """
    check_tol(tol)
    width = None if certify is None else _angle(certify, degrees)
    if wrist_grid is not None and not wrist:
        raise InputError("a wrist grid is that of wrist=True", "wrist_grid", value=wrist_grid)
    if dims is not None:
        grid = _wrist_grid(wrist_grid, degrees) if wrist else None
        return _family_design(mech, dims, fixed, inputs, degrees, tol, step, out, scheduler, chunk, resume, progress,
                              width, grid)
    if wrist:
        raise InputError("wrist measures are recorded over a family's dimensions: give dims", "wrist")
    if not isinstance(mech, Mechanism) or parameters is None:
        raise InputError("expected a Mechanism and parameters, or a family name and dims", "parameters")
    params = tuple(parse_parameter(f"{name}={a!r}:{b!r}:{c!r}", mech)
                   for name, (a, b, c) in _degrees(parameters, degrees, "parameters").items())
    given = {n: Axis(n, *r) for n, r in _degrees(inputs or {}, degrees, "inputs").items()}
    step_deg = 2.0 if step is None else (float(step) if degrees else math.degrees(float(step)))
    spec = DesignSpec(params, default_inputs(mech, given, step_deg), tol, width)
    return run_design(mech, spec, out, scheduler=scheduler, chunk=chunk, resume=resume, progress=progress)


def _angle(value: float, degrees: bool) -> float:
    return float(value) if degrees else math.degrees(float(value))


def _wrist_grid(grid: Sequence[float] | None, degrees: bool) -> tuple[float, float, float]:
    """The wrist grid in degrees (:func:`spherikin.design_range.wrist_grid` checks it)."""
    from .design_range import wrist_grid

    if grid is None:
        return wrist_grid(None)
    if isinstance(grid, str) or not isinstance(grid, Sequence) or len(grid) != 3:
        raise InputError("expected (tilt stop, tilt step, azimuth step)", "wrist_grid", value=grid)
    try:
        values = [_angle(v, degrees) for v in grid]
    except (TypeError, ValueError):
        raise InputError("expected (tilt stop, tilt step, azimuth step) as numbers", "wrist_grid",
                         value=grid) from None
    return wrist_grid(values)


def _fixed_texts(fixed: Mapping[str, float] | None, degrees: bool) -> list[str]:
    from .design_dims import SIGNS

    return [f"{k}={float(v) if k.replace('-', '_') in SIGNS else _angle(v, degrees)!r}"
            for k, v in (fixed or {}).items()]


def _family_design(family: Any, dims: Mapping[str, Sequence[float]], fixed: Mapping[str, float] | None,
                   inputs: Mapping[str, Sequence[float]] | None, degrees: bool, tol: float, step: float | None,
                   out: Any, scheduler: Any, chunk: int, resume: bool, progress: Any,
                   certify: float | None = None, wrist: tuple[float, float, float] | None = None) -> Any:
    from .design_dims import family_spec, run_family_design

    texts = [f"{k}={_angle(a, degrees)!r}:{_angle(b, degrees)!r}:{_angle(c, degrees)!r}"
             for k, (a, b, c) in dims.items()]
    ranges = {n: tuple(r) for n, r in _degrees(inputs or {}, degrees, "inputs").items()}
    step_deg = 2.0 if step is None else _angle(step, degrees)
    spec, mech = family_spec(str(family), texts, _fixed_texts(fixed, degrees), ranges, tol, step_deg,  # type: ignore[arg-type]
                             certify=certify, wrist=wrist)
    return run_family_design(spec, mech, out, scheduler=scheduler, chunk=chunk, resume=resume, progress=progress)


def optimize(family: str, dims: Mapping[str, Sequence[float]], *, objective: str = "widest_free_ii",
             constraints: Sequence[str] = (), fixed: Mapping[str, float] | None = None,
             inputs: Mapping[str, Sequence[float]] | None = None, degrees: bool = False, tol: float = TOL,
             seed: int = 0, maxiter: int = 30, popsize: int = 8, scheduler: Any = "inline", chunk: int = 4,
             out: str | os.PathLike[str] | None = None, history: str | os.PathLike[str] | None = None,
             progress: Callable[[int, float], None] | None = None, certify: float | None = None,
             wrist_grid: Sequence[float] | None = None) -> Any:
    """Optimise a family's dimensions by differential evolution (:mod:`spherikin.design_opt`).

    Parameters
    ----------
    family : str
        A family of ``spherikin new``.
    dims : mapping of str to (lo, hi)
        The dimensions varied and their bounds.
    objective : str
        What is maximised (``spherikin optimize --objective``): ``"widest_free_ii"``,
        ``"widest_free"`` (the widest type II-free or singularity-free interval of the swept
        range, degrees), ``"min_transmission"`` (the smallest transmission margin, degrees),
        ``"conditioning"`` (1 / the condition number at the file pose), or for a wrist
        family (``"3-rrr"``, ``"3-rrp"``) ``"free_tilt"`` (the largest singularity-free
        tilt about home, degrees) and ``"gci"`` (the global conditioning index), both in the
        file's working mode on the workspace grid `wrist_grid`.
    constraints : sequence of str
        ``"full_turn"``.
    fixed, inputs, degrees, tol
        As for :func:`design` with a family.
    seed, maxiter, popsize : int
    scheduler : str, distributed.Client, None or "inline"
        ``"inline"`` (default) evaluates here; None starts a LocalCluster.
    out : path, optional
        The mechanism file of the best design (.yaml or .json).
    history : path, optional
        A NetCDF file of every design evaluated (docs/json.md).
    certify : float, optional
        Prove the best design's widest type II-free intervals (``summary()["certified"]``),
        boxes down to this width (radians, degrees with `degrees`).
    wrist_grid : (tilt stop, tilt step, azimuth step), optional
        With the objective ``"free_tilt"`` or ``"gci"``: the workspace grid of each design
        (tilt from 0, azimuth from -180 to 180 degrees, torsion 0), radians (degrees with
        `degrees`); default 90, 3 and 10 degrees (``--wrist-grid``).

    Returns
    -------
    spherikin.design_opt.Result
        ``best`` (dimension -> degrees, as in files), ``summary()``, every design evaluated.

    Raises
    ------
    InputError
        ``"objective"``: not one of those above, or a wrist's objective for a family that
        is not a wrist; ``"wrist_grid"`` with another objective, or not three angles.
    """
    from pathlib import Path

    from .design_opt import best_file, history_dataset, problem
    from .design_opt import optimize as run_optimize

    check_tol(tol)
    texts = [f"{k}={_angle(a, degrees)!r}:{_angle(b, degrees)!r}" for k, (a, b) in dims.items()]
    ranges = {n: tuple(r) for n, r in _degrees(inputs or {}, degrees, "inputs").items()}
    grid = None if wrist_grid is None else _wrist_grid(wrist_grid, degrees)
    prob = problem(family, texts, _fixed_texts(fixed, degrees), objective, constraints, ranges, tol,  # type: ignore[arg-type]
                   grid)
    result = run_optimize(prob, seed=seed, maxiter=maxiter, popsize=popsize, scheduler=scheduler, chunk=chunk,
                          progress=progress, certify=None if certify is None else _angle(certify, degrees))
    if out is not None:
        Path(out).write_text(best_file(prob, result, Path(out).suffix), encoding="utf-8")
    if history is not None:
        history_dataset(prob, result).to_netcdf(history)
    return result


def ik(mech: Mechanism, rotation: Any = None, *, tt: Sequence[float] | None = None,
       rotvec: Sequence[float] | None = None, direction: Sequence[float] | None = None, degrees: bool = False,
       axis: Sequence[float] | None = None, method: str = "auto", tol: float = TOL) -> Any:
    """Inverse kinematics: every working mode that puts the output at an orientation.

    Parameters
    ----------
    mech : Mechanism
    rotation : array_like (3, 3) or scipy.spatial.transform.Rotation, optional
        The output link's rotation from the file's pose, frame coordinates.
    tt : (phi, theta, sigma), optional
        Or its tilt-and-torsion angles (docs/workspace.md).
    rotvec : (x, y, z), optional
        Or its rotation vector.
    direction : (azimuth, elevation), optional
        A point output's direction instead.
    degrees : bool
        `tt`, `rotvec` and `direction` in degrees (default radians).
    axis : (x, y, z), optional
        The tilt axis (or a point's pole); default as docs/workspace.md says.
    method : {"auto", "numeric"}
    tol : float

    Returns
    -------
    spherikin.workspace.IKResult
        ``working_modes``: per mode its ``branch``, ``inputs`` (offsets, radians), ``type``
        and ``condition_number``; ``as_dict()`` is ``spherikin ik --json``.

    Raises
    ------
    spherikin.workspace.UnreachableOrientationError
        Where a leg cannot close (an AssemblyError).

    Examples
    --------
    >>> import spherikin
    >>> from spherikin import families
    >>> eye = spherikin.mechanism_from_dict(families.agile_eye())
    >>> len(spherikin.ik(eye, tt=(30, 40, 10), degrees=True).working_modes)
    8
    """
    from .workspace import inverse_kinematics

    check_arguments(mech, tol)
    return inverse_kinematics(mech, rotation, tt=tt, rotvec=rotvec, direction=direction, degrees=degrees,
                              axis=axis, method=method, tol=tol)


def certify(mech: Mechanism, inputs: Mapping[str, Sequence[float]] | None = None, *,
            around: Mapping[str, float] | None = None, types: Sequence[str] = ("II",),
            min_width: float | None = None, degrees: bool = False, held: Mapping[str, float] | None = None,
            branch: int | None = None, jobs: int | None = 1,
            progress: Callable[[str, float], None] | None = None) -> Any:
    """Certified singularity-free boxes of inputs (interval proofs, :mod:`spherikin.certify`).

    Parameters
    ----------
    mech : Mechanism
        With the spherical Gruebler count: one that closes one RRR dyad at a time
        (four-bar, slider-crank, 5R, six-bars) is proved on its closed form, any other
        (3-RRR, 3-RRP) on its loop closure (the file's branch).
    inputs : mapping of str to (lo, hi), optional
        The box to pave (offsets from the file's pose).
    around : mapping of str to float, optional
        Instead: the pose about which the largest certified free box is sought.
    types : sequence of {"I", "II"}
    min_width : float, optional
        Boxes are split until no wider (default 0.5 degrees for a box, 0.01 about a pose).
    degrees : bool
        `inputs`, `around`, `held` and `min_width` are in degrees (default radians).
    held : mapping of str to float, optional
        The other inputs.
    branch : int, optional
        Closed-form assembly mode (default the file's).
    jobs : int, optional
        With `inputs`: processes that share the box queue (0: one per core).
    progress : callable (stage, share), optional
        With `inputs`: ``("paving", share of the box's volume decided)`` as boxes are
        decided, then ``("witnesses", share of the open boxes searched)``.

    Returns
    -------
    spherikin.certify.Certificate or spherikin.certify.Around
        In degrees, as the command line (``as_dict()`` is ``spherikin certify --json``).
    """
    from .certify.pave import certify_any

    check_mechanism(mech)
    return certify_any(mech, inputs, around=around, types=types, min_width=min_width, degrees=degrees,
                       held=held, branch=branch, jobs=jobs, progress=progress)


def workspace_map(mech: Mechanism, tilt: Sequence[float] | None = None, azimuth: Sequence[float] | None = None, *,
                  torsion: float | None = None, elevation: Sequence[float] | None = None, mode: str | None = None,
                  degrees: bool = False, axis: Sequence[float] | None = None, tol: float = TOL,
                  out: str | os.PathLike[str] | None = None, curves: bool = True, method: str = "auto",
                  condition_limit: float = 10.0, resume: bool = False,
                  progress: Callable[[str, int, int], None] | None = None) -> Any:
    """The orientation workspace at one torsion, per working mode (``spherikin workspace``).

    Parameters
    ----------
    mech : Mechanism
    tilt, azimuth : (start, stop, step), optional
        The grid (an output link: tilt within [0, pi], default 0 to 90 degrees in steps of
        1; azimuth default -180 to 180 in steps of 2); the stop is included.
    torsion : float, optional
        The torsion of every orientation (default 0).
    elevation : (start, stop, step), optional
        A point output: its elevation (default -90 to 90 degrees in steps of 1), with
        `azimuth`.
    mode : str, optional
        One working mode, e.g. ``"+-+"``; default every one.
    degrees : bool
        The angles are in degrees (default radians).
    axis : (x, y, z), optional
        The tilt axis (a point output: its pole), docs/workspace.md.
    tol : float
    out : path, optional
        Also write the NetCDF file there (written chunk by chunk).
    curves : bool
        Trace the singularity curves.
    method : {"auto", "numeric"}
        "numeric": every leg solved numerically (``--numeric``).
    condition_limit : float
        The condition number of ``ill_conditioned_fraction`` (``--condition-limit``).
    resume : bool
        Complete the file `out` of an interrupted run (``--resume``).
    progress : callable (stage, done, total), optional

    Returns
    -------
    xarray.Dataset
        The layout of docs/json.md, "Workspace files" (degrees in its coordinates);
        ``spherikin.workspace.summarize_workspace(ds)`` is the summary of the command.
    """
    from .workspace import run_workspace, workspace_spec

    check_arguments(mech, tol)
    def deg(r: Sequence[float] | None) -> tuple[float, ...] | None:
        return None if r is None else tuple(float(v) if degrees else math.degrees(float(v)) for v in r)

    sigma = None if torsion is None else (float(torsion) if degrees else math.degrees(float(torsion)))
    spec = workspace_spec(mech, tilt=deg(tilt), azimuth=deg(azimuth), torsion=sigma, elevation=deg(elevation),
                          mode=mode, tol=tol, axis=axis, method=method, condition_limit=condition_limit)
    return run_workspace(mech, spec, out, curves=curves, resume=resume, progress=progress)


def open_dataset(path: str | os.PathLike[str]) -> Any:
    """Open a sweep, map or design file lazily (xarray with dask chunks).

    Returns
    -------
    xarray.Dataset
    """
    from .sweeps import open_dataset as _open

    return _open(path, lazy=True)


__all__ = ["design", "ik", "map", "modes", "open_dataset", "optimize", "sweep", "trace", "workspace_map"]
