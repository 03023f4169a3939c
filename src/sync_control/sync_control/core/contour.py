"""Contours of a five-axis CNC machine and their errors (book Ch.6, (6.1)-(6.12)).

A contour is a tool path p(sigma) in the workpiece frame (m), sigma in [0, 1], with the rotary
table's angles theta_a(sigma), theta_c(sigma). The table-tilting machine's inverse kinematics (6.1),
with Dz the offset between the machine and workpiece frames, gives the linear axes' path:

    X = p_x cos c + p_y sin c
    Y = -p_x sin c cos a + p_y cos c cos a + (p_z + Dz) sin a
    Z =  p_x sin c sin a - p_y cos c sin a + (p_z + Dz) cos a - Dz

The rotary axes A, C follow their commands exactly, as the book's open-loop steppers: they are
not agents, their errors are 0, and the machine path X(sigma) is what the three linear axes track.

Every derivative is exact: the path is evaluated on truncated Taylor series in sigma, `Jet`, so
X', X'', X''' and the tangent's derivatives come from the same formulas as X itself.

Contour error. With e = x^d - x on the machine axes and c the nearest point of the contour to x,
the exact contour error is delta = c - x, which `ContourPlan.contour_error` finds by Newton's
method. The book's estimate (6.4)-(6.6), for the three linear axes with e_A = e_C = 0, is

    delta ~ T e,   T = I - T_v T_v^T with the row vector T_v = [T_x T_y T_z] = t - (e_t / 2 rho) n,

t, n the unit tangent and normal at x^d, rho the radius of curvature, e_t = e . t; it agrees with
the exact error to first order in e_t / rho (`estimated_contour_error`).

Coupling (6.12), three-axis form: delta = 0 makes c_1 e_1 = c_2 e_2 = c_3 e_3 with

    c_1 = T_y T_z,   c_2 = T_x T_z,   c_3 = T_x T_y.

The plan gives each axis c_i with T_v = t, that is e_t = 0, and its exact c_i', c_i''. The book's
c_i also moves with e_t, by O(e_t / rho) (`state_dependence`). A c_i near 0, on a contour
parallel to a coordinate plane, makes c_i^-1 in the law unbounded: such a contour is refused
unless the plan sets a guard `c_min`, which holds |c_i| >= c_min with its sign, c_i' = c_i'' = 0
where it holds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .fields import REQUIRED, Field, Fields, read_fields
from .jet import Jet

C_FLOOR = 1e-2
"""Without a guard, the smallest |c_i| a contour may reach; c_i = T_j T_k <= 1/2.

Below it c_i^-1 amplifies the errors more than 50-fold.
"""


def _point(meaning: str, default=REQUIRED, unit: str = "m") -> Field:
    """Three numbers of a path, one per axis, each in [-10, 10]."""
    return Field(meaning, "numbers", unit, -10.0, 10.0, size=3, default=default)


def _norm(v: Sequence[Jet]) -> Jet:
    return (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()


# ---- paths in the workpiece frame (m) ------------------------------------------------------------


class LinePath:
    """p(sigma) = start + sigma (end - start): the linear 3-D contour (Figs 6.5-6.7)."""

    kind = "line"
    fields: Fields = {
        "kind": Field("line: a straight segment", default=REQUIRED),
        "start": _point("[x, y, z] of the start (workpiece frame)"),
        "end": _point("[x, y, z] of the end (workpiece frame)"),
    }

    def __init__(self, start, end):
        self.start, self.end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)

    @classmethod
    def from_config(cls, config: Mapping, where: str) -> LinePath:
        """The path of a `plan.path` mapping of this kind.

        Parameters
        ----------
        config : Mapping
            The mapping, with this kind's `fields`.
        where : str
            Its place in the scenario, such as "plan.path", for the messages.

        Returns
        -------
        LinePath
            The path.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        values = read_fields(config, cls.fields, where, owner=f"path {cls.kind}")
        return cls(values["start"], values["end"])

    def point(self, s: Jet) -> list[Jet]:
        """p(sigma) in the workpiece frame (m), as Jets of sigma.

        Parameters
        ----------
        s : Jet
            sigma as a Jet (`Jet.variable`).

        Returns
        -------
        list of Jet
            [p_x, p_y, p_z].
        """
        return [s * (b - a) + a for a, b in zip(self.start, self.end)]


class WavePath:
    """p_j(sigma) = start_j + span_j sigma + amplitude_j sin(pi cycles_j sigma), j = x, y, z.

    A smooth nonlinear 3-D contour, our choice for Figs 6.8-6.10, which give no formula.
    """

    kind = "wave"
    fields: Fields = {
        "kind": Field("wave: start + span sigma + amplitude sin(pi cycles sigma) per axis", default=REQUIRED),
        "start": _point("[x, y, z] at sigma = 0 (workpiece frame)"),
        "span": _point("[x, y, z] travelled from sigma = 0 to 1"),
        "amplitude": _point("[x, y, z] of the sine term", [0.0, 0.0, 0.0]),
        "cycles": _point("[x, y, z] half-periods of the sine over the contour", [1.0, 1.0, 1.0], unit=""),
    }

    def __init__(self, start, span, amplitude, cycles):
        self.start, self.span = np.asarray(start, dtype=float), np.asarray(span, dtype=float)
        self.amplitude, self.cycles = np.asarray(amplitude, dtype=float), np.asarray(cycles, dtype=float)

    @classmethod
    def from_config(cls, config: Mapping, where: str) -> WavePath:
        """The path of a `plan.path` mapping of this kind.

        Parameters
        ----------
        config : Mapping
            The mapping, with this kind's `fields`.
        where : str
            Its place in the scenario, such as "plan.path", for the messages.

        Returns
        -------
        WavePath
            The path.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        values = read_fields(config, cls.fields, where, owner=f"path {cls.kind}")
        return cls(values["start"], values["span"], values["amplitude"], values["cycles"])

    def point(self, s: Jet) -> list[Jet]:
        """p(sigma) in the workpiece frame (m), as Jets of sigma.

        Parameters
        ----------
        s : Jet
            sigma as a Jet (`Jet.variable`).

        Returns
        -------
        list of Jet
            [p_x, p_y, p_z].
        """
        out = []
        for a, d, amp, n in zip(self.start, self.span, self.amplitude, self.cycles):
            sine, _ = (s * (math.pi * n)).sin_cos()
            out.append(s * d + sine * amp + a)
        return out


PATHS = {cls.kind: cls for cls in (LinePath, WavePath)}


# ---- the machine --------------------------------------------------------------------------------


@dataclass(frozen=True)
class FiveAxisKinematics:
    """The table-tilting five-axis machine's inverse kinematics (6.1); dz (m) the offset Dz."""

    dz: float = 0.0

    def machine(self, p: Sequence[Jet], a: Jet, c: Jet) -> list[Jet]:
        """[X, Y, Z] of (6.1) for a workpiece point and the rotary angles.

        Parameters
        ----------
        p : sequence of Jet
            The workpiece point [p_x, p_y, p_z] (m).
        a, c : Jet
            The rotary angles theta_A, theta_C (rad).

        Returns
        -------
        list of Jet
            The machine axes' [X, Y, Z] (m).
        """
        sa, ca = a.sin_cos()
        sc, cc = c.sin_cos()
        pz = p[2] + self.dz
        x = p[0] * cc + p[1] * sc
        y = -(p[0] * sc * ca) + p[1] * cc * ca + pz * sa
        z = p[0] * sc * sa - p[1] * cc * sa + pz * ca - self.dz
        return [x, y, z]


@dataclass(frozen=True)
class PathPoint:
    """The machine path at sigma: X, its frame and the coupling, with their sigma-derivatives.

    X and its sigma-derivatives X1, X2 (m); the unit tangent t, unit normal n, curvature kappa
    (1/m); the coupling c of (6.12) with T_v = t and its sigma-derivatives c1, c2. Arrays over
    samples, the last axis x, y, z where a vector.
    """

    x: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    t: np.ndarray
    n: np.ndarray
    kappa: np.ndarray
    c: np.ndarray
    c1: np.ndarray
    c2: np.ndarray


def coupling_of(tv: Sequence) -> list:
    """The coupling (6.12) in its three-axis form, [T_y T_z, T_x T_z, T_x T_y].

    Parameters
    ----------
    tv : sequence
        [T_x, T_y, T_z]: numbers, arrays or Jets.

    Returns
    -------
    list
        [c_1, c_2, c_3], of the entries' type.
    """
    return [tv[1] * tv[2], tv[0] * tv[2], tv[0] * tv[1]]


class Contour:
    """A workpiece path with its rotary schedule on the machine (module docstring)."""

    def __init__(self, path, kinematics: FiveAxisKinematics, a_rad=(0.0, 0.0), c_rad=(0.0, 0.0)):
        self.path, self.kinematics = path, kinematics
        self.a_rad, self.c_rad = tuple(map(float, a_rad)), tuple(map(float, c_rad))

    def machine_jets(self, sigma) -> list[Jet]:
        """The machine path X(sigma) as Jets, the rotary angles linear in sigma.

        Parameters
        ----------
        sigma : float or numpy.ndarray
            The path parameter in [0, 1].

        Returns
        -------
        list of Jet
            [X, Y, Z] (m) to order `jet.ORDER`.
        """
        s = Jet.variable(sigma)
        a = s * (self.a_rad[1] - self.a_rad[0]) + self.a_rad[0]
        c = s * (self.c_rad[1] - self.c_rad[0]) + self.c_rad[0]
        return self.kinematics.machine(self.path.point(s), a, c)

    def at(self, sigma) -> PathPoint:
        """The machine path, its frame and the coupling at sigma.

        Parameters
        ----------
        sigma : float or numpy.ndarray
            The path parameter in [0, 1], a number or one per sample.

        Returns
        -------
        PathPoint
            X, its frame and c with their sigma-derivatives.
        """
        x = self.machine_jets(sigma)
        x1 = [j.derivative() for j in x]
        speed = _norm(x1)
        t = [j / speed for j in x1]
        c = coupling_of(t)
        t1 = _vector([j.value(1) for j in t])  # dt/dsigma = kappa |X'| n
        bend = np.sqrt(np.sum(t1 * t1, axis=-1))
        n = t1 / np.where(bend > 0.0, bend, 1.0)[..., None]
        return PathPoint(
            x=_vector([j.value(0) for j in x]),
            x1=_vector([j.value(1) for j in x]),
            x2=_vector([j.value(2) for j in x]),
            t=_vector([j.value(0) for j in t]),
            n=n,
            kappa=bend / speed.value(0),
            c=_vector([j.value(0) for j in c]),
            c1=_vector([j.value(1) for j in c]),
            c2=_vector([j.value(2) for j in c]),
        )


def _vector(parts: list) -> np.ndarray:
    """[x, y, z] parts (numbers, or arrays over samples) as one array, x, y, z on the last axis."""
    return np.array(parts) if np.ndim(parts[0]) == 0 else np.stack(np.broadcast_arrays(*parts), axis=-1)


def estimated_contour_error(point: PathPoint, e: np.ndarray) -> np.ndarray:
    """The book's estimate delta = T e of (6.4)-(6.6) for the linear axes.

    Parameters
    ----------
    point : PathPoint
        The machine path at the desired positions x^d.
    e : numpy.ndarray
        The axes' errors e = x^d - x (m), last axis x, y, z.

    Returns
    -------
    numpy.ndarray
        delta (m), shaped like e.
    """
    e_t = np.sum(e * point.t, axis=-1, keepdims=True)
    tv = point.t - 0.5 * e_t * point.kappa[..., None] * point.n
    return e - tv * np.sum(tv * e, axis=-1, keepdims=True)


def state_dependence(point: PathPoint, e: np.ndarray) -> np.ndarray:
    """|c_i(e_t) - c_i(0)| / |c_i(0)|: how much the book's state-dependent T_v (6.6) would change c_i.

    Parameters
    ----------
    point : PathPoint
        The machine path at the desired positions x^d.
    e : numpy.ndarray
        The axes' errors e = x^d - x (m), last axis x, y, z.

    Returns
    -------
    numpy.ndarray
        The relative change per sample and axis.
    """
    e_t = np.sum(e * point.t, axis=-1, keepdims=True)
    tv = point.t - 0.5 * e_t * point.kappa[..., None] * point.n
    full = np.stack(coupling_of(np.moveaxis(tv, -1, 0)), axis=-1)
    return np.abs(full - point.c) / np.abs(point.c)
