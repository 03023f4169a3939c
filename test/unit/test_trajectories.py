"""Desired trajectories: the setpoint step and the jerk-limited S-curve of book Ch.3."""
import math

import numpy as np
import pytest

from sync_control.core.trajectories import RestToRest, Setpoint

V, A, J = 2.0, 4.0, 20.0            # a_max reached iff v j >= a^2 (40 >= 16): T_j = 0.2 s
# distance -> regime with (V, A, J): v_max needs >= v T_acc = 2 (2 0.2 + 0.3) = 1.4,
# a_max needs >= 2 a^3 / j^2 = 0.32
REGIMES = {
    "v_and_a": (5.0, V, A, J),
    "a_only": (1.0, V, A, J),
    "neither": (0.2, V, A, J),
    "v_only": (2.0, 1.0, 5.0, 20.0),    # v j = 20 < a^2 = 25: a_max just out of reach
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
    for t in (np.arange(36) + 0.37) / 36 * traj.duration:      # off the kinks of x''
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
    assert t.peak_velocity == pytest.approx(J * t_j ** 2)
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
    assert traj.peak_velocity == pytest.approx(49.11, abs=0.01)       # < 120.14
    assert traj.peak_acceleration == pytest.approx(768.1, abs=0.1)    # < 1201.4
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
    assert traj.duration == RestToRest(0.0, 5.0, V, A, J).duration   # the largest displacement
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
        x[0] = 1.0                                   # shared arrays are read-only


@pytest.mark.parametrize("kwargs", [
    dict(v_max=0.0), dict(a_max=-1.0), dict(j_max=math.inf), dict(v_max=math.nan),
    dict(a_max=True), dict(target=math.nan), dict(target=[1.0, 2.0]), dict(start=[[0.0]]),
])
def test_bad_arguments_are_refused(kwargs):
    args = dict(start=0.0, target=1.0, v_max=V, a_max=A, j_max=J) | kwargs
    with pytest.raises(ValueError):
        RestToRest(**args)
