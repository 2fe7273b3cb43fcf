"""A lock on a run's file ``OUT``, so that two runs never write it at once."""

from __future__ import annotations

import errno
import json
import os
from typing import Self

from ..errors import InputError


class OutLock:
    """An exclusive lock on ``OUT`` (the file ``OUT.lock`` beside it, locked with
    ``flock``), held while a run writes ``OUT``: a second run on the same file is
    refused at once. The operating system releases it when the process ends, however
    it ends; the lock file is removed when the run ends.

    Raises
    ------
    InputError
        (argument ``"out"``) where another run holds it.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path) + ".lock"
        self.fd: int | None = None

    def __enter__(self) -> Self:
        import fcntl

        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                from .dataset import write_error

                raise write_error(self.path, exc) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    other = _read_pid(self.path)
                    raise InputError(f"another run{f' (process {other})' if other else ''} is writing "
                                     f"{self.path[:-5]!r}; wait for it, or give another file", "out",
                                     value=self.path[:-5]) from None
                raise
            try:  # the file locked is still the one at the path (not removed by a run ending)
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:  # who holds it, for the message of a run refused (not needed for the lock)
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps({"pid": os.getpid()}).encode())
        except OSError:
            pass
        self.fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is None:
            return
        try:
            os.remove(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None


def _read_pid(path: str) -> int | None:
    try:
        with open(path, encoding="utf-8") as f:
            return int(json.load(f)["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


__all__ = ["OutLock"]
