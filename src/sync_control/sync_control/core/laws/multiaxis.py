"""Synchronization control laws of multiple motion axes (book Ch.3) and the uncoupled PD baseline.

Each uses only its successor's data: eps_i = w_i - w_{i+1} (3.10), from `Topology.eps`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conditions import Condition
from ..params import ParameterSpec
from ..signals import SyncSignal, tracking_errors, tracking_signal, weighted_errors
from ..topology import Topology
from .base import Effort, LawState, SynchronizationLaw, register_law, without_sign_terms


def _spec(name, default, high, unit, description, **kw) -> ParameterSpec:
    return ParameterSpec(name, default, 0.0, high, unit, description, **kw)


# The book's Ch.3 gains (Sec 3.5). The book prints K_D, K_e in "A*ms/rad" and K_H in "A*ms^2/rad";
# read as milliseconds (the plots' time unit) they give a well-damped loop at 4 kHz. K_C and
# Delta_C printed as 318 and 159 "A*ms/rad" would feed forward ~15 A at 49 rad/s, four times the
# ~4 A peak current the book reports, so they are read as A*us/rad, the book's own gloss (README).
K_P = _spec("k_p", 2069.0, 1e6, "A/rad", "proportional gain K_P on the coupled error E (3.16)")
K_D = _spec("k_d", 1.114, 1e4, "A*s/rad", "derivative gain K_D on E' (3.16)")
ALPHA = _spec("alpha", 0.5, 10.0, "1", "coupling weight alpha of eps in E = e + alpha*eps (3.13)")
K_E = _spec(
    "k_e", 0.955, 1e4, "A*s/rad", "gain K_e of the damping term (I + alpha T)^-1 K_e e' (3.16); Theorem 3.1's C_1 = C_2"
)
K_H = _spec("k_h", 3.18e-4, 1e2, "A*s^2/rad", "feedforward gain K_H on x^d'' (3.26), a constant stand-in for H")
K_C = _spec("k_c", 3.18e-4, 1e4, "A*s/rad", "feedforward gain K_C on x^d' (3.26), a constant stand-in for C")
DELTA_H = _spec("delta_h", 1.59e-4, 1e2, "A*s^2/rad", "robust bound Delta_H >= |K_H - H| (3.27)")
DELTA_C = _spec("delta_c", 1.59e-4, 1e4, "A*s/rad", "robust bound Delta_C >= |K_C - C| (3.27)")
ROBUST_WIDTH = _spec(
    "robust_width", 0.0, 1e4, "rad/s", "width of tanh(E'/width) replacing sign(E') in the robust term; 0 = sign (3.26)"
)


@dataclass(frozen=True)
class DampingSolveState(LawState):
    """y_{i+1} = c_{i+1} z_{i+1}: the successor's newest share of the damping solve."""

    successor_y: np.ndarray


@register_law
class SetpointSynchronizationLaw(SynchronizationLaw):
    """PD-type setpoint synchronization controller (3.16), its damping term solved around the ring.

        tau = K_P E + K_D E' + (I + alpha T)^-1 K_e e',   E = e + alpha eps = (I + alpha T) e   (3.13)

    with eps_i = c_i e_i - c_{i+1} e_{i+1} (3.10). Agent i's rows need only its successor:
    E_i = e_i + alpha_i (w_i - w_{i+1}), E_i' likewise with w'.

    The damping term z = (I + alpha T)^-1 K_e e' is dense in e'. Row i of (I + alpha T) z = K_e e'
    reads

        (1 + alpha_i c_i) z_i - alpha_i c_{i+1} z_{i+1} = K_e,i e_i',

    so each agent solves its own row with its successor's newest z: one Jacobi sweep around the
    ring per step. The signal's z carries y_i = c_i z_i computed with the successor's y of the
    previous step, the law's state; the effort uses the successor's y of this step. On an open
    chain the last row of T is zero and z_n = K_e,n e_n'.
    """

    name = "setpoint_synchronization"
    parameters = (K_P, K_D, ALPHA, K_E)

    def __init__(self, index: int, topology: Topology, n_dof: int = 1, gains: dict | None = None):
        super().__init__(index, topology, n_dof, gains)
        self.has_successor = topology.successor(index) is not None

    def initial_state(self) -> DampingSolveState:
        return DampingSolveState(successor_y=np.zeros(self.n_dof))

    def _damping_share(self, e_dot: np.ndarray, c: np.ndarray, successor_y: np.ndarray) -> np.ndarray:
        """z_i = (K_e e_i' + alpha_i y_{i+1}) / (1 + alpha_i c_i)."""
        g = self.gains
        if not self.has_successor:
            return g.k_e * e_dot
        return (g.k_e * e_dot + g.alpha * successor_y) / (1.0 + g.alpha * c)

    def signal(self, state, own, desired):
        e, e_dot = tracking_errors(own, desired)
        w, w_dot = weighted_errors(e, e_dot, desired)
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=desired.c * self._damping_share(e_dot, desired.c, state.successor_y))

    def feedback(self, state, own, desired, own_signal, successor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """K_P E + K_D E' + z_i, the part (3.16) and (3.26) share.

        Parameters
        ----------
        state : DampingSolveState
            The law's state of step k: the successor's y of step k-1.
        own : AgentState
            The agent's state of step k.
        desired : Desired
            The agent's desired motion and coupling of step k.
        own_signal : SyncSignal
            The agent's own signal of step k.
        successor : SyncSignal or None
            The successor's signal of step k; None at the end of an open chain.

        Returns
        -------
        tau : numpy.ndarray
            K_P E + K_D E' + z_i (A).
        e_big_dot : numpy.ndarray
            E' (rad/s).
        successor_y : numpy.ndarray
            The successor's y used, the law's state for step k+1.
        """
        g = self.gains
        e_dot = desired.x_dot - own.v
        successor_y = state.successor_y
        if successor is None:
            e_big, e_big_dot = own_signal.e, e_dot
        else:
            e_big = own_signal.e + g.alpha * Topology.eps(own_signal.w, successor.w)
            e_big_dot = e_dot + g.alpha * Topology.eps(own_signal.w_dot, successor.w_dot)
            successor_y = successor.z
        tau = g.k_p * e_big + g.k_d * e_big_dot + self._damping_share(e_dot, desired.c, successor_y)
        return tau, e_big_dot, successor_y

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        tau, _, successor_y = self.feedback(state, own, desired, own_signal, successor)
        return Effort(tau, successor_y)

    def update(self, state, effort):
        return DampingSolveState(successor_y=effort.terms)

    coupling_gain = "alpha"

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """Theorem 3.1 per DOF: (I + alpha T) positive, T constant, lambda_min(K_e) >= ||alpha T (H'/2 - C)||.

        (I + alpha T) positive: its symmetric part positive definite for every c along the plan,
        alpha = diag(alpha_i). T constant: c' = 0, as the Ch.3 laws have no c' terms (book §3.6).
        C is each plant's largest viscous coefficient; H is constant on an axis, so H' = 0.
        """
        laws, check, top = context.laws, context.check, context.topology
        coupling, rate = np.asarray(check.coupling), np.asarray(check.coupling_rate)
        out = []
        for d in range(laws[0].n_dof):
            tag = f" (DOF {d + 1})" if laws[0].n_dof > 1 else ""
            alpha = np.diag([law.gains.alpha[d] for law in laws])
            viscous = np.diag([b.viscous_max[d] for b in check.bounds])
            positive, coupling_norm = np.inf, 0.0
            for c in coupling[:, :, d]:
                m = np.eye(top.n) + alpha @ top.sync_matrix(c)
                positive = min(positive, float(np.linalg.eigvalsh(0.5 * (m + m.T)).min()))
                coupling_norm = max(coupling_norm, float(np.linalg.norm(alpha @ top.sync_matrix(c) @ viscous, 2)))
            out.append(
                Condition(
                    "Theorem 3.1",
                    f"(I + alpha T) positive: lambda_min of its symmetric part{tag}",
                    None,
                    positive,
                    0.0,
                    strict=True,
                )
            )
            out.append(
                Condition(
                    "Theorem 3.1",
                    f"T constant: 0 >= max |c_i'| along the plan{tag}",
                    None,
                    0.0,
                    float(np.abs(rate[:, :, d]).max()) if rate.size else 0.0,
                )
            )
            out.append(
                Condition(
                    "Theorem 3.1",
                    f"lambda_min(K_e) >= ||alpha T (H'/2 - C)||{tag}",
                    None,
                    min(law.gains.k_e[d] for law in laws),
                    coupling_norm,
                )
            )
        return out


@register_law
class SynchronousTrackingLaw(SetpointSynchronizationLaw):
    """Synchronous tracking controller (3.26), the setpoint law with feedforward and a robust term.

        tau = K_H x^d'' + K_C x^d' + K_P E + K_D E' + (I + alpha T)^-1 K_e e' + K_N sgn(E')

    The book's K_N = Delta_H |x^d''| + Delta_C |x^d'| (3.27) takes norms over all axes; agent i
    uses its own axis, K_N,i = Delta_H |x_i^d''| + Delta_C |x_i^d'|. sgn is sign(E') for
    robust_width = 0, else tanh(E' / robust_width) against chattering.
    """

    name = "synchronous_tracking"
    parameters = (K_P, K_D, ALPHA, K_E, K_H, K_C, DELTA_H, DELTA_C, ROBUST_WIDTH)

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        tau, e_big_dot, successor_y = self.feedback(state, own, desired, own_signal, successor)
        k_n = g.delta_h * np.abs(desired.x_ddot) + g.delta_c * np.abs(desired.x_dot)
        width = g.robust_width
        sgn = np.where(width > 0.0, np.tanh(e_big_dot / np.where(width > 0.0, width, 1.0)), np.sign(e_big_dot))
        return Effort(tau + g.k_h * desired.x_ddot + g.k_c * desired.x_dot + k_n * sgn, successor_y)

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """Theorem 3.1's, and Theorem 3.2's Delta_H >= |K_H - H_i| and Delta_C >= |K_C - C_i| per agent and DOF.

        H_i and C_i range over each plant's bounds.
        """
        out = super().conditions(context)
        for i, (law, b) in enumerate(zip(context.laws, context.check.bounds), start=1):
            g = law.gains
            for d in range(law.n_dof):
                tag = f" (DOF {d + 1})" if law.n_dof > 1 else ""
                h = max(abs(g.k_h[d] - b.inertia_min[d]), abs(g.k_h[d] - b.inertia_max[d]))
                c = max(abs(g.k_c[d] - b.viscous_min[d]), abs(g.k_c[d] - b.viscous_max[d]))
                out.append(Condition("Theorem 3.2", f"Delta_H >= |K_H - H_i|{tag}", i, g.delta_h[d], h))
                out.append(Condition("Theorem 3.2", f"Delta_C >= |K_C - C_i|{tag}", i, g.delta_c[d], c))
        return out

    def linearizable(self):
        """Without the sign(E') term (where robust_width = 0): its slope is zero almost everywhere."""
        return without_sign_terms(self, ("delta_h", "delta_c"))


@register_law
class PDLaw(SynchronizationLaw):
    """Uncoupled PD baseline with feedforward: tau = K_P e + K_D e' + K_H x^d'' + K_C x^d'.

    The book's "standard PD" and "PD-type trajectory control" comparisons, Figs 3.5, 3.8, 3.12: no
    neighbour data enters. (3.26) with alpha = K_e = Delta = 0 reduces to it.
    """

    name = "pd"
    parameters = (
        K_P,
        K_D,
        _spec("k_h", 0.0, 1e2, "A*s^2/rad", K_H.description),
        _spec("k_c", 0.0, 1e4, "A*s/rad", K_C.description),
    )

    def signal(self, state, own, desired):
        return tracking_signal(own, desired)

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        return Effort(
            g.k_p * own_signal.e + g.k_d * (desired.x_dot - own.v) + g.k_h * desired.x_ddot + g.k_c * desired.x_dot
        )
