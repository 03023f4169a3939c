"""Task plans: the desired motion x_i^d(t) and coupling c_i(t) of every agent (book Ch.2-5).

The planner node owns the task geometry and publishes one `Desired` per agent per step; agents stay
generic. A plan maps (agent index, t) to a `Desired`. `PLANS` maps a scenario's `plan.kind` to its
class, each built from the plan section and the agents' start positions.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .coupling import line_coupling
from .formation import FormationPlan
from .registry import registrar
from .signals import Desired
from .trajectories import CubicMove, ExponentialApproach, RestToRest, Setpoint, TrapezoidalMove, Waypoints

PLANS: dict[str, type] = {}


# Class decorator: make a plan buildable by its `kind` (scenario `plan.kind`).
register_plan = registrar(PLANS, "kind")
register_plan(FormationPlan)


def build_plan(config: dict, start: Sequence[float]):
    """The plan of a scenario's `plan` section (with its `repeat`); `start` are the agents' initial
    positions. Raises ValueError naming the offending field."""
    if not isinstance(config, dict):
        raise ValueError("plan: need a mapping with kind")
    plan = PLANS.get(config.get("kind"))
    if plan is None:
        raise ValueError(f"plan.kind: {config.get('kind')!r} is not one of {', '.join(map(repr, PLANS))}")
    return repeat_plan(plan.from_config(config, start), config)


@register_plan
class LinePlan:
    """n axes moving together along a straight line in n-D (book Ch.3, (3.1) and (3.9)).

    Axis i moves x_i^d(t) = x_i(0) + (D_i / D_ref) s(t), where s(t) is a scalar profile from 0 to
    D_ref = max |D_i| (a step for the setpoint experiment, a jerk-limited rest-to-rest move for the
    tracking one, its limits applying to the axis that moves farthest); c_i = D_ref / D_i (3.37).
    """

    kind = "line"

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> "LinePlan":
        if "displacement" not in config:
            raise ValueError("plan.displacement: missing (one displacement per agent, state units)")
        displacement = config["displacement"]
        if not isinstance(displacement, list) or len(displacement) != len(start):
            raise ValueError(f"plan.displacement: need a list of {len(start)} numbers (one per agent), "
                             f"got {displacement!r}")
        profile = config.get("profile")
        if not isinstance(profile, dict):
            raise ValueError("plan.profile: missing; e.g. {kind: setpoint} or {kind: rest_to_rest, v_max, a_max, j_max}")
        try:
            return cls(start, displacement, profile)
        except (KeyError, TypeError) as err:
            raise ValueError(f"plan.profile: {err} (rest_to_rest needs v_max, a_max, j_max)") from None
        except ValueError as err:
            raise ValueError(f"plan: {err}") from None

    def __init__(self, start: Sequence[float], displacement: Sequence[float], profile: dict):
        self.start = np.asarray(start, dtype=float)
        self.displacement = np.asarray(displacement, dtype=float)
        if self.start.shape != self.displacement.shape:
            raise ValueError("plan: one start position and one displacement per axis are needed")
        self.coupling = line_coupling(self.displacement)
        reference = float(np.max(np.abs(self.displacement)))
        self.scale = self.displacement / reference
        kind = profile.get("kind")
        if kind == "setpoint":
            self.profile = Setpoint(0.0, reference)
        elif kind == "rest_to_rest":
            self.profile = RestToRest(0.0, reference, float(profile["v_max"]), float(profile["a_max"]),
                                      float(profile["j_max"]))
        else:
            raise ValueError(f"plan.profile.kind: {kind!r} is not one of 'setpoint', 'rest_to_rest'")
        self._zero = np.zeros(1)

    @property
    def n(self) -> int:
        return self.displacement.size

    @property
    def horizon(self) -> float:
        """The span (s) that holds every motion of the plan: until x^d rests for good."""
        return self.profile.duration

    def desired(self, index: int, t: float) -> Desired:
        """x_i^d, x_i^d', x_i^d'' and the constant c_i of agent `index` (1-based) at time t (s)."""
        s, s_dot, s_ddot = self.profile.sample(t)
        k = self.scale[index - 1]
        return Desired(x=np.array([self.start[index - 1] + k * s]), x_dot=np.array([k * s_dot]),
                       x_ddot=np.array([k * s_ddot]), c=self.coupling[index - 1:index].copy(),
                       c_dot=self._zero, c_ddot=self._zero)


_PROFILES = {
    "trapezoidal": ("accel",),
    "cubic": (),
    "exponential": ("time_constant",),
}


def _agent_points(raw, path: str) -> list[np.ndarray]:
    """One agent's knots: each a number (1 DOF) or a list of numbers (one per DOF)."""
    if not isinstance(raw, list) or len(raw) < 2:
        raise ValueError(f"{path}: need a list of >= 2 knots, got {raw!r}")
    points = [np.atleast_1d(np.asarray(p, dtype=float)) for p in raw]
    if any(p.ndim != 1 or p.shape != points[0].shape or not np.all(np.isfinite(p)) for p in points):
        raise ValueError(f"{path}: every knot needs the same number of finite values, got {raw!r}")
    return points


@register_plan
class WaypointPlan:
    """Each agent moves through its own knots, with constant coupling c_i.

    Knot times are shared or per agent, on the one time base the ring integrals need
    (seeds/book-ch4-5.md §5). Book Ch.4 (CNC, Fig 4.3: trapezoidal velocity between knots), Ch.5
    experiment (Table 5.1: one cubic joint move) and Ch.5 simulation ((5.33): exponential approach
    in Cartesian space, c = [6, 5, 5, 6] from (5.31)). Knots are in the agent's task space.
    """

    kind = "waypoints"

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> "WaypointPlan":
        try:
            return cls(config)
        except (TypeError, ValueError) as err:
            message = str(err)
            raise ValueError(message if message.startswith("plan.") else f"plan: {message}") from None

    def __init__(self, config: dict):
        profile = config.get("profile")
        kind = profile.get("kind") if isinstance(profile, dict) else None
        if kind not in _PROFILES:
            raise ValueError(f"plan.profile.kind: {kind!r} is not one of {', '.join(_PROFILES)}")
        missing = [k for k in _PROFILES[kind] if k not in profile]
        if missing:
            raise ValueError(f"plan.profile.{missing[0]}: missing (a number > 0)")
        raw_points = config.get("points")
        if not isinstance(raw_points, list) or len(raw_points) < 2:
            raise ValueError("plan.points: need one list of knots per agent (>= 2 agents)")
        points = [_agent_points(p, f"plan.points.{i}") for i, p in enumerate(raw_points)]
        if kind == "exponential":
            if any(len(p) != 2 for p in points):
                raise ValueError("plan.points: the exponential profile takes exactly 2 knots (start, goal) per agent")
            tau = profile["time_constant"]
            self.trajectories = [ExponentialApproach(p[0], p[1], tau) for p in points]
        else:
            times = config.get("times")
            per_agent = times if isinstance(times, list) and times and all(isinstance(t, list) for t in times) \
                else [times] * len(points)
            if len(per_agent) != len(points) or any(not isinstance(t, list) or len(p) != len(t)
                                                    for p, t in zip(points, per_agent)):
                raise ValueError(f"plan.times: need one time (s) per knot, shared or one list per agent, got {times!r}")
            if kind == "trapezoidal":
                def move(a, b, duration, accel=profile["accel"]):
                    return TrapezoidalMove(a, b, duration, accel)
            else:
                move = CubicMove
            self.trajectories = [Waypoints(p, t, move) for p, t in zip(points, per_agent)]
        coupling = config.get("coupling", [1.0] * len(points))
        if not isinstance(coupling, list) or len(coupling) != len(points):
            raise ValueError(f"plan.coupling: need one c_i per agent ({len(points)}), got {coupling!r}")
        self.coupling = []
        for i, (c, p) in enumerate(zip(coupling, points)):
            c = np.broadcast_to(np.asarray(c, dtype=float), p[0].shape).copy()
            if not np.all(np.isfinite(c)) or np.any(c == 0.0):
                raise ValueError(f"plan.coupling.{i}: c_i must be finite and non-zero (it is inverted), got {coupling[i]!r}")
            self.coupling.append(c)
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
        return Desired(x=np.array(x, dtype=float), x_dot=np.array(x_dot, dtype=float),
                       x_ddot=np.array(x_ddot, dtype=float), c=self.coupling[index - 1].copy(),
                       c_dot=zero, c_ddot=zero)


def repeat_plan(plan, config: dict):
    """The plan, or its back-and-forth repetition when the `plan.repeat` field gives a period P (s).

    Raises ValueError naming `plan.repeat` if P is not a number in (0, 3600] or the motion is not at
    rest at P/2 (the reversal would then jump in velocity).
    """
    period = config.get("repeat", False)
    if period is False or period is None:
        return plan
    if isinstance(period, bool) or not isinstance(period, (int, float)) or not 0.0 < period <= 3600.0:
        raise ValueError(f"plan.repeat: {period!r} is not a period in (0, 3600] s (or false)")
    return BackAndForth(plan, float(period))


class BackAndForth:
    """A plan played forward over [0, P/2] and backwards in time over [P/2, P], repeated with period P.

    With phase tau = t mod P and h = P/2, the desired motion is x^d(tau) for tau < h and x^d(P - tau)
    after, so x^d' changes sign and x^d'' keeps it (likewise c, c', c''). A move that is at rest at
    h (h at least its duration: the rest between moves is h minus the duration) thus continues in
    x^d, x^d' and x^d'' at every reversal and every restart, for as long as the run lasts.
    """

    def __init__(self, plan, period: float):
        self.plan = plan
        self.period = period
        half = 0.5 * period
        for i in range(1, plan.n + 1):
            d = plan.desired(i, half)
            if np.any(d.x_dot != 0.0) or np.any(d.x_ddot != 0.0):
                raise ValueError(f"plan.repeat: agent {i} still moves at P/2 = {half} s "
                                 f"(x_d' = {d.x_dot.tolist()}); give P at least twice the move's duration")

    @property
    def n(self) -> int:
        return self.plan.n

    @property
    def horizon(self) -> float:
        """One period holds every motion there is."""
        return self.period

    def desired(self, index: int, t: float) -> Desired:
        tau = t % self.period
        if tau <= 0.5 * self.period:
            return self.plan.desired(index, tau)
        d = self.plan.desired(index, self.period - tau)
        return Desired(x=d.x, x_dot=-d.x_dot, x_ddot=d.x_ddot, c=d.c, c_dot=-d.c_dot, c_ddot=d.c_ddot)
