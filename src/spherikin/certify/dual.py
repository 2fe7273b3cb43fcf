"""Forward-mode derivatives over Arb balls, for mean-value enclosures at every step.

A :class:`Dual` carries three things about one intermediate quantity of a computation
over a box X of inputs with centre c: ``v``, an enclosure of its values over X; ``g``, an
enclosure of its gradient over X; and ``c``, an enclosure of its value at c. Each is an
Arb ball (python-flint), every operation is Arb's and rounds outwards. At the steps of a
computation (:func:`tight`) the value's enclosure is intersected with its mean-value form
``c + sum_k g_k (X_k - c_k)`` (the mean-value theorem: valid because every operation so
far is differentiable on the box, the square roots being of positive balls and the
quotients by balls that exclude zero, or the enclosures are infinite). Both enclosures
hold every value, so their intersection does; it narrows quadratically with the box
instead of linearly, which keeps the long chain of a closed form tight.
"""

from __future__ import annotations

from typing import Any

Ball = Any


class Dual:
    """Value, gradient and centre value, Arb balls (see the module's docstring).

    Parameters
    ----------
    v : flint.arb
        The value's enclosure over the box.
    g : list of flint.arb
        The gradient's enclosure over the box.
    c : flint.arb
        The value's enclosure at the box's centre.
    d : list of flint.arb
        The box minus its centre, one ball per varying input (shared).
    """

    __slots__ = ("c", "d", "g", "v")

    def __init__(self, v: Ball, g: list[Ball], c: Ball, d: list[Ball]) -> None:
        self.v = v
        self.g = g
        self.c = c
        self.d = d

    def tight(self) -> Dual:
        """The same quantity, its value's enclosure intersected with the mean-value form."""
        mv = self.c
        for a, b in zip(self.g, self.d):
            mv += a * b
        return Dual(self.v.intersection(mv), self.g, self.c, self.d)

    def __add__(self, other: Any) -> Dual:
        if type(other) is Dual:
            return Dual(self.v + other.v, [a + b for a, b in zip(self.g, other.g)], self.c + other.c, self.d)
        return Dual(self.v + other, self.g, self.c + other, self.d)

    __radd__ = __add__

    def __neg__(self) -> Dual:
        return Dual(-self.v, [-a for a in self.g], -self.c, self.d)

    def __sub__(self, other: Any) -> Dual:
        if type(other) is Dual:
            return Dual(self.v - other.v, [a - b for a, b in zip(self.g, other.g)], self.c - other.c, self.d)
        return Dual(self.v - other, self.g, self.c - other, self.d)

    def __rsub__(self, other: Any) -> Dual:
        return Dual(other - self.v, [-a for a in self.g], other - self.c, self.d)

    def __mul__(self, other: Any) -> Dual:
        if type(other) is Dual:
            sv, ov = self.v, other.v
            return Dual(sv * ov, [a * ov + sv * b for a, b in zip(self.g, other.g)], self.c * other.c, self.d)
        return Dual(self.v * other, [a * other for a in self.g], self.c * other, self.d)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Dual:
        if type(other) is Dual:
            ov = other.v
            q = self.v / ov
            return Dual(q, [(a - q * b) / ov for a, b in zip(self.g, other.g)], self.c / other.c, self.d)
        return Dual(self.v / other, [a / other for a in self.g], self.c / other, self.d)

    def __rtruediv__(self, other: Any) -> Dual:
        q = other / self.v
        r = -q / self.v
        return Dual(q, [r * a for a in self.g], other / self.c, self.d)

    def __pow__(self, k: int) -> Dual:
        if k != 2:
            raise ValueError("only squares")
        v2 = 2 * self.v
        return Dual(self.v * self.v, [v2 * a for a in self.g], self.c * self.c, self.d)

    def sqrt(self) -> Dual:
        r = self.v.sqrt()
        h = 1 / (2 * r)
        return Dual(r, [a * h for a in self.g], self.c.sqrt(), self.d)

    def sin_cos(self) -> tuple[Dual, Dual]:
        """(sin, cos) of the quantity."""
        sv, cv = self.v.sin_cos()
        sc, cc = self.c.sin_cos()
        return (Dual(sv, [cv * a for a in self.g], sc, self.d), Dual(cv, [-sv * a for a in self.g], cc, self.d))

    def sin(self) -> Dual:
        return self.sin_cos()[0]

    def cos(self) -> Dual:
        return self.sin_cos()[1]

    def __gt__(self, other: Any) -> bool:
        return bool(self.v > other)

    def __lt__(self, other: Any) -> bool:
        return bool(self.v < other)


class Jet:
    """Second-order Taylor forms over Arb balls (a box X with centre c, shared ``d = X - c``).

    ``v`` encloses the values over X, ``g`` the gradient over X, ``h`` the Hessian over X
    (the upper triangle, row by row), ``c`` the value at c and ``gc`` the gradient at c.
    :meth:`tight` intersects the gradient with its mean-value form ``gc + h d`` and the
    value with Taylor's form with the Lagrange remainder, ``c + gc . d + d^T h d / 2``
    (valid for twice differentiable steps: here products, sums and sines). The remainder
    is second order in the box's width, so long chains stay tight where
    :class:`Dual`'s first-order form wraps.

    Parameters
    ----------
    v, g, h, c, gc : flint.arb and lists of them
    d : list of flint.arb
        X minus its centre (shared).
    """

    __slots__ = ("c", "d", "g", "gc", "h", "v")

    def __init__(self, v: Ball, g: list[Ball], h: list[Ball], c: Ball, gc: list[Ball], d: list[Ball]) -> None:
        self.v, self.g, self.h, self.c, self.gc, self.d = v, g, h, c, gc, d

    @staticmethod
    def variables(box: list[Ball], centre: list[Ball]) -> list[Jet]:
        """Independent variables over `box` (balls), about `centre` (balls in them)."""
        n = len(box)
        d = [b - m for b, m in zip(box, centre)]
        zero = 0 * box[0] if n else 0
        one = zero + 1
        hz = [zero] * (n * (n + 1) // 2)
        return [Jet(b, [one if i == k else zero for i in range(n)], hz, m, [one if i == k else zero for i in range(n)], d)
                for k, (b, m) in enumerate(zip(box, centre))]

    def tight(self) -> Jet:
        d, h, n = self.d, self.h, len(self.d)
        g = list(self.g)
        k = 0
        rows: list[list[Ball]] = [[] for _ in range(n)]
        for i in range(n):
            for j in range(i, n):
                rows[i].append(h[k])
                k += 1
        full = [[rows[min(i, j)][abs(j - i)] for j in range(n)] for i in range(n)]
        for i in range(n):
            mv = self.gc[i]
            for j in range(n):
                mv = mv + full[i][j] * d[j]
            g[i] = g[i].intersection(mv)
        t = self.c
        k = 0
        for i in range(n):
            t = t + self.gc[i] * d[i]
        for i in range(n):
            for j in range(i, n):
                if i == j:
                    sq = d[i].abs_upper()
                    t = t + h[k] * (sq * sq).union(0) / 2
                else:
                    t = t + h[k] * (d[i] * d[j])
                k += 1
        return Jet(self.v.intersection(t), g, h, self.c, self.gc, d)

    def _lin(self, a: Any, b: Any) -> Jet:
        """a self + b (a and b numbers or balls)."""
        return Jet(a * self.v + b, [a * x for x in self.g], [a * x for x in self.h], a * self.c + b,
                   [a * x for x in self.gc], self.d)

    def __add__(self, other: Any) -> Jet:
        if type(other) is Jet:
            return Jet(self.v + other.v, [a + b for a, b in zip(self.g, other.g)],
                       [a + b for a, b in zip(self.h, other.h)], self.c + other.c,
                       [a + b for a, b in zip(self.gc, other.gc)], self.d)
        return Jet(self.v + other, self.g, self.h, self.c + other, self.gc, self.d)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return self._lin(-1, 0)

    def __sub__(self, other: Any) -> Jet:
        return self + (-other)

    def __rsub__(self, other: Any) -> Jet:
        return self._lin(-1, other)

    def __mul__(self, other: Any) -> Jet:
        if type(other) is not Jet:
            return self._lin(other, 0)
        n = len(self.g)
        u, w = self, other
        h = []
        k = 0
        for i in range(n):
            for j in range(i, n):
                h.append(u.h[k] * w.v + u.g[i] * w.g[j] + u.g[j] * w.g[i] + u.v * w.h[k])
                k += 1
        return Jet(u.v * w.v, [a * w.v + u.v * b for a, b in zip(u.g, w.g)], h, u.c * w.c,
                   [a * w.c + u.c * b for a, b in zip(u.gc, w.gc)], self.d)

    __rmul__ = __mul__

    def _unary(self, f0: Ball, f1: Ball, f2: Ball, c0: Ball, c1: Ball) -> Jet:
        """f(self) from f, f', f'' over the box (f0, f1, f2) and f, f' at the centre."""
        n = len(self.g)
        h = []
        k = 0
        for i in range(n):
            for j in range(i, n):
                h.append(f1 * self.h[k] + f2 * self.g[i] * self.g[j])
                k += 1
        return Jet(f0, [f1 * a for a in self.g], h, c0, [c1 * a for a in self.gc], self.d)

    def sin_cos(self) -> tuple[Jet, Jet]:
        """(sin, cos) of the quantity."""
        s, c = self.v.sin_cos()
        sc, cc = self.c.sin_cos()
        return self._unary(s, c, -s, sc, cc), self._unary(c, -s, -c, cc, -sc)

    def __gt__(self, other: Any) -> bool:
        return bool(self.v > other)

    def __lt__(self, other: Any) -> bool:
        return bool(self.v < other)


def tight(x: Any) -> Any:
    """:meth:`Dual.tight` or :meth:`Jet.tight`; a ball as it is."""
    return x.tight() if isinstance(x, (Dual, Jet)) else x


def value(x: Any) -> Ball:
    """The value's enclosure of a Dual or Jet, or the ball itself."""
    return x.v if isinstance(x, (Dual, Jet)) else x


__all__ = ["Dual", "Jet", "tight", "value"]
