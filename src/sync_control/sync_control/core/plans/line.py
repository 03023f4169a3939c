"""Axes moving together along a straight line (book Ch.3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..coupling import line_coupling
from ..fields import REQUIRED, Field, Fields
from ..signals import Desired
from ..trajectories import RestToRest, Setpoint
from .base import LIMIT, limit, profile_kind, profile_parts, read_plan, read_profile, register_plan


@register_plan
class LinePlan:
    """n axes moving together along a straight line in n-D (book Ch.3, (3.1) and (3.9)).

    Axis i moves x_i^d(t) = x_i(0) + (D_i / D_ref) s(t), where s(t) is a scalar profile from 0 to
    D_ref = max |D_i| (a step for the setpoint experiment, a jerk-limited rest-to-rest move for the
    tracking one, its limits applying to the axis that moves farthest); c_i = D_ref / D_i (3.37).
    """

    kind = "line"
    fields: Fields = {
        "displacement": Field(
            "one displacement D_i per agent, none 0: c_i = max|D| / D_i",
            "numbers",
            "state units",
            1 / LIMIT,
            LIMIT,
            magnitude=True,
            size="n",
            default=REQUIRED,
        ),
        "profile": Field(
            "the path profile s(t) from 0 to max|D|: a mapping with kind setpoint or rest_to_rest",
            "mapping",
            default=REQUIRED,
        ),
    }
    profiles: dict[str, Fields] = {
        "setpoint": {"kind": profile_kind("setpoint: x^d steps to the target at t = 0 (the book's Exp 1)")},
        "rest_to_rest": {
            "kind": profile_kind("rest_to_rest: the jerk-limited S-curve (the book's Exp 2)"),
            "v_max": limit("velocity limit", "state units/s"),
            "a_max": limit("acceleration limit", "state units/s^2"),
            "j_max": limit("jerk limit", "state units/s^3"),
        },
    }

    parts = classmethod(lambda cls: profile_parts(cls.profiles))

    @classmethod
    def from_config(cls, config: dict, start: Sequence[float]) -> LinePlan:
        """The plan of a `plan` mapping of kind line.

        Parameters
        ----------
        config : dict
            The `plan` mapping: `fields` and the nested mappings of `parts`.
        start : sequence of float
            The axes' initial positions x_i(0), one per axis (state units).

        Returns
        -------
        LinePlan
            The plan.

        Raises
        ------
        ValueError
            Naming the bad field.
        """
        values = read_plan(config, cls.fields, "kind line", {"n": len(start)})
        kind, limits = read_profile(values["profile"], cls.profiles)
        try:
            return cls(start, values["displacement"], kind, limits)
        except ValueError as err:
            raise ValueError(f"plan: {err}") from None

    def __init__(
        self, start: Sequence[float], displacement: Sequence[float], profile: str, limits: Mapping[str, float]
    ):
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
        """x_i^d, x_i^d', x_i^d'' and the constant c_i of one axis at t.

        Parameters
        ----------
        index : int
            The axis, 1-based.
        t : float
            Time (s).

        Returns
        -------
        Desired
            One entry each (state units); c_i' = c_i'' = 0.
        """
        s, s_dot, s_ddot = self.profile.sample(t)
        k = self.scale[index - 1]
        return Desired(
            x=np.array([self.start[index - 1] + k * s]),
            x_dot=np.array([k * s_dot]),
            x_ddot=np.array([k * s_ddot]),
            c=self.coupling[index - 1 : index].copy(),
            c_dot=self._zero,
            c_ddot=self._zero,
        )
