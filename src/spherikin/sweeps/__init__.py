"""Batched sweeps and singularity maps over the input space, exact singular poses."""

from .core import *
