"""A sweep or a map, computed: poses and analysis chunk by chunk, then located, traced.

:func:`run` checks the arguments, takes its Dataset from the runner
(:mod:`spherikin.sweeps.runner`: new or resumed), fills it chunk by chunk with
:func:`compute_chunk` (poses on the branch and the batched analysis), then locates the
singular poses of a sweep (:func:`~spherikin.sweeps.locate.locate_1d`) or traces the
curves of a map (:func:`~spherikin.sweeps.curves.trace_curves`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import analyze_poses
from ..kinematics.angles import point_paths
from ..model import Mechanism
from . import runner
from .curves import trace_curves
from .dataset import angle_values, empty_dataset, with_results
from .grid import SweepSpec, check_spec, input_vectors, row_chunks
from .locate import SingularPose, locate_1d
from .poser import Poser

FloatArray = NDArray[np.float64]

#: Poses, output velocities W and type II measures f_II of a chunk's rows.
_Grid = tuple[FloatArray, FloatArray, FloatArray]


def compute_chunk(mech: Mechanism, spec: SweepSpec, poser: Poser, rows: slice) -> tuple[dict[str, Any], FloatArray]:
    """Poses and analysis of one chunk of rows of the grid.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    poser : Poser
        The branch.
    rows : slice
        Rows of the first swept input.

    Returns
    -------
    dict of ndarray
        The grid variables of these rows (shape (rows, [n_1])), ``branch``, the joint
        angles (:func:`~spherikin.sweeps.dataset.angle_values`), ``point_<k>`` (rows,
        [n_1], 3), and ``W``
        (rows, [n_1], 3, n_inputs), ``f_II`` (see
        :func:`~spherikin.backends.analyze_poses` with ``signed=True``).
    axes : ndarray, shape (rows, [n_1,] J, 3)
        The poses, NaN where not assembled.
    """
    vec = input_vectors(mech, spec, rows)
    axes, _ = poser.poses(vec)
    out = analyze_poses(mech, axes, spec.tol, signed=True)
    out["branch"] = np.where(out["assembled"], poser.branch, -1).astype(np.int32)
    with np.errstate(invalid="ignore"):
        out.update(angle_values(mech, axes))
        for k, (link, p) in enumerate(spec.points, start=1):
            out[f"point_{k}"] = point_paths(mech, axes, link, np.asarray(p))
    return out, axes


def run(
    mech: Mechanism,
    spec: SweepSpec,
    out: str | os.PathLike[str] | None = None,
    *,
    resume: bool = False,
    chunk_points: int = 65536,
    progress: Callable[[str, int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    curves: bool = True,
    curve_step: float = 0.02,
) -> Any:
    """Compute a sweep (one swept input) or a map (two) and write it to NetCDF.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    out : path, optional
        The NetCDF file. Written after every `checkpoint_seconds` and at the end,
        atomically; after an interruption (KeyboardInterrupt or any exception) the rows
        computed so far are written (``computed`` true there, attribute ``complete`` 0)
        before the exception propagates.
    resume : bool
        Continue the file `out`: keep its computed rows, compute the rest, then locate
        the singular poses and trace the curves. The file must come from the same
        mechanism and arguments.
    chunk_points : int
        Samples per chunk (whole rows of the first swept input).
    progress : callable (stage, done, total), optional
        Stages ``"poses"`` (samples computed, of the grid's), ``"locate"`` (samples
        searched between, of the sweep's), ``"curves"`` (seed points of the grid used
        up). May raise to interrupt.
    checkpoint_seconds : float
        Seconds between writes of `out` while computing.
    curves : bool
        Trace the curves of a map.
    curve_step : float
        Largest continuation step, as a fraction of the map's larger side.

    Returns
    -------
    xarray.Dataset
        The layout of :mod:`spherikin.sweeps`.

    Raises
    ------
    InputError
        For bad arguments; ResumeError where `out` was made by another sweep.
    """
    check_spec(mech, spec)
    if out is not None:
        runner.check_out(out)
    poser = Poser(mech, spec.branch)
    ds = runner.start(out, spec.as_json(mech), lambda: empty_dataset(mech, spec, poser), resume)
    chunks = row_chunks(spec, chunk_points)
    dim = spec.axes[0].name
    grid: dict[int, _Grid] = {}

    def compute(todo: Sequence[int]) -> Iterator[tuple[int, tuple[dict[str, Any], FloatArray]]]:
        for k in todo:
            yield k, compute_chunk(mech, spec, poser, chunks[k])

    def store(ds: Any, k: int, result: tuple[dict[str, Any], FloatArray]) -> None:
        values, axes = result
        grid[k] = (axes, values.pop("W"), values.pop("f_II"))
        for name, value in values.items():
            if name in ds:
                ds[name][{dim: chunks[k]}] = value
        ds["computed"][{dim: chunks[k]}] = True

    def finish(ds: Any) -> Any:
        whole: _Grid | None = None
        if len(spec.axes) == 1 or curves:  # a map without curves needs no poses any more
            whole = _whole_grid(mech, spec, poser, chunks, grid)
        grid.clear()
        return _locate_or_trace(mech, spec, poser, ds, whole, progress, curves, curve_step)

    computed = ds["computed"].values
    todo = [k for k, rows in enumerate(chunks) if not bool(computed[rows].all())]
    per_row = computed[:1].size
    return runner.run_chunks(
        ds, out, todo, compute, store, total=computed.size,
        progress=None if progress is None else (lambda d, t: progress("poses", d, t)),
        checkpoint_seconds=checkpoint_seconds, finish=finish,
        size=lambda k: (chunks[k].stop - chunks[k].start) * per_row,
    )


def _whole_grid(mech: Mechanism, spec: SweepSpec, poser: Poser, chunks: list[slice], have: dict[int, _Grid]) -> _Grid:
    """Poses, W and f_II of the whole grid (chunks computed in an earlier run: again)."""
    shape = spec.shape
    n_j, n_in = len(mech.joints), len(mech.inputs)
    axes = np.empty((*shape, n_j, 3))
    w = np.empty((*shape, 3, n_in))
    f2 = np.empty(shape)
    for k, rows in enumerate(chunks):
        if k in have:
            part = have.pop(k)
        else:
            values, ax = compute_chunk(mech, spec, poser, rows)
            part = (ax, values["W"], values["f_II"])
        axes[rows], w[rows], f2[rows] = part
    return axes, w, f2


def _locate_or_trace(mech: Mechanism, spec: SweepSpec, poser: Poser, ds: Any, whole: _Grid | None,
                     progress: Callable[[str, int, int], None] | None, curves: bool, curve_step: float) -> Any:
    """The Dataset with the singular poses of a sweep or the curves of a map."""
    found: list[SingularPose] = []
    traced: list[tuple[str, FloatArray]] = []
    if whole is not None:
        axes, w, f2 = whole
        if len(spec.axes) == 1:
            a = spec.axes[0]
            base = input_vectors(mech, spec)[0].copy()
            if progress is not None:
                progress("locate", 0, len(a.radians))
            found = locate_1d(mech, poser, base, mech.inputs.index(a.name), a.radians, axes, spec.tol, w, f2)
            if progress is not None:
                progress("locate", len(a.radians), len(a.radians))
        elif curves:
            traced = trace_curves(mech, poser, spec, axes, spec.tol, curve_step,
                                  None if progress is None else (lambda d, t: progress("curves", d, t)), w, f2)
    return with_results(mech, spec, ds, found, traced, poser.closed)


__all__ = ["compute_chunk", "run"]
