"""The fault matrix: SIGKILL and SIGSTOP of an agent, the sim, the planner and the recorder, in
lockstep and in realtime, each during a recorded run.

For every case: the launcher exits 1 within a bounded time, its one failure line names the
process that failed first (not a neighbour that starved), no process is left behind, and the
bag keeps what was recorded and says the run failed (its metadata, also after `bag.sh reindex`).
The README's "Faults and limits" table lists what each case prints and how long it takes.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support import SCENARIOS, child_env, child_with, start_launch, wait_for_line
from sync_tools.bag.reader import bag_info
from sync_tools.launch import stop_process
from sync_tools.rundir import read_outcome, recorded_run_dir
from sync_tools.runs import load_bag

MODES = {
    "lockstep": (
        SCENARIOS / "ch3_tracking_sync.yaml",
        ["--set", "duration=30.0", "--set", "lockstep_timeout=2.0", "--set", "check.points=4"],
    ),
    "realtime": (
        SCENARIOS / "ch3_live_tuning.yaml",
        [
            "--set",
            "duration=60.0",
            "--set",
            "lockstep_timeout=2.0",
            "--set",
            "faults.hold_after_s=1.0",
            "--set",
            "check.points=4",
        ],
    ),
}
TARGETS = {
    "agent": ("__ns:=/agent_2", "/agent_2/controller"),
    "sim": ("__node:=sim", "/sim"),
    "planner": ("__node:=planner", "/planner"),
    "recorder": ("sync_tools.bag.recorder", "recorder"),
}
EXIT_WITHIN_S = 20.0


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def descendants(pid: int) -> list[int]:
    found = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(proc.name))
            except (OSError, IndexError, ValueError):
                continue
    return found


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("target", sorted(TARGETS))
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGSTOP"])
def test_a_fault_ends_the_run_naming_the_node_that_failed_first(tmp_path, domain_id, mode, target, sig):
    scenario, extra = MODES[mode]
    marker, name = TARGETS[target]
    bag, log = tmp_path / "bag", tmp_path / "launch.log"
    graph = start_launch(scenario, "--record", bag, *extra, domain=domain_id, log=log, udp_only=True)
    try:
        wait_for_line(log, "running:", graph)
        children = descendants(graph.pid)
        victim = child_with(graph.pid, marker)
        time.sleep(1.2 if target == "recorder" else 0.3)  # the recorder's first flush (1 s): data to keep
        t0 = time.monotonic()
        os.kill(victim, getattr(signal, sig))
        code = graph.wait(timeout=EXIT_WITHIN_S + 30)
        took = time.monotonic() - t0
    finally:
        stop_process(graph)
    text = log.read_text()
    failure = [line for line in text.splitlines() if line.startswith("launch: failed: ")]
    assert code == 1 and len(failure) == 1, text[-3000:]
    assert failure[0].startswith(f"launch: failed: {name} ") or failure[0].startswith(f"launch: failed: the {name} "), (
        failure[0]
    )
    assert took < EXIT_WITHIN_S, f"{took:.1f} s to end the run"
    print(f"fault {sig} {target} {mode}: exit {code} {took:.1f} s after the signal; {failure[0]}")
    assert not [pid for pid in children if alive(pid)], "a child outlived the launcher"

    outcome = read_outcome(recorded_run_dir(bag))
    assert outcome["outcome"] == "failed" and outcome["reason"] in failure[0]
    assert outcome["recording"].startswith("cut short")
    info = bag_info(bag)
    assert not info["complete"] and info["cut_short"]
    reindexed = subprocess.run(
        [sys.executable, "-m", "sync_tools.bag.cli", "reindex", str(bag)],
        env=child_env(domain_id),
        capture_output=True,
        text=True,
    )
    assert reindexed.returncode == 0, reindexed.stderr
    again = subprocess.run(
        [sys.executable, "-m", "sync_tools.bag.cli", "info", str(bag)],
        env=child_env(domain_id),
        capture_output=True,
        text=True,
    )
    assert again.returncode == 0 and "is incomplete: cut short" in again.stderr, again.stderr
    run = load_bag(bag)
    assert not run.complete and run.run.t.size > 10
    assert any("incomplete" in w for w in run.warnings) and any("FAILED" in w for w in run.warnings), run.warnings
