"""n-dof singularity analysis: statements 1-3 against the rank truth.

Mechanisms are built here from their topology; any set of joint axes is a pose, so
singular poses are constructed geometrically (aligned links) or located with Brent's
method on a determinant along a one-parameter family of poses.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import brentq

from randmech import null_space_type
from spherikin import geometry
from spherikin.analysis import analyze_multi_dof
from spherikin.cli import main
from spherikin.kinematics.velocity import loop_equations, relative_velocity_map, selector
from spherikin.model import Mechanism
from spherikin.spec import mechanism_as_dict, mechanism_from_dict


def five_bar() -> Mechanism:
    """Fig. 10: ground 0, inputs 1, 2 (A1, A2), link 3 (B1 with 1), link 4 (C with 3, B2 with 2)."""
    joints = [("A1", "0", "1"), ("A2", "0", "2"), ("B1", "1", "3"), ("C", "3", "4"), ("B2", "4", "2")]
    return _mech(["0", "1", "2", "3", "4"], joints, ["A1", "A2"], ("4", "0"))


def three_leg(kind: str = "revolute") -> Mechanism:
    """3-RRR (kind revolute) or 3-RRP (kind slider): base 0, legs i -> i+3 -> platform 7."""
    joints = []
    for i in (1, 2, 3):
        joints += [(f"A{i}", "0", str(i)), (f"B{i}", str(i), str(i + 3)), (f"C{i}", "7" if kind == "slider" else str(i + 3),
                                                                             str(i + 3) if kind == "slider" else "7")]
    types = {f"C{i}": kind for i in (1, 2, 3)}
    return _mech([str(n) for n in range(8)], joints, ["A1", "A2", "A3"], ("7", "0"), types)


def _mech(links, joints, inputs, output, types=None) -> Mechanism:
    types = types or {}
    return mechanism_from_dict(
        {
            "spherikin": 1,
            "frame": links[0],
            "links": links,
            "joints": [
                {"name": n, "type": types.get(n, "revolute"), "links": [a, b], "axis": [1.0, 0.0, 0.0]}
                for n, a, b in joints
            ],
            "inputs": [{"joint": j} for j in inputs],
            "output": {"link": output[0], "reference": output[1]},
        }
    )


def on_circle(p, q, angle):
    n = geometry.normalize(np.cross(p, q))
    return np.cos(angle) * p + np.sin(angle) * np.cross(n, p)


def truth(mech: Mechanism, axes: np.ndarray) -> str:
    """Gosselin-Angeles type from null spaces computed here (all inputs, output link)."""
    return null_space_type(mech, axes, mech.inputs)


# ---------------------------------------------------------------------- 5R (Section 6.1)


@pytest.mark.parametrize("seed", range(8))
def test_five_bar_statements(seed):
    rng = np.random.default_rng(seed)
    mech = five_bar()
    a1, a2, b1, b2, c = geometry.normalize(rng.normal(size=(5, 3)))
    cases = {
        "none": ([a1, a2, b1, c, b2], []),
        "I": ([a1, a2, b1, on_circle(a1, b1, rng.uniform(0.4, 2.7)), b2], ["1a"]),  # links 1 and 3 aligned
        "II": ([a1, a2, b1, on_circle(b2, b1, rng.uniform(0.4, 2.7)), b2], ["2", "3"]),  # links 3 and 4 aligned
        "III": ([a1, a2, on_circle(a1, b2, 0.6), on_circle(a1, b2, 1.4), b2], ["1a", "2", "3"]),  # 1, 3, 4 aligned
    }
    for kind, (axes, conditions) in cases.items():
        axes = np.array(axes)
        res = analyze_multi_dof(mech, axes)
        assert res.singularity.type == kind == truth(mech, axes)
        assert res.singularity.paper_type == kind
        assert res.singularity.conditions == conditions
    # type I: P41 = P10 in the first sub-mechanism (H = P_10), links 1 and 3 aligned
    res = analyze_multi_dof(mech, np.array(cases["I"][0]))
    sub1 = res.submechanisms[0]
    assert sub1.input == "A1" and sub1.result.singularity.conditions == ["8b"]
    assert geometry.axis_angle(sub1.h_pole, geometry.to_positive_shell(a1)) < 1e-9
    # type II: the two P_i coincide (statement 3) and H_i = P_i in both
    res = analyze_multi_dof(mech, np.array(cases["II"][0]))
    assert geometry.axis_angle(res.submechanisms[0].pole, res.submechanisms[1].pole) < 1e-9
    for sub in res.submechanisms:
        assert geometry.axis_angle(sub.h_pole, sub.pole) < 1e-9
    # type III: H (P41 of the first) is not determined
    res = analyze_multi_dof(mech, np.array(cases["III"][0]))
    assert res.submechanisms[0].h_pole is None


def test_five_bar_near_singular_is_none():
    rng = np.random.default_rng(42)
    mech = five_bar()
    a1, a2, b1, b2 = geometry.normalize(rng.normal(size=(4, 3)))
    base = on_circle(a1, b1, 2.0)
    normal = geometry.normalize(np.cross(a1, b1))
    for eps in (1e-6, -1e-6):
        c = geometry.normalize(base + eps * normal)
        axes = np.array([a1, a2, b1, c, b2])
        res = analyze_multi_dof(mech, axes)
        assert 1e-7 < res.singularity.measures["1a"] < 1e-5
        assert res.singularity.type == "none" == res.singularity.paper_type == truth(mech, axes)


def test_common_factor_of_the_5r_is_not_a_singularity():
    """Joint B2 on the axis of A1: P_1 = P_10 (12a), discarded by the paper; P_41 undetermined."""
    rng = np.random.default_rng(9)
    mech = five_bar()
    a1, a2, b1, c = geometry.normalize(rng.normal(size=(4, 3)))
    axes = np.array([a1, a2, b1, c, a1])
    res = analyze_multi_dof(mech, axes)
    assert truth(mech, axes) == "none" == res.singularity.type
    sub1 = res.submechanisms[0].result
    assert sub1.singularity.type == "none"
    assert sub1.singularity.paper_type == "III"
    assert sub1.poles["P_oi"] is None
    assert "common factor" in sub1.singularity.note
    # links 1, 3, 4 turn as one about A1: rate about P_40 (positive shell) = +-input rate about A1
    assert sub1.ratio == pytest.approx(float(geometry.positive_shell_sign(a1)), rel=1e-9)


# ---------------------------------------------------------------------- 3-RRR and 3-RRP


def gosselin_angeles(axes: np.ndarray) -> tuple[float, float]:
    """det A and det B of A omega = B thetadot for the 3-RRR (u_i, v_i, w_i per leg)."""
    u, v, w = axes[0::3], axes[1::3], axes[2::3]
    a = np.cross(v, w)
    b = np.diag(np.einsum("ij,ij->i", u, a))
    return float(np.linalg.det(a)), float(np.linalg.det(b))


def random_three_leg_pose(rng) -> np.ndarray:
    return geometry.normalize(rng.normal(size=(9, 3)))


@pytest.mark.parametrize("kind", ["revolute", "slider"])
@pytest.mark.parametrize("seed", range(6))
def test_three_leg_type_ii_is_det_a_zero(kind, seed):
    """Along a path of poses (one middle axis turning), det A = 0 is where the analysis says II,
    the three P_i coincide (statement 3) and every b_i = 0 (statement 2)."""
    rng = np.random.default_rng(100 + seed)
    mech = three_leg(kind)
    axes = random_three_leg_pose(rng)
    turn = axes[2]  # v_1 turning about w_1: v_1 x w_1 sweeps a full circle, det A changes sign

    def at(t):
        out = axes.copy()
        out[1] = geometry.rotation_matrix(turn, t) @ axes[1]
        return out

    ts = np.linspace(-np.pi, np.pi, 721)
    vals = [gosselin_angeles(at(t))[0] for t in ts]
    roots = [brentq(lambda t: gosselin_angeles(at(t))[0], t0, t1, xtol=1e-15)
             for t0, t1, v0, v1 in zip(ts[:-1], ts[1:], vals[:-1], vals[1:]) if v0 * v1 < 0]
    assert roots
    for t in roots[:2]:
        pose = at(t)
        res = analyze_multi_dof(mech, pose)
        assert res.singularity.type in ("II", "III")
        assert truth(mech, pose) == res.singularity.type
        if res.singularity.type == "II":
            assert set(res.singularity.conditions) == {"2", "3"}
            assert abs(gosselin_angeles(pose)[1]) > 1e-6
        poles = [s.pole for s in res.submechanisms]
        assert max(geometry.axis_angle(poles[0], p) for p in poles[1:]) < 1e-8
    # generic poses between the roots are regular
    pose = at(0.5 * (roots[0] + (roots[1] if len(roots) > 1 else roots[0] + 0.2)))
    if abs(gosselin_angeles(pose)[0]) > 1e-3 and abs(gosselin_angeles(pose)[1]) > 1e-3:
        assert analyze_multi_dof(mech, pose).singularity.type == "none" == truth(mech, pose)


@pytest.mark.parametrize("kind", ["revolute", "slider"])
@pytest.mark.parametrize("leg", [0, 1, 2])
def test_three_leg_type_i_is_det_b_zero(kind, leg):
    """A leg folded or stretched (u_i, v_i, w_i on one great circle; for the 3-RRP: the great
    circle through link i perpendicular to its slipping curve): det B = 0, statement 1a, P_7i = P_i0."""
    rng = np.random.default_rng(7 + leg)
    mech = three_leg(kind)
    axes = random_three_leg_pose(rng)
    axes[3 * leg + 2] = on_circle(axes[3 * leg], axes[3 * leg + 1], rng.uniform(0.5, 2.5))
    det_a, det_b = gosselin_angeles(axes)
    assert abs(det_b) < 1e-12 and abs(det_a) > 1e-3
    res = analyze_multi_dof(mech, axes)
    assert res.singularity.type == "I" == truth(mech, axes)
    assert res.singularity.conditions == ["1a"]
    sub = res.submechanisms[leg]
    assert sub.result.singularity.conditions == ["8b"]
    assert geometry.axis_angle(sub.h_pole, geometry.to_positive_shell(axes[3 * leg])) < 1e-9
    # 1e-6 away: none
    normal = geometry.normalize(np.cross(axes[3 * leg], axes[3 * leg + 1]))
    near = axes.copy()
    near[3 * leg + 2] = geometry.normalize(axes[3 * leg + 2] + 1e-6 * normal)
    near_res = analyze_multi_dof(mech, near)
    assert near_res.singularity.type == "none" == near_res.singularity.paper_type == truth(mech, near)


def test_three_leg_type_iii():
    """A leg folded (det B = 0) at a pose where det A = 0 too: type III."""
    rng = np.random.default_rng(77)
    mech = three_leg("slider")
    axes = random_three_leg_pose(rng)
    axes[2] = on_circle(axes[0], axes[1], 1.2)  # leg 1 on one great circle: det B = 0
    turn = axes[5]  # v_2 turning about w_2

    def at(t):
        out = axes.copy()
        out[4] = geometry.rotation_matrix(turn, t) @ axes[4]
        return out

    ts = np.linspace(-np.pi, np.pi, 721)
    vals = [gosselin_angeles(at(t))[0] for t in ts]
    t0, t1 = next((a, b) for a, b, va, vb in zip(ts[:-1], ts[1:], vals[:-1], vals[1:]) if va * vb < 0)
    pose = at(brentq(lambda t: gosselin_angeles(at(t))[0], t0, t1, xtol=1e-15))
    res = analyze_multi_dof(mech, pose)
    assert res.singularity.type == "III" == truth(mech, pose)
    assert "1a" in res.singularity.conditions and "2" in res.singularity.conditions


def test_three_leg_generic_poses_are_none():
    rng = np.random.default_rng(5)
    mech = three_leg("revolute")
    checked = 0
    for _ in range(50):
        axes = random_three_leg_pose(rng)
        det_a, det_b = gosselin_angeles(axes)
        if min(abs(det_a), abs(det_b)) < 1e-3:
            continue
        res = analyze_multi_dof(mech, axes)
        assert res.singularity.type == "none" == res.singularity.paper_type == truth(mech, axes)
        checked += 1
    assert checked > 20


# ---------------------------------------------------------------------- the command line


def test_analyze_json_of_singular_pose_files(tmp_path, capsys):
    """Singular and generic poses written as files: analyze --json reports them, with submechanisms."""
    rng = np.random.default_rng(1)
    mech = five_bar()
    a1, a2, b1, b2, c = geometry.normalize(rng.normal(size=(5, 3)))
    for kind, axes in (("none", [a1, a2, b1, c, b2]), ("I", [a1, a2, b1, on_circle(a1, b1, 1.7), b2]),
                       ("II", [a1, a2, b1, on_circle(b2, b1, 1.1), b2])):
        path = tmp_path / f"five-{kind}.json"
        path.write_text(json.dumps(mechanism_as_dict(mech.with_axes(np.array(axes)))))
        assert main(["analyze", str(path), "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["singularity"]["type"] == kind
        assert data["ratio"] is None
        assert [s["input"] for s in data["submechanisms"]] == ["A1", "A2"]
        for sub in data["submechanisms"]:
            assert sub["pole"] is not None and len(sub["poles"]) == 10
            assert set(sub["measures"]) >= {"8a", "8b", "9a", "9b", "rank_I", "rank_II"}
        # P_40 of the whole 2-dof mechanism depends on the input rates: not determined at a
        # generic pose; at type I the output can turn about one axis only, which the pose fixes
        p40 = next(p for p in data["poles"] if set(p["links"]) == {"4", "0"})
        if kind == "none":
            assert p40["determined"] is False and p40["point"] is None
        if kind == "I":
            assert p40["determined"] is True
            omega = relative_velocity_map(mech, "4", "0", np.array(axes)) @ null_space(loop_equations(mech, np.array(axes)))
            assert np.linalg.matrix_rank(omega, tol=1e-9) == 1
            assert np.linalg.norm(np.cross(omega[:, 0], p40["point"])) < 1e-9 * np.linalg.norm(omega)


def test_point_output_gets_the_rank_truth_and_a_statement(tmp_path, capsys):
    """Output point B of the 5R (the axis point of joint C): the pole method does not apply; the
    rank truth is given, for the point's velocity: II where links 3 and 4 are aligned, I where
    links 1 and 3 are aligned."""
    rng = np.random.default_rng(3)
    data = mechanism_as_dict(five_bar())
    data["output"]["point"] = "C"
    mech = mechanism_from_dict(data)
    a1, a2, b1, b2, c = geometry.normalize(rng.normal(size=(5, 3)))
    for kind, axes in (("none", [a1, a2, b1, c, b2]), ("I", [a1, a2, b1, on_circle(a1, b1, 1.7), b2]),
                       ("II", [a1, a2, b1, on_circle(b2, b1, 1.1), b2])):
        axes = np.array(axes)
        path = tmp_path / f"point-{kind}.json"
        path.write_text(json.dumps(mechanism_as_dict(mech.with_axes(axes))))
        assert main(["analyze", str(path), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        sing = out["singularity"]
        assert sing["type"] == kind
        assert sing["paper_type"] is None and sing["conditions"] == []
        assert "cannot be applied" in sing["note"]
        # independent truth: null spaces with the point's velocity as the output
        m = loop_equations(mech, axes)
        vel = -geometry.skew(axes[3]) @ relative_velocity_map(mech, "4", "0", axes)
        e = selector(mech, ["A1", "A2"])
        ii = null_space(np.vstack([m, e]), rcond=1e-10)
        i = null_space(np.vstack([m, vel]), rcond=1e-10)
        assert (ii.shape[1] > 0 and np.linalg.norm(vel @ ii) > 1e-8) == (kind == "II")
        assert (i.shape[1] > 0 and np.linalg.norm(e @ i) > 1e-8) == (kind == "I")


def test_point_output_must_be_a_joint_of_the_output_link():
    from spherikin.errors import SpecError

    data = mechanism_as_dict(five_bar())
    data["output"]["point"] = "A1"
    with pytest.raises(SpecError, match=r"output\.point: joint 'A1' is not on the output link '4'"):
        mechanism_from_dict(data)
    data["output"]["point"] = "nope"
    with pytest.raises(SpecError, match=r"output\.point: unknown joint 'nope'"):
        mechanism_from_dict(data)


# ---------------------------------------------------------------------- built-ins reached with --input


#: The joints of each leg whose folding is a type I (for the 5R: links 1 and 3, 2 and 4).
LEGS = {
    "5r": {"A1": ("A1", "B", "C"), "A2": ("A2", "D", "C")},
    "3-rrr": {f"A{i}": (f"A{i}", f"B{i}", f"C{i}") for i in (1, 2, 3)},
    "3-rrp": {f"A{i}": (f"A{i}", f"B{i}", f"S{i}") for i in (1, 2, 3)},
}


def _leg_stretch(mech, axes, joints):
    """Signed type-I factor of a leg: det[u, v, w] of its three joints."""
    u, v, w = (axes[mech.joint_index[j]] for j in joints)
    return float(geometry.triple_product(u, v, w))


def _find_leg_singularity(mech, name):
    """(driven input, its value, leg) where a leg folds, driving one input from the file's pose."""
    from spherikin.errors import AssemblyError
    from spherikin.position import solve_inputs

    for inp in mech.inputs:
        for leg, joints in LEGS[name].items():
            def g(t, inp=inp, joints=joints):
                return _leg_stretch(mech, solve_inputs(mech, {inp: t}), joints)

            for direction in (+1.0, -1.0):
                ts = direction * np.radians(np.arange(0.0, 361.0, 3.0))
                vals = []
                for t in ts:
                    try:
                        vals.append(g(t))
                    except AssemblyError:  # beyond a dead centre on this side
                        break
                for t0, t1, v0, v1 in zip(ts[:-1], ts[1:], vals[:-1], vals[1:]):
                    if v0 * v1 < 0:
                        return inp, brentq(g, t0, t1, xtol=1e-14), leg
    return None


@pytest.mark.parametrize("name", ["5r"])
def test_builtin_generic_and_type_i_reached_with_input(name, capsys):
    """Generic at the file's pose; type I where a leg is folded or stretched (for the 5R:
    links 1 and 3 aligned), reached with `analyze --input NAME=DEG` from a root found by
    driving one input.

    The 3-RRP and the Agile-Eye-like 3-RRR are left out here: driven by one input from
    their files' poses they meet no leg singularity before the path ends (the 3-RRP at input
    dead centres, tested below; the 3-RRR at branch points where all three legs stretch
    together and det A, det B vanish at once). Their types are tested on constructed poses
    above, and their files' poses are checked generic here."""
    from spherikin.spec import load_mechanism

    mech = load_mechanism(name)
    for mech_name in (name, "3-rrr", "3-rrp"):
        assert main(["analyze", mech_name, "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["singularity"]["type"] == "none" and data["singularity"]["conditions"] == []
        assert len(data["submechanisms"]) == len(load_mechanism(mech_name).inputs)
    found = _find_leg_singularity(mech, name)
    assert found is not None, "no leg folds"
    inp, root, leg = found
    assert main(["analyze", name, "--input", f"{inp}={float(np.degrees(root))!r}", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["singularity"]["type"] == "I"
    assert "1a" in data["singularity"]["conditions"]
    sub = next(s for s in data["submechanisms"] if s["input"] == leg)
    assert "8b" in sub["conditions"]
    # H_i = P_i0: the pole of the output relative to input link i is on the input axis
    pose = np.array([data["pose"][j.name] for j in mech.joints])
    assert geometry.axis_angle(np.array(sub["H"]), geometry.to_positive_shell(pose[mech.joint_index[leg]])) < 1e-9
    assert truth(mech, pose) == "I"


@pytest.mark.parametrize("name", ["3-rrp"])
def test_builtin_type_ii_at_the_located_dead_centre(name, tmp_path, capsys):
    """Driving A1 until the platform's input dead centre: the located pose, written as a file,
    is type II (statements 2 and 3: the three P_i coincide)."""
    from spherikin.position import trace_path
    from spherikin.spec import load_mechanism

    mech = load_mechanism(name)
    result = trace_path(mech, {"A1": np.radians(np.arange(0.0, 180.0, 2.0))})
    dead = result.dead_centre
    assert dead is not None and dead.kind == "fold"
    path = tmp_path / "dead.yaml"
    import yaml

    path.write_text(yaml.safe_dump(mechanism_as_dict(mech.with_axes(dead.axes))))
    assert main(["analyze", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["singularity"]["type"] == "II" == truth(mech, dead.axes)
    assert set(data["singularity"]["conditions"]) == {"2", "3"}
    poles = [np.array(s["pole"]) for s in data["submechanisms"]]
    assert max(geometry.axis_angle(poles[0], p) for p in poles[1:]) < 1e-8
