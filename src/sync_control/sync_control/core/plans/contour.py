"""Three linear axes of a five-axis CNC machine along a contour (book Ch.6, `core.contour`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..contour import C_FLOOR, PATHS, Contour, FiveAxisKinematics
from ..fields import REQUIRED, Field, Fields, check_fields, one_of, read_fields
from ..signals import Desired
from ..trajectories import TrapezoidalMove
from .base import read_plan, register_plan

ROTARY_FIELDS: Fields = {
    "a_deg": Field("[start, end] of theta_A, linear in sigma", "numbers", "deg", -120.0, 120.0, size=2, default=[0, 0]),
    "c_deg": Field("[start, end] of theta_C, linear in sigma", "numbers", "deg", -360.0, 360.0, size=2, default=[0, 0]),
}
PROFILE_FIELDS: Fields = {
    "duration": Field(
        "time from rest to rest along the contour", "number", "s", 0.0, 3600.0, open_low=True, default=REQUIRED
    ),
    # Its bound is given when the duration is read.
    "ramp": Field(
        "time of the constant acceleration at each end: sigma' is trapezoidal",
        "number",
        "s",
        0.0,
        "duration / 2",
        open_low=True,
        default=REQUIRED,
    ),
}
GUARD_FIELDS: Fields = {
    "c_min": Field(
        "hold |c_i| >= c_min (sign kept) where the contour brings it lower; without a guard such a contour is refused",
        "number",
        "",
        0.0,
        C_FLOOR,
        open_low=True,
    )
}


@register_plan
class ContourPlan:
    """Three linear axes of a five-axis CNC machine along a contour (book Ch.6)."""

    kind = "contour"
    fields: Fields = {
        "path": Field(
            f"the workpiece-frame tool path: a mapping with kind {' or '.join(PATHS)} (below)",
            "mapping",
            default=REQUIRED,
        ),
        "rotary": Field("the rotary axes A, C (open loop, exact): a mapping {a_deg, c_deg}", "mapping"),
        "dz": Field("offset Dz between machine and workpiece frames of (6.1)", "number", "m", -1.0, 1.0, default=0.0),
        "profile": Field("how sigma goes from 0 to 1: a mapping {duration, ramp}", "mapping", default=REQUIRED),
        "guard": Field("optional {c_min}: where |c_i| would fall below it (axis-parallel segments)", "mapping"),
    }
    SAMPLES = 2001  # of sigma, for the validation of c and the nearest-point search's start
    WINDOW = 0.05  # of sigma around the plan's, where the nearest-point search starts

    @classmethod
    def parts(cls) -> dict[str, Fields]:
        """The format's sections of the nested mappings: each path kind's, rotary, profile and guard.

        Returns
        -------
        dict
            Fields by section title.
        """
        out = {f"path with kind {kind}": p.fields for kind, p in PATHS.items()}
        out.update({"rotary": ROTARY_FIELDS, "profile": PROFILE_FIELDS, "guard": GUARD_FIELDS})
        return out

    @classmethod
    def from_config(cls, config: Mapping, start: Sequence[float]) -> ContourPlan:
        """The plan of a `plan` mapping of kind contour.

        Parameters
        ----------
        config : Mapping
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            The three axes' initial positions X, Y, Z (m), which must be the contour's start.

        Returns
        -------
        ContourPlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        values = read_plan(config, cls.fields, "kind contour")
        path_config = values["path"]
        path = one_of(PATHS, path_config.get("kind"), "plan.path.kind").from_config(path_config, "plan.path")
        rotary = read_fields(values["rotary"], ROTARY_FIELDS, "plan.rotary")
        profile = values["profile"]
        check_fields(profile, PROFILE_FIELDS, "plan.profile")
        duration = PROFILE_FIELDS["duration"].read(profile, "duration", "plan.profile")
        ramp = PROFILE_FIELDS["ramp"].read(profile, "ramp", "plan.profile", {"duration / 2": duration / 2})
        c_min = read_fields(values["guard"], GUARD_FIELDS, "plan.guard")["c_min"]
        angles = [np.radians(np.asarray(rotary[key], dtype=float)) for key in ("a_deg", "c_deg")]
        contour = Contour(path, FiveAxisKinematics(values["dz"]), *angles)
        return cls(contour, duration, ramp, c_min, start)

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
        """The path parameter and its rates at t, a trapezoidal sigma' from rest to rest.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of float
            sigma, sigma' (1/s), sigma'' (1/s^2).
        """
        return self.profile.sample(t)

    def desired(self, index: int, t: float) -> Desired:
        """x_i^d, its rates and c_i, c_i', c_i'' of one axis at t.

        Parameters
        ----------
        index : int
            The axis: 1 = X, 2 = Y, 3 = Z.
        t : float
            Time (s).

        Returns
        -------
        Desired
            One entry each: m, m/s, m/s^2, and c_i of (6.12) with its rates, held at +-c_min where guarded.
        """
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
        """The exact contour error delta = c - x per sample, c the nearest point of the machine path.

        c is found by Newton's method on (X(sigma) - x) . X'(sigma) = 0, from the nearest grid point
        within sigma_t +- WINDOW, clipped to [0, 1]: the tool never runs that far off its place.

        Parameters
        ----------
        x : numpy.ndarray
            The machine axes' positions [X, Y, Z] (m), one row per sample.
        sigma_t : numpy.ndarray
            The plan's sigma at each sample.

        Returns
        -------
        numpy.ndarray
            delta (m), one row per sample.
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
