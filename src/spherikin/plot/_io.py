"""Files of the figures and the report: output paths, text written, datasets read."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import InputError


def check_directory(path: str | Path) -> None:
    """Check that the directory of an output file exists.

    Raises
    ------
    InputError
        ``argument`` "out", where it does not.
    """
    p = Path(path)
    if p.parent and not p.parent.exists():
        raise InputError(f"the directory {str(p.parent)!r} does not exist", "out", value=str(path))


def write_text(path: str | Path, text: str) -> Path:
    """Write a UTF-8 text file.

    Raises
    ------
    InputError
        ``argument`` "out", where the directory does not exist or the file cannot be written.
    """
    p = Path(path)
    check_directory(path)
    try:
        p.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror}", "out", value=str(path)) from None
    return p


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
