"""Harmonic joint goals (the master-slave paper)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fields import REQUIRED, Field, Fields, check_fields
from ..master_slave.goals import HarmonicGoal
from ..signals import Desired
from .base import LIMIT, plan_fields, register_plan

COEFFICIENTS = Field("an agent's coefficients: a number or one per DOF", "numbers", "state units", -LIMIT, LIMIT)
"""What each agent's entry of A, B and offset is."""


@register_plan
class HarmonicPlan:
    """Harmonic joint goals x_i^d(t) = o_i + A_i sin(omega t) + B_i cos(omega t), with c_i = 1.

    The master-slave paper's goals, `master_slave.goals.HarmonicGoal`; the horizon is unbounded.
    """

    kind = "harmonic"
    fields: Fields = {
        "omega": Field("the goals' frequency", "number", "rad/s", 1 / LIMIT, LIMIT, default=REQUIRED),
        "A": Field("per agent (>= 2), the sin coefficients", "list", default=REQUIRED, entry=COEFFICIENTS),
        "B": Field("per agent, the cos coefficients", "list", size="n", default=0.0, entry=COEFFICIENTS),
        "offset": Field("per agent, the offsets", "list", size="n", default=0.0, entry=COEFFICIENTS),
    }

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> HarmonicPlan:
        """The plan of a `plan` mapping of kind harmonic.

        Parameters
        ----------
        config : dict
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            The agents' initial positions; not used.

        Returns
        -------
        HarmonicPlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        check_fields(config, plan_fields(cls), "plan", "kind harmonic")
        omega = cls.fields["omega"].read(config, "omega", "plan")
        a = cls.fields["A"].read(config, "A", "plan")
        if len(a) < 2:
            raise ValueError(f"plan.A: need one entry per agent (>= 2), got {config['A']!r}")
        n = len(a)
        # B and offset after A: their size is the number of agents, that of A.
        parts = {"A": a}
        for key in ("B", "offset"):
            value = cls.fields[key].read(config, key, "plan", {"n": n})
            parts[key] = value if isinstance(value, list) else [np.array(value)] * n  # the default, for every agent
        for key, values in parts.items():
            for i, v in enumerate(values):
                if v.ndim > 1:
                    raise ValueError(f"plan.{key}.{i}: need a number or one per DOF, got {v.tolist()!r}")
        shape = [np.broadcast_shapes(*(np.shape(parts[k][i]) for k in parts)) for i in range(n)]
        goals = [
            HarmonicGoal(
                omega=omega,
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
        """The goal x_i^d, its rates and c_i = 1 of one agent at t.

        Parameters
        ----------
        index : int
            The agent, 1-based.
        t : float
            Time (s).

        Returns
        -------
        Desired
            One entry per DOF (state units); c' = c'' = 0.
        """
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
