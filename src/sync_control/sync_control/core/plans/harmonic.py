"""Harmonic joint goals (the master-slave paper)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fields import Fields, check_fields, is_number, number_array
from ..master_slave.goals import HarmonicGoal
from ..signals import Desired
from .base import LIMIT, plan_fields, register_plan


@register_plan
class HarmonicPlan:
    """Harmonic joint goals, x_i^d(t) = o_i + A_i sin(omega t) + B_i cos(omega t), c_i = 1 (the
    master-slave paper's goals, `master_slave.goals.HarmonicGoal`; its horizon is unbounded).
    """

    kind = "harmonic"
    fields: Fields = {
        "omega": f"the goals' frequency (rad/s, [{1 / LIMIT:g}, {LIMIT:g}])",
        "A": f"per agent, the sin coefficients (a number or one per DOF, state units, |A| <= {LIMIT:g})",
        "B": "per agent, the cos coefficients (as A); default 0",
        "offset": "per agent, the offsets (as A); default 0",
    }

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> HarmonicPlan:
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
        goals = [
            HarmonicGoal(
                omega=float(omega),
                A=np.broadcast_to(parts["A"][i], shape[i]).astype(float),
                B=np.broadcast_to(parts["B"][i], shape[i]).astype(float),
                offset=np.broadcast_to(parts["offset"][i], shape[i]).astype(float),
                rate=np.zeros(shape[i]),
            )
            for i in range(n)
        ]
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
        return Desired(
            x=np.atleast_1d(g),
            x_dot=np.atleast_1d(g_dot),
            x_ddot=np.atleast_1d(g_ddot),
            c=np.atleast_1d(one),
            c_dot=np.atleast_1d(zero),
            c_ddot=np.atleast_1d(zero.copy()),
        )
