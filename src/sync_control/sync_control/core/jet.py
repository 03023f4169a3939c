"""Exact derivatives of a path by truncated Taylor series (`Jet`), for the plans whose desired
motion and coupling are formulas of a path parameter (the Ch.6 contour, the Ch.7 platform path).
"""

from __future__ import annotations

import math

import numpy as np

ORDER = 3
"""The default order: X''' is the highest derivative the Ch.6 coupling's c'' needs."""


class Jet:
    """A truncated Taylor series f(sigma_0 + h) = sum_k a[k] h^k, k = 0..ORDER (a[k] = f^(k) / k!).

    The coefficients are a list of numbers, or of arrays (one series per sample): every operation
    is elementwise over them, and plain floats keep the planner's per-step evaluation cheap.
    """

    __slots__ = ("a",)

    def __init__(self, a: list):
        self.a = a

    @classmethod
    def variable(cls, sigma, order: int = ORDER) -> Jet:
        """sigma_0 + h, to order `order`."""
        return cls([sigma, 1.0] + [0.0] * (order - 1))

    def __add__(self, other):
        if isinstance(other, Jet):
            return Jet([x + y for x, y in zip(self.a, other.a)])
        return Jet([self.a[0] + other] + self.a[1:])

    __radd__ = __add__

    def __neg__(self):
        return Jet([-x for x in self.a])

    def __sub__(self, other):
        return self + (-other)

    def __mul__(self, other):
        if not isinstance(other, Jet):
            return Jet([x * other for x in self.a])
        x, y = self.a, other.a
        return Jet([sum(x[j] * y[k - j] for j in range(k + 1)) for k in range(len(x))])

    __rmul__ = __mul__

    def __truediv__(self, other):
        if not isinstance(other, Jet):
            return Jet([x / other for x in self.a])
        x, y, q = self.a, other.a, []
        for k in range(len(x)):
            q.append((x[k] - sum(y[j] * q[k - j] for j in range(1, k + 1))) / y[0])
        return Jet(q)

    def sqrt(self) -> Jet:
        x, y = self.a, [np.sqrt(self.a[0])]
        for k in range(1, len(x)):
            y.append((x[k] - sum(y[j] * y[k - j] for j in range(1, k))) / (2.0 * y[0]))
        return Jet(y)

    def sin_cos(self) -> tuple[Jet, Jet]:
        """(sin, cos) by s' = c x', c' = -s x' in coefficients."""
        x, s, c = self.a, [np.sin(self.a[0])], [np.cos(self.a[0])]
        for k in range(1, len(x)):
            s.append(sum(j * x[j] * c[k - j] for j in range(1, k + 1)) / k)
            c.append(-sum(j * x[j] * s[k - j] for j in range(1, k + 1)) / k)
        return Jet(s), Jet(c)

    def derivative(self) -> Jet:
        """d/dsigma, one order shorter."""
        return Jet([k * self.a[k] for k in range(1, len(self.a))])

    def value(self, k: int = 0):
        """f^(k)(sigma_0)."""
        return math.factorial(k) * self.a[k]
