"""One resumable, chunked run that writes a NetCDF file and loses nothing on interruption.

Both the sweeps and maps (:func:`spherikin.sweeps.run`) and the design sweeps
(:func:`spherikin.designs.run_design`) run through here:

* :func:`check_out` fails before any work where the file cannot be written;
* :func:`start` gives the Dataset to fill: a new one, or, on resuming, the file's own
  after checking that it was made by the same run (its attribute ``spec``);
* :func:`run_chunks` stores each finished chunk in the Dataset, writes it at least
  every ``checkpoint_seconds`` and at the end, and after an interruption
  (KeyboardInterrupt or any exception) writes what was computed, attribute
  ``complete`` 0, before the exception propagates.

Chunks are numbered; the caller gives the numbers still to compute and a callable that
computes them, yielding each chunk as it finishes, in any order (in this process, or
as the tasks of a cluster finish).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from ..errors import NO_VALUE, InputError
from .dataset import open_dataset, write_dataset

R = TypeVar("R")


class ResumeError(InputError):
    """A file to resume was made by another run (another mechanism or other arguments).

    Its ``argument`` is ``"resume"``.
    """

    def __init__(self, reason: str, argument: str | None = "resume", *, key: str | None = None,
                 value: Any = NO_VALUE) -> None:
        super().__init__(reason, argument, key=key, value=value)


def check_out(out: str | os.PathLike[str]) -> None:
    """Fail before any work where the NetCDF file `out` cannot be written.

    Raises
    ------
    InputError
        (argument ``"out"``, the path as value) where `out` is ``-`` (standard output,
        where NetCDF cannot go), a directory, or its directory does not exist or cannot
        be written in.
    """
    if os.fspath(out) == "-":
        raise InputError("a NetCDF file cannot be written to standard output (it needs a seekable file, "
                         "rewritten at each checkpoint); give a file name", "out", value="-")
    path = Path(out)
    if path.is_dir():
        raise InputError("is a directory, expected a file", "out", value=str(path))
    parent = path.parent
    if not parent.is_dir():
        raise InputError(f"the directory {str(parent)!r} does not exist", "out", value=str(path))
    if not os.access(parent, os.W_OK):
        raise InputError(f"cannot write in the directory {str(parent)!r}", "out", value=str(path))


def start(out: str | os.PathLike[str] | None, spec: str, empty: Callable[[], Any], resume: bool) -> Any:
    """The Dataset a run fills.

    Parameters
    ----------
    out : path or None
        The run's file.
    spec : str
        The run's mechanism and arguments as canonical JSON (attribute ``spec``).
    empty : callable () -> xarray.Dataset
        A new Dataset with nothing computed.
    resume : bool
        Continue the file `out` instead.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        (argument ``"resume"``) where there is no file `out` to resume.
    ResumeError
        Where `out` was made by another run.
    """
    if not resume:
        return empty()
    if out is None or not os.path.exists(out):
        raise InputError(f"no file {os.fspath(out) if out else ''!r} to resume", "resume")
    ds = open_dataset(out)
    if ds.attrs.get("spec") != spec:
        raise ResumeError(f"{os.fspath(out)} was made with another mechanism or other arguments; "
                          "give the same ones, or do not resume")
    return ds


def run_chunks(
    ds: Any,
    out: str | os.PathLike[str] | None,
    todo: Sequence[int],
    compute: Callable[[Sequence[int]], Iterable[tuple[int, R]]],
    store: Callable[[Any, int, R], None],
    *,
    total: int,
    progress: Callable[[int, int], None] | None = None,
    checkpoint_seconds: float = 10.0,
    finish: Callable[[Any], Any] | None = None,
    size: Callable[[int], int] | None = None,
) -> Any:
    """Compute the chunks still to do, store them, checkpoint, finish, write.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`start`; filled in place by `store`.
    out : path or None
        Written atomically at least every `checkpoint_seconds`, at the end, and after
        an interruption (then with attribute ``complete`` 0).
    todo : sequence of int
        The numbers of the chunks still to compute.
    compute : callable (chunk numbers) -> iterable of (int, result)
        Computes the chunks given, yielding each one's number and result as it
        finishes (any order). A generator is closed when the run stops early, so its
        ``finally`` can cancel outstanding work.
    store : callable (ds, chunk number, result)
        Puts one chunk's result into the Dataset.
    total : int
        The number of items (samples, designs) of the whole run, those done earlier
        included; without `size`, the number of chunks.
    progress : callable (done, total), optional
        Called with the number of items done and `total`: once at the start (where
        some were done in an earlier run, or with 0 to show the run has begun), then as
        chunks finish. May raise to interrupt.
    checkpoint_seconds : float
    finish : callable (ds) -> xarray.Dataset, optional
        The work after the chunks (its result is written and returned); an exception
        in it is an interruption too.
    size : callable (chunk number) -> int, optional
        The number of items in a chunk of `todo` (default 1: progress counts chunks).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        (argument ``"out"``) where another run is writing `out`
        (:class:`~spherikin.sweeps.lock.OutLock`) or it cannot be written.
    """
    if out is not None:
        from .lock import OutLock

        with OutLock(out):
            return _run_chunks(ds, out, todo, compute, store, total, progress, checkpoint_seconds, finish, size)
    return _run_chunks(ds, out, todo, compute, store, total, progress, checkpoint_seconds, finish, size)


def _run_chunks(ds: Any, out: str | os.PathLike[str] | None, todo: Sequence[int],
                compute: Callable[[Sequence[int]], Iterable[tuple[int, R]]], store: Callable[[Any, int, R], None],
                total: int, progress: Callable[[int, int], None] | None, checkpoint_seconds: float,
                finish: Callable[[Any], Any] | None, size: Callable[[int], int] | None) -> Any:
    items = size if size is not None else (lambda k: 1)
    done = total - sum(items(k) for k in todo)
    last = time.monotonic()
    try:
        if progress is not None:
            progress(done, total)
        finished = iter(compute(todo))
        try:
            for k, result in finished:
                store(ds, k, result)
                done += items(k)
                if out is not None and time.monotonic() - last >= checkpoint_seconds:
                    write_dataset(ds, out)
                    last = time.monotonic()
                if progress is not None:
                    progress(done, total)
        finally:
            close = getattr(finished, "close", None)
            if close is not None:
                close()
        if finish is not None:
            ds = finish(ds)
    except BaseException:
        ds.attrs["complete"] = 0
        if out is not None:
            write_dataset(ds, out)
        raise
    if out is not None:
        write_dataset(ds, out)
    return ds


def dask_client(scheduler: Any) -> tuple[Any, Callable[[], None]]:
    """A dask.distributed client for `scheduler` and how to release it.

    Parameters
    ----------
    scheduler : str, Client or None
        A scheduler address, a client (kept open), or None or ``"local"`` for a
        LocalCluster on this machine (closed with the client).

    Returns
    -------
    (client, close)

    Raises
    ------
    InputError
        (argument ``"scheduler"``) where the address cannot be reached.
    """
    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        return scheduler, lambda: None
    if scheduler is None or scheduler == "local":
        import logging

        # the HTTP server on a free port (with None it still tries 8787 and warns where
        # another cluster holds it); the workers' warnings (the tasks cancelled, the
        # processes stopped by a Ctrl-C) not printed, their errors printed
        try:
            cluster = LocalCluster(dashboard_address=":0", silence_logs=logging.ERROR)
        except (OSError, RuntimeError, TimeoutError) as exc:  # its worker processes could not start
            raise InputError(f"cannot start a LocalCluster on this machine ({exc})", "scheduler",
                             value="local") from None
        client = Client(cluster)

        def close() -> None:
            client.close()
            cluster.close()

        return client, close
    _check_address(scheduler)
    try:
        client = Client(str(scheduler), timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot connect ({exc})", "scheduler", value=scheduler) from None
    return client, client.close


def _check_address(scheduler: Any) -> None:
    """Refuse, before any connection is tried, an address dask cannot parse (``'not a url'``)
    or whose protocol it does not know: a Client made of one fails later, deep in the writing."""
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address, parse_host_port

    expected = "expected a scheduler address PROTOCOL://HOST:PORT (e.g. tcp://127.0.0.1:8786) or 'local'"
    try:
        protocol, location = parse_address(str(scheduler))
        if protocol != "inproc":
            parse_host_port(location)
        registry.get_backend(protocol)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{expected} ({exc})", "scheduler", value=scheduler) from None


__all__ = ["ResumeError", "check_out", "dask_client", "run_chunks", "start"]
