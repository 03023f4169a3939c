"""Regressors and task maps against Pinocchio: Y theta = H a_r + C(q, v) v_r + F at random states."""

import numpy as np
import pinocchio as pin
import pytest

from sync_control.core.laws.manipulator import build_model, resolve_model
from sync_control.core.regressors import (
    AxisRegressor,
    CrsA460Regressor,
    PinocchioRegressor,
    TwoLinkPlanarRegressor,
    fit_theta,
    inverse_dynamics,
    true_theta,
)
from sync_control.core.tasks import CartesianSpace, SingularConfiguration
from sync_control.core.urdf import robot_model
from sync_sim.plants.arm import read_urdf

BOOK_THETA = np.array([0.12, 0.03, 0.045])  # (5.34) with l = 0.3 m, m = 1 kg


def model_of(name):
    return robot_model(read_urdf(name))


def resolved_model(config, urdf, n_dof):
    """build_model of the config with its defaults made explicit (theta fitted), as the launcher does."""
    robot = model_of(urdf) if urdf else None
    return build_model(resolve_model(config, robot, n_dof), robot, n_dof)


def dynamics_terms(model, q, v):
    """H(q) (symmetrized: crba fills the upper triangle), C(q, v) (Christoffel) and g(q) from Pinocchio."""
    data = model.createData()
    h = pin.crba(model, data, q)
    h = np.triu(h) + np.triu(h, 1).T
    return h, pin.computeCoriolisMatrix(model, data, q, v), pin.computeGeneralizedGravity(model, data, q)


def random_states(rng, n_dof, count=50):
    return [rng.uniform(-np.pi, np.pi, (4, n_dof)) for _ in range(count)]


@pytest.mark.parametrize("name", ["planar_2link", "crs_a460_3dof"])
@pytest.mark.parametrize("friction", [False, True])
def test_pinocchio_slotine_li_regressor_is_h_a_plus_c_v_r_plus_g(name, friction):
    model = model_of(name)
    y = PinocchioRegressor(model, friction=friction)
    theta = y.theta()
    assert y.n_params == 10 * model.nv + (model.nv if friction else 0) == theta.size
    worst = 0.0
    for q, v, v_r, a_r in random_states(np.random.default_rng(1), model.nv):
        h, c, g = dynamics_terms(model, q, v)
        expected = h @ a_r + c @ v_r + g + (model.damping * v_r if friction else 0.0)
        worst = max(worst, np.max(np.abs(y(q, v, v_r, a_r) @ theta - expected)))
    assert worst < 1e-10


def test_book_two_link_regressor_equals_pinocchio_and_the_printed_y23_does_not():
    """(5.35) with theta (5.34) = [0.12, 0.03, 0.045] gives Pinocchio's torques on planar_2link;
    the book's printed Y23 (q2' instead of q1') does not."""
    model = model_of("planar_2link")
    book, pinocchio = TwoLinkPlanarRegressor(), PinocchioRegressor(model)
    theta_p = pinocchio.theta()
    worst = printed_worst = 0.0
    for q, v, v_r, a_r in random_states(np.random.default_rng(3), 2):
        tau = pinocchio(q, v, v_r, a_r) @ theta_p
        y = book(q, v, v_r, a_r)
        worst = max(worst, np.max(np.abs(y @ BOOK_THETA - tau)))
        y[1, 2] = a_r[0] * np.cos(q[1]) + v[1] * v_r[0] * np.sin(q[1])  # as printed
        printed_worst = max(printed_worst, np.max(np.abs(y @ BOOK_THETA - tau)))
    assert worst < 1e-10
    assert printed_worst > 1e-2
    assert np.allclose(true_theta(book, model), BOOK_THETA, atol=1e-12)


def test_crs_a460_twelve_parameter_model_reproduces_pinocchio():
    """Fit theta of (5.29) to the URDF from random states, then check fresh states to round-off."""
    model = model_of("crs_a460_3dof")
    regressor = CrsA460Regressor()
    theta, residual = fit_theta(regressor, model)
    assert residual < 1e-10
    data = model.createData()
    worst = 0.0
    for q, v, v_r, a_r in random_states(np.random.default_rng(4), 3):
        h, c, g = dynamics_terms(model, q, v)
        worst = max(
            worst, np.max(np.abs(regressor(q, v, v_r, a_r) @ theta - (h @ a_r + c @ v_r + g + model.damping * v_r)))
        )
        assert np.allclose(regressor(q, v, v, a_r) @ theta, inverse_dynamics(model, data, q, v, a_r), atol=1e-10)
    assert worst < 1e-10
    w = dict(zip(regressor.names, theta))
    # The geometry's closed forms: forearm + 1 kg tool, 3.5 kg with its centre 0.194 m out, upper arm 0.305 m.
    b = (2.5 * 0.14 + 1.0 * 0.33) / 3.5
    assert w["w1"] == pytest.approx(3.5 * 0.305 * b, rel=1e-10)
    assert (
        w["w2"]
        == pytest.approx(w["w4"], rel=1e-10)
        == pytest.approx(3.5 * b**2 + 0.023 + 1.0 * (0.33 - b) ** 2 + 2.5 * (b - 0.14) ** 2, rel=1e-10)
    )
    assert w["g31"] == pytest.approx(-3.5 * 9.81 * b, rel=1e-10)
    assert [w["fv1"], w["fv2"], w["fv3"]] == pytest.approx([1.5, 1.5, 0.8], rel=1e-10)


def test_crs_a460_printed_c22_c23_break_skew_symmetry_and_ours_keep_it():
    """N = H' - 2C must be skew (N + N^T = 0). Ours (Christoffel) is; with the print's C22, C23 it is not."""
    regressor = CrsA460Regressor()
    theta = fit_theta(regressor, model_of("crs_a460_3dof"))[0]
    w1 = theta[0]
    rng = np.random.default_rng(5)
    q, v = rng.normal(size=(2, 3))
    zero, eye = np.zeros(3), np.eye(3)

    def h_of(q):
        g = regressor(q, zero, zero, zero) @ theta
        return np.column_stack([regressor(q, zero, zero, eye[j]) @ theta - g for j in range(3)])

    step = 1e-6
    h_dot = (h_of(q + step * v) - h_of(q - step * v)) / (2 * step)
    c = np.column_stack(
        [
            regressor(q, v, eye[j], zero) @ theta - regressor(q, v, zero, zero) @ theta - theta[9:] * eye[j]
            for j in range(3)
        ]
    )
    n = h_dot - 2 * c
    assert np.max(np.abs(n + n.T)) < 1e-8
    printed = c.copy()
    printed[1, 1] = -0.5 * np.cos(q[2]) * w1 * v[2]
    printed[1, 2] = -0.5 * np.cos(q[2]) * w1 * v[2] - np.cos(q[2]) * w1 * v[1]
    n = h_dot - 2 * printed
    assert np.max(np.abs(n + n.T)) > 0.1 * w1 * np.max(np.abs(v))


def test_axis_regressor():
    y = AxisRegressor(2)
    theta = np.array([2.0, 0.5, 3.0, 0.25])  # H_1, C_1, H_2, C_2
    tau = y(np.zeros(2), np.ones(2), np.array([1.0, -2.0]), np.array([4.0, 5.0])) @ theta
    assert tau.tolist() == [2.0 * 4.0 + 0.5 * 1.0, 3.0 * 5.0 + 0.25 * -2.0]
    assert y.names == ("H_1", "C_1", "H_2", "C_2")


def test_cartesian_map_of_the_planar_arm():
    model = model_of("planar_2link")
    task = CartesianSpace(model, "tool", axes=[0, 1], base=[1.0, 2.0, 0.0])
    q, v = np.array([0.4, 1.1]), np.array([0.7, -0.3])
    point = task.update(q, v)
    x, x_dot = point.x, point.x_dot
    l1 = l2 = 0.3
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
    assert x == pytest.approx([1.0 + l1 * c1 + l2 * c12, 2.0 + l1 * s1 + l2 * s12], abs=1e-14)
    jac = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    assert point.jacobian == pytest.approx(jac, abs=1e-14)
    assert x_dot == pytest.approx(jac @ v, abs=1e-14)
    # J' q' is the tool's classical acceleration at q'' = 0, and J' = dJ/dt along q'.
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(2))
    accel = pin.getFrameClassicalAcceleration(
        model, data, model.getFrameId("tool"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    ).linear[:2]
    assert point.jacobian_dot @ v == pytest.approx(accel, abs=1e-12)
    step = 1e-6
    ahead, behind = task.update(q + step * v, v), task.update(q - step * v, v)
    assert point.jacobian_dot == pytest.approx((ahead.jacobian - behind.jacobian) / (2 * step), abs=1e-8)
    # The joint reference is d/dt (J^-1 x'_r): q''_r = J^-1 (x''_r - J' q'_r).
    x_r_dot, x_r_ddot = np.array([0.2, -0.1]), np.array([1.0, 0.5])
    q_r_dot, q_r_ddot = point.joint_reference(x_r_dot, x_r_ddot)
    assert jac @ q_r_dot == pytest.approx(x_r_dot, abs=1e-14)
    assert jac @ q_r_ddot + point.jacobian_dot @ q_r_dot == pytest.approx(x_r_ddot, abs=1e-13)
    assert point.to_joint(np.array([1.0, 2.0])) == pytest.approx(jac.T @ [1.0, 2.0], abs=1e-14)


def test_singular_arm_is_refused():
    task = CartesianSpace(model_of("planar_2link"), "tool", [0, 1])
    task.update(np.array([0.3, 0.01]), np.zeros(2))  # |sin q2| = 0.01: near but not below 1e-3 scaled
    with pytest.raises(SingularConfiguration, match="singular configuration at q = \\[0.3, 0.0\\]"):
        task.update(np.array([0.3, 0.0]), np.zeros(2))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"frame": "hand", "axes": [0, 1]}, "frame: 'hand' is not a frame"),
        ({"frame": "tool", "axes": [0, 0]}, "axes: need 2 distinct world axes"),
        ({"frame": "tool", "axes": [0, 3]}, r"axes\.1: 3 outside the allowed range \[0, 2\]"),
        ({"frame": "tool", "axes": [0, 1], "base": [0, 1]}, "base: need 3 numbers"),
    ],
)
def test_cartesian_map_refuses_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CartesianSpace(model_of("planar_2link"), **kwargs)


def test_build_model_defaults_theta_to_the_urdf():
    model = resolved_model({"regressor": "crs_a460"}, "crs_a460_3dof", 3)
    assert model.theta == pytest.approx(fit_theta(CrsA460Regressor(), model_of("crs_a460_3dof"))[0], abs=1e-12)
    planar = resolved_model(
        {"regressor": "two_link_planar", "task": "cartesian", "frame": "tool", "axes": [0, 1], "base": [1.0, 0.0, 0.0]},
        "planar_2link",
        2,
    )
    assert planar.theta == pytest.approx(BOOK_THETA, abs=1e-12)
    assert isinstance(planar.task, CartesianSpace)
    given = resolved_model(
        {"regressor": "axis", "theta": [1.0, 2.0], "theta_min": [0.0, 0.0], "theta_max": [5.0, 5.0]}, None, 1
    )
    assert given.theta.tolist() == [1.0, 2.0] and given.theta_max.tolist() == [5.0, 5.0]


@pytest.mark.parametrize(
    "config, urdf, n_dof, message",
    [
        ([1, 2], None, 2, "law.model: expected a mapping"),
        (
            {"regressor": "axis", "theta": [1, 2], "gain": 1},
            None,
            1,
            "law.model.gain: unknown field for task joint; allowed: regressor, task, theta",
        ),
        ({"regressor": "scara"}, None, 2, "law.model.regressor: 'scara' is not one of 'axis', 'two_link_planar'"),
        ({"regressor": "two_link_planar", "theta": [1, 2, 3]}, None, 3, "two_link_planar has 2 DOF, the agent 3"),
        ({"regressor": "axis"}, None, 1, "law.model.theta: required for the axis regressor \\(H_1, C_1\\)"),
        ({"regressor": "axis", "theta": [1.0]}, None, 1, "law.model.theta: need 2 numbers"),
        (
            {"regressor": "axis", "theta": [1.0, float("nan")]},
            None,
            1,
            "law.model.theta.1: expected a finite number, got nan",
        ),
        ({"regressor": "axis", "theta": ["1", 2.0]}, None, 1, "law.model.theta.0: expected a finite number, got '1'"),
        ({"regressor": "crs_a460"}, None, 3, "robot_description: law.model without theta needs the robot's URDF"),
        ({"regressor": "two_link_planar", "friction": True}, None, 2, "law.model.friction: only the pinocchio"),
        ({"regressor": "two_link_planar", "task": "polar"}, None, 2, "law.model.task: 'polar' is not one of"),
        (
            {"regressor": "two_link_planar", "task": "cartesian", "frame": "tool"},
            None,
            2,
            "robot_description: task cartesian needs",
        ),
        (
            {"regressor": "two_link_planar", "task": "cartesian", "frame": "hand"},
            "planar_2link",
            2,
            "law.model.frame: 'hand' is not a frame",
        ),
        (
            {"regressor": "two_link_planar", "frame": "tool"},
            None,
            2,
            "law.model.frame: unknown field for task joint; allowed: regressor",
        ),
        ({"regressor": "crs_a460"}, "planar_2link", 3, "robot_description: the URDF has 2 joints, the agent 3"),
        ({"regressor": "two_link_planar"}, "crs_a460_3dof", 2, "robot_description: the URDF has 3 joints"),
        (
            {"regressor": "axis", "theta": [1, 2], "theta_min": [2, 0], "theta_max": [1, 3]},
            None,
            1,
            "law.model.theta_min: above theta_max",
        ),
    ],
)
def test_build_model_refuses_bad_config(config, urdf, n_dof, message):
    with pytest.raises(ValueError, match=message):
        resolved_model(config, urdf, n_dof)


def test_build_model_needs_theta_that_the_resolution_fills_in():
    with pytest.raises(ValueError, match="law.model.theta: missing"):
        build_model({"regressor": "crs_a460"}, model_of("crs_a460_3dof"), 3)
    with pytest.raises(ValueError, match="not a valid URDF"):
        robot_model("<robot")
