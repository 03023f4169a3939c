"""Helpers for graph tests (imported by name; conftest.py holds the fixtures)."""

import copy
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def child_env(domain: int, udp_only: bool = False) -> dict:
    """The environment of a child on its own ROS domain.

    udp_only keeps Fast DDS off shared memory: a process a test freezes (SIGSTOP) would otherwise
    hold shared-memory ports that participants of tests on other domains then fail to open.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    if udp_only:
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    return env


def launch(scenario, *args, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run the launcher on `scenario` on its own ROS domain; returns the finished process."""
    env = child_env(domain)
    return subprocess.run(
        [sys.executable, "-m", "sync_tools.launch", str(scenario), *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def start_launch(scenario, *args, domain: int, log: Path, udp_only: bool = False) -> subprocess.Popen:
    """Start the launcher on `scenario` in the background on its own ROS domain, its output (and its
    nodes') going to the file `log` so that no pipe fills up; stop it with launch.stop_process."""
    env = child_env(domain, udp_only)
    with open(log, "w") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "sync_tools.launch", str(scenario), *map(str, args)],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            text=True,
        )


def synctl(*args, domain: int, timeout: float = 120.0, udp_only: bool = True) -> subprocess.CompletedProcess:
    """Run `synctl ARGS` on a ROS domain; returns the finished process (stdout, stderr, returncode).
    UDP only by default: a short-lived CLI needs no shared memory, and Fast DDS prints a failed
    shared-memory port (another process of the session holding it) on stdout, which tests compare."""
    env = child_env(domain, udp_only)
    return subprocess.run(
        [sys.executable, "-m", "sync_tools.synctl", *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


REPRODUCTION_LAYOUT = "composed"
"""How the reproductions host their graph runs: every agent its own rclpy node over DDS, all in one
process. A lockstep run's numbers do not depend on the layout (test_layouts.py); its CPU is about a
third of one process per node's (README, Speed)."""


def record_runs(base: Path, runs: dict, layout: str = REPRODUCTION_LAYOUT) -> dict:
    """Launch and record each {name: (scenario file, [launcher args], domain)} under `base`, every
    run on its own fixed domain (module fixtures keep outside conftest.domain_id's range: 200-232)
    and in `layout`; returns {name: bag directory}. Each must end with exit 0."""
    bags = {}
    for name, (scenario, extra, domain) in runs.items():
        bag = base / name
        done = launch(scenario, "--record", bag, "--layout", layout, *extra, domain=domain)
        assert done.returncode == 0, done.stderr[-2000:]
        bags[name] = bag
    return bags


def child_pid(parent: int, namespace: str) -> int:
    """The PID of the agent process the launcher `parent` started in `namespace`."""
    return child_with(parent, f"__ns:={namespace}")


def child_with(parent: int, argument: str) -> int:
    """The PID of the child of `parent` with `argument` on its command line (e.g. "__node:=sim",
    "sync_tools.bag.recorder")."""
    for pid, cmdline in children(parent):
        if argument.encode() in cmdline:
            return pid
    raise AssertionError(f"no child of {parent} with {argument}")


def children(parent: int) -> list[tuple[int, list[bytes]]]:
    """The live children of `parent`: each one's PID and command line."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
        except (OSError, IndexError, ValueError):
            continue
        if ppid == parent:
            found.append((int(proc.name), cmdline))
    return found


def stall_graph(launcher: int, seconds: float) -> int:
    """Stop the launcher and every process it started at once (SIGSTOP), as a host that stalls as a
    whole stops them, for `seconds`, then continue them; returns how many were stopped."""
    pids = [launcher] + [pid for pid, _ in children(launcher)]
    for pid in pids:
        os.kill(pid, signal.SIGSTOP)
    time.sleep(seconds)  # the stall under test
    for pid in reversed(pids):
        os.kill(pid, signal.SIGCONT)
    return len(pids)


def wait_for_line(log: Path, text: str, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    """Poll the file `log` until a line holds `text`; fail if `proc` ends first or on timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in log.read_text():
            return
        assert proc.poll() is None, f"ended with {proc.returncode} before {text!r}: {log.read_text()[-2000:]}"
        time.sleep(0.05)
    raise AssertionError(f"no {text!r} within {timeout} s: {log.read_text()[-2000:]}")


def ring_subscriptions(node, n: int, proc: subprocess.Popen, timeout: float = 60.0) -> dict[int, list[str]]:
    """Poll the graph (through the rclpy `node`) until every /agent_<i>/controller of a ring of n
    is discovered with its state and two sync_error subscriptions; returns each agent's subscribed
    topics. Fails with the launcher's state if `proc` ended or the time ran out."""
    deadline = time.monotonic() + timeout
    expected = {f"/agent_{i}" for i in range(1, n + 1)}
    while time.monotonic() < deadline and proc.poll() is None:
        names = {ns for name, ns in node.get_node_names_and_namespaces() if name == "controller"}
        if names >= expected:
            topics = {
                i: [t for t, _ in node.get_subscriber_names_and_types_by_node("controller", f"/agent_{i}")]
                for i in range(1, n + 1)
            }
            if all(
                f"/agent_{i}/state" in topics[i] and sum(t.endswith("/sync_error") for t in topics[i]) == 2
                for i in topics
            ):
                return topics
        time.sleep(0.1)
    raise AssertionError(f"graph of {n} agents not discovered (launcher exit code {proc.poll()})")


def neighbour_topics(topics: dict[int, list[str]], i: int) -> set[str]:
    """The other agents' topics agent i subscribes to."""
    return {t for t in topics[i] if t.startswith("/agent_") and not t.startswith(f"/agent_{i}/")}


def call_service(node, client, request, timeout: float = 10.0):
    """The response of one service call from the rclpy `node` (asserted to come within `timeout`)."""
    from rclpy.executors import SingleThreadedExecutor

    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(request)
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    executor.spin_until_future_complete(future, timeout_sec=timeout)
    executor.remove_node(node)
    assert future.done()
    return future.result()


def interrupt(proc: subprocess.Popen, timeout: float) -> int:
    """Ctrl-C a launcher (SIGINT) and its exit code; past `timeout` it is stopped by PID."""
    from sync_tools.launch import stop_process

    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        return stop_process(proc)


def analysis_case(name: str = "opcl_swing", transient: int = 4, sampled: int = 4, steps: int = 64) -> dict:
    """A case of the assumed configuration (scenarios/analysis/paper_assumed.yaml) with short
    integration settings, for the toolkit's machinery tests."""
    import yaml

    raw = copy.deepcopy(yaml.safe_load((SCENARIOS / "analysis" / "paper_assumed.yaml").read_text())["cases"][name])
    raw["integration"].update(transient_periods=transient, sampled_periods=sampled, steps_per_period=steps)
    return raw
