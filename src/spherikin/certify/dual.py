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


def tight(x: Any) -> Any:
    """:meth:`Dual.tight` of a Dual; a ball as it is."""
    return x.tight() if isinstance(x, Dual) else x


def value(x: Any) -> Ball:
    """The value's enclosure of a Dual, or the ball itself."""
    return x.v if isinstance(x, Dual) else x


__all__ = ["Dual", "tight", "value"]
