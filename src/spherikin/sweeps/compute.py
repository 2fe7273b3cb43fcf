"""A sweep or a map, computed: poses and analysis chunk by chunk, then located, traced.

:func:`run` checks the arguments, takes its Dataset from the runner
(:mod:`spherikin.sweeps.runner`: new or resumed), fills it chunk by chunk with
:func:`compute_chunk` (poses on the branch and the batched analysis), then locates the
singular poses of a sweep (:func:`~spherikin.sweeps.locate.locate_1d`) or traces the
curves of a map (:func:`~spherikin.sweeps.curves.trace_curves`).
"""

from __future__ import annotations

import json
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
from .curves import trace_seeds
from .dataset import angle_values, curve_vars, layout, open_dataset, singular_vars, summary_dict
from .digest import Digest
from .grid import SweepSpec, check_spec, input_vectors, row_chunks
from .locate import SingularPose, locate_brackets, merge_located
from .measures import type_i_crossing
from .poser import Poser
from .stream import GridFile, OutLock, WriteError, finished, write_error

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


#: Samples per chunk by default: a sweep's and a map's on the closed form (fast), and
#: where the poses need the numeric position analysis (slow: a chunk, and so a
#: checkpoint, every few seconds).
CHUNK_POINTS = {"sweep": 65536, "map": 262144, "numeric": 1024}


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
    so memory does not grow with the grid, and what the summary and the location of
    singular poses need is kept from it (:class:`~spherikin.sweeps.digest.Digest`).
    Then the singular poses of a sweep are located (Brent's method on the brackets the
    signed measures give) or the curves of a map traced (from the seeds on the grid's
    edges).

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    out : path, optional
        The NetCDF file, written as ``OUT.part-PID`` and renamed over ``OUT`` at the end
        or after an interruption (KeyboardInterrupt or any exception: the rows computed
        so far, ``computed`` true there, attribute ``complete`` 0) before the exception
        propagates. Every `checkpoint_seconds` ``OUT`` is replaced by a copy of what is
        computed, so that a process killed outright loses at most that much. Two runs
        on one ``OUT`` are refused (a lock, ``OUT.lock``). Without `out`, the result is
        computed in a temporary file and returned in memory.
    resume : bool
        Continue the file `out`: keep its computed chunks (read, not recomputed),
        compute the rest, then locate the singular poses and trace the curves. A
        complete file is returned as it is. The file must come from the same mechanism
        and arguments.
    chunk_points : int, optional
        Samples per chunk (whole rows of the first swept input); default
        :data:`CHUNK_POINTS`: 65536 for a sweep, 262144 for a map, 1024 where the poses
        need the numeric position analysis.
    progress : callable (stage, done, total), optional
        Stages ``"poses"`` (samples computed, of the grid's), ``"locate"`` (brackets
        searched), ``"curves"`` (seed points of the grid used up). May raise to
        interrupt.
    checkpoint_seconds : float
        The least time between checkpoints of `out` (each at least twenty times as
        long as the last copy took).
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
        For bad arguments, or where `out` cannot be written; ResumeError where `out` was
        made by another sweep.
    """
    import shutil
    import tempfile

    tmpdir = tempfile.mkdtemp(prefix="spherikin-") if out is None else None
    path = os.path.join(tmpdir, "sweep.nc") if tmpdir is not None else os.fspath(out)  # type: ignore[arg-type]
    try:
        run_file(mech, spec, path, resume=resume, chunk_points=chunk_points, progress=progress,
                 checkpoint_seconds=checkpoint_seconds, curves=curves, curve_step=curve_step, scheduler=scheduler)
        if tmpdir is not None:
            return open_dataset(path, lazy=False)
    finally:
        if tmpdir is not None:
            shutil.rmtree(tmpdir, ignore_errors=True)
    return open_dataset(path, lazy=True)


def run_file(
    mech: Mechanism,
    spec: SweepSpec,
    out: str | os.PathLike[str],
    *,
    resume: bool = False,
    chunk_points: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    curves: bool = True,
    curve_step: float = 0.02,
    scheduler: Any = None,
) -> dict[str, Any]:
    """:func:`run` to the file `out`, giving its summary instead of the Dataset.

    The summary (:func:`~spherikin.sweeps.dataset.summarize`'s) is taken from the
    chunks as they are computed: the file is not read back, and neither xarray nor
    dask is imported.

    Returns
    -------
    dict
        As :func:`~spherikin.sweeps.dataset.summarize`, and ``branch_method``.
    """
    check_spec(mech, spec)
    runner.check_out(out)
    poser = Poser(mech, spec.branch)
    lay = layout(mech, spec, poser)
    kind = "numeric" if not poser.closed else ("sweep" if len(spec.axes) == 1 else "map")
    chunks = row_chunks(spec, chunk_points or CHUNK_POINTS[kind])
    path = os.fspath(out)
    if scheduler not in (None, "inline"):  # reached before the file is touched, or refused
        scheduler = runner.dask_client(scheduler)
    try:
        with OutLock(path):
            return _run_locked(mech, spec, poser, lay, chunks, path, resume, progress, checkpoint_seconds, curves,
                               curve_step, scheduler)
    finally:
        if isinstance(scheduler, tuple):
            scheduler[1]()


def _run_locked(mech: Mechanism, spec: SweepSpec, poser: Poser, lay: Any, chunks: list[slice], path: str,
                resume: bool, progress: Callable[[str, int, int], None] | None, checkpoint_seconds: float,
                curves: bool, curve_step: float, scheduler: Any) -> dict[str, Any]:
    """:func:`run_file` while holding the file's lock."""
    rows_per = chunks[0].stop - chunks[0].start
    if resume:
        ended = finished(path, lay)
        if ended is not None:
            return {**ended, "branch_method": lay.attrs["branch_method"]}
    grid = GridFile.resume(path, lay, rows_per) if resume else GridFile.create(path, lay, rows_per)
    signs = is_square(mech) and (len(spec.axes) == 1 or curves)
    digest = Digest(spec, lay, signs)
    try:
        summary = _fill(mech, spec, poser, grid, digest, chunks, progress, checkpoint_seconds, curves,
                        curve_step, scheduler)
    except (WriteError, OSError) as exc:  # the part file may be broken: keep the last checkpoint
        grid.discard()
        if isinstance(exc, WriteError):
            raise
        raise write_error(path, exc) from None
    except BaseException:
        grid.close(complete=False, attrs={"summary": json.dumps(digest.tally.as_dict())})
        raise
    return {**summary, "branch_method": lay.attrs["branch_method"]}


def _fill(mech: Mechanism, spec: SweepSpec, poser: Poser, grid: GridFile, digest: Digest, chunks: list[slice],
          progress: Callable[[str, int, int], None] | None, checkpoint_seconds: float, curves: bool,
          curve_step: float, scheduler: Any) -> dict[str, Any]:
    """Compute the chunks not done, locate or trace, finish the file; its summary."""
    per_row = int(np.prod(spec.shape[1:])) if len(spec.axes) > 1 else 1
    done_rows = grid.computed_rows(chunks)
    todo = [k for k, d in enumerate(done_rows) if not d]
    for k, d in enumerate(done_rows):  # an earlier run's chunks: read, not recomputed
        if d:
            digest.add(k, chunks[k], grid.read(digest.needs(), chunks[k]))
    total = int(np.prod(spec.shape))
    done = total - sum((chunks[k].stop - chunks[k].start) * per_row for k in todo)
    if progress is not None:
        progress("poses", done, total)
    for k, values in _computed(mech, spec, poser, chunks, todo, scheduler):
        grid.write(chunks[k], values)
        digest.add(k, chunks[k], values)
        done += (chunks[k].stop - chunks[k].start) * per_row
        if grid.due(checkpoint_seconds) and done < total:
            grid.checkpoint({"summary": json.dumps(digest.tally.as_dict())})
        if progress is not None:
            progress("poses", done, total)
    found, traced = _locate_or_trace(mech, spec, poser, digest, progress, curves, curve_step)
    counts = digest.tally.as_dict()
    attrs = {"complete": 1, "curve_method": "continuation" if poser.closed else "grid edges",
             "locate_xtol_rad": LOCATE_XTOL, "summary": json.dumps(counts)}
    sing, cv = singular_vars(mech, found), curve_vars(spec, traced)
    grid.finish(sing, cv, attrs)
    lay = grid.layout
    at_file = {n: float(v.attrs.get("at_file", np.nan)) for n in mech.inputs for v in lay.variables
               if v.name == f"angle_{n}"}
    return summary_dict(counts, {**lay.attrs, **attrs}, at_file, {n: x[1] for n, x in sing.items()},
                        cv["curve_id"][1], cv["curve_type"][1])


def _computed(mech: Mechanism, spec: SweepSpec, poser: Poser, chunks: list[slice], todo: Sequence[int],
              scheduler: Any) -> Iterator[tuple[int, dict[str, NDArray[Any]]]]:
    """The chunks `todo`, computed here in order, or on a dask.distributed cluster (as
    they finish) where `scheduler` is a (client, release) of
    :func:`~spherikin.sweeps.runner.dask_client` (released at the end)."""
    if scheduler in (None, "inline"):
        for k in todo:
            yield k, chunk_variables(mech, spec, poser, chunks[k])
        return
    client, release = scheduler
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


def _locate_or_trace(mech: Mechanism, spec: SweepSpec, poser: Poser, digest: Digest,
                     progress: Callable[[str, int, int], None] | None, curves: bool,
                     curve_step: float) -> tuple[list[SingularPose], list[tuple[str, FloatArray]]]:
    """The singular poses of a sweep or the curves of a map, from the brackets and
    seeds the chunks gave."""
    if not digest.signs:
        return [], []
    if len(spec.axes) == 1:
        a = spec.axes[0]
        brackets = digest.brackets()
        total = len(brackets.type_i) + len(brackets.type_ii) + len(brackets.folds)
        if progress is not None:
            progress("locate", 0, total)
        base = input_vectors(mech, spec, slice(0, 1))[0].copy()
        index = mech.inputs.index(a.name)
        roots = locate_brackets(mech, poser, base, index, brackets, lambda k: math.radians(a.start + a.step * k),
                                (math.radians(a.start), math.radians(a.start + a.step * (a.size - 1))))
        found = merge_located(mech, poser, base, index, roots, spec.tol)
        if progress is not None:
            progress("locate", total, total)
        return found, []
    traced = trace_seeds(mech, poser, spec, digest.seeds(), curve_step,
                         None if progress is None else (lambda d, t: progress("curves", d, t)))
    return [], traced


__all__ = ["CHUNK_POINTS", "chunk_variables", "compute_chunk", "run", "run_file"]
