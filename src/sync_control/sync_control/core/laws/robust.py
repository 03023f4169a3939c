"""Robust cross-coupled synchronization of machine axes on a ring (book (6.14)-(6.19), (7.14)-(7.15)).

With E_i, u_i, r_i of the coupled sliding reference (6.14)-(6.17), `sliding.coupled_reference`,
the acceleration and velocity references a_r = c^-1 (u' - c' x'), v_r = c^-1 u, and
s = c^-1 r = v_r - x':

    tau_i = K^H a_r + K^C v_r + G + k_r s + K^s sgn(s) + c k_eps (eps_i - eps_{i-1})      (6.18)
    K^s = Delta^H |a_r| + Delta^C |v_r|                                                     (6.19)

K^H, K^C are the law's estimates of the axis' inertia H and viscous coefficient C, G its gravity
compensation, Delta^H >= |K^H - H| and Delta^C >= |K^C - C| the bounds of the estimates' errors.
The book runs K^s as a constant, Table 6.1: `k_s` > 0 here, and `k_s` = 0 computes it by (6.19).
sgn is sign(s) for robust_width = 0, else tanh(s / robust_width), as the book recommends against
chattering. Ch.7's law (7.14) is the same with G = 0. The uncoupled PID baseline is `pid.PIDLaw`.

Theorems 6.1, 7.1: the closed loop

    H c^-1 r' + C c^-1 r + k_r c^-1 r + Z + sgn(.) K^s + c k_eps (eps_i - eps_{i-1}) = 0,

Z the estimates' error terms, converges (e_i -> 0, eps_i -> 0) when Delta^H >= |K^H - H_i|,
Delta^C >= |K^C - C_i|, a constant K^s covers (6.19) along the plan,
k_r >= H_i (d/dt c_i^-1) c_i = -H_i c_i' / c_i, and beta, Lambda, k_eps are equal on every axis
of the closed ring.

Int (eps_i - eps_{i-1}) is an explicit Euler sum with the control period, as in the Ch.4-5 laws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conditions import Condition
from ..params import ParameterSpec
from ..signals import AgentState, Desired, SyncSignal, tracking_signal
from .base import Effort, LawState, SynchronizationLaw, register_law, ring_conditions, without_sign_terms
from .sliding import coupled_reference

EFFORT = "effort"  # the agent's effort unit (A for the Ch.6 axes, N for the Ch.7 sliders)
BETA = ParameterSpec(
    "beta",
    0.0,
    0.0,
    1e4,
    "1/s",
    "coupling gain beta in E_i = c_i e_i + beta Int(eps_i - eps_{i-1}) (6.15); "
    "the stability proof needs the same value on every axis",
    ring_uniform=True,
)
LAM = ParameterSpec(
    "lam",
    1.0,
    1e-3,
    1e4,
    "1/s",
    "Lambda > 0 in u_i and r_i = E_i' + Lambda E_i (6.16-6.17); the stability proof needs the same value on every axis",
    ring_uniform=True,
)
K_EPS = ParameterSpec(
    "k_eps",
    0.0,
    0.0,
    1e9,
    f"{EFFORT}/unit",
    "k_eps of the coupling term c_i k_eps (eps_i - eps_{i-1}) (6.18); "
    "the stability proof needs the same value on every axis",
    ring_uniform=True,
)
K_R = ParameterSpec(
    "k_r", 1.0, 0.0, 1e9, f"{EFFORT}*s/unit", "k_r of the feedback k_r c^-1 r (6.18); Theorem 6.1 needs k_r >= -H c'/c"
)
K_H = ParameterSpec("k_h", 0.0, 0.0, 1e6, f"{EFFORT}*s^2/unit", "K^H, the law's estimate of the inertia H (6.18)")
K_C = ParameterSpec("k_c", 0.0, 0.0, 1e6, f"{EFFORT}*s/unit", "K^C, the law's estimate of the viscous C (6.18)")
DELTA_H = ParameterSpec("delta_h", 0.0, 0.0, 1e6, f"{EFFORT}*s^2/unit", "Delta^H >= |K^H - H| (6.19)")
DELTA_C = ParameterSpec("delta_c", 0.0, 0.0, 1e6, f"{EFFORT}*s/unit", "Delta^C >= |K^C - C| (6.19)")
K_S = ParameterSpec(
    "k_s",
    0.0,
    0.0,
    1e6,
    EFFORT,
    "constant robust gain K^s (Table 6.1); 0 = computed Delta^H |a_r| + Delta^C |v_r| (6.19)",
)
GRAVITY = ParameterSpec("g", 0.0, -1e6, 1e6, EFFORT, "gravity compensation G of (6.18) (effort that holds the axis)")
ROBUST_WIDTH = ParameterSpec(
    "robust_width", 0.0, 0.0, 1e6, "unit/s", "width of tanh(s / width) replacing sign(s) in the robust term; 0 = sign"
)


@dataclass(frozen=True)
class IntegralState(LawState):
    """One integral per DOF, an explicit Euler sum with the control period.

    Int(eps_i - eps_{i-1}) here, Int e in `pid.PIDLaw`.
    """

    integral: np.ndarray


@dataclass(frozen=True, slots=True)
class RobustTerms:
    """What `update` and analyses read of a step: eps_i, eps_i - eps_{i-1}, s = c^-1 r."""

    eps: np.ndarray
    d_eps: np.ndarray
    s: np.ndarray


def _sgn(s: np.ndarray, width: np.ndarray) -> np.ndarray:
    """sign(s) where width = 0, tanh(s / width) elsewhere."""
    return np.where(width > 0.0, np.tanh(s / np.where(width > 0.0, width, 1.0)), np.sign(s))


@register_law
class RobustSynchronizationLaw(SynchronizationLaw):
    """Robust cross-coupled synchronization (6.18)-(6.19), (7.14)-(7.15), as the module docstring states."""

    name = "robust_synchronization"
    parameters = (BETA, LAM, K_EPS, K_R, K_H, K_C, DELTA_H, DELTA_C, K_S, GRAVITY, ROBUST_WIDTH)
    theorem = "Theorems 6.1, 7.1"
    coupling_gain = "beta"
    cross_coupled_error = True

    needs_dt = True

    def initial_state(self) -> IntegralState:
        return IntegralState(integral=np.zeros(self.n_dof))

    def signal(self, state, own: AgentState, desired: Desired) -> SyncSignal:
        return tracking_signal(own, desired)

    def effort(self, state, own, desired, own_signal, predecessor, successor):
        g = self.gains
        c = desired.c
        ref = coupled_reference(
            g.beta,
            g.lam,
            desired,
            own_signal.e,
            desired.x_dot - own.v,
            own_signal,
            state.integral,
            predecessor,
            successor,
        )
        a_r = (ref.u_dot - desired.c_dot * own.v) / c
        v_r = ref.u / c
        s = v_r - own.v
        k_s = np.where(g.k_s > 0.0, g.k_s, g.delta_h * np.abs(a_r) + g.delta_c * np.abs(v_r))
        tau = g.k_h * a_r + g.k_c * v_r + g.g + g.k_r * s + k_s * _sgn(s, g.robust_width) + c * g.k_eps * ref.d_eps
        return Effort(tau, RobustTerms(eps=ref.eps, d_eps=ref.d_eps, s=s))

    def update(self, state: IntegralState, effort: Effort) -> IntegralState:
        """Int(eps_i - eps_{i-1}) += dt (eps_i - eps_{i-1})."""
        return IntegralState(integral=state.integral + self.dt * effort.terms.d_eps)

    @classmethod
    def conditions(cls, context) -> list[Condition]:
        """The conditions of Theorems 6.1 and 7.1 of the module docstring, per axis and DOF.

        H_i and C_i range over each plant's bounds along the path. A constant K^s is checked with
        the plan's peak |x^d''| and |x^d'|, the values of a_r and v_r on the plan, where e = 0.
        """
        laws, check = context.laws, context.check
        out = ring_conditions(cls, laws, "axis")
        for i, (law, b) in enumerate(zip(laws, check.bounds), start=1):
            g = law.gains
            for d in range(law.n_dof):
                tag = f" (DOF {d + 1})" if law.n_dof > 1 else ""
                h = max(abs(g.k_h[d] - b.inertia_min[d]), abs(g.k_h[d] - b.inertia_max[d]))
                viscous = max(abs(g.k_c[d] - b.viscous_min[d]), abs(g.k_c[d] - b.viscous_max[d]))
                out.append(Condition(cls.theorem, f"Delta^H >= |K^H - H_i|{tag}", i, g.delta_h[d], h))
                out.append(Condition(cls.theorem, f"Delta^C >= |K^C - C_i|{tag}", i, g.delta_c[d], viscous))
                if g.k_s[d] > 0.0 and check.motion:
                    speed, accel = check.motion[i - 1][0][d], check.motion[i - 1][1][d]
                    out.append(
                        Condition(
                            cls.theorem,
                            f"K^s >= Delta^H |x^d''| + Delta^C |x^d'| along the plan{tag}",
                            i,
                            g.k_s[d],
                            g.delta_h[d] * accel + g.delta_c[d] * speed,
                        )
                    )
            out.append(
                Condition(
                    cls.theorem, "k_r >= H (d/dt c^-1) c along the plan", i, float(g.k_r.min()), b.task_inertia_rate
                )
            )
        return out

    def linearizable(self) -> RobustSynchronizationLaw:
        """Without the robust term where it is sign(s) (robust_width = 0): zero slope almost everywhere."""
        return without_sign_terms(self, ("delta_h", "delta_c", "k_s"))

    def ring_invariants(self) -> list[np.ndarray]:
        """The ring's integrals sum to zero at every step (sum_i (eps_i - eps_{i-1}) = 0)."""
        return list(np.eye(self.n_dof))
