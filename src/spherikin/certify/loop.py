"""The loop-closure constraint in joint space over a box of inputs: a parametric Krawczyk test.

For a mechanism without a closed form (no dyad decomposition: the 3-RRR wrists, the
3-RRP), the pose is the solution of the chain's loop closure
(:mod:`spherikin.position.chain`): link orientations R_l are products of the rotations of
the spanning tree's joints (the joint angles q, offsets from the file's pose), and each
chord k between links a and b gives two equations ``F_k = E_k^T R_a^T R_b a_k = 0`` (E_k
two unit vectors orthogonal to the chord's axis a_k). The unknowns are the tree angles
that are not inputs (q), the parameters the inputs (x): F(q, x) = 0 is square.

Over an input box X, with q~ a float solution at X's centre x_m (Newton-polished), Y a
float approximation of the inverse of dF/dq there (the midpoint preconditioner) and the
float tangent S = -Y dF/dx, the unknowns are sheared along the solution:
q = q~ + S (x - x_m) + p, G(p, x) = F(q~ + S (x - x_m) + p, x), so that G(0, x) is
second order in the box's width. For a box P = [-r, r] of p the Krawczyk operator::

    K(P, X) = -Y G(0, X) + (I - Y dG/dp(P, X)) P

is enclosed in Arb (python-flint: every operation rounds outwards, the file's axes are
taken as exact numbers and normalised in Arb): ``Y G(0, X)`` and ``I - Y dG/dp(P, X)``
(with dG/dp = dF/dq, analytic: ``d(R_l v)/dq_t = s_t u_t x R_l v``) as second-order
Taylor forms in x (:class:`spherikin.certify.dual.Jet`, Y applied before the enclosure is
taken), each the hull of its forms over the halves of X along every side. Where K(P, X)
lies in the interior of P, for every x in X there is exactly one solution in the tube
T(x) = q~ + S (x - x_m) + P (Krawczyk's theorem for each fixed x: K(P, x) lies inside
K(P, X)), it lies in q~ + S (x - x_m) + K(P, X), and it is continuous in x. P is found
by epsilon-inflation from the image of the Newton step. Where moreover
``||I - Y dF/dq||_inf < 1`` over the tube, every matrix of the interval Jacobian is
regular, so dF/dq(q(x), x) is regular for every x in X: its null vectors are the motions
with the inputs locked, the null vectors of [C; E] with the chord rates eliminated
(:mod:`spherikin.position.chain`), so no pose of the box is of type II. Type I is proved
on the tube about K by the Arb enclosure of det(W^T W) from the enclosed axes
(:func:`spherikin.certify.enclose._measures`, the same Taylor forms in x).

Floats only find q~ and Y; the proof never rests on them (a bad q~ or Y makes the test
fail, never pass).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Mechanism
from ..position.chain import chain_of
from .dual import Jet, tight, value
from .enclose import _cross, _dot, _flint, _measures, _sq, _unit_axes

FloatArray = NDArray[np.float64]
#: balls narrower than this (radians) are held as constants, not Taylor variables (speed only)
_POINT = 1e-9
Ball = Any
Vec = list[Any]
Mat = list[list[Any]]


@dataclass(frozen=True)
class Proof:
    """What the Krawczyk test proved over one input box X.

    For every x in X there is exactly one solution q(x) in the tube
    T(x) = centre + shear (x_v - x_mid_v) + box (x_v: the varied inputs), and it lies in
    centre + shear (x_v - x_mid_v) + k.

    Attributes
    ----------
    centre : ndarray
        q~, the float solution at X's centre (free tree angles, radians).
    x_mid : ndarray
        X's centre (radians, every input).
    varied : list of int
        The inputs (indices in ``mech.inputs``) whose interval is not a point.
    shear : ndarray, shape (n_free, len(varied))
    box, k : list of flint.arb
        P and K(P, X), K in P's interior.
    regular : bool
        Whether every matrix of the interval Jacobian over the tube is proved regular
        (no type II pose in the box).
    """

    centre: FloatArray
    x_mid: FloatArray
    varied: list[int]
    shear: FloatArray
    box: list[Ball]
    k: list[Ball]
    regular: bool

    def holds(self, x: Sequence[Ball], enc: Sequence[Ball]) -> bool:
        """Whether every point of `enc` lies in T(x) for every x in the balls `x` (every
        input, radians): then, where `enc` holds one solution at an x of X, it is this
        proof's q(x)."""
        arb = _flint().arb
        for r, e in enumerate(enc):
            t = e - arb(float(self.centre[r]))
            for c, v in enumerate(self.varied):
                t = t - arb(float(self.shear[r, c])) * (x[v] - arb(float(self.x_mid[v])))
            if not bool(self.box[r].contains(t)):
                return False
        return True

    def enclosure(self, x: Sequence[Ball]) -> list[Ball]:
        """An enclosure of q(x) for x in the balls `x` (in X)."""
        arb = _flint().arb
        out = []
        for r, kr in enumerate(self.k):
            t = arb(float(self.centre[r])) + kr
            for c, v in enumerate(self.varied):
                t = t + arb(float(self.shear[r, c])) * (x[v] - arb(float(self.x_mid[v])))
            out.append(t)
        return out


class LoopSystem:
    """F(q, x) of the chain's loop closure, in Arb and in floats.

    Parameters
    ----------
    mech : Mechanism
        With loops (chords) and as many equations as unknowns (2 per chord = the tree
        joints that are not inputs).
    """

    def __init__(self, mech: Mechanism) -> None:
        chain = chain_of(mech)
        self.mech = mech
        self.chain = chain
        self.free = [int(t) for t in chain.free]
        self.inputs = [int(j) for j in chain.inputs]
        self.n_free = len(self.free)
        self.order = chain.order
        self.unit = [list(v) for v in _unit_axes(mech)]
        self.chords = [int(k) for k in chain.chords]
        self.chord_a = [int(a) for a in chain.chord_a]
        self.chord_b = [int(b) for b in chain.chord_b]
        self.loop_tree = np.asarray(chain.loop_tree)
        self.carrier = [int(c) for c in chain.carrier]
        self.n_links = chain.n_links
        self.frame = chain.frame
        # each link's tree path from the frame: (joint, sign) in order
        self.paths: list[list[tuple[int, float]]] = [[] for _ in range(self.n_links)]
        for t, parent, child, sign in self.order:
            self.paths[child] = self.paths[parent] + [(int(t), float(sign))]
        # each chord's two paths below the common ancestor of its links, and where each joint sits
        self.loop_paths = []
        self.ancestors: list[tuple[tuple[int, float], ...]] = []
        self.loop_index: list[dict[int, tuple[str, int]]] = []
        for a_link, b_link in zip(self.chord_a, self.chord_b):
            pa, pb = self.paths[a_link], self.paths[b_link]
            common = 0
            while common < min(len(pa), len(pb)) and pa[common] == pb[common]:
                common += 1
            self.ancestors.append(tuple(pa[:common]))
            pa, pb = pa[common:], pb[common:]
            self.loop_paths.append((pa, pb))
            index = {j: ("a", i) for i, (j, _) in enumerate(pa)}
            index.update({j: ("b", i) for i, (j, _) in enumerate(pb)})
            self.loop_index.append(index)
        # bases exactly orthonormal to the Arb axis: b1 from a float helper, b2 = a x b1
        self.bases = []
        for k, kk in enumerate(self.chords):
            a = self.unit[kk]
            h = [_flint().arb(float(x)) for x in np.asarray(chain.bases[k])[:, 0]]
            ha = _dot(h, a)
            b1 = [h[i] - ha * a[i] for i in range(3)]
            n1 = (_sq(b1[0]) + _sq(b1[1]) + _sq(b1[2])).sqrt()
            b1 = [x / n1 for x in b1]
            self.bases.append((b1, _cross(a, b1)))

    # ------------------------------------------------------------------ Arb
    def _turn(self, j: int, angle: Any, v: Vec) -> Vec:
        """Rot(a_j, angle) v = cos v + sin (a_j x v) + (1 - cos)(a_j . v) a_j (a_j a constant)."""
        k = self.unit[j]
        s, c = angle.sin_cos() if hasattr(angle, "sin_cos") else (0, 1)
        kv = _dot(k, v)
        kxv = _cross(k, v)
        return [tight(c * v[i] + s * kxv[i] + (1 - c) * kv * k[i]) for i in range(3)]

    def _down(self, path: Sequence[tuple[int, float]], q: Sequence[Any], v: Vec) -> Vec:
        """(P_1 ... P_n) v for the tree joints `path` (from the ancestor), P_i = Rot(a, s q)."""
        for j, sign in reversed(path):
            v = self._turn(j, sign * q[j], v)
        return v

    def _up(self, path: Sequence[tuple[int, float]], q: Sequence[Any], v: Vec) -> Vec:
        """(P_1 ... P_n)^T v."""
        for j, sign in path:
            v = self._turn(j, -sign * q[j], v)
        return v

    def axes(self, q: Sequence[Any]) -> list[Vec]:
        """Every joint's axis in frame coordinates, R_carrier a_j, for joint angles q (J
        entries; balls, Duals or Jets; chords ignored)."""
        return [self._down(self.paths[self.carrier[j]], q, self.unit[j]) for j in range(len(self.unit))]

    def residual(self, q: Sequence[Any], columns: Sequence[int] = ()) -> tuple[Vec, Mat]:
        """F (2 per chord) and its derivative over the joints `columns` (tree joints).

        In the frame of the chord's links' common ancestor, with Pa and Pb the rotations
        of the tree paths below it to links a and b: ``F_i = (Pa e_i) . (Pb a_k)``, two
        short chains of rotations of one vector about constant axes; and
        ``dF_i/dq_t = s_t (Pa e_i) . (u_t x Pb a_k)`` with u_t joint t's axis in that frame
        (the chain's analytic derivative, :meth:`spherikin.position.chain.Chain.square`)."""
        f: Vec = []
        jac: Mat = []
        seen: dict[tuple[tuple[int, float], ...], Vec] = {}

        def down(path: Sequence[tuple[int, float]], v: Vec, key: tuple[tuple[int, float], ...]) -> Vec:
            if key not in seen:
                seen[key] = self._down(path, q, v)
            return seen[key]

        for k, kk in enumerate(self.chords):
            pa, pb = self.loop_paths[k]
            w = self._down(pb, q, self.unit[kk])
            e = [self._down(pa, q, base) for base in self.bases[k]]
            f += [tight(_dot(e[0], w)), tight(_dot(e[1], w))]
            rows: list[list[Any]] = [[], []]
            for t in columns:
                s = int(self.loop_tree[k, t])
                where = self.loop_index[k].get(t)
                if s == 0 or where is None:
                    rows[0].append(0)
                    rows[1].append(0)
                    continue
                side, i = where
                path = (pb if side == "b" else pa)[:i]
                u = down(path, self.unit[t], (*self.ancestors[k], *path, (t, 0.0)))
                y = [tight(x) for x in _cross(u, w)]
                rows[0].append(tight(s * _dot(e[0], y)))
                rows[1].append(tight(s * _dot(e[1], y)))
            jac += rows
        return f, jac

    # ------------------------------------------------------------------ floats
    def newton(self, x: FloatArray, guess: FloatArray, steps: int = 30) -> FloatArray | None:
        """The float solution q (free angles) at inputs x (radians) from `guess`, or None."""
        chain = self.chain
        q = np.zeros(len(self.unit))
        q[self.inputs] = x
        q[self.free] = guess
        for _ in range(steps):
            rot = chain.rotations(q)
            f, jac = chain.square(rot, chain.axes(rot))
            try:
                step = np.linalg.solve(jac[:, self.free], f)
            except np.linalg.LinAlgError:
                return None
            q[self.free] -= step
            if not np.all(np.isfinite(q)) or np.max(np.abs(step)) > 1.0:
                return None
            if np.max(np.abs(step)) < 1e-15:
                break
        rot = chain.rotations(q)
        f, jac = chain.square(rot, chain.axes(rot))
        if np.max(np.abs(f)) > 1e-11:
            return None
        return np.asarray(q[self.free], dtype=float)

    def jacobian(self, x: FloatArray, q_free: FloatArray) -> FloatArray:
        """dF/dq (free columns) at a float pose."""
        return self._jacobian(x, q_free)[:, self.free]

    def input_jacobian(self, x: FloatArray, q_free: FloatArray) -> FloatArray:
        """dF/dx (the input columns) at a float pose."""
        return self._jacobian(x, q_free)[:, self.inputs]

    def _jacobian(self, x: FloatArray, q_free: FloatArray) -> FloatArray:
        """dF/dq, every joint's column, at a float pose."""
        chain = self.chain
        q = np.zeros(len(self.unit))
        q[self.inputs] = x
        q[self.free] = q_free
        rot = chain.rotations(q)
        _, jac = chain.square(rot, chain.axes(rot))
        return np.asarray(jac)

    def full(self, x: Sequence[Any], q_free: Sequence[Any]) -> list[Any]:
        """Joint angles (J entries, zero on the chords) from inputs and free angles."""
        q: list[Any] = [0] * len(self.unit)
        for j, v in zip(self.inputs, x):
            q[j] = v
        for j, v in zip(self.free, q_free):
            q[j] = v
        return q


@lru_cache(maxsize=16)
def loop_system(mech: Mechanism) -> LoopSystem:
    """The :class:`LoopSystem` of a mechanism (built once per mechanism value)."""
    return LoopSystem(mech)


def _ball(lo: float, hi: float) -> Ball:
    arb = _flint().arb
    return arb(float(lo)).union(arb(float(hi)))


def _inf_norm_upper(rows: Sequence[Sequence[Ball]]) -> float:
    return max(float(sum((x.abs_upper() for x in row), _flint().arb(0)).upper()) for row in rows)


def _precondition(ya: Mat, rows: Sequence[Any], n: int) -> list[Any]:
    """Y rows (Y a matrix of balls, rows a vector of Duals or balls), each tightened."""
    out = []
    for r in range(n):
        acc: Any = 0
        for c in range(len(rows)):
            x = rows[c]
            if not (isinstance(x, int) and x == 0):
                acc = acc + ya[r][c] * x
        out.append(tight(acc))
    return out


def _angles(sys: LoopSystem, qt: Sequence[Ball], sa: Mat, xm: Sequence[Ball], varied: Sequence[int],
            x_box: Sequence[Ball]) -> Any:
    """The joint angles of (p, x_v) in the sheared coordinates q = q~ + S (x_v - x_mid) + p."""
    arb = _flint().arb

    def point(p: Sequence[Any], x: Sequence[Any]) -> list[Any]:
        xs: list[Any] = list(x_box)
        for c, d in zip(varied, x):
            xs[c] = d
        dx = [d - xm[c] for c, d in zip(varied, x)]
        q = [tight(qt[r] + p[r] + sum((sa[r][c] * dx[c] for c in range(len(varied))), arb(0)))
             for r in range(len(qt))]
        return sys.full(xs, q)

    return point


#: pieces per varied input of the box over which the interval Jacobian is enclosed (their hull)
_PIECES = 2


def _pieces(box: Sequence[Ball], centre: Sequence[Ball], count: int) -> list[list[Jet]]:
    """Taylor variables over each piece of a box cut in `count` along every side (the
    whole box, about `centre`, where count is 1)."""
    if count <= 1 or not box:
        return [Jet.variables(list(box), list(centre))]
    arb = _flint().arb
    cuts = []
    for b in box:
        lo, hi = b.lower(), b.upper()
        edges = [lo + (hi - lo) * arb(k) / count for k in range(count + 1)]
        cuts.append([(edges[k].union(edges[k + 1]), (edges[k] + edges[k + 1]) / 2) for k in range(count)])
    out = []
    for combo in itertools.product(*cuts):
        out.append(Jet.variables([c[0] for c in combo], [c[1].mid() for c in combo]))
    return out


def krawczyk(sys: LoopSystem, x_box: Sequence[Ball], x_mid: FloatArray, centre: FloatArray,
             inflation: int = 6) -> Proof | None:
    """The parametric Krawczyk test over the input box `x_box` (balls, radians).

    The unknowns are sheared along the float tangent of the solution: q = q~ + S (x -
    x_mid) + p with S = -Y dF/dx(q~, x_mid) (any float matrix is a valid change of
    coordinates; this one makes the residual at p = 0 second order in the box's width),
    and the test is on p, for G(p, x) = F(q~ + S (x - x_mid) + p, x). Y G(0, X) and
    I - Y dF/dq over P x X are enclosed as second-order Taylor forms in x (Jets, with P
    a constant ball; Y applied before the enclosure is taken, so that the
    preconditioning does not multiply overestimates), each the hull of its forms over
    the pieces of X (:data:`_PIECES` along every varied side).

    Parameters
    ----------
    sys : LoopSystem
    x_box : sequence of flint.arb
        One ball per input (``mech.inputs`` order); a point holds that input.
    x_mid : ndarray
        The box's centre (radians).
    centre : ndarray
        q~: a float solution at x_mid (free angles).
    inflation : int
        Epsilon-inflation steps.

    Returns
    -------
    Proof or None
        None where the test did not succeed (nothing is proved).
    """
    arb = _flint().arb
    n = sys.n_free
    try:
        jq = sys.jacobian(x_mid, centre)
        y = np.linalg.inv(jq)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(y)):
        return None
    varied = [c for c, b in enumerate(x_box) if b.rad() > _POINT]
    shear = -y @ sys.input_jacobian(x_mid, centre)[:, varied]
    ya = [[arb(float(y[r, c])) for c in range(n)] for r in range(n)]
    qt = [arb(float(v)) for v in centre]
    xm = [arb(float(v)) for v in x_mid]
    sa = [[arb(float(shear[r, c])) for c in range(len(varied))] for r in range(n)]

    point = _angles(sys, qt, sa, xm, varied, x_box)

    pieces = _pieces([x_box[c] for c in varied], [xm[c] for c in varied], _PIECES)
    step: list[Any] = []
    for xp in pieces:  # Y G(0, X): the hull over the pieces
        f, _ = sys.residual(point([arb(0)] * n, xp))
        part = [value(v) for v in _precondition(ya, f, n)]
        step = part if not step else [a.union(b) for a, b in zip(step, part)]
    rad = [float(s.abs_upper()) * 1.5 + 1e-14 for s in step]
    for _ in range(inflation):
        box = [_ball(-r, r) for r in rad]
        imy: list[list[Any]] = []
        for xp in pieces:  # I - Y dF/dq over each piece of X, their hull
            _, m = sys.residual(point(box, xp), sys.free)
            cols = [[m[k][c] for k in range(n)] for c in range(n)]
            ym = [_precondition(ya, col, n) for col in cols]  # ym[c][r] = (Y M)[r][c]
            part = [[(1 if r == c else 0) - value(ym[c][r]) for c in range(n)] for r in range(n)]
            imy = part if not imy else [[a.union(b) for a, b in zip(ra, rb)] for ra, rb in zip(imy, part)]
        k = [-step[r] + sum((imy[r][c] * box[c] for c in range(n)), arb(0)) for r in range(n)]
        beta = _inf_norm_upper(imy)
        if beta >= 1.0:  # no regularity proof, and the next P (no narrower) would not give one
            return None
        if all(bool(b.contains_interior(v)) for b, v in zip(box, k)):
            regular = beta < 1.0
            return Proof(np.asarray(centre, dtype=float), np.asarray(x_mid, dtype=float), varied, shear,
                         box, k, regular)
        if not all(v.is_finite() for v in k):
            return None
        # epsilon-inflation: the next P is K's hull, widened by a tenth and a little
        rad = [max(float(v.abs_upper()) * 1.1, r) + 1e-14 for v, r in zip(k, rad)]
    return None


def measures(sys: LoopSystem, proof: Proof, x_box: Sequence[Ball],
             kinds: Sequence[str]) -> tuple[Ball | None, Ball | None]:
    """Enclosures of det(W^T W) and det([C; E]) over the poses the proof encloses: the
    axes of the tube about K (the proof's sheared coordinates, p in K a constant ball) as
    second-order Taylor forms in x over X about x_mid, tightened at every step."""
    arb = _flint().arb
    n = sys.n_free
    qt = [arb(float(v)) for v in proof.centre]
    xm = [arb(float(v)) for v in proof.x_mid]
    sa = [[arb(float(proof.shear[r, c])) for c in range(len(proof.varied))] for r in range(n)]
    point = _angles(sys, qt, sa, xm, proof.varied, x_box)
    xd = Jet.variables([x_box[c] for c in proof.varied], [xm[c] for c in proof.varied])
    axes = sys.axes(point(list(proof.k), xd))
    axes = [[tight(x) for x in v] for v in axes]
    f_i, f_ii = _measures(sys.mech, axes, kinds)
    return (None if f_i is None else value(tight(f_i)), None if f_ii is None else value(tight(f_ii)))


__all__ = ["LoopSystem", "Proof", "krawczyk", "loop_system", "measures"]
