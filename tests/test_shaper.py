"""The paper's spherical shaper (Section 5.1), reproduced: i = 1 (crank), o = 5 (ram), f = k = 0.

* Type I where P51 = P10: the great circle through link 1 (joints A, B) is perpendicular to
  the great circle through link 3 (the slot), the ram's dead centre. Found from the built-in
  shaper with the position analysis: Brent's method on the crank angle.
* Type II where P51 = P50: the great circle through link 4 (joints E, F) is perpendicular to
  the ram's guide. The built-in's crank turns fully without it, so it is constructed with
  special dimensions: the guide's pole put on the great circle of E and F.
* Type III where P51 is not determined (P41 not determined): both at once.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import brentq

from randmech import null_space_type
from spherikin import geometry
from spherikin.analysis import analyze_single_dof
from spherikin.kinematics.velocity import loop_equations, relative_velocity_map
from spherikin.position import solve_inputs
from spherikin.spec import load_mechanism

MECH = load_mechanism("shaper")
J = MECH.joint_index


def crank_pose(theta: float) -> np.ndarray:
    return solve_inputs(MECH, {"A": theta})


def perpendicular_1_3(axes: np.ndarray) -> float:
    """(A x B) . n_slot: zero where the great circle of link 1 is perpendicular to the slot."""
    return float(np.cross(axes[J["A"]], axes[J["B"]]) @ axes[J["slot"]])


def ram_dead_centres() -> list[float]:
    thetas = np.radians(np.arange(0.0, 361.0, 5.0))
    values = [perpendicular_1_3(crank_pose(t)) for t in thetas]
    roots = []
    for t0, t1, v0, v1 in zip(thetas[:-1], thetas[1:], values[:-1], values[1:]):
        if v0 * v1 < 0:
            roots.append(brentq(lambda t: perpendicular_1_3(crank_pose(t)), t0, t1, xtol=1e-13))
    return roots


def truth(axes: np.ndarray) -> str:
    return null_space_type(MECH, axes, ["A"])


def guide_on_link_4_circle(axes: np.ndarray) -> np.ndarray:
    """Special dimensions: the ram guide's pole on the great circle through E and F."""
    out = axes.copy()
    n = geometry.normalize(np.cross(axes[J["E"]], axes[J["F"]]))
    g = axes[J["guide"]]
    out[J["guide"]] = geometry.normalize(g - (g @ n) * n)
    return out


@pytest.fixture(scope="module")
def dead_centres() -> list[float]:
    return ram_dead_centres()


def test_type_i_at_the_dead_centres_of_the_ram(dead_centres):
    assert len(dead_centres) == 2  # a full crank turn has two dead centres of the ram
    for theta in dead_centres:
        axes = crank_pose(theta)
        res = analyze_single_dof(MECH, axes)
        assert res.singularity.type == "I" == truth(axes) == res.singularity.paper_type
        assert res.singularity.conditions == ["8b"]  # P51 = P10 (8a, 9a cannot hold here)
        assert geometry.axis_angle(res.poles["P_oi"], res.poles["P_if"]) < 1e-9
        assert res.ratio == 0.0
        # the ram stands still while the crank turns (velocity analysis)
        x = null_space(loop_equations(MECH, axes))[:, 0]
        omega_ram = relative_velocity_map(MECH, "ram", "frame", axes) @ x
        assert np.linalg.norm(omega_ram) < 1e-9 * abs(x[J["A"]])


def test_near_the_dead_centre_is_none(dead_centres):
    theta = dead_centres[0]
    for dt in (2e-6, -2e-6):
        res = analyze_single_dof(MECH, crank_pose(theta + dt))
        assert 1e-7 < res.singularity.measures["8b"] < 1e-4
        assert res.singularity.type == "none" == res.singularity.paper_type


def test_type_ii_link_4_perpendicular_to_the_guide():
    axes = guide_on_link_4_circle(crank_pose(np.radians(40.0)))
    res = analyze_single_dof(MECH, axes)
    assert res.singularity.type == "II" == truth(axes) == res.singularity.paper_type
    assert res.singularity.conditions == ["9b"]  # P51 = P50
    assert geometry.axis_angle(res.poles["P_oi"], res.poles["P_of"]) < 1e-9
    assert res.ratio is None


def test_type_iii_p51_not_determined(dead_centres):
    axes = guide_on_link_4_circle(crank_pose(dead_centres[0]))
    res = analyze_single_dof(MECH, axes)
    assert res.singularity.type == "III" == truth(axes) == res.singularity.paper_type
    assert res.poles["P_oi"] is None  # P51
    from spherikin.kinematics.poles import instant_poles

    poles = instant_poles(MECH, axes)
    assert not poles.get("rod", "crank").determined  # P41
    assert not poles.get("ram", "crank").determined  # P51
