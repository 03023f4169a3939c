"""Three linear axes of a five-axis CNC machine along a contour (book Ch.6, `core.contour`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..contour import C_FLOOR, PATHS, Contour, FiveAxisKinematics
from ..fields import Fields, check_fields, is_number, number_array, one_of
from ..signals import Desired
from ..trajectories import TrapezoidalMove
from .base import PLAN_FIELDS, register_plan

ROTARY_FIELDS: Fields = {
    "a_deg": "[start, end] of theta_A (deg, in [-120, 120]), linear in sigma; default [0, 0]",
    "c_deg": "[start, end] of theta_C (deg, in [-360, 360]), linear in sigma; default [0, 0]",
}
PROFILE_FIELDS: Fields = {
    "duration": "time from rest to rest along the contour (s, (0, 3600])",
    "ramp": "time of the constant acceleration at each end (s, (0, duration/2]): sigma' is trapezoidal",
}
GUARD_FIELDS: Fields = {
    "c_min": "hold |c_i| >= c_min (sign kept) where the contour brings it lower "
    f"((0, {C_FLOOR:g}]); without a guard such a contour is refused"
}


@register_plan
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
    def from_config(cls, config: Mapping, start: Sequence[float]) -> ContourPlan:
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
            raise ValueError(
                f"plan.path: c_{i + 1} of (6.12) falls to {low[i]:.3g} at sigma = {where:.3f} "
                f"(the machine path runs nearly parallel to a coordinate plane there); c_i must stay "
                f"at least {C_FLOOR:g} from 0, or set plan.guard.c_min to hold it"
            )
        if start is not None:
            start = np.asarray(start, dtype=float)
            x0 = path.x[0]
            if start.shape != (3,):
                raise ValueError(
                    f"plan: a contour drives three linear axes (x, y, z), the scenario has {start.size} agents"
                )
            if np.max(np.abs(start - x0)) > 1e-9:
                raise ValueError(
                    f"agents.initial: the axes start at {start.tolist()} m but the contour at "
                    f"{x0.tolist()} m; set each axis' initial q to the contour's start"
                )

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
        return Desired(
            x=np.array([point.x[i]]),
            x_dot=np.array([point.x1[i] * s1]),
            x_ddot=np.array([point.x2[i] * s1 * s1 + point.x1[i] * s2]),
            c=np.array([c]),
            c_dot=np.array([c_dot]),
            c_ddot=np.array([c_ddot]),
        )

    def contour_error(self, x: np.ndarray, sigma_t: np.ndarray) -> np.ndarray:
        """The exact delta = c - x per sample (rows of x: machine [X, Y, Z], m; sigma_t: the plan's
        sigma at each sample), c the nearest point of the machine path: Newton on
        (X(sigma) - x) . X'(sigma) = 0 from the nearest grid point within sigma_t +- WINDOW (the
        tool never runs that far off its place), clipped to [0, 1].
        """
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
