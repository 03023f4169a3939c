"""Task plans: the desired motion x_i^d(t) and coupling c_i(t) of every agent (book Ch.2-3).

The planner node owns the task geometry and publishes one `Desired` per agent per step; agents stay
generic. A plan maps (agent index, t) to a `Desired`.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .coupling import line_coupling
from .signals import Desired
from .trajectories import RestToRest, Setpoint


def build_plan(config: dict, start: Sequence[float]) -> "LinePlan":
    """The plan of a scenario's `plan` section; `start` are the agents' initial positions.

    Raises ValueError naming the offending field.
    """
    kind = config.get("kind")
    if kind != "line":
        raise ValueError(f"plan.kind: {kind!r} is not one of 'line'")
    if "displacement" not in config:
        raise ValueError("plan.displacement: missing (one displacement per agent, state units)")
    displacement = config["displacement"]
    if not isinstance(displacement, list) or len(displacement) != len(start):
        raise ValueError(f"plan.displacement: need a list of {len(start)} numbers (one per agent), got {displacement!r}")
    profile = config.get("profile")
    if not isinstance(profile, dict):
        raise ValueError("plan.profile: missing; e.g. {kind: setpoint} or {kind: rest_to_rest, v_max, a_max, j_max}")
    try:
        return LinePlan(start, displacement, profile)
    except (KeyError, TypeError) as err:
        raise ValueError(f"plan.profile: {err} (rest_to_rest needs v_max, a_max, j_max)") from None
    except ValueError as err:
        raise ValueError(f"plan: {err}") from None


class LinePlan:
    """n axes moving together along a straight line in n-D (book Ch.3, (3.1) and (3.9)).

    Axis i moves x_i^d(t) = x_i(0) + (D_i / D_ref) s(t), where s(t) is a scalar profile from 0 to
    D_ref = max |D_i| (a step for the setpoint experiment, a jerk-limited rest-to-rest move for the
    tracking one, its limits applying to the axis that moves farthest); c_i = D_ref / D_i (3.37).
    """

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

    def desired(self, index: int, t: float) -> Desired:
        """x_i^d, x_i^d', x_i^d'' and the constant c_i of agent `index` (1-based) at time t (s)."""
        s, s_dot, s_ddot = self.profile.sample(t)
        k = self.scale[index - 1]
        return Desired(x=np.array([self.start[index - 1] + k * s]), x_dot=np.array([k * s_dot]),
                       x_ddot=np.array([k * s_ddot]), c=self.coupling[index - 1:index].copy(),
                       c_dot=self._zero, c_ddot=self._zero)
