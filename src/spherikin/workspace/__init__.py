"""The orientation workspace of spherical parallel mechanisms, in output coordinates.

Modules
-------
coords
    The output's coordinates: R from the file's pose, tilt-and-torsion angles, rotation
    vectors; a point output's azimuth and elevation.
legs
    The legs (chains from the output's reference to the output) and their closed-form poses.
numeric
    The numeric solve of the other legs, batched over outputs (``ik`` and the grid).
labels
    The numeric legs' labels carried over the grid, so that a label is one solution.
jacobian
    The output Jacobian J, its condition number, the parallel and serial Jacobians A, B.
ik
    Inverse kinematics with every working mode.
grid
    A grid of outputs (tilt x azimuth at a torsion; a point's elevation x azimuth), every
    working mode's poses and measures, batched per block of rows.
scalar
    The same closed forms at one output in plain floats (the functions curves are traced on).
follow
    Numeric legs continued: a mode's det A along a curve, the free region by rays.
curves
    The type I and II curves by continuation, self-motion points, the largest singularity-free
    region about home.
dataset
    The workspace file (streamed NetCDF), its summary (fractions, free tilt, GCI).

Imports run one way: coords, legs <- numeric, jacobian <- ik, labels <- grid <- scalar, follow <- curves <- dataset.
"""

from .coords import Orientation, OutputFrame, output_frame, requested
from .dataset import run_workspace, summarize_workspace
from .grid import WorkspaceSpec, workspace_spec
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
    "WorkspaceSpec",
    "branch_label",
    "condition_numbers",
    "inverse_kinematics",
    "leg_matrices",
    "leg_plan",
    "output_frame",
    "output_jacobian",
    "parse_branch",
    "requested",
    "run_workspace",
    "summarize_workspace",
    "workspace_spec",
]
