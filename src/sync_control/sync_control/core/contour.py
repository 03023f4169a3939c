"""Contours of a five-axis CNC machine and their errors (book Ch.6, (6.1)-(6.12)).

A contour is a tool path p(sigma) in the workpiece frame (m), sigma in [0, 1], with the rotary
table's angles theta_a(sigma), theta_c(sigma). The table-tilting machine's inverse kinematics (6.1),
with Dz the offset between the machine and workpiece frames, gives the linear axes' path:

    X = p_x cos c + p_y sin c
    Y = -p_x sin c cos a + p_y cos c cos a + (p_z + Dz) sin a
    Z =  p_x sin c sin a - p_y cos c sin a + (p_z + Dz) cos a - Dz

The rotary axes A, C follow their commands exactly (the book's open-loop steppers): they are not
agents, their errors are 0, and the machine path X(sigma) is what the three linear axes track.

Every derivative is exact: the path is evaluated on truncated Taylor series in sigma (`Jet`), so
X', X'', X''' and the tangent's derivatives come from the same formulas as X itself.

Contour error. With e = x^d - x (machine axes) and c the nearest point of the contour to x, the
exact contour error is delta = c - x (`ContourPlan.contour_error`, a Newton search for c). The
book's estimate (6.4)-(6.6), for the three linear axes (e_A = e_C = 0), is

    delta ~ T e,   T = I - T_v T_v^T with the row vector T_v = [T_x T_y T_z] = t - (e_t / 2 rho) n,

t, n the unit tangent and normal at x^d, rho the radius of curvature, e_t = e . t; it agrees with
the exact error to first order in e_t / rho (`estimated_contour_error`).

Coupling (6.12), three-axis form: delta = 0 makes c_1 e_1 = c_2 e_2 = c_3 e_3 with

    c_1 = T_y T_z,   c_2 = T_x T_z,   c_3 = T_x T_y.

The plan gives each axis c_i with T_v = t (e_t = 0) and its exact c_i', c_i''. The book's c_i also
moves with e_t; that needs the other axes' errors of the same instant, which an agent of a
neighbour-only ring has only a step late, and changes c_i by O(e_t / rho) (README: measured along
the runs, `state_dependence`). A c_i that comes near 0 (a contour parallel to a coordinate plane)
makes c_i^-1 in the law unbounded: such a contour is refused unless the plan sets a guard
`c_min`, which holds |c_i| >= c_min (sign kept; c_i' = c_i'' = 0 where it holds).
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .jet import Jet
from .params import Fields, check_fields, is_number, number_array, one_of
from .signals import Desired
from .trajectories import TrapezoidalMove

C_FLOOR = 1e-2
"""Without a guard, the smallest |c_i| a contour may reach (c_i = T_j T_k <= 1/2): below it c_i^-1
amplifies the errors more than 50-fold."""


def _norm(v: Sequence[Jet]) -> Jet:
    return (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()


# ---- paths in the workpiece frame (m) ------------------------------------------------------------

class LinePath:
    """p(sigma) = start + sigma (end - start): the linear 3-D contour (Figs 6.5-6.7)."""

    kind = "line"
    fields: Fields = {"kind": "line: a straight segment",
                      "start": "[x, y, z] of the start (m, workpiece frame)",
                      "end": "[x, y, z] of the end (m, workpiece frame)"}

    def __init__(self, start, end):
        self.start, self.end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)

    @classmethod
    def from_config(cls, config: Mapping, where: str) -> "LinePath":
        return cls(_point(config, "start", where), _point(config, "end", where))

    def point(self, s: Jet) -> list[Jet]:
        return [s * (b - a) + a for a, b in zip(self.start, self.end)]


class WavePath:
    """p_j(sigma) = start_j + span_j sigma + amplitude_j sin(pi cycles_j sigma), j = x, y, z: a
    smooth nonlinear 3-D contour (our choice for Figs 6.8-6.10, which give no formula)."""

    kind = "wave"
    fields: Fields = {"kind": "wave: start + span sigma + amplitude sin(pi cycles sigma) per axis",
                      "start": "[x, y, z] at sigma = 0 (m, workpiece frame)",
                      "span": "[x, y, z] travelled from sigma = 0 to 1 (m)",
                      "amplitude": "[x, y, z] of the sine term (m), default 0",
                      "cycles": "[x, y, z] half-periods of the sine over the contour, default 1"}

    def __init__(self, start, span, amplitude, cycles):
        self.start, self.span = np.asarray(start, dtype=float), np.asarray(span, dtype=float)
        self.amplitude, self.cycles = np.asarray(amplitude, dtype=float), np.asarray(cycles, dtype=float)

    @classmethod
    def from_config(cls, config: Mapping, where: str) -> "WavePath":
        amplitude = _point(config, "amplitude", where) if "amplitude" in config else np.zeros(3)
        cycles = _point(config, "cycles", where) if "cycles" in config else np.ones(3)
        return cls(_point(config, "start", where), _point(config, "span", where), amplitude, cycles)

    def point(self, s: Jet) -> list[Jet]:
        out = []
        for a, d, amp, n in zip(self.start, self.span, self.amplitude, self.cycles):
            sine, _ = (s * (math.pi * n)).sin_cos()
            out.append(s * d + sine * amp + a)
        return out


PATHS = {cls.kind: cls for cls in (LinePath, WavePath)}


def _point(config: Mapping, name: str, where: str) -> np.ndarray:
    if name not in config:
        raise ValueError(f"{where}.{name}: missing ([x, y, z], m)")
    value = number_array(config[name], f"{where}.{name}")
    if value.shape != (3,) or not np.all(np.abs(value) <= 10.0):
        raise ValueError(f"{where}.{name}: need [x, y, z] within +-10 m, got {config[name]!r}")
    return value


# ---- the machine --------------------------------------------------------------------------------

@dataclass(frozen=True)
class FiveAxisKinematics:
    """The table-tilting five-axis machine's inverse kinematics (6.1); dz (m) the offset Dz."""

    dz: float = 0.0

    def machine(self, p: Sequence[Jet], a: Jet, c: Jet) -> list[Jet]:
        """[X, Y, Z] of (6.1) for the workpiece point p and the rotary angles a, c (rad)."""
        sa, ca = a.sin_cos()
        sc, cc = c.sin_cos()
        pz = p[2] + self.dz
        x = p[0] * cc + p[1] * sc
        y = -(p[0] * sc * ca) + p[1] * cc * ca + pz * sa
        z = p[0] * sc * sa - p[1] * cc * sa + pz * ca - self.dz
        return [x, y, z]


@dataclass(frozen=True)
class PathPoint:
    """The machine path at sigma (arrays over samples, last axis x, y, z where a vector):
    X and its sigma-derivatives X1, X2; the unit tangent t, unit normal n, curvature kappa (1/m),
    and the coupling c of (6.12) with T_v = t and its sigma-derivatives c1, c2."""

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
    """(6.12), three-axis form: [T_y T_z, T_x T_z, T_x T_y] (works on numbers, arrays and jets)."""
    return [tv[1] * tv[2], tv[0] * tv[2], tv[0] * tv[1]]


class Contour:
    """A workpiece path with its rotary schedule on the machine (module docstring)."""

    def __init__(self, path, kinematics: FiveAxisKinematics, a_rad=(0.0, 0.0), c_rad=(0.0, 0.0)):
        self.path, self.kinematics = path, kinematics
        self.a_rad, self.c_rad = tuple(map(float, a_rad)), tuple(map(float, c_rad))

    def machine_jets(self, sigma) -> list[Jet]:
        s = Jet.variable(sigma)
        a = s * (self.a_rad[1] - self.a_rad[0]) + self.a_rad[0]
        c = s * (self.c_rad[1] - self.c_rad[0]) + self.c_rad[0]
        return self.kinematics.machine(self.path.point(s), a, c)

    def at(self, sigma) -> PathPoint:
        """The machine path, its frame and the coupling at sigma (a number or an array)."""
        x = self.machine_jets(sigma)
        x1 = [j.derivative() for j in x]
        speed = _norm(x1)
        t = [j / speed for j in x1]
        c = coupling_of(t)
        t1 = _vector([j.value(1) for j in t])  # dt/dsigma = kappa |X'| n
        bend = np.sqrt(np.sum(t1 * t1, axis=-1))
        n = t1 / np.where(bend > 0.0, bend, 1.0)[..., None]
        return PathPoint(x=_vector([j.value(0) for j in x]), x1=_vector([j.value(1) for j in x]),
                         x2=_vector([j.value(2) for j in x]), t=_vector([j.value(0) for j in t]), n=n,
                         kappa=bend / speed.value(0), c=_vector([j.value(0) for j in c]),
                         c1=_vector([j.value(1) for j in c]), c2=_vector([j.value(2) for j in c]))


def _vector(parts: list) -> np.ndarray:
    """[x, y, z] parts (numbers, or arrays over samples) as one array, x, y, z on the last axis."""
    return np.array(parts) if np.ndim(parts[0]) == 0 else np.stack(np.broadcast_arrays(*parts), axis=-1)


def estimated_contour_error(point: PathPoint, e: np.ndarray) -> np.ndarray:
    """The book's delta = T e of (6.4)-(6.6) for the linear axes (per sample, last axis x, y, z)."""
    e_t = np.sum(e * point.t, axis=-1, keepdims=True)
    tv = point.t - 0.5 * e_t * point.kappa[..., None] * point.n
    return e - tv * np.sum(tv * e, axis=-1, keepdims=True)


def state_dependence(point: PathPoint, e: np.ndarray) -> np.ndarray:
    """|c_i(e_t) - c_i(0)| / |c_i(0)| per sample and axis: what the book's state-dependent T_v
    (6.6) would change in the plan's c_i (module docstring)."""
    e_t = np.sum(e * point.t, axis=-1, keepdims=True)
    tv = point.t - 0.5 * e_t * point.kappa[..., None] * point.n
    full = np.stack(coupling_of(np.moveaxis(tv, -1, 0)), axis=-1)
    return np.abs(full - point.c) / np.abs(point.c)


# ---- the plan -----------------------------------------------------------------------------------

ROTARY_FIELDS: Fields = {"a_deg": "[start, end] of theta_A (deg, in [-120, 120]), linear in sigma; default [0, 0]",
                         "c_deg": "[start, end] of theta_C (deg, in [-360, 360]), linear in sigma; default [0, 0]"}
PROFILE_FIELDS: Fields = {"duration": "time from rest to rest along the contour (s, (0, 3600])",
                          "ramp": "time of the constant acceleration at each end (s, (0, duration/2]): "
                                  "sigma' is trapezoidal"}
GUARD_FIELDS: Fields = {"c_min": "hold |c_i| >= c_min (sign kept) where the contour brings it lower "
                                 f"((0, {C_FLOOR:g}]); without a guard such a contour is refused"}


class ContourPlan:
    """Three linear axes of a five-axis CNC machine along a contour (book Ch.6)."""

    kind = "contour"
    fields: Fields = {
        "path": "the workpiece-frame tool path: a mapping with kind line or wave (below)",
        "rotary": "the rotary axes A, C (open loop, exact): a mapping {a_deg, c_deg}",
        "dz": "offset Dz between machine and workpiece frames of (6.1) (m, [-1, 1]), default 0",
        "profile": "how sigma goes from 0 to 1: a mapping {duration, ramp}",
        "guard": "optional {c_min}: where |c_i| would fall below it (axis-parallel segments)",
    }
    SAMPLES = 2001  # of sigma, for the validation of c and the nearest-point search's start
    WINDOW = 0.05  # of sigma around the plan's, where the nearest-point search starts

    @classmethod
    def parts(cls) -> dict[str, Fields]:
        out = {f"path with kind {kind}": p.fields for kind, p in PATHS.items()}
        out.update({"rotary": ROTARY_FIELDS, "profile": PROFILE_FIELDS, "guard": GUARD_FIELDS})
        return out

    @classmethod
    def from_config(cls, config: Mapping, start: Sequence[float]) -> "ContourPlan":
        from .plan import PLAN_FIELDS  # plan.py registers this class, so imports this module first
        check_fields(config, {**PLAN_FIELDS, **cls.fields}, "plan", "kind contour")
        path_config = config.get("path")
        if not isinstance(path_config, Mapping):
            raise ValueError(f"plan.path: need a mapping with kind ({', '.join(PATHS)}), got {path_config!r}")
        path_cls = one_of(PATHS, path_config.get("kind"), "plan.path.kind")
        check_fields(path_config, path_cls.fields, "plan.path", f"path {path_cls.kind}")
        path = path_cls.from_config(path_config, "plan.path")
        rotary = check_fields(config.get("rotary", {}), ROTARY_FIELDS, "plan.rotary")
        a_deg = _pair(rotary.get("a_deg", [0.0, 0.0]), "plan.rotary.a_deg", 120.0)
        c_deg = _pair(rotary.get("c_deg", [0.0, 0.0]), "plan.rotary.c_deg", 360.0)
        dz = config.get("dz", 0.0)
        if not is_number(dz) or not -1.0 <= dz <= 1.0:
            raise ValueError(f"plan.dz: {dz!r}; need a number in [-1, 1] (m)")
        if "profile" not in config:
            raise ValueError("plan.profile: missing; need {duration, ramp} (s)")
        profile = check_fields(config["profile"], PROFILE_FIELDS, "plan.profile")
        duration, ramp = profile.get("duration"), profile.get("ramp")
        if not is_number(duration) or not 0.0 < duration <= 3600.0:
            raise ValueError(f"plan.profile.duration: {duration!r}; need a number in (0, 3600] (s)")
        if not is_number(ramp) or not 0.0 < ramp <= duration / 2:
            raise ValueError(f"plan.profile.ramp: {ramp!r}; need a number in (0, duration / 2 = {duration / 2:g}] (s)")
        guard = check_fields(config.get("guard", {}), GUARD_FIELDS, "plan.guard")
        c_min = guard.get("c_min")
        if c_min is not None and (not is_number(c_min) or not 0.0 < c_min <= C_FLOOR):
            raise ValueError(f"plan.guard.c_min: {c_min!r}; need a number in (0, {C_FLOOR:g}]")
        contour = Contour(path, FiveAxisKinematics(float(dz)), np.radians(a_deg), np.radians(c_deg))
        return cls(contour, float(duration), float(ramp), None if c_min is None else float(c_min), start)

    def __init__(self, contour: Contour, duration: float, ramp: float, c_min: float | None, start=None):
        self.contour, self.c_min = contour, c_min
        self.profile = TrapezoidalMove(0.0, 1.0, duration, 1.0 / (ramp * (duration - ramp)))
        grid = np.linspace(0.0, 1.0, self.SAMPLES)
        self.grid, self.grid_x = grid, contour.at(grid).x
        self._window_points = int(np.ceil(2 * self.WINDOW * (self.SAMPLES - 1))) + 2  # grid points a window can hold
        self._check(start)
        self._sample = (None, None, None)  # (t, sigma's profile, path point) last evaluated: every axis asks at t

    def _check(self, start) -> None:
        """The contour's c_i away from 0 (or guarded), and the axes starting on it."""
        path = self.contour.at(self.grid)
        if not np.all(np.isfinite(path.c)) or np.any(np.linalg.norm(path.x1, axis=-1) == 0.0):
            raise ValueError("plan.path: the contour stops (X'(sigma) = 0) or is not finite: it has no tangent")
        low = np.abs(path.c).min(axis=0)
        if self.c_min is None and np.any(low < C_FLOOR):
            i = int(np.argmin(low))
            where = float(self.grid[int(np.argmin(np.abs(path.c[:, i])))])
            raise ValueError(f"plan.path: c_{i + 1} of (6.12) falls to {low[i]:.3g} at sigma = {where:.3f} "
                             f"(the machine path runs nearly parallel to a coordinate plane there); c_i must stay "
                             f"at least {C_FLOOR:g} from 0, or set plan.guard.c_min to hold it")
        if start is not None:
            start = np.asarray(start, dtype=float)
            x0 = path.x[0]
            if start.shape != (3,):
                raise ValueError(f"plan: a contour drives three linear axes (x, y, z), the scenario has {start.size} agents")
            if np.max(np.abs(start - x0)) > 1e-9:
                raise ValueError(f"agents.initial: the axes start at {start.tolist()} m but the contour at "
                                 f"{x0.tolist()} m; set each axis' initial q to the contour's start")

    @property
    def n(self) -> int:
        return 3

    @property
    def horizon(self) -> float:
        return self.profile.duration

    def sigma(self, t):
        """sigma, sigma', sigma'' at t (s)."""
        return self.profile.sample(t)

    def desired(self, index: int, t: float) -> Desired:
        """x_i^d, its rates and c_i, c_i', c_i'' of axis `index` (1 = X, 2 = Y, 3 = Z) at t."""
        if self._sample[0] != t:
            profile = self.sigma(t)
            self._sample = (t, profile, self.contour.at(profile[0]))
        _, (s, s1, s2), point = self._sample
        i = index - 1
        c, c_dot, c_ddot = point.c[i], point.c1[i] * s1, point.c2[i] * s1 * s1 + point.c1[i] * s2
        if self.c_min is not None and abs(c) < self.c_min:
            c, c_dot, c_ddot = math.copysign(self.c_min, c), 0.0, 0.0
        return Desired(x=np.array([point.x[i]]), x_dot=np.array([point.x1[i] * s1]),
                       x_ddot=np.array([point.x2[i] * s1 * s1 + point.x1[i] * s2]), c=np.array([c]),
                       c_dot=np.array([c_dot]), c_ddot=np.array([c_ddot]))

    def contour_error(self, x: np.ndarray, sigma_t: np.ndarray) -> np.ndarray:
        """The exact delta = c - x per sample (rows of x: machine [X, Y, Z], m; sigma_t: the plan's
        sigma at each sample), c the nearest point of the machine path: Newton on
        (X(sigma) - x) . X'(sigma) = 0 from the nearest grid point within sigma_t +- WINDOW (the
        tool never runs that far off its place), clipped to [0, 1]."""
        x, sigma_t = np.asarray(x, dtype=float), np.asarray(sigma_t, dtype=float)
        first = np.searchsorted(self.grid, sigma_t - self.WINDOW, side="left")
        last = np.searchsorted(self.grid, sigma_t + self.WINDOW, side="right")
        index = first[:, None] + np.arange(self._window_points)
        inside = index < last[:, None]
        index = np.minimum(index, self.grid.size - 1)
        distance = np.linalg.norm(self.grid_x[index] - x[:, None, :], axis=-1)
        nearest = np.argmin(np.where(inside, distance, np.inf), axis=1)
        sigma = self.grid[index[np.arange(index.shape[0]), nearest]]
        for _ in range(8):
            p = self.contour.at(sigma)
            d = p.x - x
            f = np.sum(d * p.x1, axis=-1)
            df = np.sum(p.x1 * p.x1, axis=-1) + np.sum(d * p.x2, axis=-1)
            sigma = np.clip(sigma - f / df, 0.0, 1.0)
        return self.contour.at(sigma).x - x


def _pair(raw, where: str, limit: float) -> tuple[float, float]:
    value = number_array(raw, where)
    if value.shape != (2,) or not np.all(np.abs(value) <= limit):
        raise ValueError(f"{where}: need [start, end] within +-{limit:g} deg, got {raw!r}")
    return float(value[0]), float(value[1])
