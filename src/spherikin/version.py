"""The installed version of spherikin, read from the package metadata on demand (the
lookup costs tens of milliseconds, so nothing reads it at import)."""

from __future__ import annotations


def version() -> str:
    """The version of the installed distribution, e.g. ``"0.1.0"``.

    Returns
    -------
    str
        ``"0+unknown"`` where spherikin runs from a source tree that is not installed.
    """
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _version

    try:
        return _version("spherikin")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"
