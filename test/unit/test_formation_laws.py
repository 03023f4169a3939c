"""The formation laws (8.12), (8.23), (8.28)-(8.31) on single steps with hand-computed values."""

import math

import numpy as np
import pytest

from sync_control.core.laws.formation import (
    AdaptiveFormationSynchronizationLaw,
    FormationSynchronizationLaw,
    MobileModel,
)
from sync_control.core.signals import AgentState, Desired, SyncSignal
from sync_control.core.topology import Topology

DT = 0.005
GAINS = {"beta": 0.0, "lam": 2.0, "k_eps": 0.0, "k_r": 3.0, "k_p": 4.0, "k_v": 5.0}


def desired(x=(1.0, 2.0), v=(0.5, -0.5), a=(0.1, 0.2), c=(1.0, 1.0)):
    return Desired(
        x=np.array([*x, 0.0]),
        x_dot=np.array([*v, 0.0]),
        x_ddot=np.array([*a, 0.0]),
        c=np.array([*c, 1.0]),
        c_dot=np.zeros(3),
        c_ddot=np.zeros(3),
    )


def step(law, own, d, pred=None, succ=None):
    state = law.initial_state()
    signal = law.signal(state, own, d)
    zero = SyncSignal.virtual(3)
    return signal, law.effort(state, own, d, signal, pred or zero, succ or zero), state


def test_translation_is_8_12_and_the_heading_8_23():
    """c = 1, beta = K_eps = 0: tau_q = M (x_d'' + Lambda e') + K_r (e' + Lambda e); the heading
    torque I (k_v (theta_d' - theta') + k_p (theta_d - theta)) with theta_d the bearing to q^d."""
    law = FormationSynchronizationLaw(1, Topology.ring(3), gains=GAINS, dt=DT, model=MobileModel(2.0, 0.5))
    own = AgentState(q=np.array([0.9, 2.1, 0.3]), v=np.array([0.4, -0.3, 0.1]))
    d = desired()
    signal, effort, _ = step(law, own, d)
    e, e_dot = d.x[:2] - own.q[:2], d.x_dot[:2] - own.v[:2]
    expected = 2.0 * (d.x_ddot[:2] + 2.0 * e_dot) + 3.0 * (e_dot + 2.0 * e)
    assert effort.tau[:2] == pytest.approx(expected, rel=1e-12)
    bearing = math.atan2(e[1], e[0])
    rate = (e[0] * e_dot[1] - e[1] * e_dot[0]) / (e @ e)
    assert signal.e[2] == pytest.approx(bearing - 0.3) and signal.w[2] == 0.0
    assert effort.tau[2] == pytest.approx(0.5 * (5.0 * (rate - 0.1) + 4.0 * (bearing - 0.3)), rel=1e-12)


def test_the_coupling_enters_through_eps_only_on_x_and_y():
    """Only the neighbours' w (x, y) enter; the heading's w is 0 on every robot, so its eps is 0."""
    gains = dict(GAINS, beta=1.0, k_eps=7.0)
    law = FormationSynchronizationLaw(2, Topology.ring(3), gains=gains, dt=DT, model=MobileModel(2.0, 0.5))
    own = AgentState(q=np.array([1.0, 2.0, 0.0]), v=np.array([0.5, -0.5, 0.0]))  # on its path: e = 0
    pred = SyncSignal(e=np.zeros(3), w=np.array([0.1, 0.0, 0.0]), w_dot=np.zeros(3), z=np.zeros(0))
    _, effort, _ = step(law, own, desired(), pred=pred)
    d_eps = -0.1  # eps_2 - eps_1 = 2 w_2 - w_1 - w_3 on x
    # E = 0, E' = beta d_eps; c^-1 r = beta d_eps; c^-1 (u' - c' q') = x_d'' + Lambda E'
    expected_x = 2.0 * (0.1 + 2.0 * 1.0 * d_eps) + 3.0 * (1.0 * d_eps) + 7.0 * d_eps
    assert effort.tau[0] == pytest.approx(expected_x, rel=1e-12) and effort.terms.d_eps[2] == 0.0


def test_the_adaptive_mass_moves_along_c_inv_accel_times_c_inv_r():
    law = AdaptiveFormationSynchronizationLaw(
        1, Topology.ring(3), gains={**GAINS, "gamma": 0.1}, dt=DT, model=MobileModel(0.0, 0.5)
    )
    own = AgentState(q=np.array([0.9, 2.1, 0.0]), v=np.array([0.4, -0.3, 0.0]))
    _, effort, state = step(law, own, desired())
    after = law.update(state, effort)
    assert after.mass == pytest.approx(DT * 0.1 * effort.terms.accel * effort.terms.s, rel=1e-12)
    assert np.array_equal(after.integral, DT * effort.terms.d_eps) and after.bearing[0] == effort.terms.bearing


def test_a_differential_drive_gets_wheel_torques():
    law = FormationSynchronizationLaw(
        1, Topology.ring(3), gains=GAINS, dt=DT, model=MobileModel(9.0, 0.26, wheel_radius=0.0975, half_track=0.165)
    )
    own = AgentState(q=np.array([0.9, 2.1, 0.0]), v=np.array([0.4, -0.3, 0.0]))
    _, effort, _ = step(law, own, desired())
    assert effort.tau.shape == (2,)
