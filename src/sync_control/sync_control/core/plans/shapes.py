"""Formations of mobile robots as synchronization (book Ch.8).

Robot i has the state q_i = [x, y, theta] (m, m, rad). Its target q_i^d lies on a closed curve
that changes with time, written as q_i^d = A_i(t) C(t) with a diagonal A_i(t) and a vector C(t)
common to all robots, (8.2): A_i = diag(cos phi_i, sin phi_i), C = [a; b]. So c_i = A_i^-1, and
the goal c_1 e_1 = ... = c_n e_n splits into two independent scalar rings, x and y (8.7).

A formation plan gives each robot x^d = [x_d, y_d, 0] and c = [c_x, c_y, 1]. The heading is not
coupled: c = 1, and x^d's heading entry is 0 because the heading law steers to the bearing of q^d.
The shape schedules, registered in `SHAPES` by `plan.shape`:

- `superellipse` (8.33)-(8.34), the §8.4 simulation: fixed angles phi_i, exponent m(t) morphing
  an ellipse into a rounded rectangle;
- `circumcircle`, §8.5 case 1, triangles on their circumcircle: radius R(t), angles phi_i(t);
- `ellipse_arcs`, §8.5 case 2: half-axes a(t), b(t) and polar angles alpha_i(t).

The §8.5 shapes move by the schedule function s(t) = t / (t + e^(1 - t)), `schedule`. Every value
and both time derivatives are analytic: the laws' feed-forward needs c', c'' and x^d''.

c_i = A_i^-1 is singular where a robot is on one of the shape's axes, an entry of A_i being 0. A
plan either has no robot within 1e-3 of that, checked when it is built, or a guard `p_min` that
inverts g(u) = sign(u) max(|u|, p_min) instead of an entry u of A_i.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..fields import REQUIRED, Field, Fields
from ..registry import registrar

SHAPES: dict[str, type] = {}

# Class decorator: make a shape schedule buildable by its `kind` (scenario `plan.shape`). A shape's
# `fields` are its constructor's arguments, in order: `FormationPlan` reads them from `plan`.
register_shape = registrar(SHAPES, "kind")

SINGULAR_BELOW = 1e-3
"""Without a guard, an entry of A_i this close to 0 (|c_i| > 1000) refuses the plan."""

S_HORIZON_S = 8.0
"""Horizon (s) of the s(t)-driven shapes: s(8) = 8 / (8 + e^-7) = 0.99989, within 1.2e-4 of the final shape."""

CHECK_POINTS = 2001
"""Times on [0, horizon] (both ends included) at which the singularity check samples A_i."""

BISECTIONS = 40
"""Halvings of a check interval (at most 32 horizons long) to find when a robot reaches an axis."""


def _length(meaning: str) -> Field:
    return Field(meaning, "number", "m", 0.0, 1e4, open_low=True, default=REQUIRED)


def _exponent(meaning: str) -> Field:
    return Field(meaning, "number", "", 0.01, 10.0, default=REQUIRED)


def _angles(meaning: str) -> Field:
    """One finite angle per robot."""
    return Field(meaning, "numbers", "deg", size="n", default=REQUIRED)


def schedule(t: float) -> tuple[float, float, float]:
    """s(t) = t / (t + e^(1 - t)) of §8.5 and its derivatives.

    s(0) = 0, s(1) = 0.5, s -> 1; s'(0) = 1/e, so the shapes start moving at once. With D = t + E,
    E = e^(1 - t): s' = E (1 + t) / D^2, s'' = -E (t D + 2 (1 + t)(1 - E)) / D^3. Before t = 0 the
    schedule rests at s = 0.

    Parameters
    ----------
    t : float
        Time (s).

    Returns
    -------
    tuple of float
        s, s' (1/s), s'' (1/s^2).
    """
    if t < 0.0:
        return 0.0, 0.0, 0.0
    e = math.exp(1.0 - t)
    d = t + e  # >= 2 for every t (its minimum is at t = 1)
    return t / d, e * (1.0 + t) / (d * d), -e * (t * d + 2.0 * (1.0 + t) * (1.0 - e)) / (d * d * d)


def sgnpow(u: np.ndarray, m: float) -> np.ndarray:
    """sign(u) |u|^m, the signed power that makes (8.34) cover all four quadrants.

    Parameters
    ----------
    u : numpy.ndarray
        The bases.
    m : float
        The exponent.

    Returns
    -------
    numpy.ndarray
        sign(u) |u|^m, shaped like u.
    """
    return np.sign(u) * np.abs(u) ** m


class ShapePoint(NamedTuple):
    """One robot's target on the shape, q^d = A_i C = [x, y] (m), with the diagonal A_i = diag(ax, ay).

    Each with its first and second time derivative, per s and per s^2; c_i = diag(1/ax, 1/ay).
    """

    x: float
    y: float
    x_dot: float
    y_dot: float
    x_ddot: float
    y_ddot: float
    ax: float
    ay: float
    ax_dot: float
    ay_dot: float
    ax_ddot: float
    ay_ddot: float


@dataclass(frozen=True)
class ShapeSample:
    """The shape at one instant, for the planner's message sync_msgs/FormationShape.

    Its kind; its parameters, lengths in m and the superellipse's m without unit; every robot's
    parametric angle phi_i (rad), which with the parameters gives q_i^d - center; the centre (m).
    """

    kind: str
    parameters: dict[str, float]
    angles_rad: tuple[float, ...]
    center: tuple[float, float] = (0.0, 0.0)


def _on_ellipse(
    a: float,
    a_dot: float,
    a_ddot: float,
    b: float,
    b_dot: float,
    b_ddot: float,
    phi_cos: float,
    phi_sin: float,
    phi_dot: float,
    phi_ddot: float,
) -> ShapePoint:
    """q^d = diag(cos phi, sin phi)[a; b] (8.2) and its derivatives, by the product and chain rules."""
    cos_dot, sin_dot = -phi_sin * phi_dot, phi_cos * phi_dot
    cos_ddot = -phi_cos * phi_dot * phi_dot - phi_sin * phi_ddot
    sin_ddot = -phi_sin * phi_dot * phi_dot + phi_cos * phi_ddot
    return ShapePoint(
        a * phi_cos,
        b * phi_sin,
        a_dot * phi_cos + a * cos_dot,
        b_dot * phi_sin + b * sin_dot,
        a_ddot * phi_cos + 2.0 * a_dot * cos_dot + a * cos_ddot,
        b_ddot * phi_sin + 2.0 * b_dot * sin_dot + b * sin_ddot,
        phi_cos,
        phi_sin,
        cos_dot,
        sin_dot,
        cos_ddot,
        sin_ddot,
    )


def _cos_sin_deg(deg: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact on the axes.

    cos 90 deg is 6e-17 in floating point, and sgnpow(6e-17, 1/8) = 0.009 would put a robot on the
    superellipse's y axis 0.009 a beside it.
    """
    quarter, rest = divmod(deg, 90.0)
    if rest == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(quarter) % 4]
    rad = math.radians(deg)
    return math.cos(rad), math.sin(rad)


def _blend(start: float, final: float, s: float, s_dot: float, s_ddot: float) -> tuple[float, float, float]:
    """p(t) = p_0 + (p_f - p_0) s(t) of §8.5 and its derivatives."""
    change = final - start
    return start + change * s, change * s_dot, change * s_ddot


@register_shape
class Superellipse:
    """|x/a|^(2/m) + |y/b|^(2/m) = 1 (8.33) with fixed a, b (m) and angles phi_i; the book's §8.4.

    q_i^d = [a sgnpow(cos phi_i, m), b sgnpow(sin phi_i, m)] (8.34), so A_i is the diagonal of the
    two signed powers. The exponent m(t) = m_0 + (m_f - m_0)(1 - e^(-t/tau_m)), tau_m in s, morphs
    the shape: m = 1 is the ellipse, m < 1 a hyperellipse (m_f = 1/8: a rounded rectangle), m > 1 a
    hypoellipse; the book has m_0 = 1, m_f = 1/8, tau_m = 1 s. With p = sgnpow(u, m) and L = ln|u|,
    p' = m' L p and p'' = (m'' L + (m' L)^2) p, so (d/dt c^-1) c = m' diag(L_x, L_y) as in §8.3.
    The horizon is 5 tau_m.
    """

    kind = "superellipse"
    fields: Fields = {
        "a": _length("half-axis along x"),
        "b": _length("half-axis along y"),
        "m0": _exponent("exponent m at t = 0, 1 for the ellipse"),
        "mf": _exponent("final exponent: below 1 towards a rectangle, 1/8 in the book"),
        "tau_m": Field("time constant of m(t)", "number", "s", 0.0, 1e3, open_low=True, default=REQUIRED),
        "phi_deg": _angles("each robot's fixed angle phi_i"),
    }
    start_angles = final_angles = "phi_deg"
    entry_names = ("sgnpow(cos phi, m)", "sgnpow(sin phi, m)")

    def __init__(self, a: float, b: float, m0: float, mf: float, tau_m: float, phi_deg: Sequence[float]):
        self.a, self.b, self.m0, self.mf, self.tau_m = a, b, m0, mf, tau_m
        self.phi_rad = tuple(math.radians(p) for p in phi_deg)
        # Per robot and axis, once (the angles are fixed): the sign and |u| of u = cos phi_i,
        # sin phi_i, and ln|u| (0 where u = 0: there p = 0 and p' = m' L p is 0 too, its limit).
        self._bases = [
            tuple((math.copysign(1.0, u), abs(u), math.log(abs(u)) if u != 0.0 else 0.0) for u in _cos_sin_deg(deg))
            for deg in phi_deg
        ]

    @property
    def horizon(self) -> float:
        return 5.0 * self.tau_m

    def exponent(self, t: float) -> tuple[float, float, float]:
        """m(t), m'(t), m''(t); before t = 0 m rests at m_0.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of float
            m, m' (1/s), m'' (1/s^2).
        """
        if t < 0.0:
            return self.m0, 0.0, 0.0
        decay = math.exp(-t / self.tau_m)
        rate = (self.mf - self.m0) / self.tau_m
        return self.mf - (self.mf - self.m0) * decay, rate * decay, -rate * decay / self.tau_m

    def point(self, index: int, t: float) -> ShapePoint:
        """Robot `index` at t.

        Parameters
        ----------
        index : int
            The robot, 0-based.
        t : float
            Time (s).

        Returns
        -------
        ShapePoint
            Its q^d, A_i and their time derivatives.
        """
        m, m_dot, m_ddot = self.exponent(t)
        (sign_x, base_x, log_x), (sign_y, base_y, log_y) = self._bases[index]
        px, py = sign_x * base_x**m, sign_y * base_y**m
        kx, ky = m_dot * log_x, m_dot * log_y
        px_dot, py_dot = kx * px, ky * py
        px_ddot, py_ddot = (m_ddot * log_x + kx * kx) * px, (m_ddot * log_y + ky * ky) * py
        return ShapePoint(
            self.a * px,
            self.b * py,
            self.a * px_dot,
            self.b * py_dot,
            self.a * px_ddot,
            self.b * py_ddot,
            px,
            py,
            px_dot,
            py_dot,
            px_ddot,
            py_ddot,
        )

    def parameters(self, t: float) -> dict[str, float]:
        """The shape's parameters at t, for the planner's message.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        dict
            a, b (m) and the exponent m.
        """
        return {"a": self.a, "b": self.b, "m": self.exponent(t)[0]}

    def angles(self, t: float) -> tuple[float, ...]:
        """Every robot's parametric angle phi_i at t, which with the parameters gives q_i^d - center.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of float
            phi_i (rad), one per robot.
        """
        return self.phi_rad

    def outline(self, t: float, theta: np.ndarray) -> np.ndarray:
        """The shape's closed curve at t, at the parametric angles `theta`, centred on 0.

        Parameters
        ----------
        t : float
            Time (s).
        theta : numpy.ndarray
            Parametric angles (rad), (k,).

        Returns
        -------
        numpy.ndarray
            The points (m), k x 2.
        """
        m = self.exponent(t)[0]
        return np.column_stack((self.a * sgnpow(np.cos(theta), m), self.b * sgnpow(np.sin(theta), m)))


@register_shape
class Circumcircle:
    """§8.5 case 1: the robots on the circumcircle of a triangle, a = b = R, phi_i = alpha_i.

    R(t) = R_0 + (R_f - R_0) s(t) in m, the book's 2.4 -> 4.8, and
    phi_i(t) = phi_i0 + (phi_if - phi_i0) s(t); q_i^d = R [cos phi_i, sin phi_i],
    A_i = diag(cos phi_i, sin phi_i). The printed angles 0 -> 120, 0 -> -120, 0 -> 0 deg put all
    three robots on one point on the x axis; the likely intent, a rigid turn 0/120/240 ->
    120/240/360 deg, crosses the axes, so it needs the guard.
    """

    kind = "circumcircle"
    fields: Fields = {
        "R0": _length("radius at t = 0"),
        "Rf": _length("final radius"),
        "phi0_deg": _angles("each robot's angle at t = 0"),
        "phif_deg": _angles("each robot's final angle"),
    }
    start_angles, final_angles = "phi0_deg", "phif_deg"
    entry_names = ("cos phi", "sin phi")

    def __init__(self, r0: float, rf: float, phi0_deg: Sequence[float], phif_deg: Sequence[float]):
        self.r0, self.rf = r0, rf
        self.phi0_rad = tuple(math.radians(p) for p in phi0_deg)
        self.phif_rad = tuple(math.radians(p) for p in phif_deg)

    @property
    def horizon(self) -> float:
        return S_HORIZON_S

    def point(self, index: int, t: float) -> ShapePoint:
        """Robot `index` at t.

        Parameters
        ----------
        index : int
            The robot, 0-based.
        t : float
            Time (s).

        Returns
        -------
        ShapePoint
            Its q^d, A_i and their time derivatives.
        """
        s = schedule(t)
        r, r_dot, r_ddot = _blend(self.r0, self.rf, *s)
        phi, phi_dot, phi_ddot = _blend(self.phi0_rad[index], self.phif_rad[index], *s)
        return _on_ellipse(r, r_dot, r_ddot, r, r_dot, r_ddot, math.cos(phi), math.sin(phi), phi_dot, phi_ddot)

    def parameters(self, t: float) -> dict[str, float]:
        """The shape's parameters at t, for the planner's message.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        dict
            R (m).
        """
        return {"R": _blend(self.r0, self.rf, *schedule(t))[0]}

    def angles(self, t: float) -> tuple[float, ...]:
        """Every robot's parametric angle phi_i at t, which with the parameters gives q_i^d - center.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of float
            phi_i (rad), one per robot.
        """
        s = schedule(t)[0]
        return tuple(p0 + (pf - p0) * s for p0, pf in zip(self.phi0_rad, self.phif_rad))

    def outline(self, t: float, theta: np.ndarray) -> np.ndarray:
        """The shape's closed curve at t, at the parametric angles `theta`, centred on 0.

        Parameters
        ----------
        t : float
            Time (s).
        theta : numpy.ndarray
            Parametric angles (rad), (k,).

        Returns
        -------
        numpy.ndarray
            The points (m), k x 2.
        """
        r = self.parameters(t)["R"]
        return np.column_stack((r * np.cos(theta), r * np.sin(theta)))


@register_shape
class EllipseArcs:
    """§8.5 case 2: the robots on arcs of an ellipse with half-axes a(t), b(t) (m; book 3 -> 5, 1 -> 3).

    a, b and the polar angles alpha_i move by s(t) as in `Circumcircle`. The parametric angle is
    the book's as printed, phi_i = atan2(b sin alpha_i, a cos alpha_i);
    q_i^d = diag(cos phi_i, sin phi_i)[a; b] and A_i = diag(cos phi_i, sin phi_i).

    phi depends on t through a, b and alpha: with u = b sin alpha, v = a cos alpha and D = u^2 + v^2,
    phi' = (v u' - u v') / D and phi'' = (v u'' - u v'') / D - phi' D' / D, D' = 2 (u u' + v v').
    The book's robot 2 starts at alpha = 0, on the x axis: it needs the guard.
    """

    kind = "ellipse_arcs"
    fields: Fields = {
        "a0": _length("half-axis along x at t = 0"),
        "af": _length("final half-axis along x"),
        "b0": _length("half-axis along y at t = 0"),
        "bf": _length("final half-axis along y"),
        "alpha0_deg": _angles("each robot's polar angle at t = 0"),
        "alphaf_deg": _angles("each robot's final polar angle"),
    }
    start_angles, final_angles = "alpha0_deg", "alphaf_deg"
    entry_names = ("cos phi", "sin phi")

    def __init__(
        self, a0: float, af: float, b0: float, bf: float, alpha0_deg: Sequence[float], alphaf_deg: Sequence[float]
    ):
        self.a0, self.af, self.b0, self.bf = a0, af, b0, bf
        self.alpha0_rad = tuple(math.radians(p) for p in alpha0_deg)
        self.alphaf_rad = tuple(math.radians(p) for p in alphaf_deg)

    @property
    def horizon(self) -> float:
        return S_HORIZON_S

    def _axes(self, s: tuple[float, float, float]):
        return _blend(self.a0, self.af, *s), _blend(self.b0, self.bf, *s)

    def point(self, index: int, t: float) -> ShapePoint:
        """Robot `index` at t.

        Parameters
        ----------
        index : int
            The robot, 0-based.
        t : float
            Time (s).

        Returns
        -------
        ShapePoint
            Its q^d, A_i and their time derivatives.
        """
        s = schedule(t)
        (a, a_dot, a_ddot), (b, b_dot, b_ddot) = self._axes(s)
        alpha, alpha_dot, alpha_ddot = _blend(self.alpha0_rad[index], self.alphaf_rad[index], *s)
        ca, sa = math.cos(alpha), math.sin(alpha)
        u = b * sa
        u_dot = b_dot * sa + b * ca * alpha_dot
        u_ddot = b_ddot * sa + 2.0 * b_dot * ca * alpha_dot - u * alpha_dot * alpha_dot + b * ca * alpha_ddot
        v = a * ca
        v_dot = a_dot * ca - a * sa * alpha_dot
        v_ddot = a_ddot * ca - 2.0 * a_dot * sa * alpha_dot - v * alpha_dot * alpha_dot - a * sa * alpha_ddot
        d = u * u + v * v  # > 0: a, b > 0 and cos, sin never vanish together
        phi_dot = (v * u_dot - u * v_dot) / d
        phi_ddot = (v * u_ddot - u * v_ddot) / d - phi_dot * 2.0 * (u * u_dot + v * v_dot) / d
        # cos(atan2(u, v)) = v / |(u, v)|: exactly 0 on the axes, where math.cos(pi / 2) is not.
        radius = math.sqrt(d)
        return _on_ellipse(a, a_dot, a_ddot, b, b_dot, b_ddot, v / radius, u / radius, phi_dot, phi_ddot)

    def parameters(self, t: float) -> dict[str, float]:
        """The shape's parameters at t, for the planner's message.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        dict
            a, b (m).
        """
        (a, _, _), (b, _, _) = self._axes(schedule(t))
        return {"a": a, "b": b}

    def angles(self, t: float) -> tuple[float, ...]:
        """Every robot's parametric angle phi_i at t, which with the parameters gives q_i^d - center.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of float
            phi_i (rad), one per robot.
        """
        s = schedule(t)
        (a, _, _), (b, _, _) = self._axes(s)
        alphas = (_blend(a0, af, *s)[0] for a0, af in zip(self.alpha0_rad, self.alphaf_rad))
        return tuple(math.atan2(b * math.sin(alpha), a * math.cos(alpha)) for alpha in alphas)

    def outline(self, t: float, theta: np.ndarray) -> np.ndarray:
        """The shape's closed curve at t, at the parametric angles `theta`, centred on 0.

        Parameters
        ----------
        t : float
            Time (s).
        theta : numpy.ndarray
            Parametric angles (rad), (k,).

        Returns
        -------
        numpy.ndarray
            The points (m), k x 2.
        """
        p = self.parameters(t)
        return np.column_stack((p["a"] * np.cos(theta), p["b"] * np.sin(theta)))
