"""Unit and property tests of the sphere geometry (spherikin.geometry)."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from randmech import random_unit_vectors, unit_vectors
from spherikin import geometry
from spherikin.errors import GeometryError, SpherikinError
from spherikin.geometry import IntersectionKind

RNG_SEED = 20110101


def _perpendicular(p: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to unit p."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(p[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(p, helper)
    return v / np.linalg.norm(v)


def _point_at(p: np.ndarray, t: float) -> np.ndarray:
    """The point at arc t (radians) from unit p along a great circle, by cos/sin (closed form)."""
    return np.cos(t) * p + np.sin(t) * _perpendicular(p)


# ---------------------------------------------------------------------- docstrings
def test_docstring_examples_run() -> None:
    result = doctest.testmod(geometry, extraglobs={"np": np})
    assert result.attempted >= 4
    assert result.failed == 0


# ---------------------------------------------------------------------- norm, normalize
def test_norm_batched_shape_and_values() -> None:
    v = np.arange(2 * 4 * 3, dtype=float).reshape(2, 4, 3)
    n = geometry.norm(v)
    assert n.shape == (2, 4)
    np.testing.assert_allclose(n, np.sqrt((v**2).sum(-1)), rtol=1e-15)


def test_normalize_gives_unit_vectors_in_same_direction() -> None:
    rng = np.random.default_rng(RNG_SEED)
    v = rng.normal(size=(3, 5, 3)) * rng.uniform(1e-6, 1e6, size=(3, 5, 1))
    u = geometry.normalize(v)
    assert u.shape == v.shape
    np.testing.assert_allclose(np.linalg.norm(u, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.cross(u, v), 0.0, atol=1e-9 * np.abs(v).max())
    assert np.all(np.sum(u * v, axis=-1) > 0)


def test_normalize_example() -> None:
    np.testing.assert_array_equal(geometry.normalize([0.0, 3.0, 4.0]), [0.0, 0.6, 0.8])


@pytest.mark.parametrize("big", [1e160, 1e300, 1e307])
def test_normalize_huge_components_do_not_overflow(big: float) -> None:
    np.testing.assert_allclose(geometry.normalize([big, big, 0.0]), [2**-0.5, 2**-0.5, 0.0], rtol=1e-15)


def test_normalize_tiny_components_with_zero_atol() -> None:
    np.testing.assert_allclose(geometry.normalize([1e-300, 0.0, 1e-300], atol=0.0), [2**-0.5, 0.0, 2**-0.5])


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        ([0.0, 0.0, 0.0], r"non-zero vectors, got a vector of length 0"),
        ([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], r"non-zero vectors"),
        ([1e-13, 0.0, 0.0], r"non-zero vectors, got a vector of length 1e-13"),
        ([np.nan, 0.0, 1.0], r"finite vectors, got a NaN or infinite component"),
        ([np.inf, 0.0, 1.0], r"finite vectors, got a NaN or infinite component"),
        ([[1.0, 0.0, 0.0], [0.0, -np.inf, 0.0]], r"finite vectors"),
        ([1.0, 2.0, 3.0, 4.0], r"Expected v of shape \(\.\.\., 3\), got \(4,\)"),
        ([[1.0, 2.0], [3.0, 4.0]], r"Expected v of shape \(\.\.\., 3\), got \(2, 2\)"),
        (1.0, r"Expected v of shape \(\.\.\., 3\), got \(\)"),
        (["a", "b", "c"], r"Expected v as an array of numbers"),
    ],
)
def test_normalize_errors(bad: object, match: str) -> None:
    with pytest.raises(GeometryError, match=match):
        geometry.normalize(bad)  # type: ignore[arg-type]


def test_geometry_error_is_a_value_error_and_a_spherikin_error() -> None:
    with pytest.raises(ValueError, match="non-zero"):
        geometry.normalize([0.0, 0.0, 0.0])
    assert issubclass(GeometryError, SpherikinError)


def test_normalize_or_nan_flags_instead_of_raising() -> None:
    out = geometry.normalize_or_nan([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [np.nan, 0.0, 0.0], [1e-13, 0.0, 0.0]])
    assert out.shape == (4, 3)
    assert np.all(np.isnan(out[0])) and np.all(np.isnan(out[2])) and np.all(np.isnan(out[3]))
    np.testing.assert_array_equal(out[1], [0.0, 1.0, 0.0])


def test_normalize_or_nan_checks_shape() -> None:
    with pytest.raises(GeometryError, match=r"shape \(\.\.\., 3\), got \(2,\)"):
        geometry.normalize_or_nan([1.0, 2.0])


# ---------------------------------------------------------------------- positive shell
SHELL_CASES = [
    # (vector, on the positive shell?)
    ([1.0, 0.0, 0.0], True),
    ([-1.0, 0.0, 0.0], False),
    ([0.3, -0.9, -0.3], True),  # x > 0 decides, whatever y and z
    ([-0.3, 0.9, 0.3], False),
    ([0.0, 1.0, 0.0], True),  # x = 0, y > 0
    ([0.0, -1.0, 0.0], False),
    ([0.0, 0.6, -0.8], True),  # x = 0, y > 0 decides, whatever z
    ([0.0, -0.6, 0.8], False),
    ([0.0, 0.0, 1.0], True),  # x = y = 0, z > 0
    ([0.0, 0.0, -1.0], False),
    # within the tolerance (1e-12) x counts as 0, then y decides
    ([1e-13, -1.0, 0.0], False),
    ([-1e-13, 1.0, 0.0], True),
    ([5e-13, 0.6, -0.8], True),
    ([-5e-13, -0.6, 0.8], False),
    # beyond the tolerance x decides
    ([2e-12, -1.0, 0.0], True),
    ([-2e-12, 1.0, 0.0], False),
    # x and y within the tolerance: z decides
    ([1e-13, -1e-13, 1.0], True),
    ([-1e-13, 1e-13, -1.0], False),
    ([0.0, 2e-12, -1.0], True),  # y beyond the tolerance decides
]


@pytest.mark.parametrize(("p", "expected"), SHELL_CASES)
def test_on_positive_shell_cases(p: list[float], expected: bool) -> None:
    assert bool(geometry.on_positive_shell(p)) is expected


@pytest.mark.parametrize(("p", "expected"), SHELL_CASES)
def test_to_positive_shell_cases(p: list[float], expected: bool) -> None:
    q = geometry.to_positive_shell(p)
    np.testing.assert_array_equal(q, np.array(p) if expected else -np.array(p))
    assert geometry.on_positive_shell(q)
    assert geometry.positive_shell_sign(p) == (1.0 if expected else -1.0)


def test_positive_shell_custom_tolerance() -> None:
    p = [1e-6, -1.0, 0.0]
    assert geometry.on_positive_shell(p)
    assert not geometry.on_positive_shell(p, atol=1e-5)
    np.testing.assert_array_equal(geometry.to_positive_shell(p, atol=1e-5), [-1e-6, 1.0, 0.0])


def test_to_positive_shell_has_no_negative_zeros() -> None:
    q = geometry.to_positive_shell([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    assert not np.any(np.signbit(q[q == 0.0]))


def test_positive_shell_batched_shapes() -> None:
    p = random_unit_vectors(np.random.default_rng(RNG_SEED), 24).reshape(2, 3, 4, 3)
    assert geometry.on_positive_shell(p).shape == (2, 3, 4)
    assert geometry.to_positive_shell(p).shape == (2, 3, 4, 3)
    assert geometry.positive_shell_sign(p).shape == (2, 3, 4)
    assert np.all(geometry.on_positive_shell(geometry.to_positive_shell(p)))


@given(unit_vectors())
def test_exactly_one_of_p_and_minus_p_on_the_shell(p: np.ndarray) -> None:
    assert bool(geometry.on_positive_shell(p)) != bool(geometry.on_positive_shell(-p))
    q = geometry.to_positive_shell(p)
    assert geometry.on_positive_shell(q)
    np.testing.assert_array_equal(geometry.to_positive_shell(q), q)  # idempotent
    np.testing.assert_array_equal(geometry.to_positive_shell(-p), q)  # one representative per axis


@given(st.floats(-1e-12, 1e-12), st.floats(0.0, 2 * np.pi))
def test_igc_points_keep_a_stable_representative(noise: float, t: float) -> None:
    """A point of the IGC (x = 0) and its x-perturbations within the tolerance map alike."""
    c = np.array([0.0, np.cos(t), np.sin(t)])
    if abs(c[1]) <= 1e-12:
        c[1] = 0.0
    noisy = c + np.array([noise, 0.0, 0.0])
    q, q_noisy = geometry.to_positive_shell(c), geometry.to_positive_shell(noisy)
    assert q[1] > 0 or (q[1] == 0 and q[2] > 0)
    np.testing.assert_allclose(q_noisy[1:], q[1:], atol=0)


# ---------------------------------------------------------------------- arcs and angles
def test_arc_length_simple_values() -> None:
    e = np.eye(3)
    np.testing.assert_allclose(geometry.arc_length(e[0], e[1]), np.pi / 2, rtol=1e-15)
    assert geometry.arc_length(e[0], e[0]) == 0.0
    assert geometry.arc_length(e[2], -e[2]) == np.pi


@pytest.mark.parametrize("t", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 0.5, np.pi / 2, 3.0, np.pi - 1e-6, np.pi - 1e-9])
def test_arc_length_accurate_near_zero_and_pi(t: float) -> None:
    p = geometry.normalize([0.3, -0.5, 0.8])
    q = _point_at(p, t)
    # absolute accuracy of a few ulps of pi, and relative accuracy near 0 (arccos would lose both)
    assert abs(float(geometry.arc_length(p, q)) - t) <= 1e-15 + 1e-12 * t


@given(unit_vectors(), st.floats(0.0, np.pi))
def test_arc_length_of_a_constructed_arc(p: np.ndarray, t: float) -> None:
    q = _point_at(p, t)
    assert abs(float(geometry.arc_length(p, q)) - t) < 1e-14
    assert abs(float(geometry.arc_length(q, p)) - t) < 1e-14


@given(unit_vectors(), unit_vectors())
def test_axis_angle_is_the_smaller_of_the_two_arcs(p: np.ndarray, q: np.ndarray) -> None:
    arc = float(geometry.arc_length(p, q))
    angle = float(geometry.axis_angle(p, q))
    assert 0.0 <= angle <= np.pi / 2 + 1e-15
    assert abs(angle - min(arc, np.pi - arc)) < 1e-14
    assert abs(float(geometry.axis_angle(p, -q)) - angle) < 1e-15


def test_arc_functions_broadcast_and_check_shapes() -> None:
    p = random_unit_vectors(np.random.default_rng(RNG_SEED), 12).reshape(4, 3, 3)
    assert geometry.arc_length(p, [1.0, 0.0, 0.0]).shape == (4, 3)
    assert geometry.axis_angle(p[:, :1], p).shape == (4, 3)
    with pytest.raises(GeometryError, match=r"Expected q of shape \(\.\.\., 3\), got \(2,\)"):
        geometry.arc_length([1.0, 0.0, 0.0], [1.0, 0.0])
    with pytest.raises(GeometryError, match=r"Expected p of shape"):
        geometry.axis_angle([1.0], [1.0, 0.0, 0.0])


# ---------------------------------------------------------------------- great circles
@given(unit_vectors(), unit_vectors())
def test_great_circle_normal_is_unit_and_perpendicular(p: np.ndarray, q: np.ndarray) -> None:
    n = geometry.great_circle_normal(p, q)
    if np.linalg.norm(np.cross(p, q)) <= 1e-12:
        assert np.all(np.isnan(n))
        return
    assert abs(np.linalg.norm(n) - 1.0) < 1e-15
    bound = 1e-15 + 1e-15 / np.linalg.norm(np.cross(p, q))  # rounding of p x q, divided by its length
    assert abs(n @ p) < bound and abs(n @ q) < bound
    assert n @ np.cross(p, q) > 0  # right-handed: from p towards q
    assert geometry.lies_on_great_circle(p, n) and geometry.lies_on_great_circle(q, n)


@pytest.mark.parametrize(
    "q",
    [
        [0.0, 0.6, 0.8],  # coincident
        [0.0, -0.6, -0.8],  # antipodal
        [1e-13, 0.6, 0.8],  # coincident within the tolerance
        [0.0, -0.6 + 1e-13, -0.8],  # antipodal within the tolerance
    ],
)
def test_great_circle_normal_undetermined(q: list[float]) -> None:
    assert np.all(np.isnan(geometry.great_circle_normal([0.0, 0.6, 0.8], q)))


def test_lies_on_great_circle() -> None:
    n = np.array([0.0, 0.0, 1.0])
    assert geometry.lies_on_great_circle([1.0, 0.0, 0.0], n)
    assert geometry.lies_on_great_circle([0.6, 0.8, 1e-10], n)
    assert not geometry.lies_on_great_circle([0.6, 0.8, 1e-8], n)
    assert geometry.lies_on_great_circle([0.6, 0.8, 1e-8], n, atol=1e-7)
    out = geometry.lies_on_great_circle(np.eye(3), n)
    np.testing.assert_array_equal(out, [True, True, False])


def test_triple_product_against_determinant() -> None:
    rng = np.random.default_rng(RNG_SEED)
    a, b, c = (random_unit_vectors(rng, 10) for _ in range(3))
    expected = np.linalg.det(np.stack([a, b, c], axis=-2))
    np.testing.assert_allclose(geometry.triple_product(a, b, c), expected, atol=1e-15)
    assert geometry.triple_product(*np.eye(3)) == 1.0
    # three points of one great circle
    p = geometry.normalize([1.0, 2.0, 3.0])
    assert abs(float(geometry.triple_product(p, _point_at(p, 0.7), _point_at(p, 2.1)))) < 1e-15


# ---------------------------------------------------------------------- intersections
def _assert_kind(kind: np.ndarray, expected: IntersectionKind) -> None:
    value = kind[()]
    assert isinstance(value, IntersectionKind), f"kind is {value!r}, not an IntersectionKind"
    assert value is expected


def test_intersection_docstring_case() -> None:
    point, kind = geometry.great_circle_intersection([0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 0, 1])
    np.testing.assert_array_equal(point, [0.0, 0.0, 1.0])
    assert kind.shape == ()
    _assert_kind(kind, IntersectionKind.POINT)


def test_intersection_of_two_generic_circles() -> None:
    rng = np.random.default_rng(RNG_SEED)
    p1, q1, p2, q2 = random_unit_vectors(rng, 4)
    point, kind = geometry.great_circle_intersection(p1, q1, p2, q2)
    _assert_kind(kind, IntersectionKind.POINT)
    # independent: the common axis is the null space of [n1; n2]
    n1, n2 = np.cross(p1, q1), np.cross(p2, q2)
    axis = np.linalg.svd(np.stack([n1, n2]))[2][-1]
    assert float(geometry.axis_angle(point, axis)) < 1e-14
    assert geometry.on_positive_shell(point)
    assert abs(np.linalg.norm(point) - 1.0) < 1e-15


def test_intersection_same_circle() -> None:
    p = geometry.normalize([0.2, 0.5, -0.4])
    a, b, c, d = (_point_at(p, t) for t in (0.1, 1.2, 2.0, 4.0))
    for p2, q2 in [(c, d), (d, c), (a, b), (-a, c)]:  # either orientation, or the very same points
        point, kind = geometry.great_circle_intersection(a, b, p2, q2)
        _assert_kind(kind, IntersectionKind.SAME_CIRCLE)
        assert np.all(np.isnan(point))


def test_intersection_same_circle_within_tolerance() -> None:
    e = np.eye(3)
    tilt = lambda s: geometry.normalize([0.0, 1.0, s])
    # circle 1: the equator through e0, e1; circle 2 through e0 and e1 tilted by sine s
    point, kind = geometry.great_circle_intersection(e[0], e[1], e[0], tilt(1e-11))
    _assert_kind(kind, IntersectionKind.SAME_CIRCLE)
    point, kind = geometry.great_circle_intersection(e[0], e[1], e[0], tilt(1e-6))
    _assert_kind(kind, IntersectionKind.POINT)
    np.testing.assert_allclose(point, e[0], atol=1e-15)
    point, kind = geometry.great_circle_intersection(e[0], e[1], e[0], tilt(1e-6), atol=1e-5)
    _assert_kind(kind, IntersectionKind.SAME_CIRCLE)


@pytest.mark.parametrize("which", ["first", "second", "both"])
@pytest.mark.parametrize("how", ["coincident", "antipodal", "coincident within tolerance"])
def test_intersection_undetermined_circle(which: str, how: str) -> None:
    rng = np.random.default_rng(RNG_SEED)
    p1, q1, p2, q2 = random_unit_vectors(rng, 4)
    bad = {"coincident": lambda p: p, "antipodal": lambda p: -p,
           "coincident within tolerance": lambda p: geometry.normalize(p + 1e-11 * _perpendicular(p))}[how]
    if which in ("first", "both"):
        q1 = bad(p1)
    if which in ("second", "both"):
        q2 = bad(p2)
    point, kind = geometry.great_circle_intersection(p1, q1, p2, q2)
    _assert_kind(kind, IntersectionKind.UNDETERMINED_CIRCLE)
    assert np.all(np.isnan(point))


def test_intersection_undetermined_beats_same_circle() -> None:
    """Both circles degenerate at one point: the circles are undetermined, not the same."""
    p = np.array([0.0, 0.0, 1.0])
    point, kind = geometry.great_circle_intersection(p, p, p, -p)
    _assert_kind(kind, IntersectionKind.UNDETERMINED_CIRCLE)
    assert np.all(np.isnan(point))


def test_intersection_with_nan_input_is_undetermined() -> None:
    nan = np.full(3, np.nan)
    point, kind = geometry.great_circle_intersection(nan, [0, 1, 0], [1, 0, 0], [0, 0, 1])
    _assert_kind(kind, IntersectionKind.UNDETERMINED_CIRCLE)
    assert np.all(np.isnan(point))


@pytest.mark.parametrize(
    ("common", "expected"),
    [
        ([0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, -1.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.6, -0.8], [0.0, 0.6, -0.8]),
        ([0.0, -0.6, 0.8], [0.0, 0.6, -0.8]),
        ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]),
    ],
)
def test_intersection_on_the_igc(common: list[float], expected: list[float]) -> None:
    """Circles meeting on the IGC (x = 0): the representative with y > 0 (or y = 0, z > 0)."""
    c = np.array(common)
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):  # through c and random other points: rounding may leave x = +-1e-17
        a, b = random_unit_vectors(rng, 2)
        point, kind = geometry.great_circle_intersection(c, a, b, c)
        _assert_kind(kind, IntersectionKind.POINT)
        np.testing.assert_allclose(point, expected, atol=1e-14)
        assert geometry.on_positive_shell(point)


def test_intersection_of_circles_meeting_on_the_igc_from_points_off_it() -> None:
    # circle 1: the plane y = z; circle 2: the plane -x + y - z = 0; none of the four
    # defining points is on the IGC, the common point (0, 1, 1)/sqrt(2) is
    a1, b1 = geometry.normalize([1.0, 1.0, 1.0]), geometry.normalize([-1.0, 1.0, 1.0])
    a2, b2 = geometry.normalize([1.0, 1.0, 0.0]), geometry.normalize([-1.0, 1.0, 2.0])
    point, kind = geometry.great_circle_intersection(a1, b1, a2, b2)
    _assert_kind(kind, IntersectionKind.POINT)
    np.testing.assert_allclose(point, [0.0, 2**-0.5, 2**-0.5], atol=1e-15)
    yz, inf = geometry.to_reference_plane(point)
    assert bool(inf)
    np.testing.assert_allclose(yz, [2**-0.5, 2**-0.5], atol=1e-15)


def test_intersection_batched_equals_looped() -> None:
    rng = np.random.default_rng(RNG_SEED)
    p1, q1, p2, q2 = (random_unit_vectors(rng, 6) for _ in range(4))
    q1[1] = p1[1]  # undetermined circle
    p2[2], q2[2] = q1[2], p1[2]  # same circle
    q2[3] = -p2[3]  # undetermined (antipodal)
    p1[4], q1[4], p2[4] = [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]  # IGC
    points, kinds = geometry.great_circle_intersection(p1, q1, p2, q2)
    assert points.shape == (6, 3) and kinds.shape == (6,)
    for k in range(6):
        point, kind = geometry.great_circle_intersection(p1[k], q1[k], p2[k], q2[k])
        np.testing.assert_array_equal(points[k], point)
        assert kinds[k] is kind[()]
    assert [kinds[k] for k in (1, 2, 3)] == [
        IntersectionKind.UNDETERMINED_CIRCLE, IntersectionKind.SAME_CIRCLE, IntersectionKind.UNDETERMINED_CIRCLE
    ]
    assert all(isinstance(kk, IntersectionKind) for kk in kinds)
    points2, kinds2 = geometry.great_circle_intersection(
        p1.reshape(2, 3, 3), q1.reshape(2, 3, 3), p2.reshape(2, 3, 3), q2.reshape(2, 3, 3)
    )
    assert points2.shape == (2, 3, 3) and kinds2.shape == (2, 3)
    np.testing.assert_array_equal(points2.reshape(6, 3), points)


def test_intersection_kind_values() -> None:
    assert IntersectionKind.POINT == "point"
    assert IntersectionKind.SAME_CIRCLE.value == "same circle"
    assert IntersectionKind.UNDETERMINED_CIRCLE.value == "undetermined circle"


@given(unit_vectors(), unit_vectors(), unit_vectors(), unit_vectors())
def test_intersection_lies_on_both_circles_on_the_positive_shell(p1, q1, p2, q2) -> None:  # type: ignore[no-untyped-def]
    point, kind = geometry.great_circle_intersection(p1, q1, p2, q2)
    n1, n2 = geometry.great_circle_normal(p1, q1, 1e-9), geometry.great_circle_normal(p2, q2, 1e-9)
    if np.isnan(n1[0]) or np.isnan(n2[0]):
        _assert_kind(kind, IntersectionKind.UNDETERMINED_CIRCLE)
        return
    if np.linalg.norm(np.cross(n1, n2)) <= 1e-9:
        _assert_kind(kind, IntersectionKind.SAME_CIRCLE)
        return
    _assert_kind(kind, IntersectionKind.POINT)
    assert abs(np.linalg.norm(point) - 1.0) < 1e-14
    assert abs(point @ n1) < 1e-12 and abs(point @ n2) < 1e-12
    assert geometry.on_positive_shell(point)


# ---------------------------------------------------------------------- reference plane
def test_reference_plane_simple_points() -> None:
    yz, inf = geometry.to_reference_plane([[1.0, 0.0, 0.0], [1.0, 1.0, -2.0], [-1.0, 1.0, -2.0], [0.0, 0.6, 0.8]])
    np.testing.assert_allclose(yz, [[0.0, 0.0], [1.0, -2.0], [-1.0, 2.0], [0.6, 0.8]], rtol=1e-15)
    np.testing.assert_array_equal(inf, [False, False, False, True])


@pytest.mark.parametrize(
    ("p", "direction"),
    [
        ([0.0, 1.0, 0.0], [1.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0]),
        ([0.0, 0.0, 1.0], [0.0, 1.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0]),
        ([0.0, -0.6, 0.8], [0.6, -0.8]),
        ([1e-13, -0.6, 0.8], [0.6, -0.8]),  # x within the tolerance of the IGC
    ],
)
def test_igc_points_project_to_directions(p: list[float], direction: list[float]) -> None:
    yz, inf = geometry.to_reference_plane(p)
    assert bool(inf)
    np.testing.assert_allclose(yz, direction, atol=1e-15)
    back = geometry.from_reference_plane(yz, inf)
    np.testing.assert_allclose(back, geometry.to_positive_shell(np.array(p) * [0, 1, 1]), atol=1e-15)


def test_from_reference_plane_directions_are_axes() -> None:
    """A direction at infinity and its opposite are one IGC point."""
    a = geometry.from_reference_plane([0.6, 0.8], True)
    b = geometry.from_reference_plane([-0.6, -0.8], True)
    c = geometry.from_reference_plane([3.0, 4.0], True)
    np.testing.assert_allclose(a, [0.0, 0.6, 0.8], atol=1e-15)
    np.testing.assert_allclose(b, a, atol=1e-15)
    np.testing.assert_allclose(c, a, atol=1e-15)


@given(unit_vectors())
def test_sphere_plane_sphere_round_trip(p: np.ndarray) -> None:
    yz, inf = geometry.to_reference_plane(p)
    back = geometry.from_reference_plane(yz, inf)
    # within the IGC tolerance (ATOL) a point counts as on the IGC: it comes back with x = 0
    np.testing.assert_allclose(back, geometry.to_positive_shell(p), atol=1e-14 + (geometry.ATOL if inf else 0.0))


@given(unit_vectors(), st.booleans())
def test_igc_round_trip(v: np.ndarray, negate: bool) -> None:
    p = np.array([0.0, v[1], v[2]])
    if np.linalg.norm(p) < 0.1:
        return
    p = geometry.normalize(p) * (-1 if negate else 1)
    yz, inf = geometry.to_reference_plane(p)
    assert bool(inf)
    assert abs(np.linalg.norm(yz) - 1.0) < 1e-15
    np.testing.assert_allclose(geometry.from_reference_plane(yz, inf), geometry.to_positive_shell(p), atol=1e-15)


@given(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))
def test_plane_sphere_plane_round_trip(y: float, z: float) -> None:
    p = geometry.from_reference_plane([y, z])
    assert geometry.on_positive_shell(p) and p[0] > 0
    yz, inf = geometry.to_reference_plane(p)
    assert not bool(inf)
    np.testing.assert_allclose(yz, [y, z], rtol=1e-12, atol=1e-12)


def test_reference_plane_central_projection_is_collinear_with_o() -> None:
    """The plane point (1, y, z) lies on the line through O and the sphere point."""
    p = random_unit_vectors(np.random.default_rng(RNG_SEED), 50)
    yz, inf = geometry.to_reference_plane(p)
    assert not inf.any()
    plane = np.concatenate([np.ones((50, 1)), yz], axis=-1)
    np.testing.assert_allclose(np.cross(plane, p), 0.0, atol=1e-12 * np.abs(plane).max())


def test_reference_plane_batched_shapes() -> None:
    p = random_unit_vectors(np.random.default_rng(RNG_SEED), 20).reshape(4, 5, 3)
    p[0, 0] = [0.0, 0.0, -1.0]
    yz, inf = geometry.to_reference_plane(p)
    assert yz.shape == (4, 5, 2) and inf.shape == (4, 5)
    back = geometry.from_reference_plane(yz, inf)
    assert back.shape == (4, 5, 3)
    np.testing.assert_allclose(back, geometry.to_positive_shell(p), atol=1e-13)


@pytest.mark.parametrize(
    ("yz", "at_inf", "match"),
    [
        ([1.0, 2.0, 3.0], False, r"Expected yz of shape \(\.\.\., 2\), got \(3,\)"),
        (1.0, False, r"Expected yz of shape \(\.\.\., 2\), got \(\)"),
        ([0.0, 0.0], True, r"non-zero vectors"),  # a point at infinity needs a direction
        ([np.nan, 0.0], False, r"finite vectors"),
        ([np.inf, 0.0], False, r"finite vectors"),
        ([[1.0, 2.0], [3.0, 4.0]], [True, False, True], r"Expected at_infinity of shape \(2,\)"),
        (["a", "b"], False, r"Expected yz as an array of numbers"),
    ],
)
def test_from_reference_plane_errors(yz: object, at_inf: object, match: str) -> None:
    with pytest.raises(GeometryError, match=match):
        geometry.from_reference_plane(yz, at_inf)  # type: ignore[arg-type]


def test_to_reference_plane_wrong_shape() -> None:
    with pytest.raises(GeometryError, match=r"Expected v of shape \(\.\.\., 3\), got \(2,\)"):
        geometry.to_reference_plane([1.0, 0.0])


# ---------------------------------------------------------------------- rotations
@given(unit_vectors(), st.floats(-10.0, 10.0))
def test_rotation_matrix_orthonormal_right_handed_matches_scipy(axis: np.ndarray, angle: float) -> None:
    r = geometry.rotation_matrix(axis, angle)
    assert r.shape == (3, 3)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(r) - 1.0) < 1e-14
    np.testing.assert_allclose(r @ axis, axis, atol=1e-14)  # the axis is fixed
    np.testing.assert_allclose(r, Rotation.from_rotvec(angle * axis).as_matrix(), atol=1e-14)


def test_rotation_matrix_is_right_handed() -> None:
    e = np.eye(3)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        np.testing.assert_allclose(geometry.rotation_matrix(e[k], np.pi / 2) @ e[i], e[j], atol=1e-15)
    # a small positive rotation moves x towards y about +z
    v = geometry.rotation_matrix([0.0, 0.0, 1.0], 1e-3) @ e[0]
    assert v[1] > 0


def test_rotation_matrix_normalises_its_axis() -> None:
    np.testing.assert_allclose(
        geometry.rotation_matrix([0.0, 0.0, 5.0], 0.3), geometry.rotation_matrix([0.0, 0.0, 1.0], 0.3), atol=1e-15
    )


def test_rotation_matrix_broadcasts() -> None:
    rng = np.random.default_rng(RNG_SEED)
    axes = random_unit_vectors(rng, 6).reshape(2, 3, 3)
    angles = rng.uniform(-np.pi, np.pi, size=(2, 3))
    r = geometry.rotation_matrix(axes, angles)
    assert r.shape == (2, 3, 3, 3)
    for i in range(2):
        for j in range(3):
            np.testing.assert_allclose(r[i, j], geometry.rotation_matrix(axes[i, j], angles[i, j]), atol=0)
    assert geometry.rotation_matrix(axes[0, 0], angles[0]).shape == (3, 3, 3)


@pytest.mark.parametrize(
    ("axis", "match"),
    [
        ([0.0, 0.0, 0.0], r"non-zero vectors"),
        ([np.nan, 0.0, 1.0], r"finite vectors"),
        ([1.0, 0.0], r"Expected axis of shape \(\.\.\., 3\), got \(2,\)"),
    ],
)
def test_rotation_matrix_errors(axis: list[float], match: str) -> None:
    with pytest.raises(GeometryError, match=match):
        geometry.rotation_matrix(axis, 0.5)


def test_skew_is_the_cross_product_matrix() -> None:
    rng = np.random.default_rng(RNG_SEED)
    v, w = rng.normal(size=(2, 7, 3))
    s = geometry.skew(v)
    assert s.shape == (7, 3, 3)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", s, w), np.cross(v, w), atol=1e-14)
    np.testing.assert_array_equal(s, -np.swapaxes(s, -1, -2))
    with pytest.raises(GeometryError, match=r"shape \(\.\.\., 3\), got \(4,\)"):
        geometry.skew([1.0, 2.0, 3.0, 4.0])


def test_rodrigues_is_rotation_matrix_for_unit_axes() -> None:
    rng = np.random.default_rng(RNG_SEED)
    axes = random_unit_vectors(rng, 5)
    angles = rng.uniform(-7.0, 7.0, size=(4, 5))
    terms = geometry.rodrigues_terms(axes)
    r = geometry.rodrigues(terms, angles)
    assert r.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(r, geometry.rotation_matrix(axes, angles), atol=1e-15)
    np.testing.assert_allclose(r, Rotation.from_rotvec((angles[..., None] * axes).reshape(-1, 3)).as_matrix()
                               .reshape(4, 5, 3, 3), atol=1e-14)


def test_cross_equals_numpy_cross_and_broadcasts() -> None:
    rng = np.random.default_rng(RNG_SEED)
    a, b = rng.normal(size=(4, 1, 3)), rng.normal(size=(1, 6, 3))
    np.testing.assert_array_equal(geometry.cross(a, b), np.cross(a, b))


def test_orthonormal_pair_and_frame() -> None:
    rng = np.random.default_rng(RNG_SEED)
    a = np.concatenate([random_unit_vectors(rng, 20), np.eye(3), -np.eye(3)])
    pair = geometry.orthonormal_pair(a)
    assert pair.shape == (26, 3, 2)
    basis = np.concatenate([a[..., None], pair], axis=-1)  # (a, e1, e2): orthonormal, right-handed
    np.testing.assert_allclose(np.swapaxes(basis, -1, -2) @ basis, np.broadcast_to(np.eye(3), basis.shape),
                               atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(basis), 1.0, atol=1e-14)
    m = random_unit_vectors(rng, 26)
    frame = geometry.orthonormal_frame(a, m)
    np.testing.assert_allclose(np.swapaxes(frame, -1, -2) @ frame, np.broadcast_to(np.eye(3), frame.shape),
                               atol=1e-14)
    np.testing.assert_array_equal(frame[..., 0], a)
    assert np.all(np.einsum("...i,...i->...", frame[..., 1], m) > 0)  # m lies in the (e1, e2) half-plane
    np.testing.assert_allclose(np.einsum("...i,...i->...", frame[..., 2], m), 0.0, atol=1e-15)
    assert np.isnan(geometry.orthonormal_frame(np.eye(3)[0], np.eye(3)[0])[..., 1:]).all()


@given(unit_vectors(), unit_vectors(), st.floats(0.01, 3.13), st.floats(-7.0, 7.0))
def test_swing_is_at_the_arc_and_the_angle(centre: np.ndarray, towards: np.ndarray, arc: float, angle: float) -> None:
    if np.linalg.norm(np.cross(centre, towards)) < 1e-3:
        return
    p = geometry.swing(centre, towards, arc, angle)
    assert abs(np.linalg.norm(p) - 1.0) < 1e-15
    assert abs(float(geometry.arc_length(centre, p)) - arc) < 1e-12
    # the angle at the centre from the great circle towards `towards` to the one towards p, right-handed
    t1 = towards - (towards @ centre) * centre
    t2 = p - (p @ centre) * centre
    measured = np.arctan2(np.cross(t1, t2) @ centre, t1 @ t2)
    assert abs((measured - angle + np.pi) % (2 * np.pi) - np.pi) < 1e-10


@given(unit_vectors(), unit_vectors(), st.floats(0.05, 3.09), st.floats(0.05, 3.09), st.sampled_from([1.0, -1.0]))
def test_circle_intersection_meets_both_cones(p: np.ndarray, q: np.ndarray, arc_p: float, arc_q: float,
                                              sign: float) -> None:
    span = float(geometry.arc_length(p, q))
    if span < 1e-2 or span > np.pi - 1e-2:
        return
    m, disc = geometry.circle_intersection(p, q, np.cos(arc_p), np.cos(arc_q), sign)
    meets = abs(arc_p - arc_q) <= span <= min(arc_p + arc_q, 2 * np.pi - arc_p - arc_q)
    margin = min(span - abs(arc_p - arc_q), min(arc_p + arc_q, 2 * np.pi - arc_p - arc_q) - span)
    if abs(margin) < 1e-6:
        return
    assert (disc > 0) == meets
    if not meets:
        assert np.isnan(m).all()
        return
    assert abs(np.linalg.norm(m) - 1.0) < 1e-14
    assert abs(m @ p - np.cos(arc_p)) < 1e-9 and abs(m @ q - np.cos(arc_q)) < 1e-9
    assert np.sign(np.linalg.det(np.stack([p, q, m]))) == sign


def test_circle_intersection_touching_parallel_and_batched() -> None:
    x, y = np.eye(3)[0], np.eye(3)[1]
    m, disc = geometry.circle_intersection(x, y, np.cos(np.pi / 4), np.cos(np.pi / 4), 1.0)  # touching at (x+y)/sqrt2
    np.testing.assert_allclose(m, (x + y) / np.sqrt(2), atol=1e-8)
    assert abs(float(disc)) < 1e-15
    m, disc = geometry.circle_intersection(x, x, 0.5, 0.5, 1.0)
    assert np.isnan(m).all() and np.isnan(disc)
    rng = np.random.default_rng(RNG_SEED)
    p, q = random_unit_vectors(rng, 8), random_unit_vectors(rng, 8)
    cp, cq, sign = rng.uniform(-1, 1, 8), rng.uniform(-1, 1, 8), rng.choice([1.0, -1.0], 8)
    m, disc = geometry.circle_intersection(p, q, cp, cq, sign)
    for k in range(8):
        mk, dk = geometry.circle_intersection(p[k], q[k], cp[k], cq[k], sign[k])
        np.testing.assert_array_equal(m[k], mk)
        np.testing.assert_array_equal(disc[k], dk)
    # a discriminant just below zero counts as touching down to -atol
    _, d = geometry.circle_intersection(x, y, 0.7072, 0.7072, 1.0)
    assert -1e-3 < float(d) < 0
    assert not np.isnan(geometry.circle_intersection(x, y, 0.7072, 0.7072, 1.0, atol=1e-3)[0]).any()
    assert np.isnan(geometry.circle_intersection(x, y, 0.7072, 0.7072, 1.0)[0]).all()
