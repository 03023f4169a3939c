"""The nonlinear-dynamics paper's pieces, pure (no ROS): Stribeck friction, the batched planar arm,
the variational matrix, and each controller's Lyapunov function along a run (paper (11)-(28))."""

import numpy as np
import pinocchio as pin
import pytest
import yaml

from support import SCENARIOS
from sync_control.core.master_slave.adaptive import AdaptiveMasterSlaveSynchronization
from sync_control.core.master_slave.mrac_pd import MRACPD, lyapunov_p
from sync_control.core.master_slave.robust import RobustSynchronization
from sync_control.core.planar import PlanarArmBatch
from sync_control.core.regressors import PinocchioRegressor
from sync_control.core.urdf import robot_model
from sync_sim.plants.arm import Manipulator, read_urdf
from sync_sim.plants.friction import StribeckFriction
from sync_tools.analysis.config import check_case, with_value
from sync_tools.analysis.systems import build_system

CASES = yaml.safe_load((SCENARIOS / "analysis" / "paper_assumed.yaml").read_text())["cases"]


def model_of(name: str) -> pin.Model:
    return pin.Model(robot_model(read_urdf(name)))


def test_stribeck_friction_and_its_slope():
    """tau_f = [F_c + (F_s - F_c) exp(-(v/v_s)^2)] tanh(v/eps) + F_v v; its slope against central
    differences; F_s = F_c is Coulomb plus viscous; the break-away peak exceeds the sliding level."""
    f = StribeckFriction.of(viscous=0.5, coulomb=0.3, static=0.8, stribeck_velocity=0.1, smoothing=0.01)
    v = np.linspace(-1.0, 1.0, 401)
    slope = (f.torque(v + 1e-7) - f.torque(v - 1e-7)) / 2e-7
    assert np.max(np.abs(f.slope(v) - slope)) < 1e-5
    plain = StribeckFriction.of(viscous=0.5, coulomb=0.3, smoothing=0.01)
    assert np.allclose(plain.torque(v), 0.3 * np.tanh(v / 0.01) + 0.5 * v, rtol=0, atol=1e-15)
    assert f.torque(0.03) > 0.75 and f.torque(1.0) == pytest.approx(0.3 + 0.5, abs=1e-3)
    with pytest.raises(ValueError, match="smoothing"):
        StribeckFriction.of(smoothing=0.0)


def test_the_arm_plant_takes_stribeck_friction():
    """kind arm with `static` (F_s != F_c): q'' is ABA of tau minus the Stribeck torque (smoothing =
    coulomb_velocity), and its one-step Jacobian in q' matches central differences."""
    arm = Manipulator(
        read_urdf("paper_2link"), viscous=0.3, coulomb=0.5, static=1.0, coulomb_velocity=0.05, stribeck_velocity=0.1
    )
    friction = StribeckFriction.of(viscous=0.3, coulomb=0.5, static=1.0, stribeck_velocity=0.1, smoothing=0.05)
    q, v, tau = np.array([0.3, -0.2]), np.array([0.05, -0.4]), np.array([1.0, 2.0])
    data = arm.model.createData()
    expected = pin.aba(arm.model, data, q, v, tau - friction.torque(v))
    assert np.max(np.abs(arm.acceleration(0.0, q, v, tau) - expected)) < 1e-12
    _, a_v, _ = arm.acceleration_jacobian(0.0, q, v, tau)
    fd = np.array(
        [(arm.acceleration(0.0, q, v + e, tau) - arm.acceleration(0.0, q, v - e, tau)) / 2e-7 for e in np.eye(2) * 1e-7]
    ).T
    assert np.max(np.abs(a_v - fd)) < 1e-6
    assert arm.config()["static"] == [1.0, 1.0] and arm.config()["stribeck_velocity"] == 0.1


@pytest.mark.parametrize("name", ["paper_2link", "paper_3link"])
def test_the_batched_planar_arm_is_pinocchio_and_takes_complex_steps(name):
    """PlanarArmBatch's q'' equals pinocchio.aba at random states (the 2-link closed form and the
    general path), and Im f(q + i h dq) / h is Pinocchio's analytic dq''/dq dq."""
    model = model_of(name)
    data, batch, n = model.createData(), PlanarArmBatch(model), model.nv
    rng = np.random.default_rng(3)
    q, v, tau = (rng.uniform(-3, 3, (20, n)) for _ in range(3))
    aba = np.array([pin.aba(model, data, *x) for x in zip(q, v, tau)])
    assert np.max(np.abs(batch.acceleration(q, v, tau) - aba)) < 1e-11
    dq = rng.standard_normal(n)
    step = batch.acceleration(q[0] + 1e-20j * dq, v[0] + 0j, tau[0] + 0j).imag / 1e-20
    pin.computeABADerivatives(model, data, q[0], v[0], tau[0])
    assert np.max(np.abs(step - data.ddq_dq @ dq)) < 1e-10


def test_the_opcl_loops_variational_matrix_matches_finite_differences():
    """systems.OPCLSystem.jacobian (Pinocchio's ABA derivatives, the limiter's and friction's
    slopes) against central differences of the vector field, and the batch's vector field equals
    the per-point Pinocchio one."""
    case = with_value(check_case(CASES["opcl_swing"]), "friction.viscous", 1.0)
    system = build_system([case])
    rng = np.random.default_rng(5)
    for _ in range(5):
        x, t = rng.uniform(-2, 2, 4), float(rng.uniform(0, 2))
        fd = np.array(
            [(system.rhs_point(0, t, x + e) - system.rhs_point(0, t, x - e)) / 2e-6 for e in np.eye(4) * 1e-6]
        ).T
        assert np.max(np.abs(system.jacobian(0, t, x) - fd)) < 1e-6 * max(1.0, np.abs(fd).max())
        assert np.max(np.abs(system.rhs(np.array([t]), x[None])[0] - system.rhs_point(0, t, x))) < 1e-12


def _rk4(f, x, h, steps):
    out = [x]
    for k in range(steps):
        t = k * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


def test_mrac_pd_lyapunov_function_never_increases_on_a_matched_plant():
    """(11)-(15) with k_0 on r and k_2' on q_s' (module docstring): on a joint q'' = beta tau - a q'
    - c q the ideal gains exist and V = eps^T P eps + beta sum k~^2/lambda has V' = -eps^T Q eps.
    Along a 20 s RK4 run V never increases (to 1e-9 relative) and the model-following error's RMS
    over the last 5 s is below a third of the first 5 s's (Barbalat: eps -> 0, slowly, as the gains
    converge without persistent excitation of all three)."""
    zeta, wn, beta, a, c = 0.8, 4.0, 2.0, 0.5, 3.0
    p = lyapunov_p(zeta, wn)
    law = MRACPD(
        zeta=np.array([zeta]),
        omega_n=np.array([wn]),
        rates=np.array([[20.0], [20.0], [20.0]]),
        p=np.array([p[0, 1], p[1, 1]]),
    )
    k_star = np.array([[wn**2 / beta], [(c - wn**2) / beta], [(a - 2 * zeta * wn) / beta]])

    def f(t, x):
        r = np.array([np.sin(1.3 * t) + 0.5 * np.sin(0.4 * t)])
        q, v, qm, vm, k = x[0:1], x[1:2], x[2:3], x[3:4], x[4:7].reshape(3, 1)
        tau = law.torque(r, q, v, k)
        acc = beta * tau - a * v - c * q
        return np.concatenate((v, acc, vm, law.model_acceleration(r, qm, vm), law.gain_rates(r, qm, vm, q, v).ravel()))

    xs = _rk4(f, np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 1e-3, 20000)
    v = np.array([law.lyapunov(x[2:3], x[3:4], x[0:1], x[1:2], x[4:7].reshape(3, 1), k_star, beta, p)[0] for x in xs])
    assert np.all(np.diff(v) <= 1e-9 * v[0]), np.max(np.diff(v))
    error = xs[:, 2] - xs[:, 0]
    first, last = np.sqrt(np.mean(error[:5000] ** 2)), np.sqrt(np.mean(error[-5000:] ** 2))
    assert last < first / 3, (first, last)


def _arm_pair():
    master, slave = model_of("paper_3link"), model_of("paper_3link")
    for m in (master, slave):
        m.gravity = pin.Motion(np.array([0.0, 0.0, -9.80665]), np.zeros(3))
    tool = slave.getFrameId("tool")
    frame = slave.frames[tool]
    slave.inertias[frame.parentJoint] = slave.inertias[frame.parentJoint] + frame.placement.act(
        pin.Inertia.FromSphere(1.0, 0.02)
    )
    return master, slave


def test_adaptive_synchronization_lyapunov_function_never_increases_and_the_slave_converges():
    """(22)-(24), e = q_s - q_m: the master runs exactly on harmonic joint goals (its state and
    acceleration given), the slave (carrying an unknown 1 kg payload, P^(0) = the URDF's) starts
    0.3 rad away. V = 1/2 s^T M s + 1/2 e^T (K_p + r K_v) e + 1/2 P~^T Gamma^-1 P~ never increases
    (to 1e-7 relative, RK4 at 1 ms), and the end-effector path converges to the master's: its
    distance in the last second is below 5 % of its start (C3, Fig. 5; 2.9 % measured, from 168 mm)."""
    master, slave = _arm_pair()
    data = slave.createData()
    regressor = PinocchioRegressor(model_of("paper_3link"))
    regressor.model.gravity = pin.Motion(np.array([0.0, 0.0, -9.80665]), np.zeros(3))
    true_p = PinocchioRegressor(slave).theta()
    law = AdaptiveMasterSlaveSynchronization(
        regressor, r=5.0, kp=np.full(3, 100.0), kv=np.full(3, 20.0), gamma=np.full(true_p.size, 0.5)
    )
    amp, w = np.array([0.6, 0.5, 0.4]), np.pi

    def master_motion(t):
        return amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)

    def f(t, x):
        q, v, p_hat = x[:3], x[3:6], x[6:]
        qm, vm, am = master_motion(t)
        tau, y, s = law.torque(q, v, p_hat, qm, vm, am)
        return np.concatenate((v, pin.aba(slave, data, q, v, tau), law.estimate_rate(y, s)))

    x0 = np.concatenate(([0.3, -0.3, 0.2], np.zeros(3), regressor.theta()))
    h, steps = 1e-3, 5000
    xs = _rk4(f, x0, h, steps)
    v = []
    for k, x in enumerate(xs):
        qm, vm, _ = master_motion(k * h)
        inertia = pin.crba(slave, data, x[:3])
        inertia = np.triu(inertia) + np.triu(inertia, 1).T
        v.append(law.lyapunov(inertia, x[:3], x[3:6], qm, vm, x[6:] - true_p))
    v = np.array(v)
    assert np.all(np.diff(v) <= 1e-7 * v[0]), np.max(np.diff(v))
    tool = slave.getFrameId("tool")

    def tip(model, q):
        d = model.createData()
        pin.framesForwardKinematics(model, d, q)
        return d.oMf[tool].translation.copy()

    gap = np.array(
        [
            np.linalg.norm(tip(slave, x[:3]) - tip(master, master_motion(100 * k * h)[0]))
            for k, x in enumerate(xs[::100])
        ]
    )
    assert gap[-10:].max() < 0.05 * gap[0], (gap[0], gap[-10:].max())


@pytest.mark.parametrize("disturbance", [0.0, 3.0])
def test_robust_synchronization_keeps_its_bound_under_a_bounded_model_error(disturbance):
    """(25)-(28): with |Delta| <= rho_0 injected (a sum of sines per joint), V = 1/2 s^T M s
    obeys V' <= -s^T K s + epsilon, so limsup |s|^2 <= epsilon m_max / (k m_min); asserted over the
    last second of a 4 s run. With Delta = 0 the same bound holds, and |s| ends below it."""
    model = model_of("paper_3link")
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.80665]), np.zeros(3))
    data = model.createData()
    regressor = PinocchioRegressor(model)
    k, eps = 20.0, 0.01
    law = RobustSynchronization(
        regressor,
        regressor.theta(),
        delta=5.0,
        k=np.full(3, k),
        rho0=max(disturbance * np.sqrt(3), 1e-3),
        rho1=0.0,
        epsilon=eps,
    )
    amp, w = np.array([0.5, 0.4, 0.3]), np.pi

    def f(t, x):
        q, v = x[:3], x[3:]
        qd, vd, ad = amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)
        tau, _ = law.torque(q, v, qd, vd, ad)
        delta = disturbance * np.sin(np.array([2.0, 3.1, 4.7]) * t + 0.3)
        return np.concatenate((v, pin.aba(model, data, q, v, tau - delta)))

    h = 1e-3
    xs = _rk4(f, np.array([0.2, -0.2, 0.1, 0.0, 0.0, 0.0]), h, 4000)
    t = np.arange(len(xs)) * h
    qd, vd = amp * np.sin(w * t[:, None]), amp * w * np.cos(w * t[:, None])
    s = (xs[:, 3:] - vd) + law.delta * (xs[:, :3] - qd)
    masses = [np.linalg.eigvalsh(pin.crba(model, data, x[:3])) for x in xs[::200]]
    m_min, m_max = min(m.min() for m in masses), max(m.max() for m in masses)
    bound = np.sqrt(eps * m_max / (k * m_min))
    assert np.linalg.norm(s[-1000:], axis=1).max() <= bound, (np.linalg.norm(s[-1000:], axis=1).max(), bound)
    assert np.linalg.norm(s[0]) > 5 * bound
