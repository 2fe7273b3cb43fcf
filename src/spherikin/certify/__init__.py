"""Certified singularity-free regions: interval proofs over boxes of inputs.

:func:`certify` paves a box of inputs (degrees) into free, singular, undecided and
unassembled boxes, :func:`certify_around` finds the largest certified free box about a
pose. The proofs are Arb enclosures (python-flint) of the closed form's poses and of the
type I and II measures (:mod:`spherikin.certify.enclose`) where the mechanism closes one
RRR dyad at a time (:func:`spherikin.position.dyad_plan`: the four-bar, slider-crank, 5R
and the six-bars); otherwise (the 3-RRR wrists, the 3-RRP) a parametric Krawczyk test on
the loop closure in joint space, the branch continued from the file's pose box to box
(:mod:`spherikin.certify.loop`, :mod:`spherikin.certify.continued`). Both need the
spherical Gruebler count.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from .enclose import Enclosure, check_certifiable, enclose
from .pave import TYPES, Around, Certificate, certify, certify_any, certify_around, check_types


class _CallableModule(types.ModuleType):
    """This package, callable as :func:`spherikin.certify` (once imported, the package is
    the attribute ``spherikin.certify``, so it must answer the call itself)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Certificate | Around:
        return certify_any(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

__all__ = [
    "TYPES",
    "Around",
    "Certificate",
    "Enclosure",
    "certify",
    "certify_any",
    "certify_around",
    "check_certifiable",
    "check_types",
    "enclose",
]
