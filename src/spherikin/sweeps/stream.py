"""A sweep's or map's NetCDF file, written chunk by chunk, so that memory does not grow.

:class:`GridFile` creates the file of a :class:`~spherikin.sweeps.dataset.Layout` with
every variable chunked along the swept inputs, writes the rows of one chunk at a time
(data first, then ``computed``, then a flush), reads them back a chunk at a time, and
adds the located poses and traced curves at the end. It works on ``OUT.part-PID``
beside the file ``OUT`` and renames it over ``OUT`` when the run ends, completed or
interrupted, so that ``OUT`` is always a whole file. To resume, the file ``OUT`` is
copied to the part file and continued there.

The format is NetCDF-4 (HDF5), read by xarray as the Dataset of :mod:`spherikin.sweeps`:
booleans are stored as int8 with the attribute ``dtype = "bool"`` (as xarray writes
them), floats with a NaN fill, strings as variable-length strings.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .dataset import Layout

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
        #: The ``computed`` rows of the last chunk written (reused).
        self._ones: NDArray[np.int8] | None = None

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
        part = f"{path}.part-{os.getpid()}"
        nc = nc4.Dataset(part, "w", format="NETCDF4")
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
        except BaseException:
            nc.close()
            os.remove(part)
            raise
        return cls(nc, path, part, layout)

    @classmethod
    def resume(cls, path: str | os.PathLike[str], layout: Layout, rows_per_chunk: int) -> GridFile:
        """Continue the file ``OUT`` of an earlier run of the same sweep: a new part
        file with its computed samples copied over, a chunk at a time.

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
            if getattr(old, "spec", None) != layout.attrs["spec"] or "computed" not in old.variables:
                raise ResumeError(f"{path} was made with another mechanism or other arguments; "
                                  "give the same ones, or do not resume")
            new = cls.create(path, layout, rows_per_chunk)
            try:
                step = max(1, rows_per_chunk)
                for lo in range(0, layout.shape[0], step):
                    rows = slice(lo, min(layout.shape[0], lo + step))
                    for v in layout.variables:
                        if v.name in old.variables:
                            new.nc.variables[v.name][rows] = old.variables[v.name][rows]
                    new.written.append((rows.start, rows.stop))
            except BaseException:
                new.discard()
                raise
            new.fresh = False
        finally:
            old.close()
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
        ``computed`` true, then flush to disk.

        Booleans are written as their bytes (int8 0 and 1), without a copy.
        """
        names = {v.name: v for v in self.layout.variables}
        for name, value in values.items():
            v = names.get(name)
            if v is None or name == "computed":
                continue
            arr = np.asarray(value)
            if arr.dtype == np.bool_:
                arr = arr.view(np.int8)  # stored as int8 (0, 1): the same bytes
            self.nc.variables[name][rows] = arr
        shape = (rows.stop - rows.start, *self.layout.shape[1:])
        if self._ones is None or self._ones.shape != shape:
            self._ones = np.ones(shape, dtype=np.int8)
        self.nc.variables["computed"][rows] = self._ones
        self.nc.sync()
        self.written.append((rows.start, rows.stop))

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
        nc = self.nc
        for dim, group in (("singular", singular), ("curve_point", curves)):
            n = len(next(iter(group.values()))[1]) if group else 0
            nc.createDimension(dim, n if n else None)
            for name, item in group.items():
                values = np.asarray(item[1])
                extra = item[2] if len(item) > 2 else {}
                if values.dtype.kind in "UO":
                    var = nc.createVariable(name, str, (dim,))
                    for i, text in enumerate(values):
                        var[i] = str(text)
                else:
                    kind = values.dtype.str.lstrip("<>=|")
                    var = nc.createVariable(name, kind, (dim,), fill_value=np.nan if values.dtype.kind == "f" else None)
                    if n:
                        var[0:n] = values
                if extra:
                    var.setncatts(extra)
        nc.setncatts(attrs)
        self.close()

    def close(self, complete: bool | None = None) -> None:
        """Close and rename the part file over the file (with ``complete`` set if given)."""
        if self.nc is None:
            return
        try:
            if self.nc.isopen():
                self._fill_unwritten()
            if complete is not None and self.nc.isopen():
                self.nc.setncattr("complete", int(complete))
        finally:
            if self.nc.isopen():
                self.nc.close()
            self.nc = None
            os.replace(self.part, self.path)

    def discard(self) -> None:
        """Close and remove the part file (the run failed before computing anything)."""
        if self.nc is not None and self.nc.isopen():
            self.nc.close()
        self.nc = None
        if os.path.exists(self.part):
            os.remove(self.part)


__all__ = ["GridFile"]
