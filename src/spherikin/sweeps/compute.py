"""A sweep or a map, computed: poses and analysis chunk by chunk, then located, traced.

:func:`run` checks the arguments, takes its Dataset from the runner
(:mod:`spherikin.sweeps.runner`: new or resumed), fills it chunk by chunk with
:func:`compute_chunk` (poses on the branch and the batched analysis), then locates the
singular poses of a sweep (:func:`~spherikin.sweeps.locate.locate_1d`) or traces the
curves of a map (:func:`~spherikin.sweeps.curves.trace_curves`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..backends import analyze_poses
from ..backends.crossing import MAX_INPUTS, type_i_crossings
from ..backends.jit import HAVE_NUMBA
from ..kinematics.angles import point_paths
from ..kinematics.velocity import is_square
from ..model import Mechanism
from ..tolerances import LOCATE_XTOL
from . import runner
from .curves import Seeds, block_seeds, join_seeds, trace_seeds
from .dataset import angle_values, curve_vars, layout, open_dataset, singular_vars
from .grid import SweepSpec, check_spec, input_vectors, row_chunks
from .locate import Brackets, SingularPose, brackets_1d, locate_brackets, merge_located
from .measures import type_i_crossing
from .poser import Poser
from .stream import GridFile

FloatArray = NDArray[np.float64]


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


def chunk_variables(mech: Mechanism, spec: SweepSpec, poser: Poser, rows: slice) -> dict[str, NDArray[Any]]:
    """Every stored variable of one chunk of rows of the grid (the layout of
    :func:`~spherikin.sweeps.dataset.layout`), self-contained: the signed measures'
    steps from the previous row are computed from that row's pose, recomputed here.

    Each variable is an array of its stored type, written to the file as it is: the
    analysis's rows (views of the kernel's output), the angles and points in one pass
    over the poses (:func:`~spherikin.sweeps.dataset.angle_values`), the signed type I
    measures in one pass over W (:func:`spherikin.backends.crossing.type_i_crossings`
    where numba is installed, else :func:`~spherikin.sweeps.measures.type_i_crossing`).

    Returns
    -------
    dict of ndarray
        Shape (rows, [n_1]) each (``point_<k>``: (rows, [n_1], 3)).
    """
    lo = rows.start
    ext = slice(lo - 1, rows.stop) if lo > 0 else rows
    skip = 1 if lo > 0 else 0
    vec = input_vectors(mech, spec, ext)
    axes, _ = poser.poses(vec)
    out = analyze_poses(mech, axes, spec.tol, signed=True)
    w, f2 = out.pop("W"), out.pop("f_II")
    values: dict[str, NDArray[Any]] = {k: v[skip:] for k, v in out.items()}
    values["branch"] = np.where(values["assembled"], np.int32(poser.branch), np.int32(-1))
    ax = axes[skip:]
    with np.errstate(invalid="ignore"):
        values.update(angle_values(mech, ax, spec.points))
        if is_square(mech) and HAVE_NUMBA and w.shape[-1] <= MAX_INPUTS:
            g_self, step0, step1 = type_i_crossings(w[skip:], w[0] if skip else None, len(spec.axes) == 2)
            values["signed_II"] = f2[skip:]
            values["signed_I"] = g_self
            values[f"signed_I_step_{spec.axes[0].name}"] = step0
            if step1 is not None:
                values[f"signed_I_step_{spec.axes[1].name}"] = step1
        elif is_square(mech):
            wr = w[skip:]
            values["signed_II"] = f2[skip:]
            values["signed_I"] = type_i_crossing(wr, wr)
            step0 = np.full(wr.shape[:-2], np.nan)
            step0[1:] = type_i_crossing(wr[:-1], wr[1:])
            if skip:
                step0[0] = type_i_crossing(w[0], wr[0])
            values[f"signed_I_step_{spec.axes[0].name}"] = step0
            if len(spec.axes) == 2:
                step1 = np.full(wr.shape[:-2], np.nan)
                step1[:, 1:] = type_i_crossing(wr[:, :-1], wr[:, 1:])
                values[f"signed_I_step_{spec.axes[1].name}"] = step1
    return values


def run(
    mech: Mechanism,
    spec: SweepSpec,
    out: str | os.PathLike[str] | None = None,
    *,
    resume: bool = False,
    chunk_points: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    curves: bool = True,
    curve_step: float = 0.02,
    scheduler: Any = None,
) -> Any:
    """Compute a sweep (one swept input) or a map (two), streamed to NetCDF.

    The grid is computed in chunks of whole rows of the first swept input; each chunk
    is written to the file as it finishes (:class:`~spherikin.sweeps.stream.GridFile`),
    so memory does not grow with the grid. Then the singular poses of a sweep are
    located (Brent's method on the brackets the stored signed measures give) or the
    curves of a map traced (from the seeds on the grid's edges), reading the file back
    a chunk at a time.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    out : path, optional
        The NetCDF file, written as ``OUT.part-PID`` and renamed over ``OUT`` at the end
        or after an interruption (KeyboardInterrupt or any exception: the rows computed
        so far, ``computed`` true there, attribute ``complete`` 0) before the exception
        propagates. Without it, the result is computed in a temporary file and returned
        in memory.
    resume : bool
        Continue the file `out`: keep its computed rows, compute the rest, then locate
        the singular poses and trace the curves. The file must come from the same
        mechanism and arguments.
    chunk_points : int, optional
        Samples per chunk (whole rows of the first swept input); default 65536 for a
        sweep, 262144 for a map.
    progress : callable (stage, done, total), optional
        Stages ``"poses"`` (samples computed, of the grid's), ``"locate"`` (brackets
        searched), ``"curves"`` (seed points of the grid used up). May raise to
        interrupt.
    checkpoint_seconds : float
        Unused (each chunk is flushed to the file as it is written); kept for callers.
    curves : bool
        Trace the curves of a map.
    curve_step : float
        Largest continuation step, as a fraction of the map's larger side.
    scheduler : str or dask.distributed.Client, optional
        Compute the chunks on a dask.distributed cluster (an address, a Client, or
        ``"local"`` for a LocalCluster on this machine); this process writes them.

    Returns
    -------
    xarray.Dataset
        The layout of :mod:`spherikin.sweeps`; read lazily (dask) from `out`, or in
        memory without `out`.

    Raises
    ------
    InputError
        For bad arguments; ResumeError where `out` was made by another sweep.
    """
    import shutil
    import tempfile

    del checkpoint_seconds
    check_spec(mech, spec)
    if out is not None:
        runner.check_out(out)
    poser = Poser(mech, spec.branch)
    lay = layout(mech, spec, poser)
    chunks = row_chunks(spec, chunk_points or (65536 if len(spec.axes) == 1 else 262144))
    rows_per = chunks[0].stop - chunks[0].start
    tmpdir = tempfile.mkdtemp(prefix="spherikin-") if out is None else None
    path = os.path.join(tmpdir, "sweep.nc") if tmpdir is not None else os.fspath(out)  # type: ignore[arg-type]
    try:
        grid = GridFile.resume(path, lay, rows_per) if resume else GridFile.create(path, lay, rows_per)
    except BaseException:
        if tmpdir is not None:
            shutil.rmtree(tmpdir, ignore_errors=True)
        raise
    per_row = int(np.prod(spec.shape[1:])) if len(spec.axes) > 1 else 1
    try:
        done_rows = grid.computed_rows(chunks)
        todo = [k for k, d in enumerate(done_rows) if not d]
        total = int(np.prod(spec.shape))
        done = total - sum((chunks[k].stop - chunks[k].start) * per_row for k in todo)
        if progress is not None:
            progress("poses", done, total)
        for k, values in _computed(mech, spec, poser, chunks, todo, scheduler):
            grid.write(chunks[k], values)
            done += (chunks[k].stop - chunks[k].start) * per_row
            if progress is not None:
                progress("poses", done, total)
        found, traced = _locate_or_trace(mech, spec, poser, grid, chunks, progress, curves, curve_step)
        grid.finish(singular_vars(mech, found), curve_vars(spec, traced),
                    {"complete": 1, "curve_method": "continuation" if poser.closed else "grid edges",
                     "locate_xtol_rad": LOCATE_XTOL})
    except BaseException:
        if tmpdir is not None:
            grid.discard()
            shutil.rmtree(tmpdir, ignore_errors=True)
        else:
            grid.close(complete=False)
        raise
    if tmpdir is not None:
        try:
            return open_dataset(path, lazy=False)
        finally:
            shutil.rmtree(tmpdir, ignore_errors=True)
    return open_dataset(path, lazy=True)


def _computed(mech: Mechanism, spec: SweepSpec, poser: Poser, chunks: list[slice], todo: Sequence[int],
              scheduler: Any) -> Iterator[tuple[int, dict[str, NDArray[Any]]]]:
    """The chunks `todo`, computed here in order or on a dask.distributed cluster (as
    they finish)."""
    if scheduler in (None, "inline"):
        for k in todo:
            yield k, chunk_variables(mech, spec, poser, chunks[k])
        return
    client, release = runner.dask_client(scheduler)
    futures: list[Any] = []
    try:
        from dask.distributed import as_completed

        futures = [client.submit(_remote_chunk, mech, spec, chunks[k], k, pure=False) for k in todo]
        for future in as_completed(futures):
            k, values = future.result()
            yield k, values
    finally:
        for f in futures:
            f.cancel()
        release()


def _remote_chunk(mech: Mechanism, spec: SweepSpec, rows: slice, k: int) -> tuple[int, dict[str, NDArray[Any]]]:
    """One chunk on a worker (its own Poser: the branch is part of the spec)."""
    return k, chunk_variables(mech, spec, Poser(mech, spec.branch), rows)


def _locate_or_trace(mech: Mechanism, spec: SweepSpec, poser: Poser, grid: GridFile, chunks: list[slice],
                     progress: Callable[[str, int, int], None] | None, curves: bool,
                     curve_step: float) -> tuple[list[SingularPose], list[tuple[str, FloatArray]]]:
    """The singular poses of a sweep or the curves of a map, from the stored signed
    measures read back a chunk at a time."""
    if not is_square(mech) or (len(spec.axes) == 2 and not curves):
        return [], []
    d0 = spec.axes[0].name
    if len(spec.axes) == 1:
        a = spec.axes[0]
        names = ["assembled", "signed_I", f"signed_I_step_{d0}", "signed_II"]
        parts: list[Brackets] = []
        last: dict[str, NDArray[Any]] | None = None
        for rows, v in grid.chunks_of(chunks, names):
            ok, gs, gt, f2 = (v[n] for n in names)
            if last is not None:
                ok, gs, gt, f2 = (np.concatenate([last[n], x]) for n, x in zip(names, (ok, gs, gt, f2)))
                parts.append(brackets_1d(ok, gs, gt, f2).shifted(rows.start - 1))
            else:
                parts.append(brackets_1d(ok, gs, gt, f2).shifted(rows.start))
            last = {n: x[-1:] for n, x in zip(names, (ok, gs, gt, f2))}
        brackets = Brackets.join(parts)
        total = len(brackets.type_i) + len(brackets.type_ii) + len(brackets.folds)
        if progress is not None:
            progress("locate", 0, total)
        base = input_vectors(mech, spec, slice(0, 1))[0].copy()
        index = mech.inputs.index(a.name)
        roots = locate_brackets(mech, poser, base, index, brackets, lambda k: math.radians(a.start + a.step * k))
        found = merge_located(mech, poser, base, index, roots, spec.tol)
        if progress is not None:
            progress("locate", total, total)
        return found, []
    d1 = spec.axes[1].name
    names = ["assembled", "signed_I", f"signed_I_step_{d0}", f"signed_I_step_{d1}", "signed_II"]
    seeds: list[Seeds] = []
    prev: dict[str, NDArray[Any]] | None = None
    for rows, v in grid.chunks_of(chunks, names):
        block = {"ok": v["assembled"], "g_self": v["signed_I"], "step0": v[f"signed_I_step_{d0}"],
                 "step1": v[f"signed_I_step_{d1}"], "f2": v["signed_II"]}
        seeds.append(block_seeds(spec, rows.start, block, prev))
        prev = {k: block[k][-1:] for k in ("ok", "g_self", "f2")}
    traced = trace_seeds(mech, poser, spec, join_seeds(seeds), curve_step,
                         None if progress is None else (lambda d, t: progress("curves", d, t)))
    return [], traced


__all__ = ["chunk_variables", "compute_chunk", "run"]
