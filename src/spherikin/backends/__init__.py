"""Executors of the batched singularity analysis: the NumPy reference and the compiled one."""
