"""The orientation workspace of spherical parallel mechanisms, in output coordinates.

Modules
-------
coords
    The output's coordinates: R from the file's pose, tilt-and-torsion angles, rotation
    vectors; a point output's azimuth and elevation.
legs
    The legs (chains from the frame to the output) and their closed-form or numeric poses.
jacobian
    The output Jacobian J, its condition number, the parallel and serial Jacobians A, B.
ik
    Inverse kinematics with every working mode.

Imports run one way: coords, legs <- jacobian <- ik.
"""

from .coords import Orientation, OutputFrame, output_frame, requested
from .ik import (
    IKResult,
    UnreachableOrientationError,
    WorkingMode,
    branch_label,
    inverse_kinematics,
    parse_branch,
)
from .jacobian import condition_numbers, leg_matrices, output_jacobian
from .legs import Leg, LegPlan, leg_plan

__all__ = [
    "IKResult",
    "Leg",
    "LegPlan",
    "Orientation",
    "OutputFrame",
    "UnreachableOrientationError",
    "WorkingMode",
    "branch_label",
    "condition_numbers",
    "inverse_kinematics",
    "leg_matrices",
    "leg_plan",
    "output_frame",
    "output_jacobian",
    "parse_branch",
    "requested",
]
