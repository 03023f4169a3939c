"""Realtime scheduling's refusals and its scenario fields, without starting a graph."""

import os

import pytest

from support import SCENARIOS
from sync_tools.scenario import ScenarioError, load
from sync_tools.scheduling import Scheduling, refusal


def test_normal_scheduling_needs_nothing_and_the_priorities_are_the_sims_and_one_below():
    assert refusal(Scheduling()) is None
    s = Scheduling(policy="rr", priority=30)
    assert (s.priority_of(hosts_sim=True), s.priority_of(hosts_sim=False)) == (30, 29)


def test_what_this_host_cannot_do_is_refused_in_one_line():
    high = os.sched_get_priority_max(os.SCHED_FIFO)
    assert refusal(Scheduling(policy="fifo", priority=high + 1)).startswith(
        f"scheduling.priority {high + 1}: SCHED_FIFO takes 1..{high} here"
    )
    beyond = max(os.sched_getaffinity(0)) + 1
    assert refusal(Scheduling(policy="fifo", cpus=(beyond,))) == (
        f"scheduling.cpus [{beyond}]: this process may use CPUs {sorted(os.sched_getaffinity(0))} only"
    )
    assert refusal(Scheduling(policy="fifo", priority=10)) is None  # root here: allowed


def test_the_scenario_section_is_read_strictly():
    spec = load(SCENARIOS / "ch3_live_tuning.yaml", ["scheduling.policy=rr", "scheduling.cpus=[0]"])
    assert spec.scheduling == Scheduling(policy="rr", cpus=(0,))
    with pytest.raises(ScenarioError, match="scheduling.policy: 'batch' is not one of"):
        load(SCENARIOS / "ch3_live_tuning.yaml", ["scheduling.policy=batch"])
    with pytest.raises(ScenarioError, match=r"scheduling.priority: 1 outside the allowed range \[2, 99\]"):
        load(SCENARIOS / "ch3_live_tuning.yaml", ["scheduling.priority=1"])
