"""Interrupts (Ctrl-C, SIGTERM) held back while a file is being written.

A KeyboardInterrupt raised in the middle of an HDF5 or NetCDF write can leave the
library's state half-changed, so that closing the file afterwards waits forever, and
the file on disk is neither the old one nor the new one. :func:`deferred_interrupts`
records the signals that arrive inside its block and raises one KeyboardInterrupt when
the block ends, after the write is whole. The blocks it guards are short (a chunk's
write, a rename), so an interrupt still stops the run at once.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

#: The signals held back: Ctrl-C, and the polite termination request (``kill``).
DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back inside the block; raise KeyboardInterrupt after it.

    Outside the main thread (where Python cannot set signal handlers) the block runs
    as it is. Nested blocks are fine: the innermost one raises at its end.

    Raises
    ------
    KeyboardInterrupt
        At the end of the block, where a signal arrived inside it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        got.append(signum)

    previous: dict[int, Any] = {}
    for sig in DEFERRED_SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:  # (a signal ignored stays ignored)
            previous[sig] = signal.signal(sig, hold)
    try:
        yield
    finally:
        for held, handler in previous.items():
            signal.signal(held, handler)
        if got:
            raise KeyboardInterrupt


def exit_on_next_interrupt(status: int = 130) -> None:
    """After an interrupt has been handled (the files are written, closed and renamed):
    make the next Ctrl-C end the process at once, with exit status `status`, whatever
    it is doing then (printing, shutting down threads)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        return

    def stop(signum: int, frame: FrameType | None) -> None:
        try:
            sys.stderr.flush()
        finally:
            os._exit(status)

    signal.signal(signal.SIGINT, stop)


__all__ = ["DEFERRED_SIGNALS", "deferred_interrupts", "exit_on_next_interrupt"]
