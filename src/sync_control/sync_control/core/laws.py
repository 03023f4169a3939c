"""Synchronization control laws of book Ch.3 and the uncoupled PD baseline.

Every law runs on one agent and sees only its own state, its own desired motion and the
`SyncSignal`s its two ring neighbours published for the same step. A step has two phases because
neighbours need each other's data: `signal()` computes what this agent publishes (from its own
data alone), `effort()` computes the command once the neighbours' signals of the step are in.
The in-process reference and the agent node both drive laws through exactly these two calls.

Gains are in effort units per state unit: for the Ch.3 motion axes the effort is a motor current
(A) and the state motor rad, so k_p is in A/rad, k_d in A*s/rad and k_h in A*s^2/rad.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from .params import Gains, ParameterSpec
from .ring import RingTopology
from .signals import AgentState, Desired, SyncSignal, tracking_errors, weighted_errors


class SynchronizationLaw(ABC):
    """One agent's decentralized law on a ring; subclasses list their gains in `parameters`."""

    name: ClassVar[str]
    parameters: ClassVar[tuple[ParameterSpec, ...]]
    # Laws that need the plant model and the control period take keyword arguments dt and model.
    uses_model: ClassVar[bool] = False

    def __init__(self, index: int, topology: RingTopology, n_dof: int = 1, gains: dict | None = None):
        self.index = index
        self.topology = topology
        self.n_dof = n_dof
        self.has_successor = topology.successor(index) is not None
        self.has_predecessor = topology.predecessor(index) is not None
        self.gains = Gains(self.parameters, n_dof, gains)
        self.reset()

    def reset(self) -> None:
        """Forget all internal state (integrators, estimates, remembered neighbour data)."""

    @abstractmethod
    def signal(self, own: AgentState, desired: Desired) -> SyncSignal:
        """Phase 1 of step k: what this agent publishes for its neighbours."""

    @abstractmethod
    def effort(self, own: AgentState, desired: Desired, own_signal: SyncSignal,
               predecessor: SyncSignal | None, successor: SyncSignal | None) -> np.ndarray:
        """Phase 2 of step k: the command tau_i, given the neighbours' signals of step k.

        A neighbour is None only where the topology has none (the ends of an open chain).
        """


def _spec(name, default, high, unit, description, **kw) -> ParameterSpec:
    return ParameterSpec(name, default, 0.0, high, unit, description, **kw)


# The book's Ch.3 gains (Sec 3.5). The book prints K_D, K_e in "A*ms/rad" and K_H in "A*ms^2/rad";
# read as milliseconds (the plots' time unit) they give a well-damped loop at 4 kHz. K_C and
# Delta_C printed as 318 and 159 "A*ms/rad" would feed forward ~15 A at 49 rad/s, four times the
# ~4 A peak current the book reports, so they are read as A*us/rad, the book's own gloss (README).
K_P = _spec("k_p", 2069.0, 1e6, "A/rad", "proportional gain K_P on the coupled error E (3.16)")
K_D = _spec("k_d", 1.114, 1e4, "A*s/rad", "derivative gain K_D on E' (3.16)")
ALPHA = _spec("alpha", 0.5, 10.0, "1", "coupling weight alpha of eps in E = e + alpha*eps (3.13)")
K_E = _spec("k_e", 0.955, 1e4, "A*s/rad",
            "gain K_e of the damping term (I + alpha T)^-1 K_e e' (3.16); Theorem 3.1's C_1 = C_2")
K_H = _spec("k_h", 3.18e-4, 1e2, "A*s^2/rad", "feedforward gain K_H on x^d'' (3.26), a constant stand-in for H")
K_C = _spec("k_c", 3.18e-4, 1e4, "A*s/rad", "feedforward gain K_C on x^d' (3.26), a constant stand-in for C")
DELTA_H = _spec("delta_h", 1.59e-4, 1e2, "A*s^2/rad", "robust bound Delta_H >= |K_H - H| (3.27)")
DELTA_C = _spec("delta_c", 1.59e-4, 1e4, "A*s/rad", "robust bound Delta_C >= |K_C - C| (3.27)")
ROBUST_WIDTH = _spec("robust_width", 0.0, 1e4, "rad/s",
                     "width of tanh(E'/width) replacing sign(E') in the robust term; 0 = sign (3.26)")


class SetpointSynchronizationLaw(SynchronizationLaw):
    """PD-type setpoint synchronization controller (3.16):

        tau = K_P E + K_D E' + (I + alpha T)^-1 K_e e',   E = e + alpha eps = (I + alpha T) e (3.13)

    with eps_i = c_i e_i - c_{i+1} e_{i+1} (3.10). Agent i's rows need only its successor:
    E_i = e_i + alpha_i (w_i - w_{i+1}), E_i' likewise with w'.

    The damping term z = (I + alpha T)^-1 K_e e' is dense in e', so no agent can evaluate it from
    neighbour data in one shot. It solves (I + alpha T) z = K_e e', whose row i reads
        (1 + alpha_i c_i) z_i - alpha_i c_{i+1} z_{i+1} = K_e,i e_i',
    so each agent solves its own row with its successor's newest z (one Jacobi sweep around the
    ring per step; a contraction of ratio alpha c / (1 + alpha c) < 1). The published signal carries
    y_i = c_i z_i computed with the successor's y of the previous step; the effort uses the
    successor's y of this step. On an open chain the last row of T is zero and z_n = K_e,n e_n'.
    """

    name = "setpoint_synchronization"
    parameters = (K_P, K_D, ALPHA, K_E)

    def reset(self) -> None:
        self._successor_y = np.zeros(self.n_dof)

    def _damping_share(self, e_dot: np.ndarray, c: np.ndarray) -> np.ndarray:
        """z_i = (K_e e_i' + alpha_i y_{i+1}) / (1 + alpha_i c_i), with y_{i+1} = c_{i+1} z_{i+1}."""
        g = self.gains
        if not self.has_successor:
            return g.k_e * e_dot
        return (g.k_e * e_dot + g.alpha * self._successor_y) / (1.0 + g.alpha * c)

    def signal(self, own, desired):
        e, e_dot = tracking_errors(own, desired)
        w, w_dot = weighted_errors(e, e_dot, desired)
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=desired.c * self._damping_share(e_dot, desired.c))

    def feedback(self, own, desired, own_signal, successor):
        """K_P E + K_D E' + z_i, the part (3.16) and (3.26) share; also returns E'."""
        g = self.gains
        e_dot = desired.x_dot - own.v
        if successor is None:
            e_big, e_big_dot = own_signal.e, e_dot
        else:
            e_big = own_signal.e + g.alpha * (own_signal.w - successor.w)
            e_big_dot = e_dot + g.alpha * (own_signal.w_dot - successor.w_dot)
            self._successor_y = successor.z
        return g.k_p * e_big + g.k_d * e_big_dot + self._damping_share(e_dot, desired.c), e_big_dot

    def effort(self, own, desired, own_signal, predecessor, successor):
        return self.feedback(own, desired, own_signal, successor)[0]


class SynchronousTrackingLaw(SetpointSynchronizationLaw):
    """Synchronous tracking controller (3.26):

        tau = K_H x^d'' + K_C x^d' + K_P E + K_D E' + (I + alpha T)^-1 K_e e' + K_N sgn(E')

    The book's K_N = Delta_H |x^d''| + Delta_C |x^d'| (3.27) takes norms over all axes; agent i
    uses its own axis, K_N,i = Delta_H |x_i^d''| + Delta_C |x_i^d'|, the decentralized reading.
    sgn is sign(E') for robust_width = 0, else tanh(E' / robust_width) against chattering.
    """

    name = "synchronous_tracking"
    parameters = (K_P, K_D, ALPHA, K_E, K_H, K_C, DELTA_H, DELTA_C, ROBUST_WIDTH)

    def effort(self, own, desired, own_signal, predecessor, successor):
        g = self.gains
        tau, e_big_dot = self.feedback(own, desired, own_signal, successor)
        k_n = g.delta_h * np.abs(desired.x_ddot) + g.delta_c * np.abs(desired.x_dot)
        width = g.robust_width
        sgn = np.where(width > 0.0, np.tanh(e_big_dot / np.where(width > 0.0, width, 1.0)), np.sign(e_big_dot))
        return tau + g.k_h * desired.x_ddot + g.k_c * desired.x_dot + k_n * sgn


class PDLaw(SynchronizationLaw):
    """Uncoupled PD (with feedforward) baseline: tau = K_P e + K_D e' + K_H x^d'' + K_C x^d'.

    The book's "standard PD" and "PD-type trajectory control" comparisons (Figs 3.5, 3.8, 3.12):
    no neighbour data enters. (3.26) with alpha = K_e = Delta = 0 reduces to exactly this.
    """

    name = "pd"
    parameters = (K_P, K_D, _spec("k_h", 0.0, 1e2, "A*s^2/rad", K_H.description),
                  _spec("k_c", 0.0, 1e4, "A*s/rad", K_C.description))

    def signal(self, own, desired):
        e, e_dot = tracking_errors(own, desired)
        w, w_dot = weighted_errors(e, e_dot, desired)
        return SyncSignal(e=e, w=w, w_dot=w_dot, z=np.zeros(0))

    def effort(self, own, desired, own_signal, predecessor, successor):
        g = self.gains
        return (g.k_p * own_signal.e + g.k_d * (desired.x_dot - own.v)
                + g.k_h * desired.x_ddot + g.k_c * desired.x_dot)


LAWS: dict[str, type[SynchronizationLaw]] = {
    law.name: law for law in (SetpointSynchronizationLaw, SynchronousTrackingLaw, PDLaw)
}


def build_law(name: str, index: int, topology: RingTopology, n_dof: int, gains: dict, *,
              dt: float | None = None, model=None) -> SynchronizationLaw:
    """The law `name` for agent `index` with `gains`; raises ValueError naming what is wrong.

    Laws with `uses_model` (Ch.4-5) also need the control period `dt` (s) and a
    `manipulator_laws.ManipulatorModel`; the others ignore both.
    """
    law = LAWS.get(name)
    if law is None:
        raise ValueError(f"law.name: {name!r} is not one of {', '.join(sorted(LAWS))}")
    extra = {}
    if law.uses_model:
        if model is None:
            raise ValueError(f"law.model: law {name} needs a model (regressor, task, theta)")
        if dt is None or not dt > 0:
            raise ValueError(f"dt: law {name} needs the control period dt > 0, got {dt!r}")
        extra = {"dt": dt, "model": model}
    try:
        return law(index, topology, n_dof, gains, **extra)
    except ValueError as err:
        raise ValueError(f"law.gains (agent {index}): {err}") from None


# The Ch.4-5 laws register themselves in LAWS; their module imports this one's base class, so it
# is imported last (in either import order LAWS ends up complete).
from . import manipulator_laws  # noqa: E402,F401
