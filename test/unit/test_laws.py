"""The Ch.3 laws against hand-derived values, the PD baseline, and the ring solve of (I + alpha T)^-1."""

import numpy as np
import pytest

from sync_control.core.laws import build_law
from sync_control.core.laws.multiaxis import (
    DampingSolveState,
    PDLaw,
    SetpointSynchronizationLaw,
    SynchronousTrackingLaw,
)
from sync_control.core.signals import AgentState, Desired
from sync_control.core.topology import Topology

ONE = np.ones(1)
ZERO = np.zeros(1)


def desired(x, x_dot=0.0, x_ddot=0.0, c=1.0):
    return Desired(
        x=np.array([x]), x_dot=np.array([x_dot]), x_ddot=np.array([x_ddot]), c=np.array([c]), c_dot=ZERO, c_ddot=ZERO
    )


def state(q, v=0.0):
    return AgentState(q=np.array([q]), v=np.array([v]))


def test_setpoint_law_matches_hand_derivation():
    """(3.16) for agent 1 of 3, c = (1, 2), alpha = 0.5, successor's previous y = 0.1."""
    law = SetpointSynchronizationLaw(1, Topology.ring(3), gains={"k_p": 10.0, "k_d": 2.0, "alpha": 0.5, "k_e": 3.0})
    before = DampingSolveState(successor_y=np.array([0.1]))
    own = state(q=0.2, v=1.0)
    d = desired(x=1.0, x_dot=0.0, c=1.0)
    sig = law.signal(before, own, d)
    e, e_dot = 0.8, -1.0
    z_prev = (3.0 * e_dot + 0.5 * 0.1) / (1 + 0.5 * 1.0)
    assert sig.e[0] == pytest.approx(e) and sig.w_dot[0] == pytest.approx(e_dot)
    assert sig.z[0] == pytest.approx(z_prev)
    succ = law.signal(before, state(q=0.5, v=0.5), desired(x=1.0, c=2.0))
    succ.z[:] = 0.4
    effort = law.effort(before, own, d, sig, None, succ)
    tau = effort.tau[0]
    w_s, w_dot_s = 2.0 * 0.5, 2.0 * -0.5
    big_e = e + 0.5 * (e - w_s)
    big_e_dot = e_dot + 0.5 * (e_dot - w_dot_s)
    z = (3.0 * e_dot + 0.5 * 0.4) / 1.5
    assert tau == pytest.approx(10.0 * big_e + 2.0 * big_e_dot + z, rel=1e-14)
    # The state remembers the successor's y of this step; the output call changed nothing.
    assert law.update(before, effort).successor_y.tolist() == [0.4]
    assert before.successor_y.tolist() == [0.1]


def test_tracking_law_without_coupling_is_exactly_pd():
    gains = {"k_p": 2069.0, "k_d": 1.114, "k_h": 3.18e-4, "k_c": 3.18e-4}
    sync = SynchronousTrackingLaw(
        2, Topology.ring(3), gains=gains | {"alpha": 0.0, "k_e": 0.0, "delta_h": 0.0, "delta_c": 0.0}
    )
    pd = PDLaw(2, Topology.ring(3), gains=gains)
    rng = np.random.default_rng(1)
    s, p = sync.initial_state(), pd.initial_state()
    for _ in range(200):
        own, d = state(*rng.normal(size=2)), desired(*rng.normal(size=3))
        neighbour = sync.signal(s, state(*rng.normal(size=2)), desired(*rng.normal(size=3)))
        a = sync.effort(s, own, d, sync.signal(s, own, d), neighbour, neighbour)
        b = pd.effort(p, own, d, pd.signal(p, own, d), neighbour, neighbour)
        assert a.tau.tobytes() == b.tau.tobytes()
        s = sync.update(s, a)


def test_robust_term_sign_and_tanh():
    law = SynchronousTrackingLaw(
        1,
        Topology.chain(2),
        gains={"k_p": 0.0, "k_d": 0.0, "k_e": 0.0, "k_h": 0.0, "k_c": 0.0, "delta_h": 2.0, "delta_c": 3.0},
    )
    own, d, s = state(q=0.0, v=0.0), desired(x=0.0, x_dot=1.0, x_ddot=-4.0), law.initial_state()
    k_n = 2.0 * 4.0 + 3.0 * 1.0
    assert law.effort(s, own, d, law.signal(s, own, d), None, None).tau[0] == pytest.approx(k_n)  # sign(E' = 1)
    law.gains.set("robust_width", 2.0)
    assert law.effort(s, own, d, law.signal(s, own, d), None, None).tau[0] == pytest.approx(k_n * np.tanh(0.5))


@pytest.mark.parametrize("alpha", [0.1, 0.5, 1.0])
def test_ring_solve_converges_to_the_dense_inverse(alpha):
    """Repeated steps with fixed e' converge to z = (I + alpha T)^-1 K_e e' (one Jacobi sweep a step)."""
    n, ring = 3, Topology.ring(3)
    laws = [
        SetpointSynchronizationLaw(i, ring, gains={"alpha": alpha, "k_e": 0.955, "k_p": 0.0, "k_d": 0.0})
        for i in (1, 2, 3)
    ]
    v = np.array([3.0, -1.0, 2.0])
    states = [state(0.0, v[i]) for i in range(n)]
    law_states = [law.initial_state() for law in laws]
    d = desired(0.0)
    dense = np.linalg.solve(np.eye(n) + alpha * ring.sync_matrix(np.ones(n)), 0.955 * -v)
    errors, effort_errors = [], []
    for _ in range(40):
        signals = [law.signal(s, x, d) for law, s, x in zip(laws, law_states, states)]
        efforts = [
            laws[i].effort(law_states[i], states[i], d, signals[i], signals[i - 1], signals[(i + 1) % n])
            for i in range(n)
        ]
        law_states = [law.update(s, e) for law, s, e in zip(laws, law_states, efforts)]
        errors.append(np.abs(np.array([s.z[0] for s in signals]) - dense).max())
        # With K_P = K_D = 0 the command is the damping term alone, solved with this step's successor y.
        effort_errors.append(np.abs(np.array([e.tau[0] for e in efforts]) - dense).max())
    assert errors[-1] < 1e-9 * np.abs(dense).max()
    assert effort_errors[-1] < 1e-9 * np.abs(dense).max()
    r = alpha / (1 + alpha)
    assert errors[10] <= errors[0] * (r**10) * 10  # geometric, ratio alpha c / (1 + alpha c)


def test_gains_refuse_bad_values_and_keep_the_old_one():
    law = build_law("synchronous_tracking", 1, Topology.ring(3), 1, {"alpha": 0.5})
    for bad in (float("nan"), float("inf"), -1.0, 11.0, "x", True, [0.1, 0.2]):
        with pytest.raises(ValueError):
            law.gains.set("alpha", bad)
        assert law.gains.alpha[0] == 0.5
    with pytest.raises(ValueError, match="law.name"):
        build_law("nope", 1, Topology.ring(3), 1, {})
