"""The improved OPCL (open-plus-closed-loop) controller with an amplifier and a limiter (paper §2.2).

Jackson and Grosu's OPCL entrains x' = F(x) + u to a goal g(t): an open-loop part makes the goal a
solution of the nominal model, a closed-loop part is linear in the goal error,
u = g' - F(g) + (H - dF/dx|_g)(g - x). At the torque level of an arm with the nominal model
M^(q) q'' + h^(q, q') = tau:

    tau_ol(t) = M^(g) g'' + h^(g, g')                open loop: the goal's inverse dynamics
    tau_cl    = K_p (g - q) + K_d (g' - q')          closed loop: H's gains, the linearized F absorbed
    tau       = L tanh(kappa (tau_ol + tau_cl) / L)  amplifier kappa, limiter L

Near the goal, with kappa = 1 and the limiter unsaturated, the error obeys
M e'' + K_d e' + K_p e = 0 to first order, asymptotically stable for K_p, K_d > 0. The limiter is
a smooth saturation, so the closed loop stays differentiable for the variational equations. The
nominal model knows no friction: the plant's Stribeck friction of §4.2 is what the closed-loop part
fights. The paper's feed-forward coefficients are the goal's A and B (`goals.HarmonicGoal`), which
set tau_ol.

Error convention: e = g - q, goal minus arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .goals import HarmonicGoal


@dataclass(frozen=True)
class ImprovedOPCL:
    """tau of the improved OPCL law.

    `model` is the nominal model, with mass_matrix(q) and bias(q, q') as `core.planar` has them;
    kp, kd (N m/rad, N m s/rad), the amplifier `gain` kappa and the `limit` L (N m) per joint.
    """

    goal: HarmonicGoal
    model: object
    kp: np.ndarray
    kd: np.ndarray
    gain: np.ndarray
    limit: np.ndarray

    def open_loop(self, t):
        """The goal and its inverse dynamics in the nominal model at t.

        Parameters
        ----------
        t : float or numpy.ndarray
            Time (s), broadcast as `HarmonicGoal.at` takes it.

        Returns
        -------
        tuple of numpy.ndarray
            (g, g', tau_ol), each (..., n).
        """
        g, g_dot, g_ddot = self.goal.at(t)
        m = self.model.mass_matrix(g)
        tau = np.einsum("...ij,...j->...i", m, g_ddot) + self.model.bias(g, g_dot)
        return g, g_dot, tau

    def command(self, q, v, g, g_dot, tau_ol):
        """kappa (tau_ol + tau_cl): the amplified command before the limiter.

        Parameters
        ----------
        q, v : numpy.ndarray
            The arm's joints q, q'.
        g, g_dot : numpy.ndarray
            The goal g, g' at t.
        tau_ol : numpy.ndarray
            The open-loop torque at t (N m).

        Returns
        -------
        numpy.ndarray
            The command (N m).
        """
        return self.gain * (tau_ol + self.kp * (g - q) + self.kd * (g_dot - v))

    def limited(self, q, v, g, g_dot, tau_ol):
        """tau = L tanh(kappa (tau_ol + tau_cl) / L) from the goal and open-loop torque of t.

        Parameters
        ----------
        q, v : numpy.ndarray
            The arm's joints q, q'.
        g, g_dot : numpy.ndarray
            The goal g, g' at t.
        tau_ol : numpy.ndarray
            The open-loop torque at t (N m).

        Returns
        -------
        numpy.ndarray
            tau (N m).
        """
        return self.limit * np.tanh(self.command(q, v, g, g_dot, tau_ol) / self.limit)

    def torque(self, t, q, v):
        """tau at time t.

        Parameters
        ----------
        t : float or numpy.ndarray
            Time (s).
        q, v : numpy.ndarray
            The arm's joints q, q'.

        Returns
        -------
        numpy.ndarray
            tau (N m).
        """
        return self.limited(q, v, *self.open_loop(t))

    def torque_slopes(self, t, q, v):
        """The slopes d tau / d q and d tau / d q', diagonal per joint, for the variational equations.

        Parameters
        ----------
        t : float or numpy.ndarray
            Time (s).
        q, v : numpy.ndarray
            The arm's joints q, q'.

        Returns
        -------
        tuple of numpy.ndarray
            The diagonals of d tau / d q and d tau / d q', each shaped like q.
        """
        g, g_dot, tau_ol = self.open_loop(t)
        th = np.tanh(self.command(q, v, g, g_dot, tau_ol) / self.limit)
        sech2 = 1.0 - th * th
        return -sech2 * self.gain * self.kp, -sech2 * self.gain * self.kd
