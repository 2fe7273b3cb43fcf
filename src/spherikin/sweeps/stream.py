"""A sweep's or map's NetCDF file, written chunk by chunk, so that memory does not grow.

:class:`GridFile` creates the file of a :class:`~spherikin.sweeps.dataset.Layout` with
every variable chunked along the swept inputs, writes the rows of one chunk at a time
(data first, then ``computed``), reads them back a chunk at a time (to resume), and
adds the located poses and traced curves at the end. It works on ``OUT.part-PID``
beside the file ``OUT`` and renames it over ``OUT`` when the run ends, completed or
interrupted, so that ``OUT`` is always a whole file. At checkpoints (:meth:`checkpoint`)
a copy of the part file, flushed, replaces ``OUT``, so that even a process killed
outright (SIGKILL, a power cut) leaves the last checkpoint. Interrupts are held back
while the file is written (:func:`spherikin.interrupts.deferred_interrupts`). To
resume, the file ``OUT`` is copied byte for byte to the part file and continued there.

:class:`~spherikin.sweeps.lock.OutLock` keeps two runs from writing the same ``OUT``.

The format is NetCDF-4 (HDF5), read by xarray as the Dataset of :mod:`spherikin.sweeps`:
booleans are stored as int8 with the attribute ``dtype = "bool"`` (as xarray writes
them), floats with a NaN fill, strings as variable-length strings.
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import time
from collections.abc import Iterator, Sequence
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..interrupts import deferred_interrupts
from .dataset import Layout, WriteError, write_error
from .lock import OutLock

FloatArray = NDArray[np.float64]

_NC_TYPES = {"float64": "f8", "int8": "i1", "int32": "i4", "bool": "i1"}
#: HDF5's chunk cache of each variable while the file is written: smaller than a chunk,
#: so that a chunk written whole goes straight to the file (not copied into a cache
#: that would grow to 64 MB per variable, nor written with its fill value first).
_CHUNK_CACHE_BYTES = 1024
_CHUNK_CACHE_SLOTS = 7
_NP_TYPES = {"float64": np.float64, "int8": np.int8, "int32": np.int32, "bool": np.int8}


def _netcdf4() -> Any:
    try:
        import netCDF4
    except ImportError as exc:  # pragma: no cover - a dependency
        raise InputError(f"NetCDF files need the netCDF4 package ({exc})") from None
    return netCDF4


def _gaps(written: Sequence[tuple[int, int]], n: int) -> list[tuple[int, int]]:
    """The rows of 0 to `n` outside the intervals `written` (lo, hi), as intervals."""
    gaps: list[tuple[int, int]] = []
    at = 0
    for lo, hi in sorted(written):
        if hi <= lo:
            continue
        if lo > at:
            gaps.append((at, min(lo, n)))
        at = max(at, hi)
    if at < n:
        gaps.append((at, n))
    return [(a, b) for a, b in gaps if b > a]


class GridFile:
    """The NetCDF file of one sweep or map, open for writing.

    Use :meth:`create` or :meth:`resume`; then :meth:`write` per chunk, :meth:`read` to
    read rows back, and :meth:`close` to finish (renaming the part file over the
    file).

    Attributes
    ----------
    path : str
        The file the run gives (``OUT``).
    part : str
        The file written (``OUT.part-PID``).
    layout : Layout
    """

    def __init__(self, nc: Any, path: str, part: str, layout: Layout, fresh: bool = True) -> None:
        self.nc = nc
        self.path = path
        self.part = part
        self.layout = layout
        #: A new file: nothing computed; unwritten rows hold no fill for the integer
        #: variables until :meth:`close` fills them (HDF5 leaves them undefined).
        self.fresh = fresh
        self.written: list[tuple[int, int]] = []
        #: A resumed file that a whole run finished (nothing left to do).
        self.complete = False
        #: The ``computed`` rows of the last chunk written (reused).
        self._ones: NDArray[np.int8] | None = None
        #: When the last checkpoint was made, and how long its copy took.
        self.checkpointed = time.monotonic()
        self.copy_seconds = 0.0

    # ------------------------------------------------------------------ opening
    @classmethod
    def create(cls, path: str | os.PathLike[str], layout: Layout, rows_per_chunk: int) -> GridFile:
        """A new file with the layout's variables, nothing computed (``computed`` 0).

        Parameters
        ----------
        path : path
            ``OUT``; the part file beside it is written.
        layout : Layout
        rows_per_chunk : int
            Rows of the first swept input per chunk (the variables' HDF5 chunking).

        Returns
        -------
        GridFile
        """
        nc4 = _netcdf4()
        path = os.fspath(path)
        _remove_stale_parts(path)
        part = f"{path}.part-{os.getpid()}"
        try:
            nc = nc4.Dataset(part, "w", format="NETCDF4")
        except OSError as exc:
            raise write_error(path, exc) from None
        try:
            for d, n in zip(layout.dims, layout.shape):
                nc.createDimension(d, n)
            points = any("xyz" in v.dims for v in layout.variables)
            if points:
                nc.createDimension("xyz", 3)
                xyz = nc.createVariable("xyz", str, ("xyz",))
                for i, c in enumerate("xyz"):
                    xyz[i] = c
            chunk = [max(1, min(rows_per_chunk, layout.shape[0]))] + list(layout.shape[1:])
            for a in layout.axes:
                n = a.size
                var = nc.createVariable(a.name, "f8", (a.name,), chunksizes=(min(n, 1 << 20),))
                var.setncatts(layout.coordinate_attrs(a.name))
                for lo in range(0, n, 1 << 20):
                    var[lo:min(n, lo + (1 << 20))] = a.degrees_of(slice(lo, lo + (1 << 20)))
            for v in layout.variables:
                sizes = [*chunk, 3] if "xyz" in v.dims else chunk
                fill = np.nan if v.dtype == "float64" else False
                var = nc.createVariable(v.name, _NC_TYPES[v.dtype], v.dims, chunksizes=sizes, fill_value=fill)
                var.set_var_chunk_cache(size=_CHUNK_CACHE_BYTES, nelems=_CHUNK_CACHE_SLOTS)
                attrs = dict(v.attrs)
                if v.dtype == "bool":
                    attrs["dtype"] = "bool"
                var.setncatts({k: (np.asarray(x) if isinstance(x, list) else x) for k, x in attrs.items()})
            nc.setncatts(layout.attrs)
            grid = cls(nc, path, part, layout)
            with deferred_interrupts():
                grid._fill_unwritten()  # every row not computed, until it is written
                nc.sync()
        except BaseException as exc:
            try:
                nc.close()
            except (OSError, RuntimeError):
                pass
            if os.path.exists(part):
                os.remove(part)
            if isinstance(exc, (OSError, RuntimeError)):
                raise write_error(path, exc) from None
            raise
        return grid

    @classmethod
    def resume(cls, path: str | os.PathLike[str], layout: Layout, rows_per_chunk: int) -> GridFile:
        """Continue the file ``OUT`` of an earlier run of the same sweep: a new part
        file, a byte-for-byte copy of ``OUT``, opened to be written on. Its attribute
        :attr:`complete` says whether the earlier run finished.

        Raises
        ------
        InputError
            (argument ``"resume"``) where there is no such file or it is not a
            NetCDF file.
        ResumeError
            Where it was made by another run (its attribute ``spec`` differs).
        """
        from .runner import ResumeError

        nc4 = _netcdf4()
        path = os.fspath(path)
        if not os.path.exists(path):
            raise InputError(f"no file {path!r} to resume", "resume")
        try:
            old = nc4.Dataset(path, "r")
        except OSError as exc:
            raise InputError(f"{path}: not a readable NetCDF file ({exc})", "resume") from None
        try:
            same = getattr(old, "spec", None) == layout.attrs["spec"] and "computed" in old.variables
            complete = bool(int(getattr(old, "complete", 0)))
        finally:
            old.close()
        if not same:
            raise ResumeError(f"{path} was made with another mechanism or other arguments; "
                              "give the same ones, or do not resume")
        _remove_stale_parts(path)
        part = f"{path}.part-{os.getpid()}"
        try:
            with deferred_interrupts():
                shutil.copyfile(path, part)
            nc = nc4.Dataset(part, "a")
        except BaseException as exc:
            if os.path.exists(part):
                os.remove(part)
            if isinstance(exc, (OSError, RuntimeError)):
                raise write_error(path, exc) from None
            raise
        new = cls(nc, path, part, layout, fresh=False)
        new.complete = complete
        return new

    # ------------------------------------------------------------------ rows
    def computed_rows(self, chunks: Sequence[slice]) -> list[bool]:
        """Whether every sample of each chunk (rows of the first input) is computed."""
        if self.fresh:
            return [False] * len(chunks)
        var = self.nc.variables["computed"]
        return [bool(np.all(np.asarray(var[rows]) == 1)) for rows in chunks]

    def write(self, rows: slice, values: dict[str, NDArray[Any]]) -> None:
        """Write the rows of one chunk: every layout variable in `values`, then
        ``computed`` true (flushed to disk at the next :meth:`checkpoint` or
        :meth:`close`; a process killed meanwhile leaves ``OUT``'s last checkpoint).

        Booleans are written as their bytes (int8 0 and 1), without a copy.
        """
        names = {v.name: v for v in self.layout.variables}
        shape = (rows.stop - rows.start, *self.layout.shape[1:])
        if self._ones is None or self._ones.shape != shape:
            self._ones = np.ones(shape, dtype=np.int8)
        with deferred_interrupts(), self._failures():
            for name, value in values.items():
                v = names.get(name)
                if v is None or name == "computed":
                    continue
                arr = np.asarray(value)
                if arr.dtype == np.bool_:
                    arr = arr.view(np.int8)  # stored as int8 (0, 1): the same bytes
                self.nc.variables[name][rows] = arr
            self.nc.variables["computed"][rows] = self._ones
        self.written.append((rows.start, rows.stop))

    def checkpoint(self, attrs: dict[str, Any] | None = None) -> None:
        """Make ``OUT`` a copy of the part file as it is now (flushed, attribute
        ``complete`` 0, `attrs` set), replacing the earlier checkpoint atomically.

        The copy is written as ``OUT.ckpt-PID`` and renamed over ``OUT``; a process
        killed at any moment leaves the earlier checkpoint or this one.
        """
        begin = time.monotonic()
        tmp = f"{self.path}.ckpt-{os.getpid()}"
        with deferred_interrupts(), self._failures():
            try:
                self.nc.setncatts({**(attrs or {}), "complete": 0})
                self.nc.sync()
                shutil.copyfile(self.part, tmp)
                os.replace(tmp, self.path)
            finally:
                if os.path.exists(tmp):
                    os.remove(tmp)
        self.checkpointed = time.monotonic()
        self.copy_seconds = self.checkpointed - begin

    def due(self, seconds: float) -> bool:
        """Whether a checkpoint is due: `seconds` since the last one, and at least
        twenty times as long as the last copy took (so that copying a large file costs
        at most a twentieth of the run)."""
        return time.monotonic() - self.checkpointed >= max(seconds, 20.0 * self.copy_seconds)

    def _failures(self) -> Any:
        """A context turning a failed write (a full disk, an I/O error) into an
        InputError that names the file."""
        return _WriteFailure(self.path)

    def _fill_unwritten(self) -> None:
        """Write the fill values of the integer and boolean variables into the rows
        never written (the float variables have a NaN fill of their own)."""
        gaps = _gaps(self.written, self.layout.shape[0])
        for v in self.layout.variables:
            if v.dtype == "float64" or not gaps:
                continue
            var = self.nc.variables[v.name]
            chunking = var.chunking()
            step = int(chunking[0]) if isinstance(chunking, list) else 1 << 16
            for lo, hi in gaps:
                start = lo
                while start < hi:  # whole chunks of the file where they can be
                    stop = min(hi, (start // step + 1) * step)
                    shape = (stop - start, *(3 if dim == "xyz" else self.layout.shape[self.layout.dims.index(dim)]
                                            for dim in v.dims[1:]))
                    fill = np.int8(v.fill) if v.dtype == "bool" else v.fill
                    var[start:stop] = np.full(shape, fill, dtype=_NP_TYPES[v.dtype])
                    start = stop

    def read(self, names: Sequence[str], rows: slice) -> dict[str, NDArray[Any]]:
        """Rows of variables, as arrays (booleans as bool, floats with NaN)."""
        out: dict[str, NDArray[Any]] = {}
        kinds = {v.name: v.dtype for v in self.layout.variables}
        for name in names:
            var = self.nc.variables[name]
            var.set_auto_mask(False)  # the floats' fill is NaN already; no masked array to fill
            arr = np.asarray(var[rows])
            out[name] = arr.astype(bool) if kinds.get(name) == "bool" else arr
        return out

    def chunks_of(self, chunks: Sequence[slice], names: Sequence[str]) -> Iterator[tuple[slice, dict[str, NDArray[Any]]]]:
        """The variables `names`, chunk by chunk."""
        for rows in chunks:
            yield rows, self.read(names, rows)

    # ------------------------------------------------------------------ ending
    def finish(self, singular: dict[str, Any], curves: dict[str, Any], attrs: dict[str, Any]) -> None:
        """Add the located poses (dim ``singular``) and traced curves (dim
        ``curve_point``), set attributes, close and rename over the file.

        Parameters
        ----------
        singular, curves : dict
            ``name -> (dim, values[, attrs])`` as :func:`~spherikin.sweeps.dataset.singular_vars`
            and :func:`~spherikin.sweeps.dataset.curve_vars` give them.
        attrs : dict
            Attributes to set (``complete`` among them).
        """
        with deferred_interrupts(), self._failures():
            self._add_found(singular, curves, attrs)
        self.close()

    def _add_found(self, singular: dict[str, Any], curves: dict[str, Any], attrs: dict[str, Any]) -> None:
        nc = self.nc
        for dim, group in (("singular", singular), ("curve_point", curves)):
            n = len(next(iter(group.values()))[1]) if group else 0
            nc.createDimension(dim, n if n else None)
            for name, item in group.items():
                add_vector(nc, name, dim, item[1], item[2] if len(item) > 2 else {})
        nc.setncatts(attrs)

    def close(self, complete: bool | None = None, attrs: dict[str, Any] | None = None) -> None:
        """Close and rename the part file over the file (with ``complete`` and `attrs`
        set if given)."""
        if self.nc is None:
            return
        with deferred_interrupts(), self._failures():
            try:
                if self.nc.isopen():
                    self.nc.setncatts({**(attrs or {}), **({} if complete is None else {"complete": int(complete)})})
            finally:
                if self.nc.isopen():
                    self.nc.close()
                self.nc = None
                os.replace(self.part, self.path)

    def discard(self) -> None:
        """Close and remove the part file (the run failed before computing anything)."""
        with deferred_interrupts():
            try:
                if self.nc is not None and self.nc.isopen():
                    self.nc.close()
            except (OSError, RuntimeError):
                pass
            self.nc = None
            if os.path.exists(self.part):
                os.remove(self.part)


def add_vector(nc: Any, name: str, dim: str, values: Any, attrs: dict[str, Any]) -> None:
    """Add a one-dimensional variable along `dim` to the open NetCDF file `nc`: strings as
    variable-length strings, numbers in their own type (floats with a NaN fill)."""
    values = np.asarray(values)
    if values.dtype.kind in "UO":
        var = nc.createVariable(name, str, (dim,))
        for i, text in enumerate(values):
            var[i] = str(text)
    else:
        kind = values.dtype.str.lstrip("<>=|")
        var = nc.createVariable(name, kind, (dim,), fill_value=np.nan if values.dtype.kind == "f" else None)
        if len(values):
            var[0:len(values)] = values
    if attrs:
        var.setncatts(attrs)


class _WriteFailure:
    """Turns an OSError (or netCDF's RuntimeError) of a write into a WriteError naming
    the file and the reason."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if isinstance(exc, (OSError, RuntimeError)) and not isinstance(exc, InputError):
            raise write_error(self.path, exc) from None


def finished(path: str | os.PathLike[str], layout: Layout) -> dict[str, Any] | None:
    """The summary of ``OUT`` where a whole run of the same sweep made it (nothing is
    left to do on resuming), else None.

    The counts are the file's attribute ``summary``, the located poses and curves its
    variables (:func:`~spherikin.sweeps.dataset.summary_dict`).
    """
    from .dataset import summary_dict

    path = os.fspath(path)
    if not os.path.exists(path):
        return None
    nc4 = _netcdf4()
    try:
        nc = nc4.Dataset(path, "r")
    except OSError:
        return None
    try:
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        if (attrs.get("spec") != layout.attrs["spec"] or not int(attrs.get("complete", 0))
                or "summary" not in attrs):
            return None
        counts = json.loads(str(attrs["summary"]))
        found = {n: np.asarray(v[:]) for n, v in nc.variables.items() if v.dimensions == ("singular",)}
        ids = np.asarray(nc.variables["curve_id"][:]) if "curve_id" in nc.variables else np.zeros(0, np.int32)
        kinds = np.asarray(nc.variables["curve_type"][:]) if "curve_type" in nc.variables else np.zeros(0, str)
        at_file = {v.name[6:]: float(v.attrs.get("at_file", np.nan)) for v in layout.variables
                   if v.name.startswith("angle_")}
    finally:
        nc.close()
    return summary_dict(counts, attrs, at_file, found, ids, kinds)


def _remove_stale_parts(path: str) -> None:
    """Remove the part and checkpoint files of ``OUT`` left by runs that were killed
    (their process no longer exists)."""
    for name in glob.glob(glob.escape(path) + ".part-*") + glob.glob(glob.escape(path) + ".ckpt-*"):
        pid = name.rsplit("-", 1)[-1]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            try:
                os.remove(name)
            except OSError:
                pass
        except PermissionError:
            pass


__all__ = ["GridFile", "OutLock", "WriteError", "add_vector", "finished", "write_error"]
