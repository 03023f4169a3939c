"""The platform plan of the book's Ch.7: a P-R-R manipulator's sliders along a path of platform poses.

The platform moves through the plan's poses X_p = (x, y, phi) in straight segments, each from rest
to rest with a trapezoidal speed along it; the book's task is a triangle at v_max = 0.3 m/s in
about 0.9 s. phi turns in proportion to the distance covered. The sliders' desired motion is the
inverse kinematics of the pose, `parallel.PRRGeometry.inverse_jets`, with exact derivatives, and
the coupling is the book's choice (7.3)-(7.9) with A_i = q_i^d, B_i = 0:

    c_i = 1 / q_i^d,   c_i' = -q_i^d' / q_i^d^2,   c_i'' = (2 q_i^d'^2 - q_i^d q_i^d'') / q_i^d^3,

so the synchronization goal is q_1 / q_1^d = q_2 / q_2^d = q_3 / q_3^d. It needs q_i^d away from 0
along the whole path; the book splits the workspace into six fan-shaped regions for it. A path
whose |q_i^d| falls below Q_FLOOR is refused unless the plan sets `guard.q_min`, which holds
|q_i^d| >= q_min inside c_i, with c_i' = c_i'' = 0 where it holds. A pose out of reach, or a path
that comes within SINGULAR_FLOOR of a serial or parallel singularity, is refused.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence

import numpy as np

from ..fields import REQUIRED, Field, Fields, number_array, read_fields
from ..jet import Jet
from ..parallel import CHAIN_FIELDS, GEOMETRY_PRESETS, MECHANISM_FIELDS, PRRGeometry, resolve_geometry
from ..signals import Desired
from ..trajectories import TrapezoidalMove
from .base import read_plan, register_plan

Q_FLOOR = 0.01
"""Without a guard, the smallest |q_i^d| (m) a path may reach: below it c_i = 1/q_i^d exceeds 100 /m."""

SINGULAR_FLOOR = 0.05
"""The smallest singularity distance (`PRRGeometry.singularity_distance`, serial and parallel) a
path may reach: at 0.05 a link is within 3 deg of square to its guide, or the platform's stiffness
against its weakest motion is 5 % of its best."""

POSE_FIELDS: Fields = {
    "x": Field("the platform's x", "number", "m", -10.0, 10.0),
    "y": Field("the platform's y", "number", "m", -10.0, 10.0),
    "phi": Field("the platform's angle", "number", "deg", -360.0, 360.0),
}
"""The three numbers of a pose [x, y, phi], in this order."""
PROFILE_FIELDS: Fields = {
    "speed": Field(
        "the platform's cruise speed along a segment", "number", "m/s", 0.0, 5.0, open_low=True, default=REQUIRED
    ),
    "accel": Field(
        "its acceleration and deceleration", "number", "m/s^2", 0.0, 1000.0, open_low=True, default=REQUIRED
    ),
}
GUARD_FIELDS: Fields = {
    "q_min": Field("hold |q_i^d| >= q_min inside c_i = 1/q_i^d", "number", "m", 0.0, Q_FLOOR, open_low=True)
}


@register_plan
class PlatformPlan:
    """The sliders of a P-R-R manipulator along a path of platform poses (module docstring)."""

    kind = "platform"
    fields: Fields = {
        "mechanism": Field(
            f"the manipulator's geometry: a preset name ({', '.join(GEOMETRY_PRESETS)}) or a mapping {{chains}}",
            default=REQUIRED,
        ),
        "poses": Field(
            "the platform's poses [x, y, phi] (below), at least two, visited in order", "list", default=REQUIRED
        ),
        "profile": Field("each segment's speed profile: a mapping {speed, accel}", "mapping", default=REQUIRED),
        "guard": Field("optional {q_min}: where |q_i^d| would fall below it", "mapping"),
    }
    SAMPLES = 400  # per segment, for the path's validation

    @classmethod
    def parts(cls) -> dict[str, Fields]:
        """The format's sections of the nested mappings: mechanism, chains, poses, profile, guard.

        Returns
        -------
        dict
            Fields by section title.
        """
        return {
            "mechanism": MECHANISM_FIELDS,
            "mechanism.chains[]": CHAIN_FIELDS,
            "poses[k] = [x, y, phi]": POSE_FIELDS,
            "profile": PROFILE_FIELDS,
            "guard": GUARD_FIELDS,
        }

    @classmethod
    def from_config(cls, config: Mapping, start: Sequence[float]) -> PlatformPlan:
        """The plan of a `plan` mapping of kind platform.

        Parameters
        ----------
        config : Mapping
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            The three sliders' initial q (m), which must be the first pose's.

        Returns
        -------
        PlatformPlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        values = read_plan(config, cls.fields, "kind platform")
        geometry = resolve_geometry(values["mechanism"], "plan.mechanism")
        raw = values["poses"]
        poses = number_array(raw, "plan.poses")
        if poses.ndim != 2 or poses.shape[1] != 3 or poses.shape[0] < 2:
            raise ValueError(f"plan.poses: need at least two poses [x (m), y (m), phi (deg)], got {raw!r}")
        for k, pose in enumerate(poses):
            for j, field in enumerate(POSE_FIELDS.values()):
                field.check(float(pose[j]), f"plan.poses.{k}.{j}")
        poses = np.column_stack([poses[:, :2], np.radians(poses[:, 2])])
        profile = read_fields(values["profile"], PROFILE_FIELDS, "plan.profile")
        q_min = read_fields(values["guard"], GUARD_FIELDS, "plan.guard")["q_min"]
        return cls(geometry, poses, profile["speed"], profile["accel"], q_min, start)

    def __init__(
        self,
        geometry: PRRGeometry,
        poses: np.ndarray,
        speed: float,
        accel: float,
        q_min: float | None = None,
        start=None,
    ):
        self.geometry, self.poses, self.q_min = geometry, np.asarray(poses, dtype=float), q_min
        size = max(math.hypot(*c.attach) for c in geometry.chains)
        self.moves, self.starts = [], [0.0]
        for k, (a, b) in enumerate(zip(self.poses[:-1], self.poses[1:])):
            # The distance of a segment: its translation, or for a turn in place the arc of the platform's joints.
            length = math.hypot(*(b[:2] - a[:2])) or size * abs(b[2] - a[2])
            if length == 0.0:
                raise ValueError(f"plan.poses.{k + 1}: the same pose as plan.poses.{k}; a segment must move")
            cruise = min(speed, math.sqrt(length * accel))
            duration = (length / cruise + cruise / accel) * (1.0 + 1e-12)
            self.moves.append(TrapezoidalMove(0.0, 1.0, duration, accel / length))
            self.starts.append(self.starts[-1] + duration)
        self._check(start)
        self._sample = (None, None)  # (t, the sliders' q, q', q'' there): every agent asks at t

    def pose(self, t):
        """The platform's pose X_p and its rates at t.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            X_p, X_p', X_p'', each (3,): m, m, rad and their rates.
        """
        k, s, s1, s2 = self._segment(t)
        delta = self.poses[k + 1] - self.poses[k]
        return self.poses[k] + s * delta, s1 * delta, s2 * delta

    def _segment(self, t: float):
        k = min(max(bisect_right(self.starts, t) - 1, 0), len(self.moves) - 1)
        s, s1, s2 = self.moves[k].sample(t - self.starts[k])
        return k, s, s1, s2

    def joints(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q^d, q^d', q^d'' of the three sliders at t, by the inverse kinematics of the pose.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            q^d, q^d', q^d'', each (3,): m, m/s, m/s^2.
        """
        k, s, s1, s2 = self._segment(t)
        a, delta = self.poses[k], self.poses[k + 1] - self.poses[k]
        rho = self.geometry.inverse_jets([Jet([a[j] + s * delta[j], delta[j], 0.0]) for j in range(3)])
        q = np.array([r.a[0] for r in rho])
        q_s = np.array([r.a[1] for r in rho])
        q_ss = np.array([2.0 * r.a[2] for r in rho])
        return q, q_s * s1, q_ss * s1 * s1 + q_s * s2

    def _check(self, start) -> None:
        """Every pose in reach, no singularity or unguarded q_i^d near 0 on the path, the sliders on it."""
        for k, pose in enumerate(self.poses):
            try:
                self.geometry.inverse(pose)
            except ValueError as err:
                raise ValueError(f"plan.poses.{k}: {err}") from None
        for k, (a, b) in enumerate(zip(self.poses[:-1], self.poses[1:])):
            for s in np.linspace(0.0, 1.0, self.SAMPLES):
                pose = a + s * (b - a)
                where = f"plan.poses: the segment from pose {k} to pose {k + 1}, at {s:.0%} of it"
                try:
                    rho = self.geometry.inverse(pose)
                except ValueError as err:
                    raise ValueError(f"{where}: {err}") from None
                serial, parallel = self.geometry.singularity_distance(pose, rho)
                if min(serial, parallel) < SINGULAR_FLOOR:
                    kind = (
                        "serial (a link square to its guide)"
                        if serial < parallel
                        else "parallel (the links' lines meet)"
                    )
                    raise ValueError(
                        f"{where}: passes within {min(serial, parallel):.3f} of a {kind} singularity; "
                        f"the path must keep a distance of at least {SINGULAR_FLOOR:g}"
                    )
                low = np.abs(rho)
                if self.q_min is None and low.min() < Q_FLOOR:
                    i = int(np.argmin(low))
                    raise ValueError(
                        f"{where}: q_{i + 1}^d = {rho[i] * 1e3:.2f} mm makes c_{i + 1} = 1/q_{i + 1}^d "
                        f"exceed {1 / Q_FLOOR:g} /m; keep |q_i^d| >= {Q_FLOOR * 1e3:g} mm (move the path "
                        f"or the guides' homes), or set plan.guard.q_min to hold it"
                    )
        if start is not None:
            start = np.asarray(start, dtype=float)
            if start.shape != (3,):
                raise ValueError(f"plan: a P-R-R manipulator has three sliders, the scenario has {start.size} agents")
            q0 = self.geometry.inverse(self.poses[0])
            if np.max(np.abs(start - q0)) > 1e-9:
                raise ValueError(
                    f"agents.initial: the sliders start at {np.round(start, 9).tolist()} m but the first "
                    f"pose needs {np.round(q0, 9).tolist()} m; set each slider's initial q to it"
                )

    @property
    def n(self) -> int:
        return 3

    @property
    def horizon(self) -> float:
        return self.starts[-1]

    def desired(self, index: int, t: float) -> Desired:
        """q_i^d, its rates and c_i = 1/q_i^d, c_i', c_i'' of one slider at t.

        Parameters
        ----------
        index : int
            The slider, 1 to 3.
        t : float
            Time (s).

        Returns
        -------
        Desired
            One entry each (m, m/s, m/s^2; c_i in 1/m), c_i held at +-1/q_min where guarded.
        """
        if self._sample[0] != t:
            self._sample = (t, self.joints(t))
        q, q1, q2 = (x[index - 1] for x in self._sample[1])
        if self.q_min is not None and abs(q) < self.q_min:
            c, c1, c2 = math.copysign(1.0 / self.q_min, q), 0.0, 0.0
        else:
            c, c1, c2 = 1.0 / q, -q1 / (q * q), (2.0 * q1 * q1 - q * q2) / (q * q * q)
        return Desired(
            x=np.array([q]),
            x_dot=np.array([q1]),
            x_ddot=np.array([q2]),
            c=np.array([c]),
            c_dot=np.array([c1]),
            c_ddot=np.array([c2]),
        )
