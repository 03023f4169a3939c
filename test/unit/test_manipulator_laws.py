"""Model-based (4.12) and adaptive (5.13-5.16) synchronization: reductions, hand values, closed loops.

The closed loops are the book's Sec 5.5 simulation in-process: four planar 2-link arms (l = 0.3 m,
m = 1 kg) on a ring, Cartesian coupling with c = [6, 5, 5, 6], x_d = x(0) + (x(f) - x(0))(1 - e^-t)
(5.33), the book's gains (Lambda 10, beta 100, k_r 1, K_eps 1, Gamma 0.1), the unstated angle
phi = 0.1 rad, bases so that the tool is on x_d(0) at the Table 5.3 joints. The adaptive runs
start there (the book's e(0) = 0); the model-based run starts each arm 5-20 mrad off those joints
so that e(0) and eps(0) are not zero. (From that start the adaptive law with the book's beta = 100,
Gamma = 0.1 diverges at 1 kHz: its estimator's speed grows with |Y|^2, and Y holds q''_r, which
carries beta (eps_i' - eps_{i-1}'), so the explicit update becomes unstable. It is a sampling
limit, not the law's: the continuous-time V is non-increasing.) Control period 1 ms (not in the
book), plant integrated with RK4 on pinocchio.aba with the torque held over a period.
"""

import numpy as np
import pinocchio as pin
import pytest

from sync_control.core.laws import build_law
from sync_control.core.laws.manipulator import (
    AdaptiveSynchronizationLaw,
    SynchronizationState,
    build_model,
    lyapunov_function,
    resolve_model,
)
from sync_control.core.signals import AgentState, Desired
from sync_control.core.topology import Topology
from sync_control.core.urdf import robot_model
from sync_sim.plants.arm import read_urdf

BOOK_GAINS = {"beta": 100.0, "lam": 10.0, "k_eps": 1.0, "k_r": 1.0}
THETA = np.array([0.12, 0.03, 0.045])  # (5.34), l = 0.3 m, m = 1 kg
THETA_HAT_0 = [0.042667, 0.010667, 0.016]  # l = 0.2 m, m = 0.8 kg (Sec 5.5)
DT = 1e-3


def desired(x, x_dot, x_ddot, c):
    n = len(x)
    return Desired(
        x=np.asarray(x, float),
        x_dot=np.asarray(x_dot, float),
        x_ddot=np.asarray(x_ddot, float),
        c=np.full(n, float(c)),
        c_dot=np.zeros(n),
        c_ddot=np.zeros(n),
    )


def model_of(config, urdf=None, n_dof=1):
    """build_model of the resolved config (theta fitted to the URDF where not given)."""
    robot = robot_model(read_urdf(urdf)) if urdf else None
    return build_model(resolve_model(config, robot, n_dof), robot, n_dof)


def crs_law(name, gains, index=1, n=3, theta=None):
    config = {"regressor": "crs_a460"} | ({"theta": theta} if theta is not None else {})
    return build_law(name, index, Topology.ring(n), 3, gains, dt=DT, model=model_of(config, "crs_a460_3dof", 3))


def test_no_coupling_is_plain_slotine_li():
    """beta = K_eps = 0: tau = Y(q, q', x_d' + Lambda e, x_d'' + Lambda e') theta + K_r (e' + Lambda e),
    whatever the neighbours do and whatever the constant c."""
    gains = {"beta": 0.0, "k_eps": 0.0, "lam": 5.0, "k_r": [80.0, 80.0, 100.0]}
    law = crs_law("model_based_synchronization", gains)
    rng = np.random.default_rng(1)
    state = law.initial_state()
    for _ in range(20):
        q, v, x, x_dot, x_ddot = rng.normal(size=(5, 3))
        own, d = AgentState(q=q, v=v), desired(x, x_dot, x_ddot, c=2.5)
        neighbour = law.signal(state, AgentState(*rng.normal(size=(2, 3))), desired(*rng.normal(size=(3, 3)), c=0.7))
        effort = law.effort(state, own, d, law.signal(state, own, d), neighbour, neighbour)
        tau, state = effort.tau, law.update(state, effort)
        e, e_dot = x - q, x_dot - v
        y = law.model.regressor(q, v, x_dot + 5.0 * e, x_ddot + 5.0 * e_dot)
        expected = y @ law.model.theta + np.array([80.0, 80.0, 100.0]) * (e_dot + 5.0 * e)
        assert tau == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_equal_weighted_errors_make_the_coupling_vanish():
    """All agents with the same w and w': eps = 0, the coupled law equals the uncoupled one and its
    integral stays zero."""
    coupled = crs_law("adaptive_synchronization", BOOK_GAINS | {"gamma": 0.3})
    alone = crs_law("adaptive_synchronization", BOOK_GAINS | {"gamma": 0.3, "beta": 0.0, "k_eps": 0.0})
    rng = np.random.default_rng(2)
    s_coupled, s_alone = coupled.initial_state(), alone.initial_state()
    for _ in range(10):
        q, v, x, x_dot, x_ddot = rng.normal(size=(5, 3))
        own, d = AgentState(q=q, v=v), desired(x, x_dot, x_ddot, c=2.0)
        sig = coupled.signal(s_coupled, own, d)
        same = type(sig)(e=sig.e / 2.0, w=sig.w.copy(), w_dot=sig.w_dot.copy(), z=sig.z)
        a = coupled.effort(s_coupled, own, d, sig, same, same)
        b = alone.effort(s_alone, own, d, alone.signal(s_alone, own, d), None, None)
        assert a.tau == pytest.approx(b.tau, rel=1e-13, abs=1e-13)
        s_coupled, s_alone = coupled.update(s_coupled, a), alone.update(s_alone, b)
    assert s_coupled.integral.tolist() == [0.0, 0.0, 0.0]
    assert s_coupled.theta == pytest.approx(s_alone.theta, rel=1e-13)


def test_one_axis_against_hand_derivation():
    """Agent 2 of 3, one CNC axis (theta = [H, C]), c = 2, c' = 0.5, c'' = 0.1, after one step of
    integration; every term of (4.8)-(4.12) and (4.31) written out."""
    model = model_of({"regressor": "axis", "theta": [0.3, 0.05]})
    gains = {"beta": 4.0, "lam": 3.0, "k_eps": 2.0, "k_r": 7.0, "gamma": 0.5}
    law = build_law("adaptive_synchronization", 2, Topology.ring(3), 1, gains, dt=0.01, model=model)
    state = law.initial_state()
    d = Desired(
        x=np.array([1.0]),
        x_dot=np.array([0.4]),
        x_ddot=np.array([-0.2]),
        c=np.array([2.0]),
        c_dot=np.array([0.5]),
        c_ddot=np.array([0.1]),
    )
    own = AgentState(q=np.array([0.9]), v=np.array([0.1]))
    pred = law.signal(state, AgentState(q=np.array([0.95]), v=np.array([0.5])), d)  # w = 0.1, w' = 0.025 + 2 * -0.1
    succ = law.signal(state, AgentState(q=np.array([0.8]), v=np.array([0.2])), d)  # w = 0.4, w' = 0.1 + 0.4
    sig = law.signal(state, own, d)
    e, e_dot = 0.1, 0.3
    w, w_dot = 2.0 * e, 0.5 * e + 2.0 * e_dot
    eps, eps_prev = w - 0.4, 0.1 - w
    eps_dot, eps_prev_dot = w_dot - 0.5, -0.175 - w_dot
    for integral in (0.0, 0.01 * (eps - eps_prev)):  # step 1 with Int = 0, step 2 with one Euler step
        big_e = w + 4.0 * integral
        big_e_dot = w_dot + 4.0 * (eps - eps_prev)
        u = 2.0 * 0.4 + 0.5 * e + 4.0 * (eps - eps_prev) + 3.0 * big_e
        u_dot = 0.5 * 0.4 + 2.0 * -0.2 + 0.1 * e + 0.5 * e_dot + 4.0 * (eps_dot - eps_prev_dot) + 3.0 * big_e_dot
        v_r, a_r = u / 2.0, (u_dot - 0.5 * 0.1) / 2.0
        theta = state.theta
        tau = theta[0] * a_r + theta[1] * v_r + 7.0 * (v_r - 0.1) + 2.0 * 2.0 * (eps - eps_prev)
        effort = law.effort(state, own, d, sig, pred, succ)
        assert effort.tau[0] == pytest.approx(tau, rel=1e-13)
        state = law.update(state, effort)
        assert state.theta == pytest.approx(theta + 0.01 * 0.5 * np.array([a_r, v_r]) * (v_r - 0.1), rel=1e-13)
        assert state.integral[0] == pytest.approx(integral + 0.01 * (eps - eps_prev), rel=1e-13)


def test_open_chain_ends_have_zero_eps_outside():
    model = model_of({"regressor": "axis", "theta": [1.0, 0.0]})
    law = build_law("model_based_synchronization", 1, Topology.chain(3), 1, BOOK_GAINS, dt=DT, model=model)
    d, own = desired([1.0], [0.0], [0.0], c=1.0), AgentState(q=np.array([0.0]), v=np.array([0.0]))
    state = law.initial_state()
    succ = law.signal(state, AgentState(q=np.array([0.5]), v=np.array([0.0])), d)
    sig = law.signal(state, own, d)
    effort = law.effort(state, own, d, sig, None, succ)
    assert effort.terms.eps.tolist() == [0.5] and effort.terms.d_eps.tolist() == [0.5]  # eps_0 := 0
    assert law.update(state, effort).integral[0] == pytest.approx(DT * 0.5)


def test_projection_keeps_the_estimate_in_its_box():
    model = model_of({"regressor": "axis", "theta": [0.5, 0.0], "theta_min": [0.2, -0.1], "theta_max": [1.0, 0.1]})
    law = build_law("adaptive_synchronization", 1, Topology.ring(2), 1, BOOK_GAINS | {"gamma": 1e3}, dt=DT, model=model)
    d = desired([0.0], [5.0], [50.0], c=1.0)
    state = law.initial_state()
    for k in range(200):
        own = AgentState(q=np.array([-0.1 * k]), v=np.array([-1.0]))
        state = law.update(state, law.effort(state, own, d, law.signal(state, own, d), None, None))
    assert state.theta.tolist() == [1.0, 0.1]  # pushed up, clipped at theta_max


def test_build_law_needs_model_and_dt():
    with pytest.raises(ValueError, match="law.model: law adaptive_synchronization needs a model"):
        build_law("adaptive_synchronization", 1, Topology.ring(2), 1, {}, dt=DT)
    model = model_of({"regressor": "axis", "theta": [1.0, 0.0]})
    with pytest.raises(ValueError, match="dt: law model_based_synchronization needs the control period dt > 0"):
        build_law("model_based_synchronization", 1, Topology.ring(2), 1, {}, model=model)
    with pytest.raises(ValueError, match="law.gains \\(agent 1\\): lam: 0.0 outside the allowed range"):
        build_law("model_based_synchronization", 1, Topology.ring(2), 1, {"lam": 0.0}, dt=DT, model=model)
    assert all(s.ring_uniform for s in AdaptiveSynchronizationLaw.parameters if s.name in ("beta", "lam", "k_eps"))
    assert not any(s.ring_uniform for s in AdaptiveSynchronizationLaw.parameters if s.name in ("k_r", "gamma"))


def test_cartesian_closed_loop_is_the_books_error_equation():
    """(4.13/5.17) in joint coordinates: with the true theta, H s_q' + C s_q + J^T (K_r c^-1 r +
    c K_eps (eps_i - eps_{i-1})) = 0 along the plant's motion, s_q = J^-1 c^-1 r, with s_q' taken by
    central differences along (q, q', q'') and t. It holds only if the law's q''_r is the exact
    time derivative of its q'_r: u' (with the neighbours' w'), J' and J^-1 all enter."""
    robot = robot_model(read_urdf("planar_2link"))
    data = robot.createData()
    model = model_of(
        {
            "regressor": "two_link_planar",
            "task": "cartesian",
            "frame": "tool",
            "axes": [0, 1],
            "base": [0.1, -0.2, 0.0],
        },
        "planar_2link",
        2,
    )
    gains = {"beta": 20.0, "lam": 4.0, "k_eps": 3.0, "k_r": 2.0}
    law = build_law("model_based_synchronization", 1, Topology.ring(2), 2, gains, dt=DT, model=model)
    q, v = np.array([0.7, 1.2]), np.array([0.4, -0.9])
    x_d = lambda t: (
        np.array([0.2, 0.3]) + np.array([0.5, -0.2]) * t + np.array([-1.0, 0.7]) * t * t,
        np.array([0.5, -0.2]) + 2 * np.array([-1.0, 0.7]) * t,
        2 * np.array([-1.0, 0.7]),
    )
    w_n = lambda t: (np.array([0.05, -0.02]) + np.array([0.3, 0.1]) * t, np.array([0.3, 0.1]))
    c = 3.0

    def step(t, q, v, integral):
        """(tau, s_q, J^T f) of the law at time t, state (q, v) and its integral."""
        state = SynchronizationState(integral=integral.copy(), theta=law.model.theta)
        d = desired(*x_d(t), c=c)
        own = AgentState(q=q, v=v)
        sig = law.signal(state, own, d)
        w, w_dot = w_n(t)
        neighbour = type(sig)(e=w / c, w=w, w_dot=w_dot, z=sig.z)
        effort = law.effort(state, own, d, sig, neighbour, neighbour)
        tau, s, eps = effort.tau, effort.terms.s, effort.terms.eps
        jac = law.task_point(own).jacobian
        f = 2.0 * s + c * 3.0 * (eps - (w - sig.w))
        return tau, np.linalg.solve(jac, s), jac.T @ f, 2 * eps

    t0, integral0 = 0.3, np.array([0.01, -0.03])
    tau, s_q, coupling, d_eps = step(t0, q, v, integral0)
    a = pin.aba(robot, data, q, v, tau)
    h = 1e-5
    s_plus = step(t0 + h, q + h * v + h * h / 2 * a, v + h * a, integral0 + h * d_eps)[1]
    s_minus = step(t0 - h, q - h * v + h * h / 2 * a, v - h * a, integral0 - h * d_eps)[1]
    s_q_dot = (s_plus - s_minus) / (2 * h)
    inertia = pin.crba(robot, data, q)
    inertia = np.triu(inertia) + np.triu(inertia, 1).T
    residual = inertia @ s_q_dot + pin.computeCoriolisMatrix(robot, data, q, v) @ s_q + coupling
    assert np.max(np.abs(s_q_dot)) > 1.0  # the error equation is not trivially small here
    assert np.max(np.abs(residual)) < 1e-6


# --- closed loop of the book's four planar arms -------------------------------------------------

R, D, PHI = 5.0, 1.0, 0.1
C = np.array([6.0, 5.0, 5.0, 6.0])


OFFSETS = np.array([[0.01, -0.02], [-0.005, 0.01], [0.02, 0.0], [0.0, -0.015]])  # rad, off Table 5.3


def four_arm_run(law_name, gains, theta=None, duration=5.0, offsets=OFFSETS):
    model = robot_model(read_urdf("planar_2link"))
    data = model.createData()
    side, radius = np.array([-1.0, -1.0, 1.0, 1.0]), np.array([R, R + D, R, R + D])
    angle_f = PHI + np.array([-0.02, -0.02, 0.02, 0.02])
    x0 = np.column_stack([side * radius * np.sin(PHI), radius * np.cos(PHI)])
    xf = np.column_stack([side * radius * np.sin(angle_f), radius * np.cos(angle_f)])
    q0 = np.array([[2 * np.pi / 3, -np.pi / 6]] * 2 + [[2 * np.pi / 3, -np.pi / 3]] * 2)
    tool = model.getFrameId("tool")
    laws = []
    for i in range(4):
        pin.framesForwardKinematics(model, data, q0[i])
        base = np.append(x0[i] - data.oMf[tool].translation[:2], 0.0)
        config = {
            "regressor": "two_link_planar",
            "task": "cartesian",
            "frame": "tool",
            "axes": [0, 1],
            "base": base.tolist(),
        } | ({"theta": theta} if theta is not None else {})
        laws.append(
            build_law(law_name, i + 1, Topology.ring(4), 2, gains, dt=DT, model=model_of(config, "planar_2link", 2))
        )
    law_states = [law.initial_state() for law in laws]
    q = q0 + offsets
    v = np.zeros((4, 2))
    steps = int(round(duration / DT))
    out = {k: np.zeros((steps, 4)) for k in ("e", "eps")}
    out["V"] = np.zeros(steps)
    out["theta"] = np.zeros((steps, 4, 3))

    def accel(q, v, tau):
        return pin.aba(model, data, q, v, tau)

    for k in range(steps):
        decay = np.exp(-k * DT)
        ds = [
            desired(x0[i] + (xf[i] - x0[i]) * (1 - decay), (xf[i] - x0[i]) * decay, -(xf[i] - x0[i]) * decay, C[i])
            for i in range(4)
        ]
        states = [AgentState(q=q[i].copy(), v=v[i].copy()) for i in range(4)]
        sigs = [law.signal(s, x, d) for law, s, x, d in zip(laws, law_states, states, ds)]
        efforts = [
            laws[i].effort(law_states[i], states[i], ds[i], sigs[i], sigs[i - 1], sigs[(i + 1) % 4]) for i in range(4)
        ]
        taus = [e.tau for e in efforts]
        inertia = []
        for i in range(4):
            h = pin.crba(model, data, q[i])
            j_inv = np.linalg.inv(laws[i].task_point(states[i]).jacobian)
            inertia.append(j_inv.T @ (np.triu(h) + np.triu(h, 1).T) @ j_inv)
        adaptive = isinstance(laws[0], AdaptiveSynchronizationLaw)
        out["V"][k] = lyapunov_function(
            inertia,
            [e.terms.s for e in efforts],
            [e.terms.eps for e in efforts],
            [s.integral for s in law_states],
            beta=gains["beta"],
            lam=gains["lam"],
            k_eps=gains["k_eps"],
            theta_tilde=[THETA - s.theta for s in law_states] if adaptive else None,
            gamma=[gains.get("gamma", 1.0)] * 4,
        )
        out["e"][k] = [np.max(np.abs(s.e)) for s in sigs]
        out["eps"][k] = [np.max(np.abs(e.terms.eps)) for e in efforts]
        out["theta"][k] = [s.theta for s in law_states]
        law_states = [law.update(s, e) for law, s, e in zip(laws, law_states, efforts)]
        for i in range(4):
            qi, vi, ti = q[i], v[i], taus[i]
            k1v = accel(qi, vi, ti)
            k2v = accel(qi + DT / 2 * vi, vi + DT / 2 * k1v, ti)
            k3v = accel(qi + DT / 2 * (vi + DT / 2 * k1v), vi + DT / 2 * k2v, ti)
            k4v = accel(qi + DT * (vi + DT / 2 * k2v), vi + DT * k3v, ti)
            q[i] = qi + DT / 6 * (vi + 2 * (vi + DT / 2 * k1v) + 2 * (vi + DT / 2 * k2v) + (vi + DT * k3v))
            v[i] = vi + DT / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return out


@pytest.fixture(scope="module")
def model_based():
    return four_arm_run("model_based_synchronization", BOOK_GAINS)


@pytest.fixture(scope="module")
def adaptive():
    return four_arm_run(
        "adaptive_synchronization", BOOK_GAINS | {"gamma": 0.1}, theta=THETA_HAT_0, offsets=0.0 * OFFSETS
    )


@pytest.fixture(scope="module")
def independent():
    return four_arm_run(
        "adaptive_synchronization",
        BOOK_GAINS | {"gamma": 0.1, "beta": 0.0, "k_eps": 0.0},
        theta=THETA_HAT_0,
        offsets=0.0 * OFFSETS,
    )


def test_model_based_law_converges_and_its_lyapunov_function_does_not_grow(model_based):
    e, eps, v = model_based["e"], model_based["eps"], model_based["V"]
    assert e[0].max() > 5e-3 and eps[0].max() > 5e-3  # the start is off the trajectory and out of sync
    assert e[-1].max() < 1e-3 and eps[-1].max() < 1e-4
    # (4.21): V' <= 0. Sampled at 1 kHz with the torque held over each period, V may only rise by
    # the discretization's share; it does not rise at all here (the tolerance is 1e-9 V(0)).
    assert np.max(np.diff(v)) <= 1e-9 * v[0]
    assert v[-1] < 1e-2 * v[0]


def test_adaptive_law_converges_with_bounded_estimates(adaptive):
    e, eps, theta = adaptive["e"], adaptive["eps"], adaptive["theta"]
    assert e.max() > 5e-3  # x_d' (0) != 0 pulls the arms off the trajectory first (book Fig 5.10: 8-10 mm)
    assert e[-1].max() < 1e-3 and eps[-1].max() < 1e-4
    assert np.all(np.abs(theta) < 3 * THETA.max())
    v = adaptive["V"]  # (5.18) with theta~ = theta - theta_hat
    assert np.max(np.diff(v)) <= 1e-9 * v[0]


def test_synchronization_beats_independent_adaptive_control(adaptive, independent):
    """Book Figs 5.11 vs 5.13: similar tracking, several times smaller synchronization errors."""
    ratio = independent["eps"].max() / adaptive["eps"].max()
    assert ratio > 4.0
    assert adaptive["e"].max() < 1.5 * independent["e"].max()
