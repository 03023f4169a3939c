"""Deadline accounting (`core.deadlines`): late and missed counts, age percentiles, tick jitter."""

import numpy as np
import pytest

from sync_control.core.deadlines import AgeStats, Jitter


def test_ages_count_late_and_missed_against_the_checked_limit():
    stats = AgeStats(["/a", "/b"], window=100, limit=2)
    for k in range(200):
        stats.observe([0, 3 if k % 10 == 0 else (1 if k % 2 else 0)])
    a, b = stats.summary(0.005)
    assert (a["late"], a["missed"], a["worst_steps"]) == (0, 0, 0)
    assert b["missed"] == 20 and b["late"] == 20 + 100 and b["worst_steps"] == 3
    assert b["steps"] == 200
    # the last 100 steps: 50 of age 1, 10 of age 3, 40 on time; 1 step = 5 ms
    assert b["age_p50_ms"] == 5.0 and b["age_p99_ms"] == 15.0


def test_jitter_measures_period_deviation():
    j = Jitter(0.005, window=100)
    t = 0.0
    for k in range(101):
        t += 0.005 + (0.002 if k == 50 else 0.0)
        j.tick(t)
    p50, p99 = j.percentiles()
    assert p50 < 1e-12 and np.isclose(j.worst, 0.002) and j.overruns == 0
    j.tick(t + 0.011)  # a tick more than 1.5 periods late: an overrun
    assert j.overruns == 1 and j.count == 101


def test_a_neighbours_signal_of_the_previous_step_is_on_time():
    stats = AgeStats(["/n"], window=10, limit=3, nominal=1)
    for age in (1, 1, 2, 4):
        stats.observe([age])
    (n,) = stats.summary(0.01)
    assert (n["late"], n["missed"]) == (2, 1)


def test_whole_run_summary_counts_every_source_and_newer_data_as_on_time():
    stats = AgeStats(["a", "b"], window=10, limit=2)
    for k in range(100):
        stats.observe([0, k % 4 - 1])  # b's data is sometimes a step newer than the step (age -1)
    summary = stats.run_summary()
    # b: ages -1, 0, 1, 2 in turn: late (> 0) 2 of 4, missed (> 2) none
    assert summary["late_fraction"] == pytest.approx(50 / 200) and summary["missed_fraction"] == 0.0
    assert (summary["age_p50_steps"], summary["age_p99_steps"]) == (0.0, 2.0)
