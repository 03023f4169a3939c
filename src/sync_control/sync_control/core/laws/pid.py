"""The uncoupled PID baseline of the book's Ch.6-7 comparisons (Tables 6.2, 7.1)."""

from __future__ import annotations

import numpy as np

from ..params import ParameterSpec
from ..signals import tracking_signal
from .base import Effort, SynchronizationLaw, register_law
from .robust import EFFORT, GRAVITY, IntegralState


@register_law
class PIDLaw(SynchronizationLaw):
    """Uncoupled PID with gravity compensation, the book's Ch.6-7 baseline (Tables 6.2, 7.1).

        tau_i = K_p e_i + K_i Int e_i + K_d e_i' + G,   e = x^d - x

    No neighbour data enters; Int e is an explicit Euler sum with the control period.
    """

    name = "pid"
    parameters = (
        ParameterSpec("k_p", 1.0, 0.0, 1e9, f"{EFFORT}/unit", "proportional gain K_p"),
        ParameterSpec("k_i", 0.0, 0.0, 1e12, f"{EFFORT}/(unit*s)", "integral gain K_i"),
        ParameterSpec("k_d", 0.0, 0.0, 1e9, f"{EFFORT}*s/unit", "derivative gain K_d"),
        GRAVITY,
    )

    needs_dt = True

    def initial_state(self) -> IntegralState:
        return IntegralState(integral=np.zeros(self.n_dof))

    def signal(self, state, own, desired):
        return tracking_signal(own, desired)

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        e = own_signal.e
        return Effort(g.k_p * e + g.k_i * state.integral + g.k_d * (desired.x_dot - own.v) + g.g, e)

    def update(self, state: IntegralState, effort: Effort) -> IntegralState:
        """Int e += dt e."""
        return IntegralState(integral=state.integral + self.dt * effort.terms)
