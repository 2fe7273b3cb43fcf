"""Inverse kinematics with every working mode.

For a requested output (:mod:`spherikin.workspace.coords`) each leg
(:mod:`spherikin.workspace.legs`) is solved alone: a dyad in closed form (two branches), a
rigid leg by a check, any other leg numerically. A **working mode** is one choice of
solution per leg: its **branch** lists them (+1 or -1 for a dyad, 0 for a rigid leg, the
solution's number for a numeric leg), so a mechanism of n dyad legs has 2^n. Each mode's
pose gives the inputs (offsets from the file's pose,
:func:`spherikin.kinematics.angles.pose_angles`), the singularity type by the rank truth
(:func:`spherikin.backends.analyze_poses`) and the condition number of the output Jacobian
(:mod:`spherikin.workspace.jacobian`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..backends import analyze_poses, measure_names
from ..errors import AssemblyError, InputError
from ..kinematics.angles import pose_angles
from ..kinematics.singularity import TYPE_NAMES
from ..model import Mechanism
from ..tolerances import TOL
from .coords import Orientation, requested
from .jacobian import condition_numbers, output_jacobian
from .legs import (
    Leg,
    LegPlan,
    closure_reason,
    dyad_solutions,
    leg_plan,
    rigid_residual,
    solving_mechanism,
    tip_axes,
    to_frame,
)
from .numeric import numeric_solutions

FloatArray = NDArray[np.float64]

METHODS = ("auto", "numeric")
#: A direct joint (frame - output) or a rigid leg closes within this.
RIGID_TOL = 1e-9


class UnreachableOrientationError(AssemblyError):
    """The output cannot take the requested orientation (or direction): a leg cannot close.

    Attributes
    ----------
    leg : int
        The leg's number (0: a joint between the frame and the output).
    reason : str
    """

    def __init__(self, leg: int, reason: str) -> None:
        self.leg = leg
        self.reason = reason
        super().__init__(reason)

    def __reduce__(self) -> Any:
        return (type(self), (self.leg, self.reason))


def branch_label(branch: Sequence[int], kinds: Sequence[str] | None = None) -> str:
    """``+-+`` for dyad signs; a numeric leg's number and a rigid leg's 0 as digits
    (comma-separated where any has two digits). `kinds` (per leg) tells a numeric leg's 1
    from a dyad's +1; without it every 1 is a dyad's."""
    kinds = kinds or ["dyad"] * len(branch)
    parts = [("+" if b == 1 else "-" if b == -1 else str(b)) if k == "dyad" else str(b) for b, k in zip(branch, kinds)]
    return ",".join(parts) if any(len(p) > 1 for p in parts) else "".join(parts)


def parse_branch(text: str, n_legs: int) -> tuple[int, ...]:
    """A branch from ``+-+``, ``+1,-1,+1`` or digits; one item per leg.

    Raises
    ------
    InputError
        ``argument`` "mode".
    """
    raw = text.strip()
    try:
        if "," in raw:
            items = tuple(int(p) for p in raw.split(","))
        else:
            items = tuple(1 if c == "+" else -1 if c == "-" else int(c) for c in raw)
    except ValueError:
        raise InputError("expected one sign per leg, e.g. +-+ or +1,-1,+1", "mode", value=text) from None
    if len(items) != n_legs:
        raise InputError(f"expected {n_legs} signs, one per leg, got {len(items)}", "mode", value=text)
    return items


@dataclass(frozen=True)
class WorkingMode:
    """One working mode at the requested output.

    Attributes
    ----------
    branch : tuple of int
        Per leg: +1 / -1 (dyad), 0 (rigid), the solution's number (numeric).
    axes : ndarray, shape (J, 3)
        The pose.
    inputs : dict of str to float
        The inputs' offsets from the file's pose, radians (in (-pi, pi]).
    type : str
        "none", "I", "II", "III": the rank truth.
    condition_number : float
        sigma_max / sigma_min of J (infinite at a singularity).
    measures : dict of str to float
        The measures of :func:`spherikin.backends.analyze_poses` (statements 1a-3 of the
        sub-mechanisms, rank_I, rank_II).
    home : bool
        Whether it is the branch of the file's pose (every dyad on its file side).
    """

    branch: tuple[int, ...]
    axes: FloatArray
    inputs: dict[str, float]
    type: str
    condition_number: float
    measures: dict[str, float]
    home: bool
    label: str = ""

    def as_dict(self) -> dict[str, Any]:
        """One entry of ``working_modes`` (degrees)."""
        return {
            "branch": list(self.branch),
            "label": self.label,
            "home": self.home,
            "inputs": {k: math.degrees(v) for k, v in self.inputs.items()},
            "type": self.type,
            "condition_number": self.condition_number if math.isfinite(self.condition_number) else None,
            "measures": dict(self.measures),
        }


@dataclass(frozen=True)
class IKResult:
    """The inverse kinematics of one output: every working mode.

    Attributes
    ----------
    mechanism : Mechanism
    orientation : Orientation
    legs : tuple of Leg
    working_modes : tuple of WorkingMode
    """

    mechanism: Mechanism
    orientation: Orientation
    legs: tuple[Leg, ...]
    working_modes: tuple[WorkingMode, ...]

    def as_dict(self) -> dict[str, Any]:
        """``spherikin ik --json`` (docs/json.md)."""
        mech = self.mechanism
        return {
            "mechanism": mech.name,
            "orientation": self.orientation.as_dict(),
            "legs": [{"number": leg.number, "links": list(leg.links), "joints": [mech.joints[j].name for j in leg.joints],
                      "kind": leg.kind, "inputs": list(leg.inputs),
                      "file_branch": leg.file_branch if leg.kind == "dyad" else None} for leg in self.legs],
            "working_modes": [m.as_dict() for m in self.working_modes],
        }


def _check_direct(mech: Mechanism, plan: LegPlan, rotation: FloatArray | None) -> None:
    for j in plan.direct:
        u0 = mech.axes[j]
        if rotation is not None and np.linalg.norm(rotation @ u0 - u0) > RIGID_TOL:
            raise UnreachableOrientationError(0, f"the joint {mech.joints[j].name} joins the frame and the output "
                                                 "link: the output can only turn about its axis")


def leg_options(mech: Mechanism, plan: LegPlan, orientation: Orientation,
                method: str = "auto") -> list[list[tuple[int, FloatArray]]]:
    """Per leg, its solutions as (label, axes (J, 3) with the leg's joints set).

    Raises
    ------
    UnreachableOrientationError
        Naming the first leg that cannot close.
    """
    rotation, point = orientation.matrix, orientation.point
    _check_direct(mech, plan, rotation)
    base = tip_axes(mech, plan, rotation, point)
    options: list[list[tuple[int, FloatArray]]] = []
    for leg in plan.legs:
        if leg.kind == "numeric" or method == "numeric":
            sols = numeric_solutions(mech, plan, leg, rotation, point)
            if not sols:
                raise UnreachableOrientationError(leg.number, f"{leg.describe(mech)} cannot close: its numerical "
                                                              "solution finds no pose")
            options.append([(k, ax) for k, ax in enumerate(sols, start=1)])
            continue
        if leg.kind == "rigid":
            if abs(float(rigid_residual(leg, base))) > RIGID_TOL:
                raise UnreachableOrientationError(
                    leg.number, f"{leg.describe(mech)} cannot close: {closure_reason(mech, leg, base)}")
            options.append([(0, base.copy())])
            continue
        plus, minus, _disc = dyad_solutions(leg, base)
        if np.isnan(plus[0]):
            raise UnreachableOrientationError(leg.number,
                                              f"{leg.describe(mech)} cannot close: {closure_reason(mech, leg, base)}")
        pair: list[tuple[int, FloatArray]] = []
        for label, m in ((1, plus), (-1, minus)):
            ax = np.full_like(base, np.nan)
            for j in (leg.base, leg.tip):
                ax[j] = base[j]
            ax[leg.middle] = m
            pair.append((label, ax))
        options.append(pair)
    return options


def inverse_kinematics(mech: Mechanism, rotation: Any = None, *, tt: Sequence[float] | None = None,
                       rotvec: Sequence[float] | None = None, direction: Sequence[float] | None = None,
                       degrees: bool = False, axis: ArrayLike | None = None, method: str = "auto",
                       tol: float = TOL) -> IKResult:
    """Every working mode of `mech` at one output orientation (or point direction).

    Parameters
    ----------
    mech : Mechanism
    rotation, tt, rotvec, direction, degrees, axis
        The output, exactly one form (:func:`spherikin.workspace.coords.requested`).
    method : {"auto", "numeric"}
        "auto": the closed form for dyad and rigid legs, numeric elsewhere; "numeric":
        every leg numerically.
    tol : float
        Tolerance of the singularity type.

    Returns
    -------
    IKResult

    Raises
    ------
    UnreachableOrientationError
        (an :class:`~spherikin.errors.AssemblyError`) where a leg cannot close.
    InputError
        For a bad output or method, or a mechanism whose output does not fix its legs.
    """
    if method not in METHODS:
        raise InputError(f"expected one of {', '.join(METHODS)}", "method", value=method)
    plan = leg_plan(mech)
    orientation = requested(mech, rotation, tt=tt, rotvec=rotvec, direction=direction, degrees=degrees, axis=axis)
    solver = solving_mechanism(mech)
    options = leg_options(solver, plan, orientation, method)
    combos = list(itertools.product(*options))
    poses = to_frame(mech, np.stack([_assemble(solver, orientation, [ax for _, ax in combo]) for combo in combos]))
    return IKResult(mech, orientation, plan.legs, modes_of(mech, plan, poses, [tuple(lb for lb, _ in c) for c in combos],
                                                            tol, method))


def _assemble(mech: Mechanism, orientation: Orientation, parts: list[FloatArray]) -> FloatArray:
    plan = leg_plan(mech)
    out = tip_axes(mech, plan, orientation.matrix, orientation.point)
    for ax in parts:
        take = np.all(np.isfinite(ax), axis=-1)
        out[take] = ax[take]
    return out


def modes_of(mech: Mechanism, plan: LegPlan, poses: FloatArray, branches: list[tuple[int, ...]], tol: float,
             method: str = "auto") -> tuple[WorkingMode, ...]:
    """The working modes of poses (M, J, 3, frame coordinates) with their branches: inputs,
    type, condition."""
    analysis = analyze_poses(mech, poses, tol)
    offsets = pose_angles(mech, poses).offset
    kappa = condition_numbers(output_jacobian(mech, poses))
    names = [f"measure_{m}" for m in measure_names(mech)]
    kinds = ["numeric" if method == "numeric" else leg.kind for leg in plan.legs]
    home = tuple(leg.file_branch if leg.kind == "dyad" else (0 if leg.kind == "rigid" else 1) for leg in plan.legs)
    out = []
    for k, branch in enumerate(branches):
        inputs = {n: float(offsets[k, mech.joint_index[n]]) for n in mech.inputs}
        out.append(WorkingMode(branch, poses[k], inputs, TYPE_NAMES[int(analysis["type"][k])], float(kappa[k]),
                               {n[len("measure_"):]: float(analysis[n][k]) for n in names},
                               method == "auto" and plan.closed_form and branch == home, branch_label(branch, kinds)))
    return tuple(out)
