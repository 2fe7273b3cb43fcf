"""Executors of the batched singularity analysis: the NumPy reference and the compiled one.

:func:`use_compiled` is the one place where the executor is chosen. The names below are
imported from :mod:`.batch` at their first use, so that importing a lighter backend
module (the plan, the reference executor) does not load numba.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .batch import (
        ANALYSIS_CHUNK,
        NOT_ASSEMBLED,
        analyze_poses,
        measure_names,
        pose_velocities,
        use_compiled,
    )

__all__ = ["ANALYSIS_CHUNK", "NOT_ASSEMBLED", "analyze_poses", "measure_names", "pose_velocities", "use_compiled"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import batch

        value = getattr(batch, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
