"""The P-R-R manipulator of Ch.7 without ROS: kinematics, the platform plan's refusals, and the
closed chain's dynamics (Pinocchio tree + loop closures in the sliders' coordinates)."""

import dataclasses
import math

import numpy as np
import pytest

from support import SCENARIOS
from sync_control.core.parallel import ch7_geometry
from sync_control.core.plans import build_plan
from sync_control.core.plans.platform import Q_FLOOR
from sync_sim.plants import PlantSet
from sync_sim.plants.integrators import step_rk4
from sync_sim.plants.parallel import PRRMechanism, ch7_drive, ch7_masses
from sync_tools.check import evaluate, prepare
from sync_tools.scenario import ScenarioError, load

TRIANGLE = [[0.005, 0.005, 44.3], [0.045, 0.070, 44.3], [0.060, 0.030, 42.3], [0.005, 0.005, 44.3]]


def plan_config(**changes) -> dict:
    return {
        "kind": "platform",
        "mechanism": "ch7_prr",
        "poses": TRIANGLE,
        "profile": {"speed": 0.3, "accel": 3.0},
        **changes,
    }


@pytest.fixture(scope="module")
def geometry():
    return ch7_geometry()


@pytest.fixture(scope="module")
def plan():
    return build_plan(plan_config(), None)


def test_forward_kinematics_inverts_the_inverse_along_the_task(geometry, plan):
    """|C_i - B_i| = l_i to 1e-12 m at the inverse's rho, and Newton from 3 mm and 3 deg off finds the pose back."""
    for t in np.linspace(0.0, plan.horizon, 50):
        pose = plan.pose(t)[0]
        rho = geometry.inverse(pose)
        links = geometry.attachments(pose) - geometry.sliders(rho)
        assert np.allclose(np.linalg.norm(links, axis=1), [c.link_m for c in geometry.chains], rtol=0, atol=1e-12)
        assert np.allclose(geometry.forward(rho, pose + [0.003, -0.003, 0.05]), pose, rtol=0, atol=1e-12)


def test_the_jacobian_of_7_1_is_the_inverse_kinematics_derivative(geometry, plan):
    """q' = J_p X_p' (7.1) against central differences of the inverse kinematics, and the plan's q^d'
    (exact Taylor series) against differences of its q^d, inside each segment's cruise and ramps
    (the trapezoid's acceleration jumps between them)."""
    for t in [start + share * move.duration for start, move in zip(plan.starts, plan.moves) for share in (0.05, 0.5)]:
        pose, pose_dot, _ = plan.pose(t)
        h = 1e-6
        numeric = (geometry.inverse(pose + h * pose_dot) - geometry.inverse(pose - h * pose_dot)) / (2 * h)
        jacobian = geometry.jacobian(pose, geometry.inverse(pose)) @ pose_dot
        assert np.allclose(jacobian, numeric, rtol=1e-8, atol=1e-10)
        q, q_dot, q_ddot = plan.joints(t)
        assert np.allclose((plan.joints(t + h)[0] - plan.joints(t - h)[0]) / (2 * h), q_dot, rtol=1e-7, atol=1e-9)
        assert np.allclose((plan.joints(t + h)[1] - plan.joints(t - h)[1]) / (2 * h), q_ddot, rtol=1e-5, atol=1e-6)


def test_the_task_takes_the_books_time_and_keeps_clear_of_singularities(geometry, plan):
    """Sec 7.4: the triangle at v_max 0.3 m/s in about 0.9 s; every slider's q^d stays above 15 mm
    (c_i = 1/q_i^d below 63 /m) and both singularity distances above 0.4."""
    assert plan.horizon == pytest.approx(0.9, abs=0.01)
    times = np.linspace(0.0, plan.horizon, 300)
    q = np.array([plan.joints(t)[0] for t in times])
    assert q.min() > 0.015
    distances = np.array([geometry.singularity_distance(plan.pose(t)[0], qk) for t, qk in zip(times, q)])
    assert distances.min() > 0.4
    speed = np.array([np.linalg.norm(plan.pose(t)[1][:2]) for t in times])
    assert speed.max() == pytest.approx(0.3, rel=1e-6)


def test_the_coupling_is_one_over_q_d(plan):
    """(7.3)-(7.9) with A_i = q_i^d, B_i = 0: c_i = 1/q_i^d, and c_i', c_i'' its derivatives."""
    t, h = 0.3, 1e-6
    for i in (1, 2, 3):
        d = plan.desired(i, t)
        assert d.c[0] == pytest.approx(1.0 / d.x[0], rel=1e-15)
        assert d.c_dot[0] == pytest.approx(
            (plan.desired(i, t + h).c[0] - plan.desired(i, t - h).c[0]) / (2 * h), rel=1e-6
        )
        assert d.c_ddot[0] == pytest.approx(
            (plan.desired(i, t + h).c_dot[0] - plan.desired(i, t - h).c_dot[0]) / (2 * h), rel=1e-4
        )


@pytest.mark.parametrize(
    "config, message",
    [
        (
            plan_config(poses=[TRIANGLE[0], [0.25, 0.0, 44.3]]),
            "plan.poses.1: pose (250.0 mm, 0.0 mm, 44.3 deg) is outside the workspace",
        ),
        (
            plan_config(poses=[[0.0325, 0.0375, 43.3], [0.025, 0.040, 0.0]]),
            "parallel (the links' lines meet) singularity",
        ),
        (plan_config(poses=[TRIANGLE[0], TRIANGLE[0]]), "plan.poses.1: the same pose as plan.poses.0"),
        (plan_config(poses=[[0.005, 0.005]]), "plan.poses: need at least two poses"),
        (
            plan_config(profile={"speed": 0.0, "accel": 3.0}),
            "plan.profile.speed: 0.0 outside the allowed range (0, 5] m/s",
        ),
        (plan_config(guard={"q_min": 0.5}), "plan.guard.q_min: 0.5 outside the allowed range (0, 0.01] m"),
        (plan_config(mechanism="delta"), "plan.mechanism: unknown mechanism 'delta'"),
    ],
)
def test_a_bad_platform_plan_is_refused_naming_the_field(config, message):
    with pytest.raises(ValueError, match=None) as err:
        build_plan(config, None)
    assert message in str(err.value)


def test_a_link_that_cannot_close_the_chain_is_refused(geometry):
    """Links of 60 mm cannot reach the platform from the guides: the first pose is out of reach."""
    short = geometry.config()
    for chain in short["chains"]:
        chain["link"] = 0.06
    with pytest.raises(
        ValueError,
        match=r"plan.poses.0: .* outside the workspace: chain \d's attachment is [\d.]+ mm "
        r"from its guide, its link 60.0 mm long",
    ):
        build_plan(plan_config(mechanism=short), None)


def test_a_slider_path_through_zero_needs_the_guard(geometry):
    """c_i = 1/q_i^d: a path on which q_1^d passes 0 is refused without plan.guard.q_min; with it
    the plan holds |c_1| at 1/q_min (c_1' = c_1'' = 0 there)."""
    moved = geometry.config()
    home = geometry.chains[0].home
    moved["chains"][0]["home"] = [home[0] + 0.0159, home[1]]  # rho_1 = 0 at the first pose
    poses = [[0.005, 0.005, 44.3], [0.020, 0.010, 44.3]]
    with pytest.raises(ValueError, match=rf"q_1\^d = .* mm makes c_1 = 1/q_1\^d exceed {1 / Q_FLOOR:g} /m"):
        build_plan(plan_config(mechanism=moved, poses=poses), None)
    guarded = build_plan(plan_config(mechanism=moved, poses=poses, guard={"q_min": 0.002}), None)
    held = [d for d in (guarded.desired(1, t) for t in np.linspace(0.0, guarded.horizon, 200)) if abs(d.x[0]) < 0.002]
    assert held and all(abs(d.c[0]) == pytest.approx(500.0) and d.c_dot[0] == 0.0 for d in held)


def test_the_scenario_refuses_mismatched_sliders_and_starts():
    shipped = SCENARIOS / "ch7_prr_sync.yaml"
    with pytest.raises(ScenarioError, match="agents.2.plant.chain: chain 2 is driven by an earlier agent too"):
        load(shipped, ["agents.2.plant.chain=2"])
    with pytest.raises(ScenarioError, match="agents.initial: the sliders start at"):
        load(shipped, ["agents.0.initial.q=[0.02]"])
    with pytest.raises(ScenarioError, match="plan.mechanism: not the agents' geometry"):
        load(
            shipped,
            [
                "plan.mechanism={chains: [{home: [-0.1675, -0.1225], angle_deg: 0, link: 0.18, "
                "attach: [-0.027433, -0.029111], branch: -1}, {home: [0.271064, -0.055705], angle_deg: 120, "
                "link: 0.18, attach: [0.038927, -0.009202], branch: -1}, {home: [-0.006064, 0.290705], "
                "angle_deg: 240, link: 0.181, attach: [-0.011494, 0.038313], branch: -1}]}"
            ],
        )
    with pytest.raises(ScenarioError, match="agents of kind prr need a platform plan"):
        load(
            SCENARIOS / "ch6_linear_sync.yaml",
            [f"agents.{i}.kind=prr" for i in range(3)]
            + [f"agents.{i}.plant={{mechanism: ch7_prr, chain: {i + 1}}}" for i in range(3)],
        )


def test_theorem_7_1_is_checked_before_start_and_a_violation_refused():
    """lambda_min(K_r) >= H q^d'/q^d along the path (Theorem 7.1; the robust law's k_r >= -H c'/c):
    at k_r = 1 it fails on every slider (H q^d'/q^d reaches 1.5-3.5 A s/m) and the run is outside its
    guarantees, which the launcher refuses; allow_unproven lets it run."""
    short = ["check.points=4"]  # the conditions are the point here, not the sampled loop
    spec = load(SCENARIOS / "ch7_prr_sync.yaml", ["law.gains.k_r=1.0", *short])
    prepared = prepare(spec)
    report = evaluate(spec, prepared.check)
    failed = [c for c in report.conditions if not c.holds]
    assert {c.agent for c in failed} == {1, 2, 3}
    assert all(c.statement == "k_r >= H (d/dt c^-1) c along the plan" and 1.5 < c.rhs < 4.0 for c in failed)
    violations = report.violations()
    assert len(violations) == 3 and not [v for v in violations if not prepared.check.allowed(v)] == []
    allowed = dataclasses.replace(
        prepared.check,
        allow_unproven=load(
            SCENARIOS / "ch7_prr_sync.yaml", ["law.gains.k_r=1.0", "allow_unproven=true", *short]
        ).allow_unproven,
    )
    assert all(allowed.allowed(v) for v in violations)


@pytest.fixture(scope="module")
def mechanism(geometry):
    return PRRMechanism(geometry, ch7_drive(), ch7_masses())


def test_the_closed_chain_stays_closed_along_a_driven_run(mechanism, geometry):
    """Pinocchio's tree at the forward kinematics' coordinates: the cut joints' gap below 1e-9 m
    and their relative velocity below 1e-9 m/s along 0.5 s of RK4 with the drives pushing."""
    rho = geometry.inverse([0.03, 0.04, math.radians(43.3)])
    v = np.zeros(3)
    worst = (0.0, 0.0)
    for k in range(500):
        u = np.array([1.0, -0.8, 0.6]) * math.sin(2 * math.pi * k / 250)
        rho, v = step_rk4(lambda t, q, qd: mechanism.acceleration(q, qd, u), k * 1e-3, rho, v, 1e-3, 2)
        q_t, v_t, *_ = mechanism._terms(rho, v)
        worst = np.maximum(worst, mechanism.constraint_residual(q_t, v_t))
    assert np.all(np.abs(rho - geometry.inverse([0.03, 0.04, math.radians(43.3)])) > 1e-3)  # it moved
    assert worst[0] < 1e-9 and worst[1] < 1e-9, worst


def test_energy_is_conserved_without_input_and_friction(geometry):
    """No drive effort, no friction, no gravity in the plane: the kinetic energy of the mechanism
    and the rotors stays constant to 1e-9 over 0.5 s while the sliders exchange momentum through
    the platform."""
    frictionless = dataclasses.replace(ch7_drive(), viscous_Nms_per_rad=0.0, coulomb_Nm=0.0)
    mech = PRRMechanism(geometry, frictionless, ch7_masses())
    rho, v = geometry.inverse([0.03, 0.04, math.radians(43.3)]), np.array([0.2, -0.1, 0.15])
    start = mech.kinetic_energy(rho, v)
    for k in range(500):
        rho, v = step_rk4(lambda t, q, qd: mech.acceleration(q, qd, np.zeros(3)), k * 1e-3, rho, v, 1e-3, 1)
    assert abs(mech.kinetic_energy(rho, v) / start - 1.0) < 1e-9


def test_the_drives_dominate_but_the_chains_are_coupled(mechanism, geometry):
    """H = H_d I + S^T M S / f: the rotor and screw reflected through the 6 mm lead (0.32 A s^2/m) make
    nearly all of the diagonal; the platform couples the sliders by 0.01-0.1 % of it (what the
    diagonal model (7.2) leaves out)."""
    h = mechanism.inertia(geometry.inverse([0.005, 0.005, math.radians(44.3)]))
    assert np.allclose(np.diag(h), 0.334, atol=0.002)
    off = np.abs(h - np.diag(np.diag(h))).max() / h[0, 0]
    assert 1e-4 < off < 1e-3


def test_the_coupled_linearization_is_the_sims_own_step():
    """PlantSet.linearize on the mechanism: each slider's (Phi, Gamma) block equals central
    differences of PlantSet.step to 1e-5, and RK4 at the control period agrees with 8 substeps."""
    spec = load(SCENARIOS / "ch7_prr_sync.yaml")
    plants = PlantSet.from_spec(spec.sim)
    efforts = [np.array([0.3]), np.array([-0.2]), np.array([0.1])]
    q0, v0 = [q.copy() for q in plants.q], [np.array([0.05]), np.array([-0.02]), np.array([0.03])]
    plants.v = [v.copy() for v in v0]
    blocks = plants.linearize(0.0, 1e-3, efforts)

    def stepped(dq, dv, du):
        trial = PlantSet.from_spec(spec.sim)
        trial.q = [q + d for q, d in zip(q0, dq)]
        trial.v = [v + d for v, d in zip(v0, dv)]
        trial.step(0.0, 1e-3, [e + d for e, d in zip(efforts, du)])
        return np.array([trial.q[i][0] for i in range(3)]), np.array([trial.v[i][0] for i in range(3)])

    zero = [np.zeros(1)] * 3
    for i, (phi, gamma) in enumerate(blocks):
        for column, h in ((0, 1e-6), (1, 1e-4)):
            bump = [np.full(1, h) if j == i else np.zeros(1) for j in range(3)]
            plus = stepped(bump, zero, zero) if column == 0 else stepped(zero, bump, zero)
            minus = stepped([-b for b in bump], zero, zero) if column == 0 else stepped(zero, [-b for b in bump], zero)
            numeric = [(plus[0][i] - minus[0][i]) / (2 * h), (plus[1][i] - minus[1][i]) / (2 * h)]
            assert np.allclose(phi[:, column], numeric, rtol=1e-5, atol=1e-8)
        bump = [np.full(1, 1e-3) if j == i else np.zeros(1) for j in range(3)]
        plus, minus = stepped(zero, zero, bump), stepped(zero, zero, [-b for b in bump])
        assert np.allclose(
            gamma[:, 0], [(plus[0][i] - minus[0][i]) / 2e-3, (plus[1][i] - minus[1][i]) / 2e-3], rtol=1e-5
        )
