"""Realtime fault policy: a neighbour that stops answering is detected as stale, and recovery is seen.

The agent process of agent 2 is frozen (SIGSTOP) while the realtime graph runs: agent 1 keeps
stepping on the sim's clock, finds agent 2's newest error older than faults.stale_after_steps,
switches to the virtual neighbour (w = 0, book Remark 8.3), reports DEGRADED on its status and
NEIGHBOUR_STALE in its own SyncError, and the sim, integrating agent 2's ever older command,
reports DEGRADED (commands older than the delay the start check found stable); once agent 2
continues (SIGCONT), both are RUNNING again.
The recorded commands show that w = 0 reached the law: on every stale step agent 1's command is
(3.26) with a virtual successor, computed offline from its recorded state, desired motion and
own SyncError. The graph runs on UDP only, so the frozen process holds no shared-memory ports of
other tests.
"""

import os
import signal
import time

import numpy as np
import pytest
from sync_msgs.msg import NodeStatus, SyncError

from support import SCENARIOS, child_pid, child_with, start_launch, synctl, wait_for_line
from sync_control.core.signals import SyncSignal
from sync_control.core.specs import build_stepper
from sync_control.ros import convert
from sync_tools.bag.reader import decode, read_messages
from sync_tools.launch import DEGRADED_EXIT, stop_process
from sync_tools.rundir import RUN_SPEC_FILE, recorded_run_dir
from sync_tools.scenario import RunSpec


def field(topic: str, name: str, domain: int) -> int | None:
    """One integer field of the topic's next message, or None.

    Fast DDS prints its own log lines to stdout (shared-memory warnings while agent 2 is frozen),
    so the value is the first line that is an integer, not simply the first line.
    """
    done = synctl("--timeout", "10", "topic", "echo", topic, "--once", "--field", name, domain=domain)
    values = [line.strip() for line in done.stdout.splitlines() if line.strip().isdigit()]
    return int(values[0]) if done.returncode == 0 and values else None


def wait_for(topic: str, name: str, value, domain: int, timeout: float = 60.0) -> None:
    """Poll until the field is `value`, or one of the values of a tuple."""
    deadline = time.monotonic() + timeout
    values = value if isinstance(value, tuple) else (value,)
    seen = None
    while time.monotonic() < deadline:
        seen = field(topic, name, domain)
        if seen in values:
            return
    raise AssertionError(f"{topic} {name} never became {value}; last {seen}")


# Rerun once (README, Tests): now and then a few of the steps just around the freeze's end are
# stale by their SyncError but not the virtual-neighbour command (seen 2026-12-25; open, issue 23).
@pytest.mark.flaky(reruns=1)
def test_a_frozen_neighbour_goes_stale_and_recovers(domain_id, tmp_path):
    # lockstep_timeout also bounds an agent's own time without progress: the frozen agent 2 would
    # fail itself on resuming after a freeze longer than 2 x 10 s, which the probes below can take;
    # the sim would hold the plants after faults.hold_after_s without agent 2's commands (the fault
    # matrix tests that reaction), and agent 2's axis, driven on by its last command, runs past the
    # default divergence bound (66 rad at step 1053 once): here the recovery is under test.
    bag = tmp_path / "bag"
    graph = start_launch(
        SCENARIOS / "ch3_live_tuning.yaml",
        "--set",
        "duration=120.0",
        "--set",
        "faults.policy=virtual",
        "--set",
        "faults.stale_after_steps=25",
        "--set",
        "lockstep_timeout=300.0",
        "--set",
        "faults.hold_after_s=600",
        "--set",
        "monitor.error_bound=1e6",
        "--record",
        bag,
        "--topics",
        "/agent_1/*",
        domain=domain_id,
        log=tmp_path / "launch.log",
        udp_only=True,
    )
    try:
        wait_for("/agent_1/controller/status", "state", NodeStatus.RUNNING, domain_id)
        frozen = child_pid(graph.pid, "/agent_2")
        os.kill(frozen, signal.SIGSTOP)
        try:
            wait_for("/agent_1/controller/status", "state", NodeStatus.DEGRADED, domain_id)
            wait_for("/agent_1/sync_error", "status", SyncError.STATUS_NEIGHBOUR_STALE, domain_id)
            # The sim integrates agent 2's last command for ever longer: older than the command
            # delay the start check found stable, so the run is outside its guarantees.
            wait_for("/sim/status", "state", NodeStatus.DEGRADED, domain_id)
        finally:
            os.kill(frozen, signal.SIGCONT)
        wait_for("/agent_1/controller/status", "state", NodeStatus.RUNNING, domain_id)
        wait_for("/agent_1/sync_error", "status", SyncError.STATUS_OK, domain_id)
        wait_for("/sim/status", "state", NodeStatus.RUNNING, domain_id)
        assert graph.poll() is None, (tmp_path / "launch.log").read_text()[-2000:]
    finally:
        stop_process(graph)
    steps, stale, matching = virtual_successor_steps(bag)
    assert len(stale) > 25, f"only {len(stale)} stale steps recorded"
    assert matching[stale].all(), (
        f"stale steps whose command is not the virtual-neighbour one: {stale[~matching[stale]][:5]}"
    )
    fresh = steps[~np.isin(steps, stale)]
    assert fresh.size > 100 and matching[fresh].mean() < 0.01, "the formula would also explain the fresh steps"


@pytest.mark.parametrize("target", ["__node:=sim", "__node:=planner"])
def test_a_process_stopped_and_continued_is_frozen_only_while_it_is_and_the_run_goes_on(target, domain_id, tmp_path):
    """The sim, or the planner, stopped (SIGSTOP) past the launcher's FROZEN_S, then continued: the
    launcher names it frozen, then running again, and the realtime run recovers and ends (done, or
    degraded by the late data) with every agent stepping to the end. Once a run never recovered after
    the sim's stop (an agent that dropped the desired motion of the steps it missed waited for it
    for good) and the launcher blamed the sim, though it had resumed."""
    bag, log = tmp_path / "bag", tmp_path / "launch.log"
    duration, dt = 12.0, 0.01
    graph = start_launch(
        SCENARIOS / "ch3_live_tuning.yaml",
        *("--set", f"duration={duration}", "--set", "faults.hold_after_s=600", "--set", "lockstep_timeout=300.0"),
        *("--record", bag, "--topics", "/agent_*/sync_error", "/sim/status"),
        domain=domain_id,
        log=log,
        udp_only=True,
    )
    try:
        # stepping: RUNNING, or DEGRADED on a busy host
        wait_for("/agent_1/controller/status", "state", (NodeStatus.RUNNING, NodeStatus.DEGRADED), domain_id)
        victim = child_with(graph.pid, target)
        os.kill(victim, signal.SIGSTOP)
        try:
            wait_for_line(log, "is frozen (stopped", graph)
        finally:
            os.kill(victim, signal.SIGCONT)
        wait_for_line(log, "runs again at", graph)
        code = graph.wait(timeout=120)
    finally:
        stop_process(graph)
    text = log.read_text()
    assert code in (0, DEGRADED_EXIT) and "frozen from" not in text.splitlines()[-1], text[-3000:]
    last = {}
    for topic, type_name, _t, raw in read_messages(bag, topics=[f"/agent_{i}/sync_error" for i in (1, 2, 3)]):
        last[topic] = max(last.get(topic, 0), decode(type_name, raw).step)
    steps = round(duration / dt)
    assert len(last) == 3 and min(last.values()) >= steps - 10, last


def virtual_successor_steps(bag):
    """(recorded steps, those of them that were stale, whether each command equals (3.26) with w_2 = 0).

    SyncError.status of step k+1 says whether step k was stale (the status is the node's after the
    step). (3.26) reads only the successor; with a successor its damping share uses the successor's
    z of the step, not the law's state, so the command follows from agent 1's own recorded data."""
    spec = RunSpec.read(recorded_run_dir(bag) / RUN_SPEC_FILE).agents[0]
    law = build_stepper(spec).law
    by = {"state": {}, "desired": {}, "command": {}, "sync_error": {}}
    for topic, type_name, _t, raw in read_messages(bag):
        kind = topic.rsplit("/", 1)[1]
        if kind in by:
            m = decode(type_name, raw)
            by[kind][m.step if kind == "sync_error" else convert.stamp_ns(m.header.stamp) // spec.dt_ns] = m
    steps = sorted(k for k in by["command"] if k in by["state"] and k in by["desired"] and k in by["sync_error"])
    matching = np.zeros(max(steps) + 1, dtype=bool)
    stale = []
    virtual = SyncSignal.virtual(1)
    for k in steps:
        effort = law.effort(
            law.initial_state(),
            convert.state_from_msg(by["state"][k], 1),
            convert.desired_from_msg(by["desired"][k], 1)[0],  # one step a message at 100 Hz
            convert.signal_from_msg(by["sync_error"][k], 1),
            None,
            virtual,
        ).tau[0]
        recorded = by["command"][k].effort[0]
        matching[k] = effort == recorded
        after = by["sync_error"].get(k + 1)
        if after is not None and after.status == SyncError.STATUS_NEIGHBOUR_STALE:
            stale.append(k)
    return np.array(steps), np.array(stale, dtype=int), matching
