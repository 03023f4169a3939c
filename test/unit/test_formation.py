"""Formation plans of book Ch.8: shape schedules, analytic derivatives, the c_i guard and refusals."""

import math

import numpy as np
import pytest

from sync_control.core.plans.formation import FormationPlan
from sync_control.core.plans.shapes import SHAPES, ShapeSample, schedule, sgnpow

# §8.4: 20 robots on a superellipse, angles off the axes (9 + 18 k deg).
SUPERELLIPSE = {
    "kind": "formation",
    "shape": "superellipse",
    "a": 20,
    "b": 40,
    "m0": 1,
    "mf": 0.125,
    "tau_m": 1.0,
    "phi_deg": [9.0 + 18.0 * k for k in range(20)],
    "guard": "none",
}
# §8.5 case 1 with angles that stay inside their quadrants (no guard needed).
CIRCLE = {
    "kind": "formation",
    "shape": "circumcircle",
    "R0": 2.4,
    "Rf": 4.8,
    "phi0_deg": [10.0, 100.0, 200.0],
    "phif_deg": [80.0, 170.0, 260.0],
    "guard": "none",
}
# §8.5 case 2 with robot 2 moved off the axis (the book's starts on it).
ARCS = {
    "kind": "formation",
    "shape": "ellipse_arcs",
    "a0": 3,
    "af": 5,
    "b0": 1,
    "bf": 3,
    "alpha0_deg": [30.0, -5.0, -30.0],
    "alphaf_deg": [75.0, -25.0, -75.0],
    "guard": "none",
}
# The likely intent of case 1 (a rigid 120 deg turn, seeds §3) and the book's case 2: both cross axes.
TURN = {**CIRCLE, "phi0_deg": [0.0, 120.0, 240.0], "phif_deg": [120.0, 240.0, 360.0], "guard": {"p_min": 0.1}}
BOOK_ARCS = {**ARCS, "alpha0_deg": [30.0, 0.0, -30.0], "guard": {"p_min": 0.1}}


def _plan(config, n=None):
    n = n or len(config.get("phi_deg") or config.get("phi0_deg") or config["alpha0_deg"])
    return FormationPlan.from_config(config, [0.0] * (3 * n))


def _rows(plan, i, t):
    d = plan.desired(i, t)
    return np.array([d.x, d.x_dot, d.x_ddot, d.c, d.c_dot, d.c_ddot])


def test_schedule_function_of_section_8_5():
    assert schedule(0.0)[0] == 0.0 and schedule(1.0)[0] == 0.5
    assert schedule(3.0)[0] == pytest.approx(0.957, abs=5e-4)
    assert schedule(8.0)[0] == pytest.approx(0.99989, abs=1e-5)
    assert schedule(0.0)[1] == pytest.approx(1.0 / math.e, rel=1e-12)  # moves at once
    assert schedule(-1.0) == (0.0, 0.0, 0.0)
    h = 1e-4
    for t in (0.01, 0.05, 0.15, 0.5, 1.0, 2.5, 6.0):
        s_minus, s, s_plus = (schedule(t + k * h)[0] for k in (-1, 0, 1))
        assert schedule(t)[1] == pytest.approx((s_plus - s_minus) / (2 * h), abs=1e-8)
        assert schedule(t)[2] == pytest.approx((s_plus - 2 * s + s_minus) / h**2, abs=1e-6)


@pytest.mark.parametrize(
    "config",
    [SUPERELLIPSE, CIRCLE, ARCS, TURN, BOOK_ARCS],
    ids=["superellipse", "circumcircle", "ellipse_arcs", "turn_guarded", "book_arcs_guarded"],
)
def test_derivatives_match_central_differences(config):
    """x', x'', c', c'' against central differences of x and c.

    |error| <= 1e-8 (1 + |value|) for first and 5e-6 (1 + |value|) for second derivatives: with
    h = 1e-5 and 2e-4 the truncation (h^2 |f'''| / 6, h^2 |f''''| / 12) and round-off (1e-16 |f| / h,
    4e-16 |f| / h^2) stay below 3e-10 and 1e-6 for these shapes. Stencils where the guard switches
    or a clamped c changes sign (a robot crossing an axis: c jumps, by design) are skipped.
    """
    plan = _plan(config)
    compared = 0
    for i in sorted({1, 2, plan.n}):
        for t in (0.01, 0.05, 0.11, 0.19, 0.4, 1.0, 2.2, 4.5):
            exact = _rows(plan, i, t)
            for h, derivative, tolerance in ((1e-5, 1, 1e-8), (2e-4, 2, 5e-6)):
                stencil = [t - h, t, t + h]
                before, here, after = (_rows(plan, i, tk) for tk in stencil)
                if any(plan.guard_active(i, tk) != plan.guard_active(i, t) for tk in stencil) or np.any(
                    np.sign(before[3]) != np.sign(after[3])
                ):
                    continue
                for value, rate in ((0, derivative), (3, 3 + derivative)):
                    numeric = (
                        (after[value] - before[value]) / (2 * h)
                        if derivative == 1
                        else (after[value] - 2 * here[value] + before[value]) / h**2
                    )
                    assert np.all(np.abs(numeric - exact[rate]) <= tolerance * (1 + np.abs(exact[rate]))), (
                        i,
                        t,
                        derivative,
                        numeric,
                        exact[rate],
                    )
                    compared += 1
    assert compared >= 4 * 8 * 2


def test_targets_lie_on_the_shapes():
    plan = _plan(SUPERELLIPSE)
    for t in (0.0, 0.3, 1.0, 5.0):
        m = plan.shape(t).parameters["m"]
        for i in range(1, 21):
            x, y, _ = plan.desired(i, t).x
            assert abs(x / 20) ** (2 / m) + abs(y / 40) ** (2 / m) == pytest.approx(1.0, abs=1e-12)
    assert plan.shape(0.0).parameters["m"] == 1.0
    assert plan.shape(1.0).parameters["m"] == pytest.approx(0.125 + 0.875 * math.exp(-1.0), abs=1e-15)
    circle = _plan(TURN)
    for t in (0.0, 0.1, 1.0, 3.0):
        r = 2.4 + 2.4 * schedule(t)[0]
        for i in (1, 2, 3):
            assert np.hypot(*circle.desired(i, t).x[:2]) == pytest.approx(r, abs=1e-12)
    arcs = _plan(BOOK_ARCS)
    for t in (0.0, 0.2, 1.0, 8.0):
        a, b = 3 + 2 * schedule(t)[0], 1 + 2 * schedule(t)[0]
        for i in (1, 2, 3):
            x, y, _ = arcs.desired(i, t).x
            assert (x / a) ** 2 + (y / b) ** 2 == pytest.approx(1.0, abs=1e-12)
    # the printed phi = atan2(b sin alpha, a cos alpha) starts the book's case 2 in a line (seeds §3)
    start = np.array([arcs.desired(i, 0.0).x[:2] for i in (1, 2, 3)])
    assert np.allclose(start, [[2.946, 0.189], [3.0, 0.0], [2.946, -0.189]], atol=5e-4)


def test_desired_layout_heading_center_and_coefficient():
    plan = _plan({**CIRCLE, "center": [1.5, -2.0]})
    d = plan.desired(1, 0.0)
    phi = math.radians(10.0)
    assert np.allclose(d.x, [1.5 + 2.4 * math.cos(phi), -2.0 + 2.4 * math.sin(phi), 0.0], atol=1e-12)
    assert np.allclose(d.c, [1 / math.cos(phi), 1 / math.sin(phi), 1.0], atol=1e-12)
    assert d.x_dot[2] == d.x_ddot[2] == d.c_dot[2] == d.c_ddot[2] == 0.0
    assert all(a.shape == (3,) for a in (d.x, d.x_dot, d.x_ddot, d.c, d.c_dot, d.c_ddot))
    superellipse = _plan(SUPERELLIPSE)
    d = superellipse.desired(3, 0.5)  # c_i = A_i^-1: c x^d = [a, b] on every robot (C of (8.2))
    assert np.allclose(d.c[:2] * d.x[:2], [20.0, 40.0], atol=1e-12)
    m, phi = superellipse.shape(0.5).parameters["m"], math.radians(45.0)  # (8.34)
    assert np.allclose(d.x[:2], [20.0 * sgnpow(math.cos(phi), m), 40.0 * sgnpow(math.sin(phi), m)], atol=1e-12)
    assert sgnpow(-0.25, 0.5) == -0.5 and sgnpow(0.0, 0.125) == 0.0
    assert (plan.n, plan.horizon, superellipse.n, superellipse.horizon) == (3, 8.0, 20, 5.0)


def test_shape_sample_and_outline():
    plan = _plan({**ARCS, "center": [1.0, 2.0]})
    sample = plan.shape(1.0)
    assert isinstance(sample, ShapeSample) and sample.kind == "ellipse_arcs"
    assert sample.parameters == pytest.approx({"a": 4.0, "b": 2.0}) and sample.center == (1.0, 2.0)
    for i, phi in enumerate(sample.angles_rad, start=1):  # the angles and parameters give q^d
        x, y, _ = plan.desired(i, 1.0).x
        assert (x, y) == pytest.approx((1.0 + 4.0 * math.cos(phi), 2.0 + 2.0 * math.sin(phi)), abs=1e-12)
    curve = plan.outline(1.0, points=50)
    assert curve.shape == (50, 2) and np.allclose(curve[0], curve[-1])
    assert np.allclose(((curve[:, 0] - 1.0) / 4.0) ** 2 + ((curve[:, 1] - 2.0) / 2.0) ** 2, 1.0)
    square = _plan(SUPERELLIPSE).outline(5.0)
    m = 0.125 + 0.875 * math.exp(-5.0)
    assert square.shape == (200, 2)
    assert np.allclose(np.abs(square[:, 0] / 20) ** (2 / m) + np.abs(square[:, 1] / 40) ** (2 / m), 1.0)
    assert _plan(TURN).shape(3.0).parameters["R"] == pytest.approx(2.4 + 2.4 * schedule(3.0)[0])
    with pytest.raises(ValueError, match=r"outline\.points: 2 outside the allowed range \[3, inf\)"):
        plan.outline(0.0, points=2)


@pytest.mark.parametrize("config", [TURN, BOOK_ARCS], ids=["turn", "book_arcs"])
def test_guard_holds_the_clamped_coefficient(config):
    plan = _plan(config)
    active = [0, 0]
    for t in np.linspace(0.0, 8.0, 801):
        for i in (1, 2, 3):
            d = plan.desired(i, t)
            assert np.all(np.abs(1.0 / d.c[:2]) >= 0.1)
            for axis, clamped in enumerate(plan.guard_active(i, t)):
                if clamped:
                    active[axis] += 1
                    assert abs(d.c[axis]) == 10.0 and d.c_dot[axis] == 0.0 and d.c_ddot[axis] == 0.0
                else:
                    assert d.c[axis] * (math.cos, math.sin)[axis](plan.shape(t).angles_rad[i - 1]) == pytest.approx(
                        1.0, abs=1e-9
                    )
    assert sum(active) > 0
    # exact q^d where clamped: the book's robot 2 starts on the x axis, c_y = +1/p_min (sign(0) = +1)
    if config is BOOK_ARCS:
        d = plan.desired(2, 0.0)
        assert plan.guard_active(2, 0.0) == (False, True)
        assert d.x[1] == 0.0 and d.c[1] == 10.0 and d.c[0] == pytest.approx(1.0)


def test_superellipse_guard_clamps_the_signed_power():
    plan = _plan({**SUPERELLIPSE, "phi_deg": [0.0, 45.0, 90.0], "guard": {"p_min": 0.2}}, n=3)
    d = plan.desired(3, 0.0)  # on the y axis: exactly there, c_x held at 1/p_min
    assert d.x[0] == 0.0 and d.x[1] == 40.0 and d.c[0] == 5.0 and d.c_dot[0] == d.c_ddot[0] == 0.0
    assert plan.guard_active(3, 0.0) == (True, False) and plan.guard_active(2, 0.0) == (False, False)
    assert not any(_plan(SUPERELLIPSE).guard_active(1, 0.0))


def _reported_time(err) -> float:
    return float(str(err.value).split("t = ")[1].split(" s")[0])


def _time_of(s: float) -> float:
    """The t (s) with s(t) = s (s is increasing), by bisection on [0, 100] s."""
    low, high = 0.0, 100.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if schedule(middle)[0] >= s else (middle, high)
    return high


def test_singular_schedules_are_refused_without_guard_naming_robot_and_time():
    with pytest.raises(
        ValueError,
        match=r"plan\.alpha0_deg\.1: robot 2 is on the shape's x axis at t = 0\.000 s "
        r"\(sin phi = 0; c_i = A_i\^-1 is singular there\); .*plan\.guard",
    ):
        _plan({**BOOK_ARCS, "guard": "none"})
    with pytest.raises(
        ValueError,
        match=r"plan\.phi_deg\.2: robot 3 is on the shape's y axis at t = 0\.000 s "
        r"\(sgnpow\(cos phi, m\) = 0",
    ):
        _plan({**SUPERELLIPSE, "phi_deg": [10.0, 20.0, 90.0]}, n=3)
    # robot 2 turns 20 -> 100 deg and crosses the y axis where |cos phi| = |cos(20 + 80 s)| < 1e-3
    with pytest.raises(ValueError, match=r"plan\.phi0_deg\.1, plan\.phif_deg\.1: robot 2 .* y axis at t = ") as err:
        _plan({**CIRCLE, "phi0_deg": [10.0, 20.0, 200.0], "phif_deg": [80.0, 100.0, 260.0]})
    s_cross = (70.0 - math.degrees(math.asin(1e-3))) / 80.0  # where cos phi reaches 1e-3
    assert _reported_time(err) == pytest.approx(_time_of(s_cross), abs=6e-4)  # printed to 1 ms
    # a robot that ends on an axis is caught as it approaches it: 1.396 rad (1 - s) = 1e-3
    with pytest.raises(ValueError, match=r"robot 1 is on the shape's y axis at t = ") as err:
        _plan({**CIRCLE, "phif_deg": [90.0, 170.0, 260.0]})
    assert _reported_time(err) == pytest.approx(_time_of(1.0 - 1e-3 / math.radians(80.0)), abs=6e-4)
    # the superellipse: |cos 60 deg|^m = 0.5^m < 1e-3 once m > 9.966, i.e. after the horizon 5 s
    with pytest.raises(ValueError, match=r"robot 2 is on the shape's y axis at t = ") as err:
        _plan({**SUPERELLIPSE, "phi_deg": [45.0, 60.0, 45.0], "m0": 1.0, "mf": 10.0}, n=3)
    m_cross = math.log(1e-3) / math.log(0.5)
    assert _reported_time(err) == pytest.approx(-math.log(1.0 - (m_cross - 1.0) / 9.0), abs=1e-3)
    with pytest.raises(ValueError, match=r"plan\.phi0_deg\.0: robot 1 is on the shape's x axis at t = 0\.000 s"):
        _plan({**TURN, "guard": "none"})


@pytest.mark.parametrize(
    "change, message",
    [
        ({"shape": "square"}, r"plan\.shape: 'square' is not one of " + ", ".join(repr(k) for k in SHAPES)),
        (
            {"phi_deg": [10.0] * 19},
            r"plan\.phi_deg: need 20 numbers \(one per n\)",
        ),
        ({"phi_deg": "all"}, r"plan\.phi_deg: need 20 numbers .*, got 'all'"),
        ({"phi_deg": [10.0] * 19 + [float("nan")]}, r"plan\.phi_deg\.19: expected a finite number, got nan"),
        ({"a": 0}, r"plan\.a: 0 outside the allowed range \(0, 10000\] m"),
        ({"b": -3.0}, r"plan\.b: -3\.0 outside the allowed range \(0, 10000\] m"),
        ({"a": 2e4}, r"plan\.a: 20000\.0 outside the allowed range"),
        ({"a": True}, r"plan\.a: expected a finite number, got True"),
        ({"m0": 0.001}, r"plan\.m0: 0\.001 outside the allowed range \[0\.01, 10\]"),
        ({"mf": 11}, r"plan\.mf: 11 outside the allowed range"),
        ({"tau_m": 0.0}, r"plan\.tau_m: 0\.0 outside the allowed range \(0, 1000\] s"),
        ({"guard": {"p_min": 0.6}}, r"plan\.guard\.p_min: 0\.6 outside the allowed range \(0, 0\.5\]"),
        ({"guard": {"p_min": 0.1, "x": 1}}, r"plan\.guard\.x: unknown field; allowed: p_min"),
        ({"guard": "yes"}, r"plan\.guard: need none or"),
        ({"center": [0.0]}, r"plan\.center: need 2 numbers, got \[0\.0\]"),
        (
            {"tau": 1.0},
            r"plan\.tau: unknown field for shape superellipse; allowed: kind, repeat, shape, center, guard, a, b",
        ),
        ({"R0": 1.0}, r"plan\.R0: unknown field for shape superellipse"),
    ],
)
def test_bad_fields_are_refused_naming_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        _plan({**SUPERELLIPSE, **change}, n=20)


def test_missing_fields_and_bad_start_are_refused():
    config = dict(CIRCLE)
    del config["Rf"]
    with pytest.raises(ValueError, match=r"plan\.Rf: missing \(final radius; m, \(0, 10000\]\)"):
        _plan(config)
    missing = r"plan\.phif_deg: missing \(each robot's final angle; one number per n, deg\)"
    with pytest.raises(ValueError, match=missing):
        _plan({key: value for key, value in CIRCLE.items() if key != "phif_deg"})
    with pytest.raises(ValueError, match=r"3 state DOF \[x, y, theta\] each, got 7 start values"):
        FormationPlan.from_config(CIRCLE, [0.0] * 7)
