"""The Ch.6-7 laws: robust cross-coupled synchronization (6.18)-(6.19) and the PID baseline."""

import numpy as np
import pytest

from sync_control.core.laws import build_law
from sync_control.core.laws.robust import IntegralState
from sync_control.core.signals import AgentState, Desired
from sync_control.core.topology import Topology

DT = 1e-3


def desired(x, x_dot=0.0, x_ddot=0.0, c=0.3, c_dot=0.0, c_ddot=0.0):
    return Desired(*(np.array([v]) for v in (x, x_dot, x_ddot, c, c_dot, c_ddot)))


def state(q, v=0.0):
    return AgentState(q=np.array([q]), v=np.array([v]))


def law(index=1, **gains):
    return build_law("robust_synchronization", index, Topology.ring(3), 1, gains, dt=DT)


def test_without_coupling_robust_term_and_model_it_is_k_r_on_the_sliding_error_plus_gravity():
    """beta = k_eps = K^s = K^H = K^C = 0 and constant c: tau = k_r (e' + Lambda e) + G, which is the
    PID with K_p = k_r Lambda, K_d = k_r, K_i = 0."""
    robust = law(lam=50.0, k_r=35.0, g=0.39)
    pid = build_law("pid", 1, Topology.ring(3), 1, {"k_p": 1750.0, "k_d": 35.0, "g": 0.39}, dt=DT)
    own, d = state(0.010, 0.020), desired(0.0102, 0.021, 0.3)
    for each in (robust, pid):
        s = each.initial_state()
        sig = each.signal(s, own, d)
        tau = each.effort(s, own, d, sig, sig, sig).tau[0]
        assert tau == pytest.approx(35.0 * (0.001 + 50.0 * 0.0002) + 0.39, rel=1e-12)


def test_hand_derivation_with_coupling_feedforward_and_robust_term():
    """(6.14)-(6.19) for agent 2 with both neighbours, time-varying c and K^s by (6.19)."""
    g = dict(beta=2.0, lam=3.0, k_eps=5.0, k_r=7.0, k_h=0.4, k_c=0.2, delta_h=0.1, delta_c=0.05, robust_width=0.01)
    agent = law(2, **g)
    d = desired(x=1.0, x_dot=0.5, x_ddot=0.2, c=0.4, c_dot=0.1, c_ddot=-0.2)
    own = state(0.99, 0.48)
    integral = IntegralState(integral=np.array([0.003]))
    sig = agent.signal(integral, own, d)
    pred = agent.signal(integral, state(0.5, 0.1), desired(0.51, 0.12, c=0.6, c_dot=-0.1))
    succ = agent.signal(integral, state(2.0, 1.0), desired(1.98, 1.01, c=0.2, c_dot=0.05))
    e, e_dot = 0.01, 0.02
    w, w_dot = 0.4 * e, 0.1 * e + 0.4 * e_dot
    d_eps = 2 * w - pred.w[0] - succ.w[0]
    d_eps_dot = 2 * w_dot - pred.w_dot[0] - succ.w_dot[0]
    big_e, big_e_dot = w + 2.0 * 0.003, w_dot + 2.0 * d_eps
    u = 0.4 * 0.5 + 0.1 * e + 2.0 * d_eps + 3.0 * big_e
    u_dot = 0.1 * 0.5 + 0.4 * 0.2 - 0.2 * e + 0.1 * e_dot + 2.0 * d_eps_dot + 3.0 * big_e_dot
    a_r, v_r = (u_dot - 0.1 * 0.48) / 0.4, u / 0.4
    s = v_r - 0.48
    k_s = 0.1 * abs(a_r) + 0.05 * abs(v_r)
    expected = 0.4 * a_r + 0.2 * v_r + 7.0 * s + k_s * np.tanh(s / 0.01) + 0.4 * 5.0 * d_eps
    effort = agent.effort(integral, own, d, sig, pred, succ)
    assert effort.tau[0] == pytest.approx(expected, rel=1e-12)
    assert agent.update(integral, effort).integral[0] == pytest.approx(0.003 + DT * d_eps)
    # a constant K^s (Table 6.1) replaces (6.19)
    constant = law(2, **{**g, "k_s": 0.3}).effort(integral, own, d, sig, pred, succ).tau[0]
    assert constant - expected == pytest.approx((0.3 - k_s) * np.tanh(s / 0.01), rel=1e-9)


def test_the_rings_integrals_sum_to_zero_step_after_step():
    laws = [law(i, beta=10.0, lam=5.0, k_eps=3.0, k_r=2.0) for i in (1, 2, 3)]
    states = [x.initial_state() for x in laws]
    rng = np.random.default_rng(0)
    for _ in range(20):
        own = [state(*rng.normal(size=2)) for _ in laws]
        d = [desired(*rng.normal(size=3), c=c) for c in (0.3, 0.2, 0.45)]
        sig = [x.signal(s, o, dd) for x, s, o, dd in zip(laws, states, own, d)]
        efforts = [
            x.effort(s, o, dd, sig[i], sig[i - 1], sig[(i + 1) % 3])
            for i, (x, s, o, dd) in enumerate(zip(laws, states, own, d))
        ]
        states = [x.update(s, ef) for x, s, ef in zip(laws, states, efforts)]
    assert abs(sum(s.integral[0] for s in states)) < 1e-12


def test_both_laws_need_the_control_period_and_refuse_gains_out_of_range():
    with pytest.raises(ValueError, match="needs the control period"):
        build_law("pid", 1, Topology.ring(3), 1, {})
    with pytest.raises(ValueError, match="lam"):
        law(lam=0.0)
    with pytest.raises(ValueError, match="robust_width"):
        law(robust_width=-1.0)
