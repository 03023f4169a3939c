"""A plan played back and forth (`plan.repeat`): forward over half a period, then backwards."""

from __future__ import annotations

import numpy as np

from ..fields import Field
from ..signals import Desired

REPEAT = Field(
    "false: the motion once; a period P: the motion forward over P/2, then backwards, repeated",
    "number",
    "s",
    0.0,
    3600.0,
    open_low=True,
    default=False,
)
"""The field `plan.repeat` of every plan."""


def repeat_plan(plan, config: dict):
    """The plan, or its back-and-forth repetition when the `plan.repeat` field gives a period P.

    Parameters
    ----------
    plan : object
        A plan (`base` module docstring).
    config : dict
        The `plan` mapping; its `repeat` is False, absent or P (s).

    Returns
    -------
    object
        `plan` itself, or a `BackAndForth` of it.

    Raises
    ------
    ValueError
        Naming `plan.repeat` if P is not a number in its range or the motion is not at rest at
        P/2, where the reversal would jump in velocity.
    """
    period = config.get("repeat")
    if period is None or period is False:
        return plan
    return BackAndForth(plan, REPEAT.check(period, "plan.repeat"))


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
                raise ValueError(
                    f"plan.repeat: agent {i} still moves at P/2 = {half} s "
                    f"(x_d' = {d.x_dot.tolist()}); give P at least twice the move's duration"
                )

    @property
    def n(self) -> int:
        return self.plan.n

    @property
    def horizon(self) -> float:
        """One period holds every motion there is."""
        return self.period

    def desired(self, index: int, t: float) -> Desired:
        """The plan's desired motion of one agent at the phase tau = t mod P, reversed after P/2.

        Parameters
        ----------
        index : int
            The agent, 1-based.
        t : float
            Time (s).

        Returns
        -------
        Desired
            As the plan's, with x^d' and c' negated on the way back.
        """
        tau = t % self.period
        if tau <= 0.5 * self.period:
            return self.plan.desired(index, tau)
        d = self.plan.desired(index, self.period - tau)
        return Desired(x=d.x, x_dot=-d.x_dot, x_ddot=d.x_ddot, c=d.c, c_dot=-d.c_dot, c_ddot=d.c_ddot)
