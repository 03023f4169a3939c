"""Agents through their own knots with constant coupling (book Ch.4 and Ch.5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fields import REQUIRED, Field, Fields, check_fields
from ..signals import Desired
from ..trajectories import CubicMove, ExponentialApproach, TrapezoidalMove, Waypoints
from .base import (
    LIMIT,
    MAX_TIME_S,
    MIN_SEGMENT_S,
    limit,
    plan_fields,
    profile_kind,
    profile_parts,
    read_profile,
    register_plan,
)


def _agent_points(knots: list, path: str) -> list[np.ndarray]:
    """One agent's knots (checked numbers): at least two, each 1-D, all of one shape."""
    given = [p.tolist() for p in knots]
    if len(knots) < 2:
        raise ValueError(f"{path}: need a list of >= 2 knots, got {given!r}")
    points = [np.atleast_1d(p) for p in knots]
    if any(p.ndim != 1 or p.shape != points[0].shape for p in points):
        raise ValueError(f"{path}: every knot needs the same number of values, got {given!r}")
    return points


def _knot_times(raw, times: list | None, points: list) -> list:
    """The knot times of `plan.times` as one list (s) per agent, shared or each its own.

    `raw` is the field as given, `times` as checked: each entry an array, a time or one agent's list.
    """
    per_agent = None
    if times and all(np.ndim(t) == 1 for t in times):
        per_agent = [t.tolist() for t in times]
    elif times is not None and all(np.ndim(t) == 0 for t in times):
        per_agent = [[float(t) for t in times]] * len(points)
    if per_agent is None or len(per_agent) != len(points) or any(len(p) != len(t) for p, t in zip(points, per_agent)):
        raise ValueError(f"plan.times: need one time (s) per knot, shared or one list per agent, got {raw!r}")
    for t in per_agent:
        if t[0] != 0.0 or any(b - a < MIN_SEGMENT_S for a, b in zip(t, t[1:])):
            raise ValueError(f"plan.times: {t} must start at 0 and increase by at least {MIN_SEGMENT_S:g} s")
    return per_agent


@register_plan
class WaypointPlan:
    """Each agent moves through its own knots, with constant coupling c_i.

    Knots are in the agent's task space; knot times are shared or per agent, on the one time base
    the ring integrals need. The profiles: trapezoidal velocity between knots, book Ch.4 CNC,
    Fig 4.3; one cubic joint move, the Ch.5 experiment, Table 5.1; an exponential approach in
    Cartesian space, the Ch.5 simulation (5.33) with c = [6, 5, 5, 6] from (5.31).
    """

    kind = "waypoints"
    fields: Fields = {
        "points": Field(
            "per agent (>= 2), its knots",
            "list",
            default=REQUIRED,
            entry=Field(
                "one agent's knots (>= 2)",
                "list",
                entry=Field("a knot: a number or one per task DOF", "numbers", "task units", -LIMIT, LIMIT),
            ),
        ),
        "times": Field(
            f"the knot times, from 0 and increasing by >= {MIN_SEGMENT_S:g} s: one list shared by all agents or "
            "one list per agent (not for profile exponential)",
            "list",
            entry=Field("a knot time, or an agent's list of them", "numbers", "s", 0.0, MAX_TIME_S),
        ),
        "profile": Field(
            "the motion between knots: a mapping with kind trapezoidal, cubic or exponential",
            "mapping",
            default=REQUIRED,
        ),
        "coupling": Field(
            "c_i per agent",
            "list",
            size="n",
            default=1.0,
            entry=Field(
                "c_i: a number or one per DOF (it is inverted)", "numbers", "", 1 / LIMIT, LIMIT, magnitude=True
            ),
        ),
    }
    profiles: dict[str, Fields] = {
        "trapezoidal": {
            "kind": profile_kind("trapezoidal: constant acceleration, cruise, deceleration per segment"),
            "accel": limit("the acceleration of every segment", "task units/s^2"),
        },
        "cubic": {"kind": profile_kind("cubic: a cubic polynomial per segment, at rest at every knot")},
        "exponential": {
            "kind": profile_kind("exponential: x^d approaches the second knot with time constant tau; no times"),
            "time_constant": limit("tau", "s"),
        },
    }
    parts = classmethod(lambda cls: profile_parts(cls.profiles))

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> WaypointPlan:
        """The plan of a `plan` mapping of kind waypoints.

        Parameters
        ----------
        config : dict
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            The agents' initial positions; not used: the first knots are the start.

        Returns
        -------
        WaypointPlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        try:
            return cls(config)
        except (TypeError, ValueError) as err:
            message = str(err)
            raise ValueError(message if message.startswith("plan.") else f"plan: {message}") from None

    def __init__(self, config: dict):
        check_fields(config, plan_fields(self), "plan", "kind waypoints")
        # The profile first, which says what the knots are; the coupling last: its size is the
        # number of agents, that of the points.
        kind, numbers = read_profile(self.fields["profile"].read(config, "profile", "plan"), self.profiles)
        values = {name: self.fields[name].read(config, name, "plan") for name in ("points", "times")}
        if len(values["points"]) < 2:
            raise ValueError("plan.points: need one list of knots per agent (>= 2 agents)")
        points = [_agent_points(p, f"plan.points.{i}") for i, p in enumerate(values["points"])]
        if kind == "exponential":
            if any(len(p) != 2 for p in points):
                raise ValueError("plan.points: the exponential profile takes exactly 2 knots (start, goal) per agent")
            if "times" in config:
                raise ValueError("plan.times: the exponential profile has none (it never arrives)")
            self.trajectories = [ExponentialApproach(p[0], p[1], numbers["time_constant"]) for p in points]
        else:
            per_agent = _knot_times(config.get("times"), values["times"], points)
            if kind == "trapezoidal":

                def move(a, b, duration, accel=numbers["accel"]):
                    return TrapezoidalMove(a, b, duration, accel)
            else:
                move = CubicMove
            self.trajectories = [Waypoints(p, t, move) for p, t in zip(points, per_agent)]
        coupling = self.fields["coupling"].read(config, "coupling", "plan", {"n": len(points)})
        if not isinstance(coupling, list):  # the default: one number for every agent
            coupling = [np.array(coupling)] * len(points)
        self.coupling = []
        for i, (c, p) in enumerate(zip(coupling, points)):
            if c.shape not in ((), p[0].shape):
                raise ValueError(f"plan.coupling.{i}: c_i must be one or {p[0].size} numbers, got {c.tolist()!r}")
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
        """x_i^d, its rates and the constant c_i of one agent at t.

        Parameters
        ----------
        index : int
            The agent, 1-based.
        t : float
            Time (s).

        Returns
        -------
        Desired
            One entry per task DOF (task units); c_i' = c_i'' = 0.
        """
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
