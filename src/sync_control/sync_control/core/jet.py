"""Exact derivatives of a path by truncated Taylor series, `Jet`.

For the plans whose desired motion and coupling are formulas of a path parameter: the Ch.6 contour
and the Ch.7 platform path.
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
        """The variable itself, sigma_0 + h.

        Parameters
        ----------
        sigma : float or numpy.ndarray
            sigma_0, a number or one per sample.
        order : int
            The highest power of h kept.

        Returns
        -------
        Jet
            [sigma_0, 1, 0, ...].
        """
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
        """The square root; a[0] must be > 0.

        Returns
        -------
        Jet
            sqrt(f) to the same order.
        """
        x, y = self.a, [np.sqrt(self.a[0])]
        for k in range(1, len(x)):
            y.append((x[k] - sum(y[j] * y[k - j] for j in range(1, k))) / (2.0 * y[0]))
        return Jet(y)

    def sin_cos(self) -> tuple[Jet, Jet]:
        """sin and cos of the series, by s' = c x' and c' = -s x' in coefficients.

        Returns
        -------
        tuple of Jet
            (sin f, cos f).
        """
        x, s, c = self.a, [np.sin(self.a[0])], [np.cos(self.a[0])]
        for k in range(1, len(x)):
            s.append(sum(j * x[j] * c[k - j] for j in range(1, k + 1)) / k)
            c.append(-sum(j * x[j] * s[k - j] for j in range(1, k + 1)) / k)
        return Jet(s), Jet(c)

    def derivative(self) -> Jet:
        """d/dsigma, one order shorter.

        Returns
        -------
        Jet
            f'.
        """
        return Jet([k * self.a[k] for k in range(1, len(self.a))])

    def value(self, k: int = 0):
        """The k-th derivative at sigma_0, f^(k)(sigma_0) = k! a[k].

        Parameters
        ----------
        k : int
            The order, at most the series'.

        Returns
        -------
        float or numpy.ndarray
            f^(k)(sigma_0), a number or one per sample.
        """
        return math.factorial(k) * self.a[k]
