"""Desired trajectories: the setpoint step and the jerk-limited S-curve of book Ch.3."""

import math

import numpy as np
import pytest

from sync_control.core.trajectories import RestToRest, Setpoint

V, A, J = 2.0, 4.0, 20.0  # a_max reached iff v j >= a^2 (40 >= 16): T_j = 0.2 s
# distance -> regime with (V, A, J): v_max needs >= v T_acc = 2 (2 0.2 + 0.3) = 1.4,
# a_max needs >= 2 a^3 / j^2 = 0.32
REGIMES = {
    "v_and_a": (5.0, V, A, J),
    "a_only": (1.0, V, A, J),
    "neither": (0.2, V, A, J),
    "v_only": (2.0, 1.0, 5.0, 20.0),  # v j = 20 < a^2 = 25: a_max just out of reach
}


def dense(traj, n=20001):
    t = np.union1d(np.linspace(-0.1, traj.duration + 0.1, n), traj.switch_times)
    x, v, a = (np.array(c) for c in zip(*(traj.sample(tk) for tk in t)))
    return t, x, v, a


@pytest.mark.parametrize("regime", REGIMES)
def test_limits_are_never_exceeded_and_the_move_is_monotone(regime):
    d, v_max, a_max, j_max = REGIMES[regime]
    traj = RestToRest(0.0, d, v_max, a_max, j_max)
    t, x, v, a = dense(traj)
    assert np.abs(v).max() <= v_max * (1 + 1e-9)
    assert np.abs(a).max() <= a_max * (1 + 1e-9)
    assert (v >= -1e-12).all() and (np.diff(x) >= -1e-12).all()
    # jerk is +j, 0, -j, 0, -j, 0, +j inside the 7 segments (empty ones skipped)
    ts = traj.switch_times
    for k, sign in enumerate((1, 0, -1, 0, -1, 0, 1)):
        if ts[k + 1] - ts[k] > 1e-9:
            mid, h = 0.5 * (ts[k] + ts[k + 1]), 1e-6
            jerk = (traj.sample(mid + h)[2] - traj.sample(mid - h)[2]) / (2 * h)
            assert jerk == pytest.approx(sign * j_max, abs=1e-6 * j_max)


@pytest.mark.parametrize("regime", REGIMES)
def test_x_xdot_xddot_are_continuous_at_every_boundary(regime):
    d, v_max, a_max, j_max = REGIMES[regime]
    traj = RestToRest(0.0, d, v_max, a_max, j_max)
    delta = 1e-9
    for tb in traj.switch_times:
        left, right = traj.sample(tb - delta), traj.sample(tb + delta)
        # a jump would be ~a_max; smooth change over 2 delta is bounded by the next derivative
        assert abs(right[0] - left[0]) <= 2 * delta * v_max * (1 + 1e-6) + 1e-14
        assert abs(right[1] - left[1]) <= 2 * delta * a_max * (1 + 1e-6) + 1e-12
        assert abs(right[2] - left[2]) <= 2 * delta * j_max * (1 + 1e-6) + 1e-10


@pytest.mark.parametrize("regime", REGIMES)
def test_derivatives_are_consistent_with_position(regime):
    d, v_max, a_max, j_max = REGIMES[regime]
    traj = RestToRest(0.0, d, v_max, a_max, j_max)
    h = 1e-6
    for t in (np.arange(36) + 0.37) / 36 * traj.duration:  # off the kinks of x''
        x_m, v_m, _ = traj.sample(t - h)
        x, v, a = traj.sample(t)
        x_p, v_p, _ = traj.sample(t + h)
        assert (x_p - x_m) / (2 * h) == pytest.approx(v, abs=1e-6 * v_max)
        assert (v_p - v_m) / (2 * h) == pytest.approx(a, abs=1e-6 * a_max)


@pytest.mark.parametrize("regime", REGIMES)
def test_ends_at_target_at_rest(regime):
    d, v_max, a_max, j_max = REGIMES[regime]
    traj = RestToRest(1.5, 1.5 + d, v_max, a_max, j_max)
    assert traj.sample(traj.duration) == (1.5 + d, 0.0, 0.0)
    assert traj.sample(traj.duration + 10.0) == (1.5 + d, 0.0, 0.0)
    x, v, a = traj.sample(traj.duration * (1 - 1e-12))
    assert x == pytest.approx(1.5 + d, abs=1e-12) and abs(v) < 1e-9 and abs(a) < 1e-9
    assert traj.sample(0.0) == (1.5, 0.0, 0.0) and traj.sample(-1.0) == (1.5, 0.0, 0.0)


def test_peaks_and_duration_per_regime():
    # v_and_a: T_j = 0.2, T_c = 0.3, cruise (5 - 1.4) / 2 = 1.8 s
    t = RestToRest(0.0, 5.0, V, A, J)
    assert (t.peak_velocity, t.peak_acceleration) == (pytest.approx(V), pytest.approx(A))
    assert t.duration == pytest.approx(2 * 0.7 + 1.8)
    # a_only: a (T_j + T_c)(2 T_j + T_c) = 1 -> T_c = (sqrt(T_j^2 + 4 d / a) - 3 T_j) / 2
    t = RestToRest(0.0, 1.0, V, A, J)
    t_c = 0.5 * (math.sqrt(0.04 + 1.0) - 0.6)
    assert t.peak_acceleration == pytest.approx(A)
    assert t.peak_velocity == pytest.approx(A * (0.2 + t_c)) and t.peak_velocity < V
    assert t.duration == pytest.approx(2 * (0.4 + t_c))
    # neither: d = 2 j T_j^3
    t = RestToRest(0.0, 0.2, V, A, J)
    t_j = (0.2 / (2 * J)) ** (1 / 3)
    assert t.peak_acceleration == pytest.approx(J * t_j) and t.peak_acceleration < A
    assert t.peak_velocity == pytest.approx(J * t_j**2)
    assert t.duration == pytest.approx(4 * t_j)
    # v_only: T_j = sqrt(v / j), peak acceleration sqrt(v j) < a_max, cruise (2 - v 2 T_j) / v
    t = RestToRest(0.0, 2.0, 1.0, 5.0, 20.0)
    t_j = math.sqrt(1.0 / 20.0)
    assert t.peak_velocity == pytest.approx(1.0)
    assert t.peak_acceleration == pytest.approx(math.sqrt(20.0))
    assert t.duration == pytest.approx(4 * t_j + (2.0 - 2 * t_j))
    # sampled peaks agree with the reported ones
    for d, v_max, a_max, j_max in REGIMES.values():
        traj = RestToRest(0.0, d, v_max, a_max, j_max)
        _, _, v, a = dense(traj)
        assert v.max() == pytest.approx(traj.peak_velocity, rel=1e-12)
        assert a.max() == pytest.approx(traj.peak_acceleration, rel=1e-12)
        assert a.min() == pytest.approx(-traj.peak_acceleration, rel=1e-12)


@pytest.mark.parametrize("boundary", [1.4, 0.32])
def test_duration_is_continuous_across_regime_changes(boundary):
    below = RestToRest(0.0, boundary * (1 - 1e-9), V, A, J).duration
    above = RestToRest(0.0, boundary * (1 + 1e-9), V, A, J).duration
    assert above == pytest.approx(below, rel=1e-6)


def test_book_exp2_limits_give_a_jerk_limited_move():
    traj = RestToRest(0.0, 6.28, 120.14, 1201.4, 12014.0)
    t_j = (6.28 / (2 * 12014.0)) ** (1 / 3)
    assert t_j == pytest.approx(0.063936, abs=1e-6)
    assert traj.duration == pytest.approx(4 * t_j, rel=1e-12)
    assert traj.duration == pytest.approx(0.2557, abs=1e-4)
    assert traj.peak_velocity == pytest.approx(49.11, abs=0.01)  # < 120.14
    assert traj.peak_acceleration == pytest.approx(768.1, abs=0.1)  # < 1201.4
    # no constant-acceleration or cruise phase
    ts = traj.switch_times
    assert ts[1] == ts[2] and ts[3] == ts[4] and ts[5] == ts[6]
    x, v, a = traj.sample(traj.duration / 2)
    assert x == pytest.approx(3.14, rel=1e-12) and v == pytest.approx(traj.peak_velocity)


def test_negative_move_mirrors_positive_one():
    up, down = RestToRest(1.0, 4.0, V, A, J), RestToRest(4.0, 1.0, V, A, J)
    assert down.duration == up.duration
    for t in np.linspace(0, up.duration, 11):
        xu, vu, au = up.sample(t)
        xd, vd, ad = down.sample(t)
        assert xd == pytest.approx(5.0 - xu)
        assert vd == pytest.approx(-vu) and ad == pytest.approx(-au)


def test_zero_distance_stays_put():
    traj = RestToRest(2.0, 2.0, V, A, J)
    assert traj.duration == 0.0
    assert traj.sample(0.5) == (2.0, 0.0, 0.0) and traj.sample(-0.5) == (2.0, 0.0, 0.0)


def test_vector_move_is_a_synchronized_straight_line():
    start, target = np.array([0.0, 1.0, 2.0]), np.array([5.0, -1.5, 2.0])
    traj = RestToRest(start, target, V, A, J)
    assert traj.duration == RestToRest(0.0, 5.0, V, A, J).duration  # the largest displacement
    for t in np.linspace(-0.1, traj.duration + 0.1, 101):
        x, v, a = traj.sample(t)
        assert x.shape == v.shape == a.shape == (3,)
        s = (x - start) / (target - start + (target == start))
        assert s[0] == pytest.approx(s[1]) and x[2] == 2.0 and v[2] == 0.0
        assert (np.abs(v) <= V * (1 + 1e-9)).all() and (np.abs(a) <= A * (1 + 1e-9)).all()
    x, v, a = traj.sample(traj.duration)
    assert np.array_equal(x, target) and not v.any() and not a.any()


def test_setpoint_steps_at_zero():
    sp = Setpoint(0.0, 6.28)
    assert sp.duration == 0.0
    assert sp.sample(-1e-9) == (0.0, 0.0, 0.0)
    assert sp.sample(0.0) == (6.28, 0.0, 0.0) and sp.sample(1.0) == (6.28, 0.0, 0.0)
    x, v, a = Setpoint([0.0, 0.0], [6.28, 3.14]).sample(0.1)
    assert np.array_equal(x, [6.28, 3.14]) and not v.any() and not a.any()
    with pytest.raises(ValueError):
        x[0] = 1.0  # shared arrays are read-only


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(v_max=0.0),
        dict(a_max=-1.0),
        dict(j_max=math.inf),
        dict(v_max=math.nan),
        dict(a_max=True),
        dict(target=math.nan),
        dict(target=[1.0, 2.0]),
        dict(start=[[0.0]]),
    ],
)
def test_bad_arguments_are_refused(kwargs):
    args = dict(start=0.0, target=1.0, v_max=V, a_max=A, j_max=J) | kwargs
    with pytest.raises(ValueError):
        RestToRest(**args)


# --- Ch.4-5 moves -------------------------------------------------------------------------------


def _derivative_errors(traj, duration, n=20001):
    """Max |d/dt x - x'| and |d/dt x' - x''| away from the acceleration steps, by central differences."""
    t = np.linspace(0.0, duration, n)
    x, v, a = (np.array([np.atleast_1d(traj.sample(tk)[j]) for tk in t]) for j in range(3))
    dt = t[1] - t[0]
    dx = (x[2:] - x[:-2]) / (2 * dt)
    dv = (v[2:] - v[:-2]) / (2 * dt)
    smooth = np.all(np.abs(a[2:] - a[:-2]) < 0.01 * np.max(np.abs(a)), axis=1)  # away from acceleration steps
    return np.max(np.abs(dx - v[1:-1])), np.max(np.abs(dv - a[1:-1])[smooth]), v


def test_trapezoidal_move_covers_the_distance_in_the_duration_at_the_given_acceleration():
    from sync_control.core.trajectories import TrapezoidalMove

    move = TrapezoidalMove(np.array([0.0, 0.1]), np.array([0.5, -0.2]), 4.0, 0.5)
    x_end, v_end, _ = move.sample(4.0)
    assert np.allclose(x_end, [0.5, -0.2]) and np.allclose(v_end, 0.0)
    err_x, err_v, v = _derivative_errors(move, 4.0)
    assert err_x < 1e-4 and err_v < 1e-6  # x' has kinks at the phase switches: O(a dt) there
    # D = v (T - v / a) with v = (aT - sqrt(a^2 T^2 - 4 a D)) / 2: 0.1340 m/s for 0.5 m in 4 s at 0.5 m/s^2.
    assert np.max(v[:, 0]) == pytest.approx((2.0 - np.sqrt(4.0 - 1.0)) / 2, rel=1e-6)
    assert np.max(np.abs(np.array([move.sample(t)[2] for t in np.linspace(0, 4, 401)]))) == pytest.approx(0.5)


def test_trapezoidal_move_refuses_an_acceleration_too_low_for_the_distance():
    from sync_control.core.trajectories import TrapezoidalMove

    with pytest.raises(ValueError, match="need accel >= 4"):
        TrapezoidalMove(0.0, 1.0, 1.0, 0.5)


def test_cubic_move_rests_at_both_ends_and_peaks_at_mid_time():
    from sync_control.core.trajectories import CubicMove

    move = CubicMove(np.radians([73.334, 60.333]), np.radians([90.0, 63.609]), 3.0)
    x, v, _ = move.sample(1.5)
    assert np.allclose(x, np.radians([(73.334 + 90) / 2, (60.333 + 63.609) / 2]))
    assert np.allclose(v, 1.5 * np.radians([90 - 73.334, 63.609 - 60.333]) / 3.0)  # 3D / 2T
    err_x, err_v, _ = _derivative_errors(move, 3.0)
    assert err_x < 1e-6 and err_v < 1e-5
    assert np.allclose(move.sample(3.0)[1], 0.0) and np.allclose(move.sample(0.0)[1], 0.0)


def test_exponential_approach_is_book_5_33():
    from sync_control.core.trajectories import ExponentialApproach

    move = ExponentialApproach(np.array([1.0, 2.0]), np.array([1.5, 1.0]), 1.0)
    x, v, a = move.sample(0.7)
    decay = np.exp(-0.7)
    assert np.allclose(x, [1.0 + 0.5 * (1 - decay), 2.0 - (1 - decay)])
    assert np.allclose(v, [0.5 * decay, -decay]) and np.allclose(a, [-0.5 * decay, decay])


def test_waypoint_plan_gives_each_agent_its_knots_and_coupling():
    from sync_control.core.plans import build_plan

    plan = build_plan(
        {
            "kind": "waypoints",
            "profile": {"kind": "trapezoidal", "accel": 0.5},
            "times": [[0, 4], [0, 2, 4]],
            "points": [[0, 0.5], [0, 0.3, 0]],
            "coupling": [1, 2],
        },
        [0.0, 0.0],
    )
    assert plan.n == 2
    assert plan.desired(2, 2.0).x == pytest.approx([0.3]) and plan.desired(2, 2.0).x_dot == pytest.approx([0.0])
    assert plan.desired(2, 3.0).x_dot[0] < 0.0 < plan.desired(1, 3.0).x_dot[0]
    assert plan.desired(2, 1.0).c == pytest.approx([2.0])


@pytest.mark.parametrize(
    "config, message",
    [
        ({"profile": {"kind": "spline"}}, "plan.profile.kind"),
        ({"profile": {"kind": "trapezoidal"}, "points": [[0, 1], [0, 1]], "times": [0, 1]}, "plan.profile.accel"),
        ({"profile": {"kind": "cubic"}, "points": [[0, 1], [0, 1]], "times": [0]}, "plan.times"),
        ({"profile": {"kind": "cubic"}, "points": [[0, 1], [0, [1, 2]]], "times": [0, 1]}, "plan.points.1"),
        (
            {"profile": {"kind": "exponential", "time_constant": 1.0}, "points": [[0, 1, 2], [0, 1, 2]]},
            "exactly 2 knots",
        ),
        (
            {"profile": {"kind": "cubic"}, "points": [[0, 1], [0, 1]], "times": [0, 1], "coupling": [1, 0]},
            "plan.coupling.1",
        ),
    ],
)
def test_waypoint_plan_errors_name_the_field(config, message):
    from sync_control.core.plans import build_plan

    with pytest.raises(ValueError, match=message):
        build_plan({"kind": "waypoints", **config}, [0.0, 0.0])
