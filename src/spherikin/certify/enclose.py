"""Rigorous enclosures of a closed-form mechanism's poses and singularity measures over a box.

The closed form of :mod:`spherikin.position.closed_form` (one spherical RRR dyad at a
time: Rodrigues rotations of the input joints, then a circle-circle intersection per
dyad) is evaluated here in Arb ball arithmetic (python-flint), with every input an
interval: each operation rounds outwards, so every pose the mechanism takes on its
branch for inputs in the box lies inside the enclosure. A dyad closes on the whole box
only where the enclosure of its discriminant is positive (then the square root is of a
positive ball and the branch's sign fixes one continuous solution); where it is
negative the dyad closes nowhere in the box; otherwise the box is mixed.

From the enclosed axes, :func:`enclose` encloses the type II measure det([C; E]) and the
type I measure det(W^T W), W = Omega [x_1 .. x_n] with the cofactor vectors x_i (the
float twins are :func:`spherikin.kinematics.velocity.type_ii_measure` and
:func:`spherikin.kinematics.velocity.output_velocities`); for three inputs W is square and
det(W^T W) is enclosed as the square of the enclosure of the signed det(W), which is
narrower (it crosses zero where the square only touches it). No float evaluation enters an
enclosure: the file's axes are taken as exact numbers and normalised in Arb.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InputError
from ..kinematics.velocity import is_square
from ..model import Mechanism
from ..position.closed_form import DyadPlan, dyad_plan
from .dual import Dual, tight, value

Ball = Any  # flint.arb
Vec = list[Ball]
Mat = list[list[Ball]]


def _flint() -> Any:
    try:
        import flint
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise InputError("certification needs python-flint (pip install 'spherikin[certify]')", "certify") from exc
    return flint


@dataclass(frozen=True)
class Enclosure:
    """What Arb proves about one box.

    Attributes
    ----------
    assembled : str
        ``"yes"`` (every dyad closes on the whole box), ``"no"`` (some dyad closes
        nowhere in it) or ``"mixed"``.
    type_i, type_ii : flint.arb or None
        Enclosures of det(W^T W) and det([C; E]) (None unless ``assembled == "yes"``).
    axes : list of list of flint.arb, or None
        The joint axes' enclosures, (J, 3).
    split : int or None
        The input (index in ``mech.inputs``) whose interval contributes most to the
        width of an undecided measure (its derivative's enclosure times its width):
        the side to split; None where no measure was enclosed or all are decided.
    """

    assembled: str
    type_i: Ball | None
    type_ii: Ball | None
    axes: list[Vec] | None
    split: int | None = None

    def excludes_zero(self, kind: str) -> bool:
        """Whether the measure of `kind` ("I" or "II") is proved nonzero on the box."""
        val = self.type_i if kind == "I" else self.type_ii
        return val is not None and bool(val > 0 or val < 0)


def check_certifiable(mech: Mechanism) -> DyadPlan:
    """The dyad plan; an InputError where the mechanism cannot be certified.

    Raises
    ------
    InputError
        Where the mechanism has no closed form (no dyad decomposition) or no spherical
        Gruebler count (no square [C; E]).
    """
    label = mech.name or "the mechanism"
    plan = dyad_plan(mech)
    if plan is None:
        raise InputError(f"certification needs a closed-form (dyad) mechanism; {label} cannot be closed one "
                         "RRR dyad at a time (a wrist whose legs are RRR dyads can be certified in output "
                         "coordinates: --around-orientation)")
    if not is_square(mech):
        raise InputError(f"certification needs the spherical Gruebler count (a square [C; E]); {label} "
                         "does not have it")
    return plan


# ---------------------------------------------------------------- Arb vectors and matrices
def _sq(x: Any) -> Any:
    """x * x (Arb's power of a ball that holds zero is not finite)."""
    return x * x


def _dot(u: Vec, v: Vec) -> Ball:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: Vec, v: Vec) -> Vec:
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _norm(u: Vec) -> Ball:
    return (_sq(u[0]) + _sq(u[1]) + _sq(u[2])).sqrt()


def _scale(u: Vec, s: Ball) -> Vec:
    return [x * s for x in u]


def _matvec(m: Mat, v: Vec) -> Vec:
    return [tight(m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2]) for r in range(3)]


def _matmul(a: Mat, b: Mat) -> Mat:
    return [[tight(a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c]) for c in range(3)] for r in range(3)]


def _rodrigues(k: Vec, t: Ball) -> Mat:
    """cos t I + sin t [k]x + (1 - cos t) k k^T, as k k^T + cos t (I - k k^T) + sin t [k]x."""
    s, c = t.sin_cos()
    s, c = tight(s), tight(c)
    kk = [[k[r] * k[q] for q in range(3)] for r in range(3)]
    kx = [[None, -k[2], k[1]], [k[2], None, -k[0]], [-k[1], k[0], None]]
    out = []
    for r in range(3):
        row = []
        for q in range(3):
            e = c * ((1 if r == q else 0) - kk[r][q]) + kk[r][q]
            if kx[r][q] is not None:
                e = e + s * kx[r][q]
            row.append(tight(e))
        out.append(row)
    return out


def _frame(p: Vec, m: Vec, d: Ball) -> tuple[Vec, Vec, Vec]:
    """The columns p, the unit part of m orthogonal to p, their cross product.

    For unit p and m with m . p = d (exactly, in the real numbers the balls enclose), the
    part of m orthogonal to p has length sqrt(1 - d^2): using the identities rather than
    recomputing them keeps the enclosure narrow (the dependency of interval arithmetic).
    """
    e2 = [m[i] - d * p[i] for i in range(3)]
    e2 = [tight(x) for x in _scale(e2, 1 / (1 - _sq(d)).sqrt())]
    e3 = [tight(x) for x in _cross(p, e2)]
    return p, e2, e3


def _det(rows: Sequence[Sequence[Any]]) -> Any:
    """Laplace expansion with the minors of the last rows memoised (O(n 2^n) products);
    zero entries are skipped (the input rows are unit rows)."""
    n = len(rows)
    memo: dict[tuple[int, int], Any] = {}

    def minor(r: int, cols: int) -> Any:
        # determinant of rows r.. over the columns in the bit set `cols` (n - r of them)
        if r == n:
            return 1
        key = (r, cols)
        if key in memo:
            return memo[key]
        total: Any = 0
        sign = 1
        for c in range(n):
            if not cols >> c & 1:
                continue
            x = rows[r][c]
            if not (isinstance(x, int) and x == 0):
                term = x * minor(r + 1, cols & ~(1 << c))
                total = total + term if sign > 0 else total - term
            sign = -sign
        memo[key] = total
        return total

    return minor(0, (1 << n) - 1)


def _last_row_cofactors(rows: Sequence[Sequence[Any]]) -> list[Any]:
    """For n - 1 rows of n entries, det(rows + [e_j]) for every j (the cofactors along a
    last row), from one table of the top rows' minors (zero entries skipped)."""
    n = len(rows) + 1
    memo: dict[int, Any] = {0: 1}

    def minor(cols: int) -> Any:
        # determinant of the first popcount(cols) rows over the columns in `cols`
        if cols in memo:
            return memo[cols]
        r = cols.bit_count() - 1
        total: Any = 0
        pos = 0  # the column's position within cols: the cofactor's sign is (-1)^(r + pos)
        for c in range(n):
            if not cols >> c & 1:
                continue
            x = rows[r][c]
            if not (isinstance(x, int) and x == 0):
                term = x * minor(cols & ~(1 << c))
                total = total + term if (r + pos) % 2 == 0 else total - term
            pos += 1
        memo[cols] = total
        return total

    full = (1 << n) - 1
    return [minor(full & ~(1 << j)) if (n - 1 + j) % 2 == 0 else -minor(full & ~(1 << j)) for j in range(n)]


@lru_cache(maxsize=32)
def _unit_axes(mech: Mechanism) -> tuple[tuple[Ball, ...], ...]:
    arb = _flint().arb
    out = []
    for a in np.asarray(mech.axes, dtype=float):
        v = [arb(float(x)) for x in a]
        out.append(tuple(_scale(v, 1 / _norm(v))))
    return tuple(out)


def degree_ball(lo: float, hi: float) -> Ball:
    """The interval [lo, hi] degrees in radians, rounded outwards."""
    arb = _flint().arb
    scale = arb.pi() / 180
    return (arb(float(lo)) * scale).union(arb(float(hi)) * scale)


# ---------------------------------------------------------------- the closed form over a box
def enclose_axes(mech: Mechanism, plan: DyadPlan, inputs: Sequence[Any],
                 signs: Sequence[float]) -> tuple[str, list[Vec] | None]:
    """The joint axes of the branch `signs` for inputs in the balls `inputs` (radians).

    Returns
    -------
    assembled : str
        ``"yes"``, ``"no"`` or ``"mixed"`` (see :class:`Enclosure`).
    axes : list of (J) vectors of 3 balls, or None unless assembled is ``"yes"``.
    """
    a = [list(v) for v in _unit_axes(mech)]
    jl = mech.topology.joint_links
    n_links = len(mech.links)
    rel: list[Mat | None] = [None] * n_links  # each link relative to its body's root; None: the identity
    pos = {j: k for k, j in enumerate(mech.input_indices)}
    for j, parent, child, sign in plan.inner:
        rot = _rodrigues(a[j], sign * inputs[pos[j]])
        base = rel[parent]
        rel[child] = rot if base is None else _matmul(base, rot)
    body = plan.body_of_link
    # a placed body's rotation R = F1 F0^T, from the frames of its dyad (computed when first needed)
    placing: dict[int, tuple[Vec, Vec, Ball, Vec, Vec]] = {}
    frames: dict[int, tuple[tuple[Vec, Vec, Vec], tuple[Vec, Vec, Vec]]] = {}
    known: dict[int, Vec] = {}  # joint -> its axis in the frame's coordinates

    def local(k: int, j: int) -> Vec:
        r = rel[k]
        return a[j] if r is None else _matvec(r, a[j])

    def world(b: int, v: Vec) -> Vec:
        if b == 0:
            return v
        if b not in frames:
            p, m, d, p0, m0 = placing[b]
            frames[b] = (_frame(p, m, d), _frame(p0, m0, d))
        f1, f0 = frames[b]
        u = [tight(_dot(col, v)) for col in f0]
        return [tight(f1[0][r] * u[0] + f1[1][r] * u[1] + f1[2][r] * u[2]) for r in range(3)]

    def axis(j: int, k: int) -> Vec:
        """Joint j's axis as link k (placed) carries it: the same for both its links."""
        if j not in known:
            known[j] = world(body[k], local(k, j))
        return known[j]

    def side(j: int, b: int) -> int:
        return int(jl[j, 0]) if body[int(jl[j, 0])] == b else int(jl[j, 1])

    def other(j: int, b: int) -> int:
        return int(jl[j, 1]) if body[int(jl[j, 0])] == b else int(jl[j, 0])

    for d, sign in zip(plan.dyads, signs):
        p = axis(d.p, other(d.p, d.x))
        q = axis(d.q, other(d.q, d.y))
        px = local(side(d.p, d.x), d.p)
        mx = local(side(d.m, d.x), d.m)
        qy = local(side(d.q, d.y), d.q)
        my = local(side(d.m, d.y), d.m)
        cp, cq = tight(_dot(px, mx)), tight(_dot(qy, my))
        g = tight(_dot(p, q))
        den = tight(1 - _sq(g))
        if not den > 0:
            return "mixed", None  # p and q may be parallel somewhere in the box
        ca = tight((cp - cq * g) / den)
        cb = tight((cq - cp * g) / den)
        disc = tight(1 - _sq(ca) - _sq(cb) - 2 * ca * cb * g)
        if disc < 0:
            return "no", None
        if not disc > 0:
            return "mixed", None  # the later dyads hang on this one
        c = tight(float(sign) * (disc / den).sqrt())
        pq = [tight(x) for x in _cross(p, q)]
        # a unit vector exactly (|m|^2 = 1 - disc + disc), with m . p = cp and m . q = cq
        m = [tight(ca * p[i] + cb * q[i] + c * pq[i]) for i in range(3)]
        known[d.m] = m
        placing[d.x] = (p, m, cp, px, mx)
        placing[d.y] = (q, m, cq, qy, my)
    carrier = mech.topology.carrier
    return "yes", [axis(j, int(carrier[j])) for j in range(len(mech.joints))]


def _measures(mech: Mechanism, axes: list[Vec], kinds: Sequence[str]) -> tuple[Ball | None, Ball | None]:
    """Enclosures of det(W^T W) and det([C; E]) from enclosed axes."""
    loops = np.asarray(mech.topology.loop_matrix)
    n_j = len(mech.joints)
    c_rows: list[list[Ball]] = []
    for k in range(loops.shape[0]):
        for comp in range(3):
            c_rows.append([axes[j][comp] * int(loops[k, j]) if loops[k, j] else 0 for j in range(n_j)])
    inputs = list(mech.input_indices)
    e_rows = [[1 if j == i else 0 for j in range(n_j)] for i in inputs]
    f_ii = _det(c_rows + e_rows) if "II" in kinds else None
    f_i = None
    if "I" in kinds:
        path = np.asarray(mech.topology.path_matrix)
        o, k = mech.link_index[mech.output.link], mech.link_index[mech.output.reference]
        omega = [[axes[j][comp] * int(path[o, j] - path[k, j]) if path[o, j] != path[k, j] else 0
                  for j in range(n_j)] for comp in range(3)]
        if mech.output.point is not None:
            pt = axes[mech.joint_index[mech.output.point]]
            cols = [_cross([omega[0][j], omega[1][j], omega[2][j]], pt) for j in range(n_j)]  # -p x w
            omega = [[cols[j][comp] for j in range(n_j)] for comp in range(3)]
        w_cols = []
        for i in range(len(inputs)):
            a_rows = c_rows + [e_rows[r] for r in range(len(inputs)) if r != i]
            x = _last_row_cofactors(a_rows)
            w_cols.append([sum((omega[comp][j] * x[j] for j in range(n_j)), _flint().arb(0)) for comp in range(3)])
        n = len(w_cols)
        if n == 1:
            f_i = _sq(w_cols[0][0]) + _sq(w_cols[0][1]) + _sq(w_cols[0][2])
        elif n == 3:  # W square: det(W^T W) = det(W)^2, from the signed det(W) (narrower)
            f_i = _square(value(tight(_det([[w_cols[c][r] for c in range(3)] for r in range(3)]))))
        else:
            f_i = _det([[_dot(w_cols[r], w_cols[s]) for s in range(n)] for r in range(n)])
    return f_i, f_ii


def _square(x: Ball) -> Ball:
    """An enclosure of the squares of the ball x: [min |x|^2, max |x|^2]."""
    lo, hi = x.abs_lower(), x.abs_upper()
    return (lo * lo).union(hi * hi)


def enclose(mech: Mechanism, plan: DyadPlan, box: Sequence[tuple[float, float]], signs: Sequence[float],
            kinds: Sequence[str]) -> Enclosure:
    """Enclose the branch's poses and the measures of `kinds` ("I", "II") over a box.

    The inputs that vary are :class:`~spherikin.certify.dual.Dual` numbers: every
    intermediate enclosure is the narrower of its direct one and its mean-value form
    about the box's centre; both are rigorous.

    Parameters
    ----------
    mech : Mechanism
    plan : DyadPlan
    box : sequence of (float, float)
        One interval per input (degrees, offsets from the file's pose), in
        ``mech.inputs`` order; a point interval holds that input.
    signs : sequence of float
        The branch's dyad signs (:attr:`spherikin.sweeps.Poser.signs`).
    kinds : sequence of str

    Returns
    -------
    Enclosure
    """
    arb = _flint().arb
    balls = [degree_ball(lo, hi) for lo, hi in box]
    free = [k for k, (lo, hi) in enumerate(box) if hi > lo]
    zero = arb(0)
    deltas: list[Ball] = []
    seeded: list[Any] = []
    for k, (lo, hi) in enumerate(box):
        if k in free:
            mid = 0.5 * (lo + hi)
            centre = degree_ball(mid, mid)
            deltas.append(balls[k] - centre)
    for k, (lo, hi) in enumerate(box):
        if k in free:
            mid = 0.5 * (lo + hi)
            seeded.append(Dual(balls[k], [arb(1) if k == q else zero for q in free], degree_ball(mid, mid), deltas))
        else:
            seeded.append(balls[k])
    status, axes = enclose_axes(mech, plan, seeded, signs)
    if status != "yes" or axes is None:
        return Enclosure(status, None, None, None)
    axes = [[tight(x) for x in v] for v in axes]
    f_i, f_ii = _measures(mech, axes, kinds)
    f_i, f_ii = tight(f_i), tight(f_ii)
    axes_v = [[value(x) for x in v] for v in axes]
    split = None
    best = -1.0
    for f in (f_i, f_ii):
        if isinstance(f, Dual) and not (f.v > 0 or f.v < 0):
            for q, (g, d) in enumerate(zip(f.g, f.d)):
                spread = float((g.abs_upper() * d.abs_upper()).mid())
                if spread > best:
                    best, split = spread, free[q]
    return Enclosure("yes", None if f_i is None else value(f_i), None if f_ii is None else value(f_ii), axes_v,
                     split)


__all__ = ["Enclosure", "check_certifiable", "degree_ball", "enclose", "enclose_axes"]
