"""The analysis of one pose, as one result value: pose, poles, relation, singularity.

This is what ``spherikin analyze`` prints; the command line only formats it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .kinematics.poles import InstantPoles, instant_poles
from .kinematics.velocity import RANK_TOL, velocity_analysis
from .model import Mechanism


@dataclass(frozen=True)
class PoseAnalysis:
    """Everything ``analyze`` reports about one pose of a mechanism.

    Attributes
    ----------
    mechanism : Mechanism
        At the analysed pose.
    dof : int
        The mobility: spherical Gruebler, 3 (L - 1) - 2 J.
    instantaneous_dof : int
        J minus the rank of the loop equations at the pose.
    poles : InstantPoles
    extra : dict
        Further JSON fields from later analyses (``ratio``, ``singularity``, ...).
    """

    mechanism: Mechanism
    dof: int
    instantaneous_dof: int
    poles: InstantPoles
    extra: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The JSON object of ``analyze --json`` (DESIGN.md)."""
        mech = self.mechanism
        out: dict[str, Any] = {
            "name": mech.name,
            "dof": self.dof,
            "instantaneous_dof": self.instantaneous_dof,
            "pose": {j.name: [float(c) for c in j.axis] for j in mech.joints},
            "poles": self.poles.as_list(),
        }
        out.update(self.extra)
        return out


def analyze_pose(mech: Mechanism, axes: np.ndarray | None = None, tol: float = 1e-9) -> PoseAnalysis:
    """Analyse one pose: instantaneous dof, every instant pole, and (where available) the
    input-output relation and singularity classification.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
        The pose; the mechanism's own by default.
    tol : float
        Tolerance of the singularity conditions (dimensionless measures).

    Raises
    ------
    InputError
        If `tol` is not a positive number.
    """
    if not (np.isfinite(tol) and tol > 0):
        from .errors import InputError

        raise InputError(f"tol: expected a positive number, got {tol}")
    if axes is not None:
        mech = mech.with_axes(axes)
    from .kinematics.singularity import analyze_multi_dof, analyze_single_dof, submechanism_dict

    va = velocity_analysis(mech, tol=RANK_TOL)
    poles = instant_poles(mech)
    extra: dict[str, Any] = {}
    if mech.output.point is not None:
        from .kinematics.singularity import point_output_singularity

        extra["ratio"] = None
        extra["singularity"] = point_output_singularity(mech, tol=tol).as_dict()
        if len(mech.inputs) > 1:
            extra["submechanisms"] = []
    elif len(mech.inputs) == 1:
        single = analyze_single_dof(mech, tol=tol)
        extra["ratio"] = single.ratio
        extra["relation"] = single.relation_dict()
        extra["singularity"] = single.singularity.as_dict()
    else:
        multi = analyze_multi_dof(mech, tol=tol)
        extra["ratio"] = None
        extra["singularity"] = multi.singularity.as_dict()
        extra["submechanisms"] = [submechanism_dict(mech, sub) for sub in multi.submechanisms]
    return PoseAnalysis(mech, mech.gruebler_dof, va.dof, poles, extra)
