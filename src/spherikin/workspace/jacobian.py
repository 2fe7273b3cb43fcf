"""The output Jacobian J (omega_out = J thetadot_in), its condition number, and the
parallel and serial Jacobians A and B of a mechanism of dyad legs.

**J from the loop equations.** With C the loop equations (``C thetadot = 0``,
:func:`spherikin.kinematics.velocity.loop_equations`), E the rows that pick the inputs'
rates and Omega the output map (:func:`spherikin.kinematics.velocity.output_map`: the
output link's angular velocity relative to its reference, or the point's velocity), the
joint rates of the motion with input rates thetadot_in solve ``[C; E] thetadot = [0;
thetadot_in]``, so ``J = Omega [C; E]^-1 [0; I]``: its column i is the output velocity of
the motion that turns input i alone at unit rate. Solved by LU (by the SVD, a
least-squares solution, where [C; E] is exactly singular or not square). Its condition number is the 2-norm one,
sigma_max / sigma_min of J, infinite where J loses rank (type I) or [C; E] does (type II).

**A and B of dyad legs.** Leg i with joints a, m, t (base, middle, tip) gives
``omega_out = s_a thetadot_a a + s_m thetadot_m m + s_t thetadot_t t``; for its input x
(one of them) and the other two y, z, the dot product with y x z eliminates the passive
rates::

    (y x z) . omega_out = s_x (x . (y x z)) thetadot_x        A omega = B thetadot_in

so row i of A is (y x z) and B is diagonal with B_ii = s_x det[x, y, z]. A point output p
carried by the leg's second link (joints a, m) gives ``pdot = (s_a thetadot_a a + s_m
thetadot_m m) x p``; with y the non-input joint, ``y . pdot = s_x det[x, p, y] thetadot_x``,
and in the tangent basis (e_az, e_el) at p ``det A = det[y_1, y_2, p]``. det A = 0 is the
parallel (type II) singularity; det B = 0, a leg folded or stretched (a, m, t on one great
circle), the serial (type I) one, where the leg's two branches meet.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..kinematics.velocity import loop_equations, output_map, selector
from ..model import Mechanism
from .legs import LegPlan

FloatArray = NDArray[np.float64]

#: [C; E] whose smallest singular value is below this fraction of its largest counts as
#: singular (J undefined: type II).
SINGULAR_RATIO = 1e-13


def output_jacobian(mech: Mechanism, axes: FloatArray) -> FloatArray:
    """J of poses: omega_out (or the point's velocity) = J thetadot_in.

    Parameters
    ----------
    axes : ndarray, shape (..., J, 3)

    Returns
    -------
    ndarray, shape (..., 3, n)
        NaN where the pose has NaN axes or [C; E] is singular.
    """
    axes = np.asarray(axes, dtype=float)
    batch = axes.shape[:-2]
    flat = axes.reshape(-1, *axes.shape[-2:])
    n_in, n_j = len(mech.inputs), flat.shape[-2]
    out = np.full((flat.shape[0], 3, n_in), np.nan)
    ok = np.all(np.isfinite(flat), axis=(-1, -2))
    if np.any(ok):
        good = flat[ok]
        c = loop_equations(mech, good)
        e = np.broadcast_to(selector(mech, mech.inputs), (len(good), n_in, n_j))
        m = np.concatenate([c, e], axis=-2)
        x, singular = _input_motions(m, n_in)
        jac = output_map(mech, good) @ x
        jac[singular] = np.nan
        out[ok] = jac
    return out.reshape(*batch, 3, n_in)


def _input_motions(m: FloatArray, n_in: int) -> tuple[FloatArray, NDArray[np.bool_]]:
    """X with [C; E] X = [0; I] for a stack (N, R, J), and where [C; E] is singular.

    A square stack is solved by LU; where one matrix of it is exactly singular, or it is
    not square, by the SVD (the least-squares X; singular below :data:`SINGULAR_RATIO`).
    """
    n_rows, n_j = m.shape[-2:]
    rhs = np.zeros((n_rows, n_in))
    rhs[-n_in:] = np.eye(n_in)
    if n_rows == n_j:
        try:
            x = np.linalg.solve(m, np.broadcast_to(rhs, (len(m), n_rows, n_in)))
            return np.asarray(x, dtype=float), ~np.all(np.isfinite(x), axis=(-1, -2))
        except np.linalg.LinAlgError:
            pass
    u, s, vt = np.linalg.svd(m, full_matrices=False)
    singular = s[:, -1] <= SINGULAR_RATIO * s[:, 0]
    if n_rows < n_j:  # fewer equations than joints: never a unique motion
        singular[:] = True
    # x = V S^-1 U^T [0; I]: U^T [0; I] is U's last n rows, transposed
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.swapaxes(vt, -1, -2) @ (np.swapaxes(u[:, -n_in:, :], -1, -2) / s[:, :, None])
    return x, singular


def condition_numbers(jac: FloatArray) -> FloatArray:
    """The 2-norm condition numbers sigma_max / sigma_min of Jacobians (..., 3, n).

    Returns
    -------
    ndarray, shape (...)
        Infinite where J is singular or not defined (a J with NaN, :func:`output_jacobian`).
    """
    jac = np.asarray(jac, dtype=float)
    flat = jac.reshape(-1, *jac.shape[-2:])
    out = np.full(flat.shape[0], np.inf)
    ok = np.all(np.isfinite(flat), axis=(-1, -2))
    if np.any(ok):
        s = np.linalg.svd(flat[ok], compute_uv=False)
        with np.errstate(divide="ignore"):
            out[ok] = np.where(s[:, -1] > s[:, 0] * 1e-300, s[:, 0] / s[:, -1], np.inf)
    return out.reshape(jac.shape[:-2])


def has_leg_matrices(mech: Mechanism, plan: LegPlan) -> bool:
    """Whether A and B are defined: every leg a dyad with exactly one input (for a point
    output: a or m), as many legs as inputs and as the output has freedoms (3 for an output
    link, 2 for a point)."""
    if len(plan.legs) != len(mech.inputs) or len(plan.legs) != (3 if plan.kind == "orientation" else 2):
        return False
    for leg in plan.legs:
        if leg.kind != "dyad" or len(leg.inputs) != 1:
            return False
        if plan.kind == "point" and mech.joint_index[leg.inputs[0]] == leg.tip:
            return False
    return True


def leg_matrices(mech: Mechanism, plan: LegPlan, axes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """det A and det B of poses (..., J, 3), in the order of the inputs (NaN where the pose
    is NaN, or A and B are not defined, :func:`has_leg_matrices`).

    Returns
    -------
    det_a, det_b : ndarray, shape (...)
    """
    axes = np.asarray(axes, dtype=float)
    batch = axes.shape[:-2]
    if not has_leg_matrices(mech, plan):
        return np.full(batch, np.nan), np.full(batch, np.nan)
    order = {name: k for k, name in enumerate(mech.inputs)}
    legs = sorted(plan.legs, key=lambda leg: order[leg.inputs[0]])
    rows, diag = [], []
    for leg in legs:
        x = mech.joint_index[leg.inputs[0]]
        if plan.kind == "point":
            y = leg.middle if x == leg.base else leg.base
            p = axes[..., leg.tip, :]
            rows.append(axes[..., y, :])
            with np.errstate(invalid="ignore"):
                diag.append(leg.signs[x] * np.linalg.det(np.stack([axes[..., x, :], p, axes[..., y, :]], axis=-2)))
        else:
            y, z = (j for j in (leg.base, leg.middle, leg.tip) if j != x)
            yz = np.cross(axes[..., y, :], axes[..., z, :])
            rows.append(yz)
            diag.append(leg.signs[x] * np.sum(axes[..., x, :] * yz, axis=-1))
    with np.errstate(invalid="ignore"):  # NaN poses (not reachable) give NaN
        if plan.kind == "point":
            p = axes[..., plan.tips[0], :]
            det_a = np.linalg.det(np.stack([rows[0], rows[1], p], axis=-2))
        else:
            det_a = np.linalg.det(np.stack(rows, axis=-2))
    return np.asarray(det_a), np.asarray(np.prod(np.stack(diag, axis=-1), axis=-1))
