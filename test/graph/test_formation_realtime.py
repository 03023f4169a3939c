"""A 20-robot realtime formation (ch8_realtime_formation, 20 Hz): the whole graph stalled for 1 s
(every process SIGSTOPped together, as on a host that stalls) abandons nobody; robot 12's process
stopped alone is abandoned by the silence rule and, once it publishes again for readmit_after_s,
readmitted; then robot 7's controller is killed (SIGKILL), and the planner abandons it after
silence_s of the sim's progress, the others keep the shape, the run ends normally and the bag is
intact. And `/planner/abandon` on a running realtime triangle: refusals with their reasons, an
accepted request on /ring.
"""

import os
import signal
import time

import numpy as np
import pytest

from support import SCENARIOS, child_pid, stall_graph, start_launch, synctl, wait_for_line
from sync_control.ros.convert import ring_records
from sync_tools.bag.reader import decode, read_messages
from sync_tools.launch import DEGRADED_EXIT, stop_process
from sync_tools.runs import load_bag

pytestmark = pytest.mark.exclusive  # 23 processes: alone on the machine (conftest)
N, KILLED, PAUSED = 20, 7, 12
SILENCE_STEPS = 6  # the scenario's supervision.silence_s, 0.3 s, at dt 0.05 s
AHEAD = 2 + 1  # its lookahead_steps and the /clock stride: how far beyond /clock a decision applies
STALL_S = 1.0


def test_stalls_a_paused_robot_readmitted_and_a_killed_one_abandoned_after_the_silence(domain_id, tmp_path):
    bag_dir, log = tmp_path / "realtime", tmp_path / "launch.log"
    proc = start_launch(
        SCENARIOS / "ch8_realtime_formation.yaml",
        "--record",
        bag_dir,
        # the abandonment is under test, not the sim's hold: 23 processes on 2 cores run late
        "--set",
        "faults.hold_after_s=600",
        # 8 s of the scenario, the time to be seen running, the stall, the pause and the kill
        "--set",
        "duration=24",
        domain=domain_id,
        log=log,
        udp_only=True,
    )
    try:
        deadline = time.monotonic() + 180.0
        while True:
            ring = synctl("--timeout", "5", "ring", domain=domain_id).stdout
            if ring.count("RUNNING") + ring.count("DEGRADED") >= N:
                break
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()[-3000:]
        assert stall_graph(proc.pid, STALL_S) == N + 4  # the launcher, sim, planner, recorder, agents
        paused = child_pid(proc.pid, f"/agent_{PAUSED}")
        os.kill(paused, signal.SIGSTOP)
        try:
            wait_for_line(log, f"abandoned agent {PAUSED} from step", proc)
        finally:
            os.kill(paused, signal.SIGCONT)
        wait_for_line(log, f"readmitted agent {PAUSED} from step", proc)
        os.kill(child_pid(proc.pid, f"/agent_{KILLED}"), signal.SIGKILL)
        code = proc.wait(timeout=180.0)
    finally:
        if proc.poll() is None:
            stop_process(proc)
    text = log.read_text()
    # 23 processes on 2 cores: late data on more than a quarter of the steps ends the run degraded
    assert code in (0, DEGRADED_EXIT), text[-3000:]
    assert f"/agent_{KILLED}/controller exited -9 after the planner abandoned it" in text

    last_step, rings = None, []
    for topic, type_name, _t_ns, raw in read_messages(bag_dir):
        if topic == f"/agent_{KILLED}/sync_error":
            last_step = decode(type_name, raw).step
        elif topic == "/ring":
            rings.append(decode(type_name, raw))
    # robot 12 abandoned and readmitted, robot 7 abandoned; at the end only robot 7 is
    records = ring_records(rings[-1])
    assert [r[0] for r in records if r[2] is None] == [KILLED], records
    ((_, paused_at, back, why_paused),) = [r for r in records if r[0] == PAUSED]
    ((_, killed_at, _, why_killed),) = [r for r in records if r[0] == KILLED]
    assert "silence rule" in why_paused and "silence rule" in why_killed
    # Nobody else for good. A robot whose messages reach the planner late just after the stall can
    # be silent to it for a moment (once robot 20, 7 steps, while the recorder had them on time):
    # readmitted like robot 12.
    transient = {r[0] for r in records if r[0] not in (PAUSED, KILLED)}
    assert all(r[2] is not None and "silence rule" in r[3] for r in records if r[0] in transient), records
    # readmitted once it had published again for readmit_after_s, 1 s = 20 steps of sim time
    assert back - paused_at > 20, (paused_at, back)
    # decided once the sim has gone more than SILENCE_STEPS past its last message, applied AHEAD on;
    # a robot that ran a few steps behind the sim when it was killed is judged from its last step
    lag = killed_at - last_step
    assert SILENCE_STEPS < lag <= 2 * SILENCE_STEPS + AHEAD + 1, lag

    bag = load_bag(bag_dir)
    assert bag.complete and bag.statuses["/sim"][0] == "DONE"
    assert bag.run.abandoned == {KILLED: killed_at} and PAUSED in [r[0] for r in bag.readmitted]
    e = np.linalg.norm(bag.run.e_on_ring()[:, :, :2], axis=2)
    # robot 12 coasted off while abandoned (its drives off) and came back once readmitted
    assert np.nanmax(e[-20:, PAUSED - 1]) < 0.25 * np.nanmax(e[paused_at:back, PAUSED - 1])
    others = np.delete(e, [KILLED - 1, PAUSED - 1, *(i - 1 for i in transient)], axis=1)
    # bounded while the ring re-forms around the virtual robots (by the start transient's peak,
    # ~2 m at 20 Hz: the robots start at rest on a moving shape), and converging in the last second
    before = np.nanmax(others[:paused_at])
    assert np.nanmax(others[paused_at:]) < 1.1 * before, (np.nanmax(others[paused_at:]), before)
    assert np.nanmax(others[-20:]) < 0.25 * before, (np.nanmax(others[-20:]), before)


def test_the_abandon_service_refuses_with_a_reason_and_records_what_it_accepts(domain_id, tmp_path):
    """Three robots in realtime (the §8.5 triangles at 5 Hz, long enough to talk to): an unknown
    agent and one of the last min_live = 2 are refused; an accepted request is latched on /ring."""
    log = tmp_path / "launch.log"
    proc = start_launch(
        SCENARIOS / "ch8_triangle_sync.yaml",
        "--mode",
        "realtime",
        "--set",
        "duration=120",
        "--set",
        "check.points=4",
        "--set",
        "faults.hold_after_s=600",
        domain=domain_id,
        log=log,
    )
    try:
        deadline = time.monotonic() + 120.0
        while True:
            ring = synctl("--timeout", "5", "ring", domain=domain_id).stdout
            if ring.count("RUNNING") + ring.count("DEGRADED") >= 3:
                break
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()[-3000:]

        def abandon(agent):
            return synctl("--timeout", "20", "abandon", agent, "--reason", "test request", domain=domain_id)

        unknown = abandon(4)
        assert unknown.returncode == 1 and "abandon refused: agent 4 is not on the ring (1..3)" in unknown.stderr
        accepted = abandon(2)
        assert accepted.returncode == 0 and accepted.stdout.startswith("agent 2 abandoned from step "), accepted
        last_ones = abandon(1)
        assert last_ones.returncode == 1 and "one of the last 2 live agents" in last_ones.stderr
        again = abandon(2)
        assert again.returncode == 1 and "agent 2 is already abandoned" in again.stderr
        ring = synctl("--timeout", "5", "ring", domain=domain_id).stdout.splitlines()[0]
        assert ", abandoned: 2 from step " in ring and "(requested: test request)" in ring, ring
    finally:
        code = stop_process(proc)
    assert code == 130, log.read_text()[-3000:]
