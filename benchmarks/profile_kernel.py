"""Profile of the NumPy singularity kernel of the four-bar (what bounds its speed).

Run: ``python benchmarks/profile_kernel.py``. Prints the functions taking the most time
in ``spherikin.backends.reference.single_dof_kernel`` over 100,000 random poses.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import time

import numpy as np

from spherikin.backends.reference import single_dof_kernel
from spherikin.spec import load_mechanism


def main(n: int = 100_000) -> str:
    mech = load_mechanism("four-bar")
    rng = np.random.default_rng(0)
    axes = mech.axes + 0.3 * rng.normal(size=(n, *mech.axes.shape))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    t = time.perf_counter()
    single_dof_kernel(mech, axes, "A")
    rate = n / (time.perf_counter() - t)
    prof = cProfile.Profile()
    prof.enable()
    single_dof_kernel(mech, axes, "A")
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(8)
    return f"NumPy kernel: {rate:,.0f} poses/s\n" + out.getvalue()


if __name__ == "__main__":
    print(main())
