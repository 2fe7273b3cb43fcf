"""`spherikin warm`: the library's compiled paths run once on small inputs, so that numba
compiles each kernel the commands use, or loads it from its cache.

Running the paths (an analysis, a trace, sweeps and maps, each small, on one thread, and
big enough for the batched kernels in parallel) instead of listing the kernels keeps it
complete as kernels are added: whatever a command would compile on its first run is
compiled here.
"""

from __future__ import annotations

import time

from ..backends.jit import HAVE_NUMBA, MIN_BATCH
from ..backends.warm import warm


def warm_all() -> float:
    """Run every compiled path once; returns the seconds it took (a second or two where
    numba's cache is warm)."""
    import numpy as np

    from .. import sweeps as sw
    from ..analysis import analyze, analyze_path
    from ..position import trace_path
    from ..spec import load_mechanism

    if not HAVE_NUMBA:
        return 0.0
    start = time.perf_counter()
    warm()
    side = int(np.ceil(np.sqrt(MIN_BATCH)))
    with np.errstate(invalid="ignore", divide="ignore"):
        for name in ("four-bar", "5r"):  # one input, two inputs
            mech = load_mechanism(name)
            analyze(mech)
            first = mech.inputs[0]
            analyze_path(mech, trace_path(mech, {first: np.linspace(0.0, 0.1, 3)}))
            for n in (3, MIN_BATCH):  # on one thread, in parallel
                sw.run(mech, sw.spec_from_ranges({first: (-10.0, 10.0, 20.0 / (n - 1))}))
            if len(mech.inputs) > 1:
                second = mech.inputs[1]
                for n in (3, side):
                    step = 20.0 / (n - 1)
                    sw.run(mech, sw.spec_from_ranges({first: (-10.0, 10.0, step), second: (-10.0, 10.0, step)}))
    return time.perf_counter() - start


__all__ = ["warm_all"]
