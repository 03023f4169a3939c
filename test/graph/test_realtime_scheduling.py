"""Realtime scheduling (`launch.sh --realtime-priority`, the scenario's `scheduling`): the sim's
process under SCHED_FIFO at the priority, the controllers' one below with their memory locked, the
planner and the recorder at normal priority; refused in one line where the user may not (here: root
without CAP_SYS_NICE), and a priority outside the range refused before anything starts.
"""

import os
import re
import subprocess
import sys

from support import ROOT, SCENARIOS, child_env, child_pid, child_with, start_launch, wait_for_line
from sync_tools.launch import stop_process

LIVE = SCENARIOS / "ch3_live_tuning.yaml"


def locked_kb(pid: int) -> int:
    return int(re.search(r"VmLck:\s+(\d+) kB", open(f"/proc/{pid}/status").read()).group(1))


def test_the_sim_and_the_controllers_run_under_sched_fifo_with_their_memory_locked(domain_id, tmp_path):
    log = tmp_path / "launch.log"
    proc = start_launch(LIVE, "--realtime-priority", 20, "--set", "duration=60", domain=domain_id, log=log)
    try:
        wait_for_line(log, "[sim]: running:", proc)
        sim, planner = child_with(proc.pid, "__node:=sim"), child_with(proc.pid, "__node:=planner")
        agents = [child_pid(proc.pid, f"/agent_{i}") for i in (1, 2, 3)]
        assert (os.sched_getscheduler(sim), os.sched_getparam(sim).sched_priority) == (os.SCHED_FIFO, 20)
        for agent in agents:
            assert (os.sched_getscheduler(agent), os.sched_getparam(agent).sched_priority) == (os.SCHED_FIFO, 19)
        assert os.sched_getscheduler(planner) == os.SCHED_OTHER
        # locked: every page the process has mapped (tens of MB: the interpreter, numpy, DDS)
        assert min(locked_kb(pid) for pid in [sim, *agents]) > 10_000 and locked_kb(planner) == 0
    finally:
        stop_process(proc)


def test_where_the_user_may_not_it_is_refused_in_one_line_before_anything_starts(domain_id):
    command = [sys.executable, "-m", "sync_tools.launch", str(LIVE), "--realtime-priority", "20"]
    done = subprocess.run(
        ["capsh", "--drop=cap_sys_nice", "--", "-c", " ".join(command)],
        env=child_env(domain_id),
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert done.returncode == 2 and done.stderr.splitlines() == [
        "launch: error: scheduling.policy fifo: this user may not run processes under SCHED_FIFO at priority 20 "
        "(needs root, CAP_SYS_NICE or RLIMIT_RTPRIO >= 20)"
    ], done.stderr
    done = subprocess.run(command[:-1] + ["100"], env=child_env(domain_id), capture_output=True, text=True)
    assert done.returncode == 2 and "--realtime-priority: 100 outside the allowed range [2, 99]" in done.stderr
