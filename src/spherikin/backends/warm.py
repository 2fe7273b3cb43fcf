"""Fill numba's on-disk cache ahead of time, so that no command waits for a compilation.

The compiled kernels (:mod:`spherikin.backends.compiled`,
:mod:`spherikin.backends.closed_form`, :mod:`spherikin.backends.single`) are compiled on
their first call, which takes tens of seconds; numba keeps them in its cache, from which
every later process loads them in a fraction of a second. :func:`warm` calls each kernel once on the paths the
library takes (one pose on one thread, a batch in parallel), which compiles what the
cache lacks and only loads the rest; ``spherikin warm`` (run by ``make install``) calls it.

The kernels' argument types do not depend on the mechanism (index tables and float
arrays of fixed ranks), so one mechanism warms them for all.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..tolerances import TOL
from . import angles, closed_form, compiled, crossing, single, single_kernels, single_solve
from .jit import HAVE_NUMBA, SERIAL_BELOW

#: What :func:`warm` can fill: the closed-form poses and the analysis.
PARTS = ("poses", "analysis")

#: Rough compile times of the kernels called from Python, in seconds on a cold cache
#: (measured on two cores; a kernel's helpers are part of it).
COMPILE_SECONDS = {
    closed_form._closed_form_block: 8.0,
    closed_form._closed_form_kernel: 8.0,  # with the lanes of _closed_form_lanes
    compiled._analyze_block: 20.0,
    compiled._analysis_kernel: 40.0,  # parallel; about 80 s where numba compiles on one thread
    angles.angle_kernel: 7.0,
    crossing.crossing_kernel: 3.0,
    single_kernels._angle_kernel: 3.0,
    single_kernels._pole_kernel: 25.0,
    single_solve._solve_kernel: 8.0,
}
#: The estimate for a kernel not listed in :data:`COMPILE_SECONDS`.
DEFAULT_SECONDS = 10.0


def compile_seconds(kernel: Any) -> float:
    """The rough time to compile `kernel` (a dispatcher) on a cold cache, seconds."""
    return COMPILE_SECONDS.get(kernel, DEFAULT_SECONDS)


def _warm_mechanism() -> Any:
    from ..spec import load_mechanism

    return load_mechanism("four-bar")


def warm(parts: tuple[str, ...] = PARTS) -> float:
    """Compile, or load from the cache, every kernel of `parts`.

    Parameters
    ----------
    parts : tuple of str
        Of :data:`PARTS`: ``"poses"`` the closed form of the poses, ``"analysis"`` the
        analysis kernel; each on one thread (a few poses) and in parallel (a batch).

    Returns
    -------
    float
        Seconds taken (a fraction of a second where the cache is warm; 0 without numba).
    """
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        raise ValueError(f"unknown parts {unknown}; expected some of {PARTS}")
    if not HAVE_NUMBA:
        return 0.0
    start = time.perf_counter()
    mech = _warm_mechanism()
    for n in (1, SERIAL_BELOW):
        if "poses" in parts:
            closed_form.closed_form_poses(mech, np.zeros((n, len(mech.inputs))), closed_form.file_mode(mech) or 0)
        if "analysis" in parts:
            compiled.analysis_kernel(mech, np.repeat(mech.axes[None], n, axis=0), TOL)
    if "analysis" in parts:  # one pose (analysis.analyze_pose) and its solve
        plan = single.single_plan(mech)
        single.run(plan.whole, plan.file_axes, TOL)
        single_solve.solve(mech, {mech.inputs[0]: 0.1})
    return time.perf_counter() - start


__all__ = ["COMPILE_SECONDS", "PARTS", "compile_seconds", "warm"]
