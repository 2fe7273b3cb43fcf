"""Position analysis: solving the loop closure for given inputs, paths, assembly modes."""

from .core import *
