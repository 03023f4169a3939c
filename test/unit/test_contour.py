"""The five-axis contour (core/contour.py): exact derivatives, the inverse kinematics (6.1), the
coupling (6.12), the contour error and the book's estimate (6.4)-(6.6), and bad input."""

import math
import re

import numpy as np
import pytest

from sync_control.core.contour import C_FLOOR, FiveAxisKinematics, coupling_of, estimated_contour_error
from sync_control.core.jet import Jet
from sync_control.core.plans import build_plan

WAVE = {
    "kind": "contour",
    "path": {
        "kind": "wave",
        "start": [0, 0, 0],
        "span": [0.03, 0.03, 0.014],
        "amplitude": [0, 0.006, -0.001],
        "cycles": [1, 1, 2],
    },
    "rotary": {"a_deg": [0, -5], "c_deg": [0, -10]},
    "dz": 0.05,
    "profile": {"duration": 1.2, "ramp": 0.2},
}
LINE = {
    "kind": "contour",
    "path": {"kind": "line", "start": [0, 0, 0], "end": [0.03, 0.025, 0.014]},
    "profile": {"duration": 1.2, "ramp": 0.2},
}


def with_(base, **changes):
    out = {**base, **changes}
    out["path"] = {**base["path"], **changes.get("path", {})}
    return out


def test_jets_give_the_derivatives_of_their_function():
    """sin(x^2) / sqrt(1 + x) at 0.7 against its closed-form derivatives."""
    x = Jet.variable(0.7)
    s, _ = (x * x).sin_cos()
    f = s / (x + 1.0).sqrt()
    g = lambda v: math.sin(v * v) / math.sqrt(1 + v)
    h = 1e-3
    numeric = [g(0.7), (g(0.7 + h) - g(0.7 - h)) / (2 * h), (g(0.7 + h) - 2 * g(0.7) + g(0.7 - h)) / h**2]
    assert [f.value(k) for k in range(3)] == pytest.approx(numeric, rel=1e-5)


@pytest.mark.parametrize("config", [LINE, WAVE], ids=["line", "wave"])
def test_path_derivatives_and_coupling_rates_agree_with_finite_differences(config):
    plan = build_plan(config, [0.0, 0.0, 0.0])
    sigma, h = np.linspace(0.05, 0.95, 7), 1e-6
    p, up, down = plan.contour.at(sigma), plan.contour.at(sigma + h), plan.contour.at(sigma - h)
    assert np.allclose((up.x - down.x) / (2 * h), p.x1, atol=1e-9)
    assert np.allclose((up.x1 - down.x1) / (2 * h), p.x2, atol=1e-7)
    assert np.allclose((up.c - down.c) / (2 * h), p.c1, atol=1e-6)
    assert np.allclose((up.c1 - down.c1) / (2 * h), p.c2, atol=1e-4)
    # and in time, as the planner publishes them
    for i in (1, 2, 3):
        a, b = plan.desired(i, 0.5 - 1e-6), plan.desired(i, 0.5 + 1e-6)
        d = plan.desired(i, 0.5)
        assert (b.x - a.x) / 2e-6 == pytest.approx(d.x_dot, rel=1e-6)
        assert (b.c - a.c) / 2e-6 == pytest.approx(d.c_dot, rel=1e-5)


def test_inverse_kinematics_is_the_identity_at_zero_angles_and_a_rotation_otherwise():
    p = [Jet.variable(v) for v in (0.01, -0.02, 0.005)]
    zero = Jet.variable(0.0) * 0.0
    machine = FiveAxisKinematics(dz=0.05)
    assert [j.value() for j in machine.machine(p, zero, zero)] == pytest.approx([0.01, -0.02, 0.005])
    a, c = zero + 0.3, zero - 0.7
    x = np.array([j.value() for j in machine.machine(p, a, c)])
    # (6.1) rotates p + Dz e_z and subtracts Dz e_z: the distance to (0, 0, -Dz) is kept
    assert np.linalg.norm(x + [0, 0, 0.05]) == pytest.approx(np.linalg.norm([0.01, -0.02, 0.055]))


def test_a_line_has_constant_coupling_from_its_direction():
    plan = build_plan(LINE, [0.0, 0.0, 0.0])
    t = np.array([0.03, 0.025, 0.014]) / np.linalg.norm([0.03, 0.025, 0.014])
    for time in (0.1, 0.6, 1.1):
        c = [plan.desired(i, time) for i in (1, 2, 3)]
        assert [d.c[0] for d in c] == pytest.approx(coupling_of(t))
        assert all(d.c_dot[0] == pytest.approx(0.0, abs=1e-12) for d in c)
    # c_i e_i all equal <=> the error lies along the tangent: no contour error
    e = 1e-5 * t
    assert np.allclose(coupling_of(t) * e, (coupling_of(t) * e)[0])


def test_the_estimate_agrees_with_the_exact_contour_error_to_first_order_in_e_over_rho():
    """(6.4)-(6.6): |exact - T e| shrinks as |e|^2 / rho (ten times smaller e: ~100 times closer)."""
    plan = build_plan(WAVE, [0.0, 0.0, 0.0])
    t = np.linspace(0.1, 1.1, 40)
    x_d = np.array([[plan.desired(i, tk).x[0] for i in (1, 2, 3)] for tk in t])
    sigma = np.array([plan.sigma(tk)[0] for tk in t])
    direction = np.random.default_rng(3).normal(size=x_d.shape)
    gaps = []
    for size in (1e-4, 1e-5):
        e = size * direction
        exact = plan.contour_error(x_d - e, sigma)
        gaps.append(np.max(np.abs(exact - estimated_contour_error(plan.contour.at(sigma), e))))
        assert np.max(np.abs(exact)) > 0.3 * size
    assert gaps[1] < gaps[0] / 50


@pytest.mark.parametrize(
    "change, message",
    [
        ({"path": {"end": [0.03, 0.025, 0.0]}}, "c_1 of (6.12) falls to 0"),
        ({"path": {"start": [0, 0]}}, "plan.path.start: need 3 numbers, got [0, 0]"),
        ({"path": {"kind": "spiral"}}, "plan.path.kind: 'spiral' is not one of 'line', 'wave'"),
        ({"path": {"kind": []}}, "plan.path.kind: [] is not one of"),
        ({"rotary": 0}, "plan.rotary: expected a mapping"),
        ({"guard": []}, "plan.guard: expected a mapping"),
        ({"profile": {"duration": 1.2, "ramp": 0.7}}, "plan.profile.ramp"),
        ({"guard": {"c_min": 0.5}}, "plan.guard.c_min"),
        ({"rotary": {"a_deg": [0, 200]}}, "plan.rotary.a_deg"),
        ({"speed": 3}, "plan.speed: unknown field"),
    ],
)
def test_bad_contours_are_refused_naming_the_field(change, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        build_plan(with_(LINE, **change), [0.0, 0.0, 0.0])


def test_a_guard_holds_a_vanishing_coefficient_and_the_axes_must_start_on_the_contour():
    flat = with_(LINE, path={"end": [0.03, 0.025, 0.0]}, guard={"c_min": C_FLOOR})
    plan = build_plan(flat, [0.0, 0.0, 0.0])
    assert abs(plan.desired(1, 0.5).c[0]) == C_FLOOR and plan.desired(1, 0.5).c_dot[0] == 0.0
    with pytest.raises(ValueError, match="agents.initial: the axes start at"):
        build_plan(LINE, [0.001, 0.0, 0.0])
