"""The improved OPCL (open-plus-closed-loop) controller with an amplifier and a limiter (paper §2.2).

Jackson and Grosu's OPCL entrains x' = F(x) + u to a goal g(t) with an open-loop part that makes
the goal a solution of the nominal model and a closed-loop part linear in the goal error:
u = g' - F(g) + (H - dF/dx|_g)(g - x). At the torque level of an arm with nominal model
M^(q) q'' + h^(q, q') = tau this is

    tau_ol(t) = M^(g) g'' + h^(g, g')                         (open loop: the goal's inverse dynamics)
    tau_cl    = K_p (g - q) + K_d (g' - q')                   (closed loop: H's gains, the linearized
                                                               F absorbed in them near the goal)
    tau       = L tanh(kappa (tau_ol + tau_cl) / L)           (amplifier kappa, limiter L)

Near the goal with kappa = 1 and an unsaturated limiter the error obeys M e'' + K_d e' + K_p e = 0
to first order (the paper's Taylor linearization, asymptotically stable for K_p, K_d > 0). The
limiter is a smooth saturation so the closed loop stays differentiable for the variational
equations. The nominal model knows no friction: the plant's Stribeck friction (§4.2) is what the
closed-loop part has to fight, which is why F_v moves the motion through its regimes.
The paper calls A and B (the goal's harmonic coefficients, `goals.HarmonicGoal`) the feed-forward
coefficients: they set tau_ol.

Error convention: e = g - q (goal minus arm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .goals import HarmonicGoal


@dataclass(frozen=True)
class ImprovedOPCL:
    """tau of the improved OPCL law; `model` has mass_matrix(q) and bias(q, q') (`core.planar`)."""

    goal: HarmonicGoal
    model: object
    kp: np.ndarray
    kd: np.ndarray
    gain: np.ndarray
    limit: np.ndarray

    def open_loop(self, t):
        """(g, g', tau_ol) at t: the goal and its inverse dynamics in the nominal model."""
        g, g_dot, g_ddot = self.goal.at(t)
        m = self.model.mass_matrix(g)
        tau = np.einsum("...ij,...j->...i", m, g_ddot) + self.model.bias(g, g_dot)
        return g, g_dot, tau

    def command(self, q, v, g, g_dot, tau_ol):
        """kappa (tau_ol + tau_cl): the amplified command before the limiter."""
        return self.gain * (tau_ol + self.kp * (g - q) + self.kd * (g_dot - v))

    def limited(self, q, v, g, g_dot, tau_ol):
        """tau = L tanh(kappa (tau_ol + tau_cl) / L) (N m) from the goal and open-loop torque of t."""
        return self.limit * np.tanh(self.command(q, v, g, g_dot, tau_ol) / self.limit)

    def torque(self, t, q, v):
        """tau at time t (s)."""
        return self.limited(q, v, *self.open_loop(t))

    def torque_slopes(self, t, q, v):
        """(d tau / d q, d tau / d q') per joint (diagonal), for the variational equations."""
        g, g_dot, tau_ol = self.open_loop(t)
        th = np.tanh(self.command(q, v, g, g_dot, tau_ol) / self.limit)
        sech2 = 1.0 - th * th
        return -sech2 * self.gain * self.kp, -sech2 * self.gain * self.kd
