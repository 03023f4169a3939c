"""The Ch.8 mobile robots (8.1) and their wheels (Appendix (8.44)-(8.48)), and actuator faults on
every plant kind."""

import math

import numpy as np
import pytest

from sync_control.core.laws.formation import wheel_torques
from sync_sim.plants import (
    MOBILE_PRESETS,
    ActuatorFault,
    DiffDriveRobot,
    PlantSet,
    PointMassRobot,
    build_disturbances,
    build_plant,
    point_mass_config,
    resolve_disturbances,
    resolve_plant,
)
from sync_sim.plants.integrators import step_rk4

P3DX = dict(MOBILE_PRESETS["pioneer_p3dx"])
R_WHEEL, HALF_TRACK, MASS, YAW = P3DX["wheel_radius_m"], P3DX["half_track_m"], P3DX["mass_kg"], P3DX["yaw_inertia_kgm2"]


def mobile(plant="pioneer_p3dx", q=(0.0, 0.0, 0.0), v=None):
    initial = {"q": list(q)} if v is None else {"q": list(q), "v": list(v)}
    return resolve_plant({"kind": "mobile", "plant": plant, "initial": initial}, "agents.3.")


def drive(model, q, v, tau, seconds, dt=0.005, substeps=4, observe=None):
    """RK4 over `seconds` with tau held, at the sim's period and substeps; observe(q, v) each period."""
    for k in range(round(seconds / dt)):
        q, v = step_rk4(lambda t, qk, vk: model.acceleration(t, qk, vk, tau), k * dt, q, v, dt, substeps)
        if observe:
            observe(q, v)
    return q, v


def lateral(q, v) -> float:
    return -v[0] * math.sin(q[2]) + v[1] * math.cos(q[2])


def test_point_mass_under_constant_force_moves_as_f_t2_over_2m():
    plant = mobile({"model": "point_mass", "mass_kg": 2.0, "yaw_inertia_kgm2": 0.1})
    tau = np.array([3.0, -1.0, 0.05])
    q, v = drive(plant.model, plant.q0, plant.v0, tau, 1.0)
    # RK4 integrates a constant acceleration exactly, so only round-off remains (1e-12 relative)
    expected = 0.5 * np.array([3.0 / 2.0, -1.0 / 2.0, 0.05 / 0.1]) * 1.0**2
    assert q == pytest.approx(expected, rel=1e-12)
    assert v == pytest.approx(2.0 * expected, rel=1e-12)


def test_equal_wheel_torques_drive_straight_along_the_heading():
    theta = 0.7
    model = mobile(q=(1.0, 2.0, theta)).model
    q, v = drive(model, np.array([1.0, 2.0, theta]), np.zeros(3), np.array([0.2, 0.2]), 1.0)
    distance = 0.5 * (0.4 / R_WHEEL / MASS) * 1.0**2  # F = (tau_l + tau_r) / r, s = F t^2 / (2 M)
    assert q == pytest.approx([1.0 + distance * math.cos(theta), 2.0 + distance * math.sin(theta), theta], rel=1e-12)
    assert v[2] == 0.0


def test_opposite_wheel_torques_spin_in_place_counter_clockwise_for_a_stronger_right_wheel():
    model = mobile().model
    tau = 0.1
    acc = model.acceleration(0.0, np.zeros(3), np.zeros(3), np.array([-tau, tau]))
    assert acc == pytest.approx([0.0, 0.0, 2.0 * HALF_TRACK * tau / (R_WHEEL * YAW)], rel=1e-14)
    assert acc[2] > 0.0
    q, v = drive(model, np.zeros(3), np.zeros(3), np.array([-tau, tau]), 1.0)
    assert q[:2] == pytest.approx([0.0, 0.0], abs=1e-15) and q[2] == pytest.approx(0.5 * acc[2], rel=1e-12)


def test_no_lateral_slip_over_a_curved_drive():
    model = mobile().model
    worst = []
    q, v = drive(
        model,
        np.zeros(3),
        np.zeros(3),
        np.array([0.2, 0.3]),
        2.0,
        observe=lambda q, v: worst.append(abs(lateral(q, v))),
    )
    assert v[2] > 1.0 and np.hypot(v[0], v[1]) > 1.0  # a real curve: > 1 rad/s and > 1 m/s at the end
    assert max(worst) < 1e-9


def test_the_laws_wheel_map_realizes_a_force_along_the_heading():
    """core.laws.formation.wheel_torques (8.47)/(8.48), through this plant's forward map (8.44)."""
    model = mobile().model
    for theta in (0.0, 0.3, math.pi / 4, 1.2, 2.0, math.pi, -2.5, -math.pi / 2):
        heading = np.array([math.cos(theta), math.sin(theta)])
        tau_q, tau_theta = 4.0 * heading, -0.3
        tau = np.array(wheel_torques(*tau_q, tau_theta, theta, model.wheel_radius_m, model.half_track_m))
        acc = model.acceleration(0.0, np.array([0.0, 0.0, theta]), np.zeros(3), tau)
        assert acc * [MASS, MASS, YAW] == pytest.approx([*tau_q, tau_theta], abs=1e-12)


def central_jacobians(model, q, v, tau, h=1e-6):
    def acc(x, u):
        return model.acceleration(0.0, x[:3], x[3:], u)

    x = np.concatenate([q, v])
    dx = np.column_stack([(acc(x + h * e, tau) - acc(x - h * e, tau)) / (2 * h) for e in np.eye(6)])
    du = np.column_stack([(acc(x, tau + h * e) - acc(x, tau - h * e)) / (2 * h) for e in np.eye(tau.size)])
    return dx[:, :3], dx[:, 3:], du


@pytest.mark.parametrize("preset", ["pioneer_p3dx", "pioneer_point_mass"])
def test_acceleration_jacobians_equal_central_differences(preset):
    model = mobile(preset).model
    rng = np.random.default_rng(1)
    for _ in range(5):
        # a lateral velocity too, so every term of the Jacobian is exercised
        q, v, tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=model.n_effort)
        for exact, approx in zip(model.acceleration_jacobian(0.0, q, v, tau), central_jacobians(model, q, v, tau)):
            assert exact == pytest.approx(approx, rel=1e-7, abs=1e-8)


def test_one_period_jacobians_equal_central_differences_of_the_step_with_a_fault():
    plants = [mobile(), mobile("pioneer_point_mass")]
    faults = build_disturbances(resolve_disturbances([{"agent": 1, "start": 0.0, "efficiency": 0.3}], plants))
    s = PlantSet(plants, faults, "rk4", 4)
    s.q = [np.array([0.1, -0.2, 0.8]), np.array([1.0, 0.5, -0.4])]
    s.v = [np.array([0.5 * math.cos(0.8), 0.5 * math.sin(0.8), 0.7]), np.array([0.2, -0.1, 0.3])]
    efforts = [np.array([0.4, -0.1]), np.array([1.0, -2.0, 0.1])]
    h, dt = 1e-6, 0.005
    for i, (phi, gamma) in enumerate(s.linearize(0.0, dt, efforts)):
        q0, v0 = s.q[i].copy(), s.v[i].copy()

        def step(x, u):
            s.q[i], s.v[i] = x[:3].copy(), x[3:].copy()
            taus = list(efforts)
            taus[i] = u
            s.step(0.0, dt, taus)
            return np.concatenate([s.q[i], s.v[i]])

        x0, u0 = np.concatenate([q0, v0]), efforts[i]
        fd_phi = np.column_stack([(step(x0 + h * e, u0) - step(x0 - h * e, u0)) / (2 * h) for e in np.eye(6)])
        fd_gamma = np.column_stack([(step(x0, u0 + h * e) - step(x0, u0 - h * e)) / (2 * h) for e in np.eye(u0.size)])
        s.q[i], s.v[i] = q0, v0
        assert gamma.shape == (6, plants[i].n_effort)
        assert phi == pytest.approx(fd_phi, rel=1e-6, abs=1e-9)
        assert gamma == pytest.approx(fd_gamma, rel=1e-6, abs=1e-9)
    # the fault scales agent 1's input columns by its efficiency
    unfaulted = s.linearize(0.0, dt, [0.3 * efforts[0], efforts[1]], disturbed=False)[0][1]
    assert s.linearize(0.0, dt, efforts)[0][1] == pytest.approx(0.3 * unfaulted, rel=1e-12)


def test_presets_resolve_and_round_trip_through_the_spec():
    p3dx, point = mobile(), mobile("pioneer_point_mass", q=(1.0, 2.0, 0.5))
    assert isinstance(p3dx.model, DiffDriveRobot) and isinstance(point.model, PointMassRobot)
    assert (p3dx.n_dof, p3dx.n_effort, point.n_effort) == (3, 2, 3)
    assert p3dx.model.inertia(None) == pytest.approx(point.model.inertia(None))
    assert YAW == pytest.approx(9.0 * (0.455**2 + 0.381**2) / 12.0)
    assert p3dx.joint_names(2) == ["agent_2_x", "agent_2_y", "agent_2_theta"]
    assert p3dx.effort_names(2) == ["agent_2_wheel_left", "agent_2_wheel_right"]
    assert point.effort_names(2) == ["agent_2_force_x", "agent_2_force_y", "agent_2_torque_theta"]
    assert p3dx.robot_description is None and p3dx.model.unit == "m"
    assert p3dx.model.effort_limit == (math.inf, math.inf)
    for plant in (p3dx, point):
        rebuilt = build_plant(plant.spec)
        assert rebuilt.model.config() == plant.model.config() and rebuilt.spec == plant.spec
    bounds = p3dx.model.bounds(np.zeros((2, 3)))
    assert bounds["inertia_min"] == (MASS, MASS, YAW) and bounds["viscous_max"] == (0.0, 0.0, 0.0)
    assert bounds["outside"] == {"nonholonomic": "only the force along the heading is realized (8.44)"}
    assert point.model.bounds(np.zeros((2, 3)))["outside"] == {}
    with pytest.raises(ValueError, match="no parameters in the axis regressor"):
        p3dx.model.true_parameters(type("R", (), {"name": "axis"})())


def test_ch8_point_mass_helper_and_effort_limit():
    config = point_mass_config(0.5 + 0.075 * 1)
    assert config == {"model": "point_mass", "mass_kg": 0.575, "yaw_inertia_kgm2": pytest.approx(0.575 / 24)}
    plant = mobile({**config, "effort_limit": [1.0, 2.0, 0.1]})
    assert plant.model.applied_effort(np.array([5.0, -5.0, 0.05]), 0.1) == pytest.approx([1.0, -2.0, 0.1])
    assert "limit" in plant.model.bounds(np.zeros((1, 3)))["outside"]


@pytest.mark.parametrize(
    "plant, message",
    [
        (
            {"model": "point_mass", "mass_kg": -1, "yaw_inertia_kgm2": 0.1},
            r"agents\.3\.plant\.mass_kg: -1 outside the allowed range \[1e-9, 10000\] kg",
        ),
        (
            {"model": "point_mass", "mass_kg": 0.0, "yaw_inertia_kgm2": 0.1},
            r"agents\.3\.plant\.mass_kg: 0\.0 outside the allowed range \[1e-9, 10000\] kg",
        ),
        (
            {"model": "point_mass", "mass_kg": 2e4, "yaw_inertia_kgm2": 0.1},
            r"agents\.3\.plant\.mass_kg: 20000\.0 outside the allowed range \[1e-9, 10000\] kg",
        ),
        ({"model": "point_mass", "mass_kg": 1.0}, r"agents\.3\.plant\.yaw_inertia_kgm2: missing"),
        (
            {"model": "diff_drive", "mass_kg": 1.0, "yaw_inertia_kgm2": 0.1, "wheel_radius_m": 0.1},
            r"agents\.3\.plant\.half_track_m: missing",
        ),
        (
            {**P3DX, "wheel_radius_m": math.nan},
            r"agents\.3\.plant\.wheel_radius_m: expected a finite number, got nan",
        ),
        (
            {"model": "unicycle", "mass_kg": 1.0},
            r"agents\.3\.plant\.model: 'unicycle' is not one of 'point_mass', 'diff_drive'",
        ),
        (
            {"model": "point_mass", "mass_kg": 1.0, "yaw_inertia_kgm2": 0.1, "wheel_radius_m": 0.1},
            r"agents\.3\.plant\.wheel_radius_m: unknown field for model point_mass",
        ),
        (
            {**P3DX, "effort_limit": [1.0, 0.0]},
            r"agents\.3\.plant\.effort_limit\.1: 0\.0 outside the allowed range \(0, inf\] N m per wheel",
        ),
        ("pioneer", r"agents\.3\.plant: unknown preset 'pioneer'; presets: pioneer_p3dx, pioneer_point_mass"),
        (7, r"agents\.3\.plant: a preset name"),
    ],
)
def test_bad_plants_are_refused_naming_the_field(plant, message):
    with pytest.raises(ValueError, match=message):
        mobile(plant)


def test_an_initial_velocity_sliding_sideways_is_refused():
    with pytest.raises(ValueError, match=r"agents\.3\.initial\.v: lateral velocity .* = 0\.1 m/s"):
        mobile(q=(0.0, 0.0, 0.0), v=(1.0, 0.1, 0.0))
    rolling = mobile(q=(0.0, 0.0, 1.0), v=(math.cos(1.0), math.sin(1.0), 0.5))
    assert lateral(rolling.q0, rolling.v0) == pytest.approx(0.0, abs=1e-15)
    mobile("pioneer_point_mass", v=(1.0, 0.1, 0.0))  # a point mass may move any way


def _fault_run(raw):
    entries = [
        {"kind": "mobile", "plant": "pioneer_p3dx"},
        {"kind": "axis", "plant": "pcb_drill_x"},
        {"kind": "arm", "plant": {"urdf": "planar_2link"}, "initial": {"q": [2.0944, -0.5236]}},
    ]
    plants = [resolve_plant(e) for e in entries]
    s = PlantSet(plants, build_disturbances(resolve_disturbances(raw, plants)), "rk4", 4)
    efforts = [np.array([0.5, 0.4]), np.array([2.0]), np.array([0.3, -0.2])]
    applied = []
    for k in range(300):
        s.step(k * 0.005, 0.005, efforts)
        applied.append([a.copy() for a in s.applied])
    return s, efforts, applied


@pytest.mark.parametrize("agent", [1, 2, 3])
def test_actuator_fault_scales_the_effort_of_its_agent_only_and_only_from_its_start(agent):
    faulted, efforts, applied = _fault_run([{"agent": agent, "start": 1.0, "efficiency": 0.2}])
    quiet, _, reference = _fault_run([])
    for k, (got, ref) in enumerate(zip(applied, reference)):
        for i, (a, r) in enumerate(zip(got, ref)):
            if i == agent - 1 and k * 0.005 >= 1.0:
                assert np.array_equal(a, 0.2 * efforts[i])
            else:
                assert np.array_equal(a, r) and np.array_equal(a, efforts[i])
    for i in range(3):
        same = np.array_equal(faulted.q[i], quiet.q[i])
        assert same == (i != agent - 1)


def test_actuator_fault_with_an_end_and_a_pulse_composes_as_sat_eta_tau_plus_d():
    raw = [
        {"agent": 1, "start": 0.5, "end": 1.0, "efficiency": 0.5},
        {"agent": 1, "start": 0.0, "end": 2.0, "amplitude": [0.1, -0.1]},
    ]
    _, efforts, applied = _fault_run(raw)
    assert applied[50][0] == pytest.approx(efforts[0] + [0.1, -0.1])  # t = 0.25 s: pulse only
    assert applied[150][0] == pytest.approx(0.5 * efforts[0] + [0.1, -0.1])  # t = 0.75 s: fault and pulse
    assert applied[250][0] == pytest.approx(efforts[0] + [0.1, -0.1])  # t = 1.25 s: fault ended
    resolved = resolve_disturbances(raw[:1], [resolve_plant({"kind": "axis", "plant": "pcb_drill_x"})])
    assert resolved == ({"kind": "fault", "agent": 1, "start_s": 0.5, "efficiency": 0.5, "end_s": 1.0},)
    assert build_disturbances(resolved) == [ActuatorFault(agent=1, start_s=0.5, efficiency=0.5, end_s=1.0)]


@pytest.mark.parametrize(
    "entry, message",
    [
        (
            {"agent": 1, "start": 1.0, "efficiency": 1.5},
            r"disturbances\.0\.efficiency: 1\.5 outside the allowed range \[0, 1\]",
        ),
        (
            {"agent": 1, "start": 1.0, "efficiency": -0.1},
            r"disturbances\.0\.efficiency: -0\.1 outside the allowed range \[0, 1\]",
        ),
        (
            {"agent": 1, "start": 1.0, "efficiency": "half"},
            r"disturbances\.0\.efficiency: expected a finite number, got 'half'",
        ),
        (
            {"agent": 1, "start": 1.0, "end": 1.0, "efficiency": 0.5},
            r"disturbances\.0\.end: 1\.0 outside the allowed range \(start = 1, inf\] s",
        ),
        (
            {"agent": 1, "start": math.nan, "efficiency": 0.5},
            r"disturbances\.0\.start: expected a finite number, got nan",
        ),
        (
            {"agent": 0, "start": 1.0, "efficiency": 0.5},
            r"disturbances\.0\.agent: 0 outside the allowed range \[1, n = 3\]",
        ),
        (
            {"agent": 4, "start": 1.0, "efficiency": 0.5},
            r"disturbances\.0\.agent: 4 outside the allowed range \[1, n = 3\]",
        ),
        ({"start": 1.0, "efficiency": 0.5}, r"disturbances\.0\.agent: missing"),
        ({"agent": 1, "efficiency": 0.5}, r"disturbances\.0\.start: missing"),
        (
            {"agent": 1, "start": 1.0, "efficiency": 0.5, "frame": "tool"},
            r"disturbances\.0\.frame: unknown field for an actuator fault",
        ),
        (
            {"agent": 1, "start": 1.0, "efficiency": 0.5, "amplitude": 1.0},
            r"disturbances\.0: need agent, start, end and either",
        ),
        (
            {"agent": 1, "start": 0, "end": 1, "amplitude": [1.0, 2.0, 3.0]},
            r"disturbances\.0\.amplitude: 3 values for agent 1's 2 actuators",
        ),
        (
            {"agent": 1, "start": 0, "end": 1, "force": [1.0, 0.0, 0.0]},
            r"disturbances\.0\.force: agent 1 is not an arm",
        ),
    ],
)
def test_bad_faults_are_refused_naming_the_field_and_range(entry, message):
    plants = [mobile(), resolve_plant({"kind": "axis", "plant": "pcb_drill_x"}), mobile("pioneer_point_mass")]
    with pytest.raises(ValueError, match=message):
        resolve_disturbances([entry], plants)
