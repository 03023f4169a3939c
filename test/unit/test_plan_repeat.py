"""plan.repeat: the move forward, then backwards in time, with period P; continuous at every turn."""

import numpy as np
import pytest

from sync_control.core.plans import BackAndForth, build_plan, repeat_plan

MOVE = {
    "kind": "line",
    "displacement": [6.28, -3.14],
    "profile": {"kind": "rest_to_rest", "v_max": 30.0, "a_max": 300.0, "j_max": 3000.0},
}


def _plan(period):
    return repeat_plan(build_plan(MOVE, [0.0, 1.0]), {**MOVE, "repeat": period})


def _sample(plan, i, t):
    d = plan.desired(i, t)
    return np.array([d.x[0], d.x_dot[0], d.x_ddot[0]])


def test_back_and_forth_mirrors_the_move_in_time_and_repeats():
    once = build_plan(MOVE, [0.0, 1.0])
    plan = _plan(2.0)
    assert isinstance(plan, BackAndForth) and plan.n == 2
    for t in (0.0, 0.1, 0.2, 0.3, 0.41, 0.7):
        x, v, a = _sample(once, 1, t)
        assert np.array_equal(_sample(plan, 1, t), [x, v, a])
        assert np.allclose(_sample(plan, 1, 2.0 - t), [x, -v, a], rtol=0, atol=1e-9)
        assert np.allclose(_sample(plan, 1, 4.0 + t), [x, v, a], rtol=0, atol=1e-9)
    assert plan.desired(2, 1.5).c[0] == once.desired(2, 0.5).c[0]


def test_desired_motion_is_continuous_at_the_reversal_and_the_restart():
    plan = _plan(2.0)
    for turn in (1.0, 2.0, 3.0):
        for i in (1, 2):
            before, after = _sample(plan, i, turn - 1e-9), _sample(plan, i, turn + 1e-9)
            assert np.allclose(before, after, rtol=0, atol=1e-5), (turn, i, before, after)
    x = np.array([_sample(plan, 1, t)[0] for t in np.arange(0.0, 4.0, 1e-3)])
    assert x.min() == 0.0 and x.max() == 6.28
    assert np.abs(np.diff(x)).max() < 30.0 * 1e-3 * 1.001  # never faster than v_max


def test_no_repeat_is_the_plan_itself_and_bad_periods_are_refused():
    once = build_plan(MOVE, [0.0, 1.0])
    assert repeat_plan(once, MOVE) is once and repeat_plan(once, {**MOVE, "repeat": False}) is once
    for bad in (0, -1.0, "2 s", True, 4000.0):
        with pytest.raises(
            ValueError,
            match=r"^plan\.repeat: (expected a finite number, got .*|.* outside the allowed range \(0, 3600\] s)$",
        ):
            _plan(bad)
    with pytest.raises(ValueError, match=r"plan\.repeat: agent 1 still moves at P/2 = 0\.1 s"):
        _plan(0.2)
