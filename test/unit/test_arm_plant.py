"""The Pinocchio manipulator plant against the 2-link planar arm's closed forms (book Ch.5, (5.34)).

Closed forms for uniform thin rods, link j of length l_j and mass m_j, joints about z, derived from
the kinetic energy: link 1 turns about its end (inertia m1 l1^2 / 3); link 2's centre moves at l1
from joint 1 plus l2 / 2 from joint 2, and it turns with inertia m2 l2^2 / 12 about its centre, so
    M11 = th1 + th2 + 2 th3 cos q2,  M12 = th2 + th3 cos q2,  M22 = th2,
    th = [m1 l1^2/3 + m2 l1^2,  m2 l2^2/3,  m2 l1 l2 / 2],
and the Christoffel symbols of M give C(q, q') q' = th3 sin q2 [-(2 q1' q2' + q2'^2), q1'^2].
With gravity g along -y (the vertical-plane arm) U = g [(m1 l1/2 + m2 l1) sin q1 + m2 l2/2 sin(q1+q2)].
"""

import math

import numpy as np
import pinocchio as pin
import pytest

from sync_sim.plants import PlantSet, build_disturbances, resolve_disturbances, resolve_plant
from sync_sim.plants.arm import Manipulator, Payload, planar_arm_urdf, read_urdf, shipped_urdfs
from sync_sim.plants.disturbances import ForcePulse
from sync_sim.plants.integrators import step_rk4

G0 = 9.80665
L = (0.4, 0.25)  # an unequal arm, so that l1 and l2 (m1, m2) cannot be swapped unnoticed
MASS = (1.5, 0.7)
VERTICAL = [0.0, -G0, 0.0]  # the x-y plane made vertical, y up
STATES = [((0.3, 0.8), (3.0, -2.0)), ((-2.1, 2.9), (-0.7, 4.0)), ((1.0, -1.3), (0.0, 0.0)), ((0.0, 0.0), (5.0, 5.0))]


def arm(lengths=L, masses=MASS, **options) -> Manipulator:
    return Manipulator(planar_arm_urdf(lengths, masses), **options)


def theta(lengths=L, masses=MASS) -> np.ndarray:
    (l1, l2), (m1, m2) = lengths, masses
    return np.array([m1 * l1**2 / 3 + m2 * l1**2, m2 * l2**2 / 3, 0.5 * m2 * l1 * l2])


def closed_form_M(q) -> np.ndarray:
    t1, t2, t3 = theta()
    c2 = math.cos(q[1])
    return np.array([[t1 + t2 + 2 * t3 * c2, t2 + t3 * c2], [t2 + t3 * c2, t2]])


def closed_form_Cqd(q, v) -> np.ndarray:
    t3 = theta()[2]
    s2 = math.sin(q[1])
    return t3 * s2 * np.array([-(2 * v[0] * v[1] + v[1] ** 2), v[0] ** 2])


def closed_form_gravity(q, g=G0) -> np.ndarray:
    (l1, l2), (m1, m2) = L, MASS
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return g * np.array([(m1 * l1 / 2 + m2 * l1) * c1 + m2 * l2 / 2 * c12, m2 * l2 / 2 * c12])


def tool_jacobian(q, lengths=L) -> np.ndarray:
    """d(tip x, y)/dq of the planar arm (closed form)."""
    l1, l2 = lengths
    s1, c1, s12, c12 = math.sin(q[0]), math.cos(q[0]), math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def test_shipped_planar_2link_is_the_generator_for_the_books_numbers():
    assert "planar_2link" in shipped_urdfs()
    text = read_urdf("planar_2link")
    assert text == planar_arm_urdf([0.3, 0.3], [1.0, 1.0], name="planar_2link")
    book = Manipulator(text)
    data = book.model.createData()
    # (5.34): theta = [0.12, 0.03, 0.045] read back from M at q2 = pi/2 (cos = 0) and q2 = 0.
    m_half = pin.crba(book.model, data, np.array([0.0, math.pi / 2]))
    m_zero = pin.crba(book.model, data, np.array([0.0, 0.0]))
    assert m_half[1, 1] == pytest.approx(0.03, rel=1e-12)
    assert m_half[0, 0] - m_half[1, 1] == pytest.approx(0.12, rel=1e-12)
    assert (m_zero[0, 1] - m_half[1, 1]) == pytest.approx(0.045, rel=1e-12)
    assert book.joints == ("joint_1", "joint_2")
    # the tool frame sits at the tip: 0.6 m out along x at q = 0
    pin.framesForwardKinematics(book.model, data, np.zeros(2))
    assert data.oMf[book.ee_frame_id].translation == pytest.approx([0.6, 0.0, 0.0], abs=1e-15)


@pytest.mark.parametrize("q, v", STATES)
def test_mass_matrix_and_coriolis_match_the_closed_form(q, v):
    plant = arm(gravity=False)
    q, v = np.array(q), np.array(v)
    data = plant.model.createData()
    m = pin.crba(plant.model, data, q)
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
    assert m == pytest.approx(closed_form_M(q), rel=1e-12, abs=1e-15)
    assert pin.computeCoriolisMatrix(plant.model, data, q, v) @ v == pytest.approx(
        closed_form_Cqd(q, v), rel=1e-12, abs=1e-14
    )
    # and the plant's own q'' is M^-1 (tau - C q') with these closed forms
    tau = np.array([0.7, -0.2])
    expected = np.linalg.solve(closed_form_M(q), tau - closed_form_Cqd(q, v))
    assert plant.acceleration(0.0, q, v, tau) == pytest.approx(expected, rel=1e-11, abs=1e-12)


@pytest.mark.parametrize("q, _", STATES)
def test_gravity_torque_of_the_vertical_arm_matches_the_closed_form(q, _):
    q = np.array(q)
    vertical = arm(gravity=VERTICAL)
    g = pin.computeGeneralizedGravity(vertical.model, vertical.model.createData(), q)
    assert g == pytest.approx(closed_form_gravity(q), rel=1e-12, abs=1e-13)
    # holding torque g(q) keeps the arm at rest; without it the arm falls as M^-1 (-g)
    assert vertical.acceleration(0.0, q, np.zeros(2), closed_form_gravity(q)) == pytest.approx([0, 0], abs=1e-12)
    free = vertical.acceleration(0.0, q, np.zeros(2), np.zeros(2))
    assert free == pytest.approx(np.linalg.solve(closed_form_M(q), -closed_form_gravity(q)), rel=1e-11, abs=1e-12)
    # the book's horizontal arm (default gravity, along -z) feels none; gravity off is exactly zero
    for horizontal in (arm(), arm(gravity=False)):
        assert pin.computeGeneralizedGravity(horizontal.model, horizontal.model.createData(), q) == pytest.approx(
            [0, 0], abs=1e-15
        )


def _coast(plant, q, v, seconds, dt=1e-3, substeps=2, tau=np.zeros(2)):
    """RK4 with tau held; returns the energy after every control period."""
    energies = [plant.energy(q, v)]
    for k in range(round(seconds / dt)):
        q, v = step_rk4(lambda t, q, v: plant.acceleration(t, q, v, tau), k * dt, q, v, dt, substeps)
        energies.append(plant.energy(q, v))
    return np.array(energies), q, v


def test_energy_is_conserved_without_input_and_friction_to_rk4_accuracy():
    # Vertical arm swinging through large angles, 2 s at dt = 1 ms. Energy is measured above its
    # minimum (arm hanging straight down, U_min = -g (m1 l1/2 + m2 (l1 + l2/2))), so the bound
    # does not depend on where U = 0 is.
    plant = arm(gravity=VERTICAL)
    q0, v0 = np.array([0.3, 0.8]), np.array([3.0, -2.0])
    u_min = -G0 * (MASS[0] * L[0] / 2 + MASS[1] * (L[0] + L[1] / 2))
    drift = {}
    for substeps in (1, 2):
        e, _, _ = _coast(plant, q0, v0, 2.0, substeps=substeps)
        drift[substeps] = np.max(np.abs(e - e[0])) / (e[0] - u_min)
    # RK4's energy error is its truncation error, O(h^4): measured 2.4e-7 at h = 1 ms and 1.5e-8 at
    # h = 0.5 ms (the setting recommended for arms); 1e-7 leaves margin for other BLAS/compilers. A
    # wrong model term (say a Coriolis sign) would not conserve energy at any h.
    assert drift[2] < 1e-7
    assert 12.0 < drift[1] / drift[2] < 20.0  # halving h divides it by ~2^4 = 16
    e, _, _ = _coast(arm(), q0, v0, 2.0)  # the book's horizontal plane: kinetic energy only
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-11


def test_friction_strictly_dissipates_at_the_rate_v_dot_friction():
    plant = arm(gravity=VERTICAL, viscous=[0.02, 0.01], coulomb=0.05, coulomb_velocity=0.05)
    q, v = np.array([0.3, 0.8]), np.array([3.0, -2.0])
    dt, substeps = 1e-3, 2
    h = dt / substeps
    energies, power = [plant.energy(q, v)], []
    for _ in range(1000):
        # Record the dissipated power v . F(v) on the RK4 substep grid, integrated by Simpson.
        for _sub in range(substeps):
            vs = [v]
            for _ in range(2):
                q, v = step_rk4(lambda t, q, v: plant.acceleration(t, q, v, np.zeros(2)), 0.0, q, v, h / 2, 1)
                vs.append(v)
            f = [x @ (plant.viscous * x + plant.coulomb * np.tanh(x / 0.05)) for x in vs]
            power.append(h / 6 * (f[0] + 4 * f[1] + f[2]))
        energies.append(plant.energy(q, v))
    energies = np.array(energies)
    assert np.all(np.diff(energies) < 0)  # strictly decreasing, every period
    lost = energies[0] - energies[-1]
    assert lost > 1.0  # J: more than the initial kinetic energy, 0.94 J
    assert lost == pytest.approx(sum(power), rel=1e-6)  # E(0) - E(T) = integral of v . F(v)


@pytest.mark.parametrize("q, _", STATES)
def test_force_torque_is_the_virtual_work_of_the_tip_force(q, _):
    plant = arm()
    q = np.array(q)
    f = np.array([5.0, -3.0, 2.0])
    tau = plant.force_torque(q, plant.ee_frame_id, f)
    # closed form: tau = J^T f with J = d(tip)/dq; f_z does no work on a horizontal planar arm
    assert tau == pytest.approx(tool_jacobian(q).T @ f[:2], rel=1e-12, abs=1e-14)
    # virtual work by central differences of the tool position from Pinocchio's forward kinematics
    data = plant.model.createData()

    def tip(qq):
        pin.framesForwardKinematics(plant.model, data, qq)
        return data.oMf[plant.ee_frame_id].translation.copy()

    eps = 1e-6
    fd = [f @ (tip(q + eps * e) - tip(q - eps * e)) / (2 * eps) for e in np.eye(2)]
    assert tau == pytest.approx(fd, rel=1e-7, abs=1e-8)
    # the plant folds it into the torque: same q'' as a joint torque J^T f
    v = np.array([0.4, -1.0])
    assert plant.acceleration(0.0, q, v, np.zeros(2), 0.0, [(plant.ee_frame_id, f)]) == pytest.approx(
        plant.acceleration(0.0, q, v, tau), rel=1e-13, abs=1e-13
    )


@pytest.mark.parametrize("q, _", STATES)
def test_payload_raises_the_mass_matrix_as_m_JtJ_predicts(q, _):
    q = np.array(q)
    bare = pin.crba(arm().model, arm().model.createData(), q)

    def loaded(payload):
        plant = arm(payload=payload)
        return pin.crba(plant.model, plant.model.createData(), q)

    m = 0.5
    # a point mass at the tool: M + m J_v^T J_v
    jac = tool_jacobian(q)
    assert loaded(Payload(mass=m)) - bare == pytest.approx(m * jac.T @ jac, rel=1e-12, abs=1e-14)
    # 0.1 m further out along the tool's x: the same as a point mass on a 0.35 m second link
    far = tool_jacobian(q, (L[0], L[1] + 0.1))
    assert loaded(Payload(mass=m, offset=[0.1, 0.0, 0.0])) - bare == pytest.approx(
        m * far.T @ far, rel=1e-12, abs=1e-14
    )
    # a rotational inertia izz about the centre adds izz J_w^T J_w, J_w = [1, 1] for a planar arm
    izz = 2e-3
    extra = loaded(Payload(mass=m, inertia=[1e-3, 1e-3, izz, 0, 0, 0])) - bare
    assert extra == pytest.approx(m * jac.T @ jac + izz * np.ones((2, 2)), rel=1e-12, abs=1e-14)


def test_torque_limit_saturates_command_plus_effort_disturbance_per_joint():
    plant = arm(gravity=False, torque_limit=[2.0, math.inf])
    assert plant.applied_effort(np.array([5.0, 50.0])) == pytest.approx([2.0, 50.0])
    assert plant.applied_effort(np.array([-5.0, 1.0]), 1.0) == pytest.approx([-2.0, 2.0])
    assert plant.applied_effort(np.array([2.0, 0.0]), np.array([-0.5, 0.0])) == pytest.approx([1.5, 0.0])
    q, v = np.array([0.2, 0.4]), np.zeros(2)
    assert plant.acceleration(0.0, q, v, np.array([9.0, 0.1])) == pytest.approx(
        np.linalg.solve(closed_form_M(q), [2.0, 0.1]), rel=1e-11
    )


def _arm_entry(**plant):
    return {"kind": "arm", "plant": {"urdf": "planar_2link", **plant}, "initial": {"q": [2.0944, -0.5236]}}


def test_plantset_force_pulse_acts_in_its_window_and_is_not_recorded_as_effort():
    plants = [resolve_plant(_arm_entry()), resolve_plant(_arm_entry())]
    raw = [{"agent": 1, "start": 0.010, "end": 0.020, "force": [5.0, 5.0, 0.0]}]
    pushed = PlantSet(plants, build_disturbances(resolve_disturbances(raw, plants)), "rk4", 2)
    quiet = PlantSet([resolve_plant(_arm_entry()), resolve_plant(_arm_entry())], [], "rk4", 2)
    tau = [np.array([0.01, -0.01])] * 2
    moved = []
    for k in range(30):
        t = k * 1e-3
        for s in (pushed, quiet):
            s.step(t, 1e-3, tau)
        moved.append(not np.array_equal(pushed.q[0], quiet.q[0]))
        assert np.array_equal(pushed.q[1], quiet.q[1])  # agent 2 is never pushed
        assert np.array_equal(pushed.applied[0], tau[0])  # effort = what the drive delivers
    assert moved.index(True) == 10  # the first period with t >= start
    # after the window the pushed arm coasts with the impulse it received: ~ J^-T f over 10 ms
    assert np.linalg.norm(pushed.v[0] - quiet.v[0]) > 0.1


def test_effort_pulse_on_an_arm_adds_joint_torques():
    plants = [resolve_plant(_arm_entry()), resolve_plant(_arm_entry())]
    raw = [
        {"agent": 2, "start": 0.0, "end": 1.0, "amplitude": [0.3, -0.1]},
        {"agent": 2, "start": 0.0, "end": 1.0, "amplitude": 0.1},
    ]
    s = PlantSet(plants, build_disturbances(resolve_disturbances(raw, plants)), "rk4", 2)
    s.step(0.0, 1e-3, [np.zeros(2), np.array([1.0, 1.0])])
    assert s.applied[1] == pytest.approx([1.4, 1.0])


def test_programmatic_model_and_file_path_give_the_same_plant(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(planar_arm_urdf(L, MASS))
    from_file = resolve_plant({"kind": "arm", "plant": {"urdf": str(path)}, "initial": {"q": [0.1, 0.2]}})
    generated = resolve_plant(
        {
            "kind": "arm",
            "plant": {"model": "planar_arm", "lengths": list(L), "masses": list(MASS)},
            "initial": {"q": [0.1, 0.2]},
        }
    )
    assert from_file.robot_description == generated.robot_description == path.read_text()
    q, v, tau = np.array([0.1, 0.2]), np.array([1.0, 2.0]), np.array([0.3, 0.4])
    assert np.array_equal(from_file.model.acceleration(0, q, v, tau), generated.model.acceleration(0, q, v, tau))
    assert from_file.joint_names(3) == ["joint_1", "joint_2"]
    axis = resolve_plant({"kind": "axis", "plant": "pcb_drill_x"})
    assert axis.robot_description is None and axis.joint_names(3) == ["agent_3_joint_1"]


@pytest.mark.parametrize(
    "entry, message",
    [
        ({"kind": "robot"}, r"agents\.0\.kind: 'robot' is not one of 'axis', 'arm'"),
        ({"kind": "arm", "plant": "planar_2link"}, r"agents\.0\.plant: an arm needs a mapping"),
        ({"kind": "arm", "plant": {}}, r"agents\.0\.plant: give either urdf"),
        (
            {"kind": "arm", "plant": {"urdf": "nope"}},
            r"agents\.0\.plant\.urdf: 'nope' is neither a shipped URDF \(.*planar_2link",
        ),
        (
            {"kind": "arm", "plant": {"model": "scara", "lengths": [1], "masses": [1]}},
            r"agents\.0\.plant\.model: 'scara'",
        ),
        (
            {"kind": "arm", "plant": {"model": "planar_arm", "lengths": [0.3, 0.0], "masses": [1, 1]}},
            r"agents\.0\.plant\.lengths\.1: 0\.0 outside the allowed range \(0, inf\) m$",
        ),
        (
            {"kind": "arm", "plant": {"model": "planar_arm", "lengths": [0.3, 0.3], "masses": [1]}},
            r"agents\.0\.plant\.masses: need 2 numbers \(one per link\), got \[1\]",
        ),
        (_arm_entry(speed=1), r"agents\.0\.plant\.speed: unknown field for kind arm; allowed: urdf, model"),
        (_arm_entry(gravity=[0, 9.8]), r"agents\.0\.plant\.gravity: need 3 numbers, got \[0, 9\.8\]"),
        (_arm_entry(gravity="on"), r"agents\.0\.plant\.gravity: need 3 numbers, got 'on'"),
        (
            _arm_entry(viscous=[0.1, -0.1]),
            r"agents\.0\.plant\.viscous\.1: -0\.1 outside the allowed range \[0, inf\) N m s/rad",
        ),
        (_arm_entry(coulomb=[0.1, 0.1, 0.1]), r"agents\.0\.plant\.coulomb: need one number or 2 \(one per joint\)"),
        (
            _arm_entry(coulomb_velocity=0.0),
            r"agents\.0\.plant\.coulomb_velocity: 0\.0 outside the allowed range \(0, inf\) rad/s",
        ),
        (
            _arm_entry(torque_limit=[0.0, 1.0]),
            r"agents\.0\.plant\.torque_limit\.0: 0\.0 outside the allowed range \(0, inf\] N m",
        ),
        (
            _arm_entry(ee_frame="hand"),
            r"agents\.0\.plant\.ee_frame: 'hand' is not a frame of 'planar_2link'; frames: .*tool",
        ),
        (
            _arm_entry(payload={"mass": -1}),
            r"agents\.0\.plant\.payload\.mass: -1 outside the allowed range \(0, inf\) kg",
        ),
        (_arm_entry(payload={"frame": "tool"}), r"agents\.0\.plant\.payload\.mass: missing"),
        (
            _arm_entry(payload={"mass": 1, "colour": "red"}),
            r"agents\.0\.plant\.payload\.colour: unknown field; allowed: mass, frame, offset, inertia",
        ),
        (
            _arm_entry(payload={"mass": 1, "frame": "base_link"}),
            r"agents\.0\.plant\.payload\.frame: 'base_link' is fixed",
        ),
        (_arm_entry(payload={"mass": 1, "offset": [0, 0]}), r"agents\.0\.plant\.payload\.offset: need 3 numbers"),
        (
            _arm_entry(payload={"mass": 1, "inertia": [1, 1, 5, 0, 0, 0]}),
            r"agents\.0\.plant\.payload\.inertia: .* not the inertia of a real body",
        ),
        ({**_arm_entry(), "initial": {"q": [0.1]}}, r"agents\.0\.initial\.q: need 2 numbers \(one per DOF\)"),
    ],
)
def test_scenario_builder_names_the_bad_field(entry, message):
    with pytest.raises(ValueError, match=message):
        resolve_plant(entry, "agents.0.")


def test_urdf_with_continuous_joints_is_refused(tmp_path):
    text = planar_arm_urdf(L, MASS).replace('type="revolute"', 'type="continuous"')
    path = tmp_path / "wheel.urdf"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"agents\.1\.plant\.urdf: robot 'planar_arm' needs revolute or prismatic"):
        resolve_plant({"kind": "arm", "plant": {"urdf": str(path)}}, "agents.1.")


@pytest.mark.parametrize(
    "entry, message",
    [
        ({"agent": 1, "start": 0, "end": 1, "force": [1, 0, 0]}, r"disturbances\.0\.force: agent 1 is not an arm"),
        ({"agent": 2, "start": 0, "end": 1, "force": [1, 0]}, r"disturbances\.0\.force: need 3 numbers, got \[1, 0\]"),
        (
            {"agent": 2, "start": 0, "end": 1, "force": [1, 0, 0], "frame": "hand"},
            r"disturbances\.0\.frame: 'hand' is not a frame of 'planar_2link'",
        ),
        (
            {"agent": 2, "start": 1, "end": 1, "force": [1, 0, 0]},
            r"disturbances\.0\.end: 1 outside the allowed range \(start = 1, inf\) s",
        ),
        (
            {"agent": 2, "start": 0, "end": 1, "amplitude": [1, 2, 3]},
            r"disturbances\.0\.amplitude: 3 values for agent 2's 2 DOF",
        ),
        (
            {"agent": 2, "start": 0, "end": 1, "amplitude": 1, "force": [1, 0, 0]},
            r"disturbances\.0: need agent, start, end and either",
        ),
        (
            {"agent": 3, "start": 0, "end": 1, "force": [1, 0, 0]},
            r"disturbances\.0\.agent: 3 outside the allowed range \[1, n = 2\]",
        ),
        (
            {"start": 0, "end": 1, "force": [1, 0, 0]},
            r"disturbances\.0\.agent: missing; a force pulse needs agent, start",
        ),
        (
            {"agent": 2, "start": 0, "end": 1, "amplitud": 1},
            r"disturbances\.0\.amplitud: unknown field; allowed: agent",
        ),
        (
            {"agent": 2, "start": 0, "end": 1, "force": [1, 0, 0], "efficency": 1},
            r"disturbances\.0\.efficency: unknown field for a force pulse; allowed: agent, start, end, force, frame$",
        ),
    ],
)
def test_disturbance_builder_checks_pulses_against_the_plants(entry, message):
    plants = [resolve_plant({"kind": "axis", "plant": "pcb_drill_x"}), resolve_plant(_arm_entry())]
    with pytest.raises(ValueError, match=message):
        resolve_disturbances([entry], plants)
    assert ForcePulse(agent=2, start_s=0.5, end_s=0.75, force=[5, 5, 0]).force == (5.0, 5.0, 0.0)
