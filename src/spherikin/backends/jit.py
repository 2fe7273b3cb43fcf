"""numba, where it is installed: the decorator of the compiled kernels and their scalar
helpers (positive shell, sines, triple normal), written once for every compiled module.

The kernels are compiled on their first call and kept in numba's on-disk cache (the
``__pycache__`` next to their source, or ``NUMBA_CACHE_DIR``): a later process loads
them in a fraction of a second. :func:`on_compile` lets the caller announce the waits of
a cold cache, which numba reports as compile events (a kernel loaded from the cache
raises none); :mod:`spherikin.backends.warm` fills the cache ahead of time.

The scalar helpers are the compiled twins of :mod:`spherikin.geometry` and of the
relation's formulas in :mod:`spherikin.kinematics.singularity` (numba cannot call those);
``tests/test_backends.py`` checks each against its twin.
"""

from __future__ import annotations

import math
import os
import weakref
from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import Any

import numpy as np

from ..tolerances import SHELL_ATOL, TRIPLE_TOL

#: Below this many poses the NumPy kernels are used (no compilation needed).
MIN_BATCH = 2048
#: Below this many poses the compiled kernels run on one thread (no thread start-up).
SERIAL_BELOW = 512

#: The kernels' OpenMP threads wait for the next kernel asleep (unless the environment
#: says otherwise): libgomp's default spin burns milliseconds of every core after each
#: parallel kernel, taken from the work between kernels (NumPy, the file's writes).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

try:  # numba is optional (the ``sweep`` extra)
    import numba as _nb

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised where numba is missing
    _nb = None  # type: ignore[assignment]
    HAVE_NUMBA = False


#: Every dispatcher made by :func:`njit` (the kernels and their compiled helpers).
KERNELS: weakref.WeakSet[Any] = weakref.WeakSet()


def njit(*args: Any, **kwargs: Any) -> Any:
    """numba's ``njit`` with the on-disk cache and NumPy's error model; the identity
    where numba is missing. The dispatchers it makes are listed in :data:`KERNELS`."""
    if not HAVE_NUMBA:
        def deco(f: Any) -> Any:
            return f
        return deco
    if args and callable(args[0]):  # bare @njit
        return njit(*args[1:], **kwargs)(args[0])
    # error_model numpy: a division by zero gives inf/NaN (flagged downstream), never an exception
    inner = _nb.njit(*args, cache=True, error_model="numpy", **kwargs)  # type: ignore[call-overload]

    def register(f: Any) -> Any:
        dispatcher = inner(f)
        KERNELS.add(dispatcher)
        return dispatcher

    return register


def compiled_kernels() -> list[Any]:
    """The dispatchers of :data:`KERNELS` that are compiled on their own (not inlined
    into their callers), the ones a warm cache holds."""
    return [k for k in KERNELS if k.targetoptions.get("inline", "never") != "always"]


#: The listener :func:`on_compile` registered with numba, if any.
_LISTENER: Any = None


def on_compile(notice: Callable[[Any], AbstractContextManager[Any]] | None) -> None:
    """Run ``notice(kernel)`` around each compilation of a kernel of :data:`KERNELS`
    that numba's on-disk cache could not provide (a cold cache: the first run, a new
    numba, or a changed source).

    Parameters
    ----------
    notice : callable (dispatcher) -> context manager, or None
        Entered when the compilation starts and exited when it ends; the helpers the
        kernel compiles on the way are part of it (one notice). None removes it.
    """
    global _LISTENER
    if not HAVE_NUMBA:
        return
    from numba.core import event

    if _LISTENER is not None:
        event.unregister("numba:compile", _LISTENER)
        _LISTENER = None
    if notice is None:
        return
    show: Callable[[Any], AbstractContextManager[Any]] = notice

    class Listener(event.Listener):
        def __init__(self) -> None:
            self.depth = 0
            self.active: AbstractContextManager[Any] | None = None

        def on_start(self, ev: Any) -> None:
            dispatcher = (ev.data or {}).get("dispatcher")
            if self.depth == 0 and dispatcher not in KERNELS:
                return
            self.depth += 1
            if self.depth == 1:
                self.active = show(dispatcher)
                self.active.__enter__()

        def on_end(self, ev: Any) -> None:
            if self.depth == 0:
                return
            self.depth -= 1
            if self.depth == 0 and self.active is not None:
                active, self.active = self.active, None
                active.__exit__(None, None, None)

    _LISTENER = Listener()
    event.register("numba:compile", _LISTENER)


def prange(n: int) -> Any:
    return range(n)


if HAVE_NUMBA:
    prange = _nb.prange  # type: ignore[assignment]


@njit(inline="always")
def shell_sign(x: float, y: float, z: float) -> float:
    atol = SHELL_ATOL
    if abs(x) > atol:
        return 1.0 if x > 0 else -1.0
    if abs(y) > atol:
        return 1.0 if y > 0 else -1.0
    if z > 0:
        return 1.0
    if z < 0:
        return -1.0
    return 0.0


@njit(inline="always")
def set_shell(out: Any, x: float, y: float, z: float) -> None:
    s = shell_sign(x, y, z)
    out[0] = x * s + 0.0
    out[1] = y * s + 0.0
    out[2] = z * s + 0.0


@njit(inline="always")
def sine3(p: Any, q: Any) -> float:
    x = p[1] * q[2] - p[2] * q[1]
    y = p[2] * q[0] - p[0] * q[2]
    z = p[0] * q[1] - p[1] * q[0]
    s = math.sqrt(x * x + y * y + z * z)
    return 0.0 if np.isnan(s) else s


@njit(inline="always")
def ssine(p: Any, q: Any, n: Any) -> float:
    x = p[1] * q[2] - p[2] * q[1]
    y = p[2] * q[0] - p[0] * q[2]
    z = p[0] * q[1] - p[1] * q[0]
    return x * n[0] + y * n[1] + z * n[2]


@njit(inline="always")
def triple_normal(p: Any, q: Any, r: Any, out: Any) -> None:  # pragma: no cover
    """singularity._triple_normal: unit normal by the best-conditioned pair, else NaN."""
    c00, c01, c02 = p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]
    c10, c11, c12 = q[1] * r[2] - q[2] * r[1], q[2] * r[0] - q[0] * r[2], q[0] * r[1] - q[1] * r[0]
    c20, c21, c22 = r[1] * p[2] - r[2] * p[1], r[2] * p[0] - r[0] * p[2], r[0] * p[1] - r[1] * p[0]
    l0 = math.sqrt(c00 * c00 + c01 * c01 + c02 * c02)
    l1 = math.sqrt(c10 * c10 + c11 * c11 + c12 * c12)
    l2 = math.sqrt(c20 * c20 + c21 * c21 + c22 * c22)
    if np.isnan(l0) or np.isnan(l1) or np.isnan(l2):
        out[0] = out[1] = out[2] = np.nan
        return
    if l0 >= l1 and l0 >= l2:
        best, x, y, z = l0, c00, c01, c02
    elif l1 >= l2:
        best, x, y, z = l1, c10, c11, c12
    else:
        best, x, y, z = l2, c20, c21, c22
    if best <= TRIPLE_TOL:
        out[0] = out[1] = out[2] = np.nan
    else:
        out[0], out[1], out[2] = x / best, y / best, z / best


def _install_pending() -> None:
    """Install the notice the command line asked for before this module was imported."""
    from .notice import PENDING

    if PENDING:
        on_compile(PENDING.pop())


_install_pending()
