"""Executors of the batched singularity analysis: the NumPy reference and the compiled one.

:func:`use_compiled` is the one place where the executor is chosen.
"""

from .batch import (
    ANALYSIS_CHUNK,
    NOT_ASSEMBLED,
    analyze_poses,
    measure_names,
    pose_velocities,
    use_compiled,
)

__all__ = ["ANALYSIS_CHUNK", "NOT_ASSEMBLED", "analyze_poses", "measure_names", "pose_velocities", "use_compiled"]
