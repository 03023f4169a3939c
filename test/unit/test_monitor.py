"""The run-time watch: divergence named when it happens, a bang-bang move left alone, delays counted."""

import math

import numpy as np

from sync_control.core.monitor import LoopMonitor, MonitorSpec

LIMIT = MonitorSpec(window_steps=200, max_limit_reversals=20, effort_limit=(15.0,))


def feed(monitor, taus, e=0.0, ages=None):
    for k, tau in enumerate(taus):
        reason = monitor.observe(k, np.array([tau]), np.array([e]), 0 if ages is None else ages[k])
        if reason:
            return k, reason
    return None


def test_a_limit_cycle_between_the_limits_is_named():
    taus = [15.0 if k % 3 else -15.0 for k in range(300)]  # reversals every step or two
    k, reason = feed(LoopMonitor(LIMIT), taus)
    assert "diverged at step" in reason and "21 times in the last 200 steps" in reason and k < 40


def test_one_sided_saturation_and_a_bang_bang_move_are_not_divergence():
    accelerate = [15.0] * 300 + [-15.0] * 300 + [3.0] * 100  # one reversal
    ringing = [15.0, -15.0] * 3 + [0.5] * 200  # a few reversals while settling (6 < 20)
    assert feed(LoopMonitor(LIMIT), accelerate) is None
    assert feed(LoopMonitor(LIMIT), ringing + accelerate) is None


def test_reversals_older_than_the_window_do_not_count():
    burst = [15.0, -15.0] * 8 + [0.0] * 250  # 15 reversals, then quiet
    assert feed(LoopMonitor(LIMIT), burst * 3) is None


def test_not_finite_and_error_bound():
    assert "not finite" in feed(LoopMonitor(LIMIT), [1.0, math.nan])[1]
    bounded = LoopMonitor(MonitorSpec(error_bound=0.1))
    assert bounded.observe(0, np.ones(1), np.array([0.05])) is None
    assert "|e| = 0.2 beyond monitor.error_bound = 0.1" in bounded.observe(1, np.ones(1), np.array([0.2]))
    unbounded = LoopMonitor(MonitorSpec())  # no drive limit: only non-finite values and the error bound
    assert feed(unbounded, [1e6, -1e6] * 200) is None


def test_neighbour_data_older_than_the_checked_delay_is_reported_and_cleared():
    monitor = LoopMonitor(MonitorSpec(window_steps=100, delay_fraction=0.05, delay_limit=2))
    ages = [1] * 100 + [3] * 10 + [1] * 300
    details = []
    for k, age in enumerate(ages):
        assert monitor.observe(k, np.zeros(1), np.zeros(1), age) is None
        details.append(monitor.late_detail)
    assert details[99] is None and details[108] is not None and "checked stable for" in details[108]
    assert details[-1] is None  # the late steps have left the window
