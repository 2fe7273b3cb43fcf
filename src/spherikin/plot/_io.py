"""Files of the figures and the report: output paths, text written, datasets read."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import InputError


def check_directory(path: str | Path) -> None:
    """Check that an output file can be made: its directory exists, it is no directory.

    Raises
    ------
    InputError
        ``argument`` "out", where it cannot.
    """
    p = Path(path)
    try:
        if p.is_dir():
            raise InputError("is a directory, expected a file", "out", value=str(path))
        if p.parent and not p.parent.exists():
            raise InputError(f"the directory {str(p.parent)!r} does not exist", "out", value=str(path))
        if not p.parent.is_dir():
            raise InputError(f"{str(p.parent)!r} is not a directory", "out", value=str(path))
    except OSError as exc:  # e.g. a name longer than the file system allows
        raise InputError(f"cannot be written: {exc.strerror or exc}", "out", value=str(path)) from None


def write_atomically(path: str | Path, write: Callable[[Path], None], argument: str = "out") -> Path:
    """Write a file whole or not at all: `write` fills a temporary file beside `path`,
    which is then renamed onto it.

    A failure (a full disk, a name too long, an interrupt) removes the temporary file and
    leaves `path` as it was: never a partial file under its name.

    Parameters
    ----------
    path : path
    write : callable (temporary path)
        Writes the whole file there.
    argument : str
        The argument named by the error.

    Raises
    ------
    InputError
        (`argument`, the path as value) where the file cannot be written, with the
        system's reason ("No space left on device").
    """
    p = Path(path)
    check_directory(p)
    tmp = p.parent / f".{secrets.token_hex(6)}.part-{os.getpid()}"  # short: within any name limit
    try:
        write(tmp)
        os.replace(tmp, p)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", argument, value=str(path)) from None
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # pragma: no cover - nothing left to do
            pass
    return p


def write_text(path: str | Path, text: str) -> Path:
    """Write a UTF-8 text file, whole or not at all (:func:`write_atomically`).

    Raises
    ------
    InputError
        ``argument`` "out", where the directory does not exist or the file cannot be written.
    """
    def write(tmp: Path) -> None:
        tmp.write_text(text, encoding="utf-8")

    return write_atomically(path, write)


def load_data(data: str | Path) -> Any:
    """Read a dataset of ``spherikin sweep`` / ``map`` (NetCDF).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        ``argument`` "data", where xarray is not installed or the file is missing or
        unreadable.
    """
    try:
        import xarray as xr
    except ImportError:
        raise InputError("reading a dataset needs xarray: pip install 'spherikin[sweep]'", "data") from None
    if not Path(data).is_file():
        raise InputError("no such dataset file", "data", value=str(data))
    try:
        return xr.load_dataset(data)
    except Exception as exc:  # noqa: BLE001 - any reader failure is bad input
        raise InputError(f"not a readable dataset ({exc})", "data", value=str(data)) from None
