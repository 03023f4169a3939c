"""The Ch.3 motion-axis plant (3.17): parameters from physical data, and its dynamics."""

import math

import numpy as np
import pytest

from sync_sim.plants.axis import AxisParameters, MotionAxis, ch3_pcb_drill_axes
from sync_sim.plants.disturbances import EffortPulse, disturbance_at
from sync_sim.plants.integrators import step_rk4, step_semi_implicit_euler

G0 = 9.80665


def make(**overrides) -> AxisParameters:
    data = dict(
        rotor_inertia_kgm2=3e-5,
        load_mass_kg=12.0,
        screw_lead_m=0.005,
        screw_inertia_kgm2=1e-5,
        torque_constant_Nm_per_A=0.4,
        viscous_Nms_per_rad=2e-4,
        coulomb_Nm=0.04,
        coulomb_velocity_rad_s=0.1,
        gravity_load_kg=5.0,
        current_limit_A=6.0,
    )
    data.update(overrides)
    return AxisParameters(**data)


def test_H_C_G_Fc_against_hand_computation():
    p = make()
    r = 0.005 / (2 * math.pi)  # 7.9577e-4 m/rad
    j = 3e-5 + 1e-5 + 12.0 * r * r  # 4.7599e-5 kg m^2
    assert p.reflected_inertia_kgm2 == pytest.approx(j, rel=1e-12)
    assert p.H == pytest.approx(1.18998e-4, rel=1e-5)  # J / K_t in A s^2/rad
    assert p.C == pytest.approx(2e-4 / 0.4, rel=1e-12)
    assert p.G == pytest.approx(5.0 * G0 * r / 0.4, rel=1e-12)
    assert p.G == pytest.approx(0.097549, rel=1e-5)
    assert p.F_c == pytest.approx(0.1, rel=1e-12)


@pytest.mark.parametrize(
    "field, bad",
    [
        ("rotor_inertia_kgm2", 0.0),
        ("rotor_inertia_kgm2", math.nan),
        ("load_mass_kg", -1.0),
        ("screw_lead_m", 0.0),
        ("screw_inertia_kgm2", math.inf),
        ("torque_constant_Nm_per_A", 0.0),
        ("viscous_Nms_per_rad", -1e-6),
        ("coulomb_Nm", math.nan),
        ("coulomb_velocity_rad_s", 0.0),
        ("gravity_load_kg", -0.1),
        ("gravity_load_kg", 13.0),
        ("current_limit_A", 0.0),
        ("current_limit_A", math.nan),
        ("load_mass_kg", "12"),
        ("load_mass_kg", True),
    ],
)
def test_invalid_parameters_are_refused_naming_the_field(field, bad):
    with pytest.raises(ValueError, match=field):
        make(**{field: bad})


def test_infinite_current_limit_means_no_saturation():
    axis = MotionAxis(make(current_limit_A=math.inf, gravity_load_kg=0.0, coulomb_Nm=0.0))
    assert axis.acceleration(0.0, 0.0, 0.0, 1e6) == pytest.approx(1e6 / axis.params.H)


def test_acceleration_at_rest_with_gravity_and_holding_current():
    p = make()
    axis = MotionAxis(p)
    a = axis.acceleration(0.0, np.zeros(1), np.zeros(1), 0.0)
    assert a.shape == (1,)
    assert a[0] == pytest.approx(-p.G / p.H)  # the unheld z axis falls
    assert axis.acceleration(0.0, 0.0, 0.0, p.G) == pytest.approx(0.0, abs=1e-9)
    # tau and d may be 1-element arrays (a JointState effort, disturbance_at's result)
    a = axis.acceleration(0.0, np.zeros(1), np.zeros(1), np.array([p.G]), np.zeros(1))
    assert a[0] == pytest.approx(0.0, abs=1e-9)


def test_float_state_gives_the_same_acceleration_as_a_float():
    axis = MotionAxis(make())
    for v, tau, d in ((0.0, 0.0, 0.0), (3.0, 2.0, 1.0), (-0.05, 9.0, -1.0)):
        a = axis.acceleration(0.0, 1.0, v, tau, d)
        assert isinstance(a, float)
        assert a == axis.acceleration(0.0, np.array([1.0]), np.array([v]), tau, np.array([d]))[0]


def test_saturation_applies_to_command_plus_disturbance():
    axis = MotionAxis(make(gravity_load_kg=0.0))
    assert axis.applied_effort(100.0) == 6.0
    assert axis.applied_effort(-100.0) == -6.0
    assert axis.applied_effort(6.0, 1.0) == 6.0  # the offset cannot exceed the drive
    assert axis.applied_effort(6.0, -1.0) == 5.0  # but it can pull a saturated command
    assert axis.acceleration(0.0, 0.0, 0.0, 100.0) == pytest.approx(6.0 / axis.params.H)


def test_coulomb_friction_is_smooth_and_odd():
    p = make(gravity_load_kg=0.0, viscous_Nms_per_rad=0.0)
    axis = MotionAxis(p)
    for v in (0.01, 0.1, 5.0):
        plus = axis.acceleration(0.0, 0.0, v, 0.0)
        assert plus == pytest.approx(-p.F_c * math.tanh(v / 0.1) / p.H)
        assert axis.acceleration(0.0, 0.0, -v, 0.0) == pytest.approx(-plus)
    assert axis.acceleration(0.0, 0.0, 0.0, 0.0) == 0.0


def _coast(axis, v0, t_end, dt=2.5e-4):
    q, v = np.zeros(1), np.array([v0])
    f = lambda t, q, v: axis.acceleration(t, q, v, 0.0)
    for k in range(round(t_end / dt)):
        q, v = step_rk4(f, k * dt, q, v, dt, 4)
    return q[0], v[0]


def test_free_deceleration_under_viscous_friction_matches_closed_form():
    p = make(gravity_load_kg=0.0, coulomb_Nm=0.0)
    lam = p.C / p.H  # 1 / mechanical time constant, 1/s
    v0, t = 50.0, 0.5
    q, v = _coast(MotionAxis(p), v0, t)
    assert v == pytest.approx(v0 * math.exp(-lam * t), rel=1e-10)
    assert q == pytest.approx(v0 / lam * (1 - math.exp(-lam * t)), rel=1e-10)


def test_deceleration_with_viscous_and_coulomb_friction_matches_closed_form():
    # While x' >> v_s, tanh = 1: H v' = -C v - F_c, so v = (v0 + F_c/C) e^{-lam t} - F_c/C.
    p = make(gravity_load_kg=0.0)
    lam, v_inf = p.C / p.H, p.F_c / p.C
    v0, t = 50.0, 0.03
    q, v = _coast(MotionAxis(p), v0, t)
    assert v > 5.0  # still far above v_s = 0.1 rad/s
    assert v == pytest.approx((v0 + v_inf) * math.exp(-lam * t) - v_inf, rel=1e-10)
    assert q == pytest.approx((v0 + v_inf) / lam * (1 - math.exp(-lam * t)) - v_inf * t, rel=1e-10)


def test_ch3_pcb_drill_axes_are_heterogeneous_and_physical():
    x, y, z = ch3_pcb_drill_axes()
    # one motor, one drive and one screw pitch on every axis (the book: equal pitch)
    for p in (x, y, z):
        assert p.screw_lead_m == x.screw_lead_m
        assert p.torque_constant_Nm_per_A == x.torque_constant_Nm_per_A
        assert p.rotor_inertia_kgm2 == x.rotor_inertia_kgm2
        assert p.current_limit_A == x.current_limit_A
    # x carries y carries z: strictly decreasing moved mass and inertia
    assert x.load_mass_kg > y.load_mass_kg > z.load_mass_kg > 0
    assert x.H > y.H > z.H
    assert x.H / z.H > 1.3
    # inside the book's own bound |K_H - H| <= Delta_H of (3.27): H in [1.59, 4.77]e-4 A s^2/rad
    for p in (x, y, z):
        assert 1.59e-4 <= p.H <= 4.77e-4
    # only the vertical axis has gravity, and it lifts no more than it moves
    assert x.G == y.G == 0.0
    assert 0.0 < z.G and z.gravity_load_kg <= z.load_mass_kg
    # hand check of z: J = 1.4e-4 + pi 7850 0.2 0.016^4 / 32 + 3 (0.01 / 2 pi)^2
    r = 0.01 / (2 * math.pi)
    j_z = 1.4e-4 + math.pi * 7850 * 0.2 * 0.016**4 / 32 + 3.0 * r * r
    assert z.H == pytest.approx(j_z / 0.5, rel=1e-12)
    assert z.G == pytest.approx(3.0 * G0 * r / 0.5, rel=1e-12)
    # friction stiffness F_c / (H v_s) inside RK4 and Euler stability at h = 0.25 ms / 4
    for p in (x, y, z):
        assert p.F_c / (p.H * p.coulomb_velocity_rad_s) * 0.25e-3 / 4 < 1.0


def test_book_disturbance_pulse_drives_axis_3_only_inside_its_window():
    pulses = [EffortPulse(agent=3, start_s=0.090, end_s=0.130, amplitude=1.0)]
    z = MotionAxis(ch3_pcb_drill_axes()[2])
    hold = z.params.G
    for t, expected in ((0.0899, 0.0), (0.090, 1.0), (0.1299, 1.0), (0.130, 0.0)):
        d = disturbance_at(pulses, 3, t, z.n_dof)
        assert z.acceleration(t, 0.0, 0.0, hold, d) == pytest.approx(expected / z.params.H)
        assert disturbance_at(pulses, 1, t, 1)[0] == 0.0


@pytest.mark.parametrize("step", [step_rk4, step_semi_implicit_euler])
def test_friction_stiffness_is_stable_at_the_book_period_with_4_substeps(step):
    # Every axis coasts to rest under friction near v = 0, where F_c tanh(v / v_s) is stiffest.
    for p in ch3_pcb_drill_axes():
        axis = MotionAxis(p)
        f = lambda t, q, v: axis.acceleration(t, q, v, p.G)  # gravity held
        q, v = 0.0, 20.0
        for k in range(4000):  # 1 s at 4 kHz
            q, v = step(f, k * 2.5e-4, q, v, 2.5e-4, 4)
        assert abs(v) < 1e-3 and isinstance(v, float)
