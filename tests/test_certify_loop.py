"""Certification without a closed form (the loop closure in joint space, a parametric
Krawczyk test): against the chain's float equations, sweeps' located poses, the rank
truth and the numeric position analysis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

flint = pytest.importorskip("flint")

import spherikin
from spherikin.backends.batch import analyze_poses
from spherikin.certify import certify
from spherikin.certify.dual import Jet, value
from spherikin.certify.enclose import degree_ball
from spherikin.certify.loop import krawczyk, loop_system
from spherikin.cli import main
from spherikin.errors import InputError
from spherikin.families import agile_eye
from spherikin.kinematics.singularity import rank_measures
from spherikin.position.chain import chain_of
from spherikin.sweeps import Poser

HELD = {"A2": 20.0, "A3": 10.0}  # a slice of the Agile Eye that a type II pose crosses


@pytest.fixture(scope="module")
def eye() -> spherikin.Mechanism:
    return spherikin.mechanism_from_dict(agile_eye())


def _continued(mech: spherikin.Mechanism, x_deg: np.ndarray, steps: int = 400) -> np.ndarray:
    """The pose at inputs x (degrees, every input) by Newton continuation on the chain's
    square loop closure along the straight path from the file's pose (a test-local solver)."""
    chain = chain_of(mech)
    q = np.zeros(chain.n_joints)
    for t in np.linspace(0.0, 1.0, steps + 1)[1:]:
        q[chain.inputs] = np.radians(t * x_deg)
        for _ in range(50):
            rot = chain.rotations(q)
            f, jac = chain.square(rot, chain.axes(rot))
            step = np.linalg.lstsq(jac[:, chain.free], f, rcond=None)[0]
            q[chain.free] -= step
            if np.max(np.abs(step)) < 1e-15:
                break
    rot = chain.rotations(q)
    assert np.max(np.abs(chain.square(rot, chain.axes(rot))[0])) < 1e-12
    return np.asarray(chain.axes(rot))


# ------------------------------------------------------------------ the enclosures
def test_jet_forms_hold_the_float_values() -> None:
    """Second-order Taylor forms of a composite (products, sines) hold sampled values, and
    their excess over the range shrinks with the box (second order)."""
    arb = flint.arb

    def fun(a, b):  # Jets and floats alike
        if isinstance(a, Jet):
            s, c = (a * b + a).tight().sin_cos()
            return ((s * c).tight() * a - b * b * 3 + 1).tight()
        return math.sin(a * b + a) * math.cos(a * b + a) * a - b * b * 3 + 1

    rng = np.random.default_rng(1)
    ratios = []
    for r in (0.1, 0.01):
        centre = np.array([0.4, -0.05])
        box = [arb(c - r).union(arb(c + r)) for c in centre]
        x, y = Jet.variables(box, [arb(c) for c in centre])
        enc = value(fun(x, y))
        pts = rng.uniform(centre - r, centre + r, size=(400, 2))
        vals = [fun(u, v) for u, v in np.vstack([pts, centre - r, centre + r])]
        assert all(enc.contains(arb(v)) for v in vals)
        ratios.append(2 * float(enc.rad()) / (max(vals) - min(vals)))
    assert ratios[0] < 2.0 and ratios[1] < 1.15 and ratios[1] < ratios[0]


def test_arb_loop_closure_is_the_chains(eye: spherikin.Mechanism) -> None:
    """F and dF/dq in Arb at a point hold the chain's float residual and Jacobian."""
    sys = loop_system(eye)
    chain = chain_of(eye)
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.5, 0.5, chain.n_joints)
    q[chain.chords] = 0.0
    rot = chain.rotations(q)
    f, jac = chain.square(rot, chain.axes(rot))
    fa, ja = sys.residual([flint.arb(float(v)) for v in q], list(chain.tree))
    for r in range(len(f)):
        assert abs(float(fa[r].mid()) - f[r]) <= float(fa[r].rad()) + 1e-12
        for c, t in enumerate(chain.tree):
            got = ja[r][c]
            mid = 0.0 if isinstance(got, int) else float(got.mid())
            assert abs(mid - jac[r, t]) <= (0.0 if isinstance(got, int) else float(got.rad())) + 1e-12


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_krawczyk_encloses_the_solutions_of_its_box(eye: spherikin.Mechanism, data: st.DataObject) -> None:
    """The test succeeds on boxes near home, and the solutions of the numeric position
    analysis at points of the box lie in the proof's enclosure."""
    sys = loop_system(eye)
    w = data.draw(st.floats(0.5, 3.0))
    lo = np.array([data.draw(st.floats(-20, 20)) for _ in eye.inputs])
    hi = lo + w
    mid = np.radians(0.5 * (lo + hi))
    start = Poser(eye).poses(mid[None])[0][0]
    assert np.all(np.isfinite(start))
    centre = sys.newton(mid, np.zeros(sys.n_free))
    assert centre is not None
    balls = [degree_ball(a, b) for a, b in zip(lo, hi)]
    proof = krawczyk(sys, balls, mid, centre)
    assert proof is not None  # boxes this narrow, this near home, are proved
    chain = chain_of(eye)
    for u in np.random.default_rng(0).uniform(0, 1, size=(5, len(lo))):
        x = lo + u * (hi - lo)
        q = sys.newton(np.radians(x), centre)
        assert q is not None
        enc = proof.enclosure([degree_ball(v, v) for v in x])
        assert all(e.contains(flint.arb(float(v))) for e, v in zip(enc, q))
        full = np.zeros(chain.n_joints)
        full[chain.inputs] = np.radians(x)
        full[chain.free] = q
        assert np.allclose(chain.axes(chain.rotations(full)), Poser(eye).poses(np.radians(x)[None])[0][0], atol=1e-8)


# ------------------------------------------------------------------ the Agile Eye
def test_agile_eye_box_about_home_is_free_of_type_ii(eye: spherikin.Mechanism) -> None:
    cert = certify(eye, {n: (-8.0, 8.0) for n in eye.inputs}, min_width=1.0)
    assert cert.verdict == "free" and cert.free_fraction == pytest.approx(1.0)
    assert not cert.singular and not cert.undecided and not cert.unassembled
    assert max(hi - lo for b in cert.free for lo, hi in b) >= 4.0  # boxes of several degrees are proved


@pytest.fixture(scope="module")
def crossing(eye: spherikin.Mechanism) -> tuple[float, spherikin.certify.Certificate]:
    """The type II pose a sweep of A1 locates on the slice HELD, and a paving across it."""
    ds = spherikin.sweep(eye, {"A1": (-100, -85, 0.5)}, held=HELD, degrees=True)
    kinds = ds["singular_type"].values
    located = ds["singular_A1"].values[np.isin(kinds, ["II", "III"])]
    assert len(located) == 1
    s = float(located[0])
    return s, certify(eye, {"A1": (s - 3.0, s + 3.0)}, held=HELD, min_width=0.25)


def test_a_box_crossed_by_a_type_ii_pose_is_not_free(eye: spherikin.Mechanism, crossing: tuple) -> None:
    s, cert = crossing
    assert cert.verdict == "singular"
    assert not any(lo <= s <= hi for (lo, hi), in cert.free)
    assert cert.free and cert.free_fraction < 1.0
    assert len(cert.singular) >= 1
    for ((lo, hi),), w in cert.singular:
        assert lo <= w["A1"] <= hi
        assert abs(w["A1"] - s) < 0.1  # the sweep's located pose, to its accuracy
        # the rank truth on the branch (a test-local continuation) vanishes linearly at the
        # witness: it is a type II pose of the branch
        sig = []
        for d in (0.1, 0.01, 0.001):
            x = np.array([w["A1"] + d, HELD["A2"], HELD["A3"]])  # the side nearer the file's pose
            axes = _continued(eye, x)
            sig.append(float(rank_measures(eye, axes, eye.inputs)[1]))
        assert 5 < sig[0] / sig[1] < 20 and 5 < sig[1] / sig[2] < 20
        assert sig[2] < 1e-3


def test_free_boxes_end_where_the_sweep_locates_the_pose(crossing: tuple) -> None:
    s, cert = crossing
    ends = [hi for (lo, hi), in cert.free if hi <= s] + [lo for (lo, hi), in cert.free if lo >= s]
    assert min(abs(e - s) for e in ends) < 2.0


@pytest.fixture(scope="module")
def pavings(eye: spherikin.Mechanism, crossing: tuple) -> list[tuple[spherikin.Mechanism, object, dict]]:
    home = certify(eye, {"A1": (-10.0, 10.0), "A2": (-10.0, 10.0)}, held={"A3": 5.0}, min_width=1.0)
    rrp = spherikin.load_mechanism("3-rrp")
    both = certify(rrp, {"A1": (-3.0, 3.0), "A2": (-3.0, 3.0)}, types=["I", "II"], min_width=1.0)
    assert both.verdict == "free"
    return [(eye, home, {"A3": 5.0}), (eye, crossing[1], HELD), (rrp, both, {})]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_no_pose_in_a_free_box_is_type_ii(pavings: list, data: st.DataObject) -> None:
    """Poses of the numeric position analysis (the file's branch, continued from home)
    sampled in free boxes are not of the types certified by the rank truth."""
    mech, cert, held = data.draw(st.sampled_from(pavings))
    box = data.draw(st.sampled_from(cert.free))
    point = dict(held)
    for n, (lo, hi) in zip(cert.names, box):
        point[n] = data.draw(st.floats(lo, hi))
    vec = np.radians([point.get(n, 0.0) for n in mech.inputs])
    axes = Poser(mech).poses(vec[None])[0]
    assert np.all(np.isfinite(axes))
    code = int(analyze_poses(mech, axes, engine="numpy")["type"][0])
    assert code not in (2, 3) and ("I" not in cert.types or code != 1)


def test_around_on_the_loop_closure_against_the_sweep(eye: spherikin.Mechanism) -> None:
    """The certified radius about A1 = 0 (A2, A3 held) ends at the nearest pose the sweep
    locates, within its accuracy and the boxes next to the pose that cannot be proved; the
    witness just outside is a type II pose of the branch (the rank truth vanishes there)."""
    from spherikin.certify import certify_around

    ds = spherikin.sweep(eye, {"A1": (-180, 180, 1)}, held=HELD, degrees=True)
    located = ds["singular_A1"].values[np.isin(ds["singular_type"].values, ["II", "III"])]
    nearest = float(np.min(np.abs(located)))
    res = certify_around(eye, {"A1": 0.0}, held=HELD, min_width=0.1)
    assert res.limit in ("singular", "undecided")
    assert 0.99 * nearest <= res.radius <= nearest + 0.1
    assert res.witness is not None
    w = res.witness["A1"]
    assert res.radius <= abs(w) <= res.radius + 1.0 and abs(abs(w) - nearest) < 0.1
    sig = []
    for d in (0.1, 0.01, 0.001):  # towards the file's pose from the witness
        x = np.array([w - np.sign(w) * d, HELD["A2"], HELD["A3"]])
        sig.append(float(rank_measures(eye, _continued(eye, x), eye.inputs)[1]))
    assert 5 < sig[0] / sig[1] < 20 and 5 < sig[1] / sig[2] < 20


# ------------------------------------------------------------------ the command line
def test_command_line_on_the_built_in_wrists(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    assert main(["certify", "3-rrr", "--input", "A1=-4:4", "--input", "A2=-4:4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "free" and data["free_fraction"] == 1.0
    assert main(["certify", "3-rrp", "--input", "A1=-2:2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "free"
    assert main(["certify", "3-rrr", "--input", "A1=0:4", "--branch", "1"]) == 2
    assert "branch" in capsys.readouterr().err
    with pytest.raises(InputError, match="branch"):
        certify(spherikin.load_mechanism("3-rrr"), {"A1": (0, 4)}, branch=2)
