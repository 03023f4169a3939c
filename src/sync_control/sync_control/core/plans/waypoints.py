"""Agents through their own knots with constant coupling (book Ch.4 and Ch.5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fields import Fields, check_fields, number_array
from ..signals import Desired
from ..trajectories import CubicMove, ExponentialApproach, TrapezoidalMove, Waypoints
from .base import LIMIT, MAX_TIME_S, MIN_SEGMENT_S, plan_fields, profile_parts, read_profile, register_plan


def _agent_points(raw, path: str) -> list[np.ndarray]:
    """One agent's knots: each a number (1 DOF) or a list of numbers (one per DOF)."""
    if not isinstance(raw, list) or len(raw) < 2:
        raise ValueError(f"{path}: need a list of >= 2 knots, got {raw!r}")
    points = [np.atleast_1d(number_array(p, f"{path}.{k}")) for k, p in enumerate(raw)]
    if any(p.ndim != 1 or p.shape != points[0].shape for p in points):
        raise ValueError(f"{path}: every knot needs the same number of finite values, got {raw!r}")
    if any(np.any(np.abs(p) > LIMIT) for p in points):
        raise ValueError(f"{path}: a knot beyond +-{LIMIT:g}, got {raw!r}")
    return points


def _knot_times(times, points: list) -> list:
    """plan.times: one list of knot times (s) shared by every agent, or one list per agent."""
    per_agent = (
        times
        if isinstance(times, list) and times and all(isinstance(t, list) for t in times)
        else [times] * len(points)
    )
    if len(per_agent) != len(points) or any(
        not isinstance(t, list) or len(p) != len(t) for p, t in zip(points, per_agent)
    ):
        raise ValueError(f"plan.times: need one time (s) per knot, shared or one list per agent, got {times!r}")
    out = [number_array(t, "plan.times").tolist() for t in per_agent]
    for t in out:
        if t[0] != 0.0 or t[-1] > MAX_TIME_S or any(b - a < MIN_SEGMENT_S for a, b in zip(t, t[1:])):
            raise ValueError(
                f"plan.times: {t} must start at 0 and increase by at least {MIN_SEGMENT_S:g} s "
                f"up to at most {MAX_TIME_S:g} s"
            )
    return out


@register_plan
class WaypointPlan:
    """Each agent moves through its own knots, with constant coupling c_i.

    Knot times are shared or per agent, on the one time base the ring integrals need
    (seeds/book-ch4-5.md §5). Book Ch.4 (CNC, Fig 4.3: trapezoidal velocity between knots), Ch.5
    experiment (Table 5.1: one cubic joint move) and Ch.5 simulation ((5.33): exponential approach
    in Cartesian space, c = [6, 5, 5, 6] from (5.31)). Knots are in the agent's task space.
    """

    kind = "waypoints"
    fields: Fields = {
        "points": f"per agent, its knots (>= 2; each a number or one per task DOF, task units, |x| <= {LIMIT:g})",
        "times": f"knot times (s, from 0, increasing by >= {MIN_SEGMENT_S:g}, up to {MAX_TIME_S:g}): one list "
        "shared by all agents or one per agent (not for profile exponential)",
        "profile": "the motion between knots: a mapping with kind trapezoidal, cubic or exponential",
        "coupling": f"c_i per agent (a number or one per DOF, |c| in [{1 / LIMIT:g}, {LIMIT:g}]), default 1",
    }
    profiles: dict[str, Fields] = {
        "trapezoidal": {
            "kind": "trapezoidal: constant acceleration, cruise, deceleration per segment",
            "accel": f"the acceleration of every segment (task units/s^2, [{1 / LIMIT:g}, {LIMIT:g}])",
        },
        "cubic": {"kind": "cubic: a cubic polynomial per segment, at rest at every knot"},
        "exponential": {
            "kind": "exponential: x^d approaches the second knot with time constant tau; no times",
            "time_constant": f"tau (s, [{1 / LIMIT:g}, {LIMIT:g}])",
        },
    }
    parts = classmethod(lambda cls: profile_parts(cls.profiles))

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> WaypointPlan:
        check_fields(config, plan_fields(cls), "plan", "kind waypoints")
        try:
            return cls(config)
        except (TypeError, ValueError) as err:
            message = str(err)
            raise ValueError(message if message.startswith("plan.") else f"plan: {message}") from None

    def __init__(self, config: dict):
        kind, numbers = read_profile(config, self.profiles)
        raw_points = config.get("points")
        if not isinstance(raw_points, list) or len(raw_points) < 2:
            raise ValueError("plan.points: need one list of knots per agent (>= 2 agents)")
        points = [_agent_points(p, f"plan.points.{i}") for i, p in enumerate(raw_points)]
        if kind == "exponential":
            if any(len(p) != 2 for p in points):
                raise ValueError("plan.points: the exponential profile takes exactly 2 knots (start, goal) per agent")
            if "times" in config:
                raise ValueError("plan.times: the exponential profile has none (it never arrives)")
            self.trajectories = [ExponentialApproach(p[0], p[1], numbers["time_constant"]) for p in points]
        else:
            per_agent = _knot_times(config.get("times"), points)
            if kind == "trapezoidal":

                def move(a, b, duration, accel=numbers["accel"]):
                    return TrapezoidalMove(a, b, duration, accel)
            else:
                move = CubicMove
            self.trajectories = [Waypoints(p, t, move) for p, t in zip(points, per_agent)]
        coupling = config.get("coupling", [1.0] * len(points))
        if not isinstance(coupling, list) or len(coupling) != len(points):
            raise ValueError(f"plan.coupling: need one c_i per agent ({len(points)}), got {coupling!r}")
        self.coupling = []
        for i, (c, p) in enumerate(zip(coupling, points)):
            c = number_array(c, f"plan.coupling.{i}")
            if c.shape not in ((), p[0].shape) or not np.all((1 / LIMIT <= np.abs(c)) & (np.abs(c) <= LIMIT)):
                raise ValueError(
                    f"plan.coupling.{i}: c_i must be one or {p[0].size} numbers with |c| in "
                    f"[{1 / LIMIT:g}, {LIMIT:g}] (it is inverted), got {coupling[i]!r}"
                )
            self.coupling.append(np.broadcast_to(c, p[0].shape).copy())
        self._zeros = [np.zeros_like(p[0]) for p in points]

    @property
    def n(self) -> int:
        return len(self.trajectories)

    @property
    def horizon(self) -> float:
        """The span (s) that holds every motion: until every x^d rests (inf for an exponential approach)."""
        return max(t.duration for t in self.trajectories)

    def desired(self, index: int, t: float) -> Desired:
        x, x_dot, x_ddot = self.trajectories[index - 1].sample(t)
        zero = self._zeros[index - 1]
        return Desired(
            x=np.array(x, dtype=float),
            x_dot=np.array(x_dot, dtype=float),
            x_ddot=np.array(x_ddot, dtype=float),
            c=self.coupling[index - 1].copy(),
            c_dot=zero,
            c_ddot=zero,
        )
