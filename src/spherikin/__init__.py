"""spherikin: kinematic and singularity analysis of spherical mechanisms by instant poles.

The public API (everything else is reachable through its modules, see
``docs/architecture.md``)::

    import spherikin
    mech = spherikin.load_mechanism("four-bar")      # a file or a built-in
    result = spherikin.analyze(mech)                 # one pose: poles, ratio, singularity
    result.as_dict()                                 # == spherikin analyze four-bar --json

Names are imported on first use, so that ``import spherikin`` and the command line start
fast.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

#: Public name -> the module that defines it.
_WHERE = {
    "load_mechanism": "spec",
    "mechanism_from_dict": "spec",
    "mechanism_as_dict": "spec",
    "builtin_names": "spec",
    "Mechanism": "model",
    "analyze": "analysis",
    "PoseAnalysis": "analysis",
    "PathAnalysis": "analysis",
    "solve_pose": "position",
    "PoseSolution": "position",
    "trace": "api",
    "modes": "api",
    "sweep": "api",
    "map": "api",
    "design": "api",
    "optimize": "api",
    "ik": "api",
    "workspace_map": "api",
    "certify": "api",
    "open_dataset": "api",
    "SpherikinError": "errors",
    "SpecError": "errors",
    "InputError": "errors",
    "AssemblyError": "errors",
}

__all__ = [
    "AssemblyError", "InputError", "Mechanism", "PathAnalysis", "PoseAnalysis", "PoseSolution", "SpecError",
    "SpherikinError", "__version__", "analyze", "builtin_names", "certify", "design", "ik", "load_mechanism",
    "map", "mechanism_as_dict", "mechanism_from_dict", "modes", "open_dataset", "optimize", "solve_pose", "sweep", "trace",
    "workspace_map",
]


def __getattr__(name: str) -> Any:
    if name == "__version__":  # read from the installed metadata on first use (it is slow)
        from .version import version

        globals()[name] = value = version()
        return value
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'spherikin' has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # for type checkers and editors: the same names, imported eagerly
    from .analysis import PathAnalysis, PoseAnalysis, analyze
    from .api import design, ik, map, modes, open_dataset, optimize, sweep, trace, workspace_map
    from .errors import AssemblyError, InputError, SpecError, SpherikinError
    from .model import Mechanism
    from .position import PoseSolution, solve_pose
    from .spec import builtin_names, load_mechanism, mechanism_as_dict, mechanism_from_dict
