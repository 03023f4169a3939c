"""Realtime fault policy: a neighbour that stops answering is detected as stale, and recovery is seen.

The agent process of agent 2 is frozen (SIGSTOP) while the realtime graph runs: agent 1 keeps
stepping on the sim's clock, finds agent 2's newest error older than faults.stale_after_steps,
switches to the virtual neighbour (w = 0, book Remark 8.3), reports DEGRADED on its status and
NEIGHBOUR_STALE in its own SyncError; once agent 2 continues (SIGCONT), agent 1 is RUNNING again.
The graph runs on UDP only, so the frozen process holds no shared-memory ports of other tests.
"""
import os
import signal
import time
from pathlib import Path

from support import SCENARIOS, start_launch, synctl
from sync_msgs.msg import NodeStatus, SyncError
from sync_tools.launch import stop_process


def child_pid(parent: int, namespace: str) -> int:
    """The PID of the agent process the launcher `parent` started in `namespace`."""
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
        except (OSError, IndexError, ValueError):
            continue
        if ppid == parent and f"__ns:={namespace}".encode() in cmdline:
            return int(proc.name)
    raise AssertionError(f"no child of {parent} in {namespace}")


def field(topic: str, name: str, domain: int) -> int | None:
    """One integer field of the topic's next message, or None.

    Fast DDS prints its own log lines to stdout (shared-memory warnings while agent 2 is frozen),
    so the value is the first line that is an integer, not simply the first line.
    """
    done = synctl("--timeout", "10", "topic", "echo", topic, "--once", "--field", name, domain=domain,
                  udp_only=True)
    values = [line.strip() for line in done.stdout.splitlines() if line.strip().isdigit()]
    return int(values[0]) if done.returncode == 0 and values else None


def wait_for(topic: str, name: str, value: int, domain: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    seen = None
    while time.monotonic() < deadline:
        seen = field(topic, name, domain)
        if seen == value:
            return
    raise AssertionError(f"{topic} {name} never became {value}; last {seen}")


def test_a_frozen_neighbour_goes_stale_and_recovers(domain_id, tmp_path):
    # lockstep_timeout also bounds an agent's own time without progress: the frozen agent 2 would
    # fail itself on resuming after a freeze longer than 2 x 10 s, which the probes below can take.
    graph = start_launch(SCENARIOS / "ch3_live_tuning.yaml", "--set", "duration=120.0",
                         "--set", "faults.policy=virtual", "--set", "faults.stale_after_steps=25",
                         "--set", "lockstep_timeout=300.0", domain=domain_id, log=tmp_path / "launch.log",
                         udp_only=True)
    try:
        wait_for("/agent_1/controller/status", "state", NodeStatus.RUNNING, domain_id)
        frozen = child_pid(graph.pid, "/agent_2")
        os.kill(frozen, signal.SIGSTOP)
        try:
            wait_for("/agent_1/controller/status", "state", NodeStatus.DEGRADED, domain_id)
            wait_for("/agent_1/sync_error", "status", SyncError.STATUS_NEIGHBOUR_STALE, domain_id)
        finally:
            os.kill(frozen, signal.SIGCONT)
        wait_for("/agent_1/controller/status", "state", NodeStatus.RUNNING, domain_id)
        wait_for("/agent_1/sync_error", "status", SyncError.STATUS_OK, domain_id)
        assert graph.poll() is None, (tmp_path / "launch.log").read_text()[-2000:]
    finally:
        stop_process(graph)
