"""Task plans: the desired motion x_i^d(t) and coupling c_i(t) of every agent (book Ch.2-5).

The planner node owns the task geometry and publishes one `Desired` per agent per step; agents stay
generic. A plan maps (agent index, t) to a `Desired`. `PLANS` maps a scenario's `plan.kind` to its
class, each built from the plan section and the agents' start positions; each declares the fields
it reads (`fields`, added to `PLAN_FIELDS`) and any nested mapping's (`parts`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .contour import ContourPlan
from .coupling import line_coupling
from .formation import FormationPlan
from .master_slave.goals import HarmonicGoal
from .params import Fields, check_fields, is_number, number_array, one_of
from .platform import PlatformPlan
from .registry import registrar
from .signals import Desired
from .trajectories import CubicMove, ExponentialApproach, RestToRest, Setpoint, TrapezoidalMove, Waypoints

PLANS: dict[str, type] = {}

LIMIT = 1e9
"""The largest magnitude of a plan's numbers, and 1 / LIMIT the smallest of those that may not be 0:
beyond, the trajectories' squares and inverses overflow a double."""
MIN_SEGMENT_S = 1e-6
MAX_TIME_S = 1e6

PLAN_FIELDS: Fields = {
    "kind": "which plan (a registered kind, below; each adds its own fields)",
    "repeat": "false (default), or a period P (s, (0, 3600]): the motion forward over P/2, then backwards",
}
"""The fields every plan has; `build_plan` reads them."""


# Class decorator: make a plan buildable by its `kind` (scenario `plan.kind`).
register_plan = registrar(PLANS, "kind")
register_plan(FormationPlan)
register_plan(ContourPlan)
register_plan(PlatformPlan)


def build_plan(config: dict, start: Sequence[float]):
    """The plan of a scenario's `plan` section (with its `repeat`); `start` are the agents' initial
    positions. Raises ValueError naming the offending field."""
    if not isinstance(config, Mapping):
        raise ValueError(f"plan: need a mapping with kind ({', '.join(PLANS)}), got {config!r}")
    plan = one_of(PLANS, config.get("kind"), "plan.kind")
    return repeat_plan(plan.from_config(config, start), config)


def plan_fields(plan) -> Fields:
    """Every field of a plan of class `plan`: the common ones and its own."""
    return {**PLAN_FIELDS, **plan.fields}


def _profile_parts(profiles: dict[str, Fields]) -> dict[str, Fields]:
    """A plan's `parts` (the format's sections of its nested mappings): each profile kind's fields."""
    return {f"profile with kind {kind}": fields for kind, fields in profiles.items()}


def _profile(config: Mapping, profiles: dict[str, Fields]) -> tuple[str, dict[str, float]]:
    """The kind of `plan.profile` and its other fields, each a number in [1 / LIMIT, LIMIT]."""
    profile = config.get("profile")
    if not isinstance(profile, Mapping):
        raise ValueError(f"plan.profile: need a mapping with kind ({', '.join(profiles)}) and its fields, "
                         f"got {profile!r}")
    kind = profile.get("kind")
    fields = one_of(profiles, kind, "plan.profile.kind")
    check_fields(profile, fields, "plan.profile", f"profile {kind}")
    values = {}
    for name in fields:
        if name == "kind":
            continue
        value = profile.get(name)
        if not is_number(value) or not 1 / LIMIT <= value <= LIMIT:
            raise ValueError(f"plan.profile.{name}: {'missing' if value is None else repr(value)}; "
                             f"profile {kind} needs a number in [{1 / LIMIT:g}, {LIMIT:g}]")
        values[name] = float(value)
    return kind, values


@register_plan
class LinePlan:
    """n axes moving together along a straight line in n-D (book Ch.3, (3.1) and (3.9)).

    Axis i moves x_i^d(t) = x_i(0) + (D_i / D_ref) s(t), where s(t) is a scalar profile from 0 to
    D_ref = max |D_i| (a step for the setpoint experiment, a jerk-limited rest-to-rest move for the
    tracking one, its limits applying to the axis that moves farthest); c_i = D_ref / D_i (3.37).
    """

    kind = "line"
    fields: Fields = {
        "displacement": f"one displacement D_i per agent (state units, |D_i| in [{1 / LIMIT:g}, {LIMIT:g}]; "
                        "c_i = max|D| / D_i)",
        "profile": "the path profile s(t) from 0 to max|D|: a mapping with kind setpoint or rest_to_rest",
    }
    profiles: dict[str, Fields] = {
        "setpoint": {"kind": "setpoint: x^d steps to the target at t = 0 (the book's Exp 1)"},
        "rest_to_rest": {"kind": "rest_to_rest: the jerk-limited S-curve (the book's Exp 2)",
                         "v_max": f"velocity limit (state units/s, [{1 / LIMIT:g}, {LIMIT:g}])",
                         "a_max": f"acceleration limit (state units/s^2, [{1 / LIMIT:g}, {LIMIT:g}])",
                         "j_max": f"jerk limit (state units/s^3, [{1 / LIMIT:g}, {LIMIT:g}])"},
    }

    parts = classmethod(lambda cls: _profile_parts(cls.profiles))

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> "LinePlan":
        check_fields(config, plan_fields(cls), "plan", "kind line")
        if "displacement" not in config:
            raise ValueError("plan.displacement: missing (one displacement per agent, state units)")
        displacement = number_array(config["displacement"], "plan.displacement")
        if displacement.shape != (len(start),):
            raise ValueError(f"plan.displacement: need a list of {len(start)} numbers (one per agent), "
                             f"got {config['displacement']!r}")
        if not np.all((1 / LIMIT <= np.abs(displacement)) & (np.abs(displacement) <= LIMIT)):
            raise ValueError(f"plan.displacement: {displacement.tolist()}: each |D_i| must be in "
                             f"[{1 / LIMIT:g}, {LIMIT:g}]; an axis that does not move has no c_i "
                             "(the line must not be perpendicular to an axis)")
        kind, limits = _profile(config, cls.profiles)
        try:
            return cls(start, displacement, kind, limits)
        except ValueError as err:
            raise ValueError(f"plan: {err}") from None

    def __init__(self, start: Sequence[float], displacement: Sequence[float], profile: str,
                 limits: Mapping[str, float]):
        """`profile` is a key of `profiles`, `limits` its numbers (v_max, a_max, j_max)."""
        self.start = np.asarray(start, dtype=float)
        self.displacement = np.asarray(displacement, dtype=float)
        if self.start.shape != self.displacement.shape:
            raise ValueError("plan: one start position and one displacement per axis are needed")
        self.coupling = line_coupling(self.displacement)
        reference = float(np.max(np.abs(self.displacement)))
        self.scale = self.displacement / reference
        if profile == "setpoint":
            self.profile = Setpoint(0.0, reference)
        else:
            self.profile = RestToRest(0.0, reference, limits["v_max"], limits["a_max"], limits["j_max"])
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
    per_agent = times if isinstance(times, list) and times and all(isinstance(t, list) for t in times) \
        else [times] * len(points)
    if len(per_agent) != len(points) or any(not isinstance(t, list) or len(p) != len(t)
                                            for p, t in zip(points, per_agent)):
        raise ValueError(f"plan.times: need one time (s) per knot, shared or one list per agent, got {times!r}")
    out = [number_array(t, "plan.times").tolist() for t in per_agent]
    for t in out:
        if t[0] != 0.0 or t[-1] > MAX_TIME_S or any(b - a < MIN_SEGMENT_S for a, b in zip(t, t[1:])):
            raise ValueError(f"plan.times: {t} must start at 0 and increase by at least {MIN_SEGMENT_S:g} s "
                             f"up to at most {MAX_TIME_S:g} s")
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
        "trapezoidal": {"kind": "trapezoidal: constant acceleration, cruise, deceleration per segment",
                        "accel": f"the acceleration of every segment (task units/s^2, [{1 / LIMIT:g}, {LIMIT:g}])"},
        "cubic": {"kind": "cubic: a cubic polynomial per segment, at rest at every knot"},
        "exponential": {"kind": "exponential: x^d approaches the second knot with time constant tau; no times",
                        "time_constant": f"tau (s, [{1 / LIMIT:g}, {LIMIT:g}])"},
    }
    parts = classmethod(lambda cls: _profile_parts(cls.profiles))

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> "WaypointPlan":
        check_fields(config, plan_fields(cls), "plan", "kind waypoints")
        try:
            return cls(config)
        except (TypeError, ValueError) as err:
            message = str(err)
            raise ValueError(message if message.startswith("plan.") else f"plan: {message}") from None

    def __init__(self, config: dict):
        kind, numbers = _profile(config, self.profiles)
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
                raise ValueError(f"plan.coupling.{i}: c_i must be one or {p[0].size} numbers with |c| in "
                                 f"[{1 / LIMIT:g}, {LIMIT:g}] (it is inverted), got {coupling[i]!r}")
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
        return Desired(x=np.array(x, dtype=float), x_dot=np.array(x_dot, dtype=float),
                       x_ddot=np.array(x_ddot, dtype=float), c=self.coupling[index - 1].copy(),
                       c_dot=zero, c_ddot=zero)


@register_plan
class HarmonicPlan:
    """Harmonic joint goals, x_i^d(t) = o_i + A_i sin(omega t) + B_i cos(omega t), c_i = 1 (the
    master-slave paper's goals, `master_slave.goals.HarmonicGoal`; its horizon is unbounded)."""

    kind = "harmonic"
    fields: Fields = {
        "omega": f"the goals' frequency (rad/s, [{1 / LIMIT:g}, {LIMIT:g}])",
        "A": f"per agent, the sin coefficients (a number or one per DOF, state units, |A| <= {LIMIT:g})",
        "B": "per agent, the cos coefficients (as A); default 0",
        "offset": "per agent, the offsets (as A); default 0",
    }

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> "HarmonicPlan":
        check_fields(config, plan_fields(cls), "plan", "kind harmonic")
        omega = config.get("omega")
        if not is_number(omega) or not 1 / LIMIT <= omega <= LIMIT:
            raise ValueError(f"plan.omega: need a number in [{1 / LIMIT:g}, {LIMIT:g}] rad/s, got {omega!r}")
        if "A" not in config:
            raise ValueError("plan.A: missing (per agent, the sin coefficients)")
        n = len(config["A"]) if isinstance(config["A"], list) else 0
        if n < 2:
            raise ValueError(f"plan.A: need one entry per agent (>= 2), got {config['A']!r}")
        parts = {}
        for key in ("A", "B", "offset"):
            raw = config.get(key, [0.0] * n)
            if not isinstance(raw, list) or len(raw) != n:
                raise ValueError(f"plan.{key}: need one entry per agent ({n}), got {raw!r}")
            parts[key] = [number_array(v, f"plan.{key}.{i}") for i, v in enumerate(raw)]
            for i, v in enumerate(parts[key]):
                if v.ndim > 1 or np.any(np.abs(v) > LIMIT):
                    raise ValueError(f"plan.{key}.{i}: need a number or one per DOF with |x| <= {LIMIT:g}")
        shape = [np.broadcast_shapes(*(np.shape(parts[k][i]) for k in parts)) for i in range(n)]
        goals = [HarmonicGoal(omega=float(omega), A=np.broadcast_to(parts["A"][i], shape[i]).astype(float),
                              B=np.broadcast_to(parts["B"][i], shape[i]).astype(float),
                              offset=np.broadcast_to(parts["offset"][i], shape[i]).astype(float),
                              rate=np.zeros(shape[i])) for i in range(n)]
        return cls(goals)

    def __init__(self, goals: list[HarmonicGoal]):
        self.goals = goals

    @property
    def n(self) -> int:
        return len(self.goals)

    @property
    def horizon(self) -> float:
        return float("inf")

    def desired(self, index: int, t: float) -> Desired:
        g, g_dot, g_ddot = self.goals[index - 1].at(t)
        one = np.ones_like(g)
        zero = np.zeros_like(g)
        return Desired(x=np.atleast_1d(g), x_dot=np.atleast_1d(g_dot), x_ddot=np.atleast_1d(g_ddot),
                       c=np.atleast_1d(one), c_dot=np.atleast_1d(zero), c_ddot=np.atleast_1d(zero.copy()))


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
