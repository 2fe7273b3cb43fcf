"""The compile notice asked for before numba is imported.

The command line asks for a notice around every compilation of a kernel on a cold cache
(:func:`spherikin.backends.jit.on_compile`) before it knows whether the command will
compile anything. Importing numba to register it would cost every command, ``--help``
included, the numba start-up; so the request waits here, and :mod:`.jit` installs it when
it is imported.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import Any

#: The notice to install when :mod:`spherikin.backends.jit` is imported (None: none).
PENDING: list[Callable[[Any], AbstractContextManager[Any]] | None] = []


def request(notice: Callable[[Any], AbstractContextManager[Any]] | None) -> None:
    """Install `notice` now if the kernels' module is loaded, else when it is."""
    import sys

    jit = sys.modules.get("spherikin.backends.jit")
    if jit is not None:
        jit.on_compile(notice)
        return
    PENDING[:] = [notice]


__all__ = ["PENDING", "request"]
