"""synctl against a real graph: four agents in realtime mode at 100 Hz, started by the launcher.

Four agents, so that a ring neighbour (i +- 1) and a non-neighbour (i + 2) differ. Every check
runs synctl as its own process, as a user would, on the test's ROS domain. A second, lockstep
graph has an agent frozen (SIGSTOP) to see --timeout honoured against a node that never answers.
"""

import math
import os
import re
import signal
import time

import pytest
import yaml

from support import SCENARIOS, child_pid, start_launch, synctl
from sync_tools.launch import stop_process

N = 4
DT = 0.01


def _scenario(tmp_path) -> str:
    """ch3_live_tuning with four agents at dt = 10 ms: a 100 Hz realtime graph this machine keeps up with."""
    raw = yaml.safe_load((SCENARIOS / "ch3_live_tuning.yaml").read_text())
    raw["agents"] = [{"kind": "axis", "plant": f"pcb_drill_{'xyzx'[i]}"} for i in range(N)]
    raw["plan"]["displacement"] = [6.28] * N
    raw["dt"] = DT
    # gains the start check proves for four agents at 100 Hz with commands up to a period late
    # (alpha up to 1); the scenario's own are for three
    raw["law"]["gains"].update(k_p=0.1, k_d=0.005, k_e=0.001, robust_width=20.0)
    raw["check"] = {"command_delay_steps": 1}
    # synctl is under test, not the sim's hold: the loaded machine may run the loop late for a while
    raw["faults"] = {"hold_after_s": 600.0}
    path = tmp_path / "ring4_realtime.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def _ok(done):
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture
def graph(tmp_path, domain_id):
    proc = start_launch(_scenario(tmp_path), domain=domain_id, log=tmp_path / "launch.log")
    expected = {f"/agent_{i}/controller" for i in range(1, N + 1)} | {"/sim", "/planner"}
    deadline = time.monotonic() + 90.0
    try:
        while True:
            listed = set(synctl("node", "list", domain=domain_id).stdout.split())
            ring = synctl("ring", domain=domain_id).stdout
            if listed >= expected and ring.count("RUNNING") + ring.count("DEGRADED") == N:
                break
            assert proc.poll() is None, (tmp_path / "launch.log").read_text()[-3000:]
            assert time.monotonic() < deadline, f"graph not running after 90 s; nodes {sorted(listed)}\n{ring}"
        yield domain_id, listed
    finally:
        code = stop_process(proc)
        assert code == 130, (tmp_path / "launch.log").read_text()[-3000:]


def test_synctl_inspects_and_tunes_a_running_graph(graph):
    domain, listed = graph

    def run(*args, **kw):
        return synctl(*args, domain=domain, **kw)

    assert listed == {f"/agent_{i}/controller" for i in range(1, N + 1)} | {"/sim", "/planner"}
    topics = _ok(run("topic", "list", "-t")).splitlines()
    assert "/agent_3/sync_error [sync_msgs/msg/SyncError]" in topics
    assert "/clock [rosgraph_msgs/msg/Clock]" in topics and "/ring [sync_msgs/msg/RingStatus]" in topics
    assert all(re.fullmatch(r"/\S+ \[\w+/msg/\w+\]", line) for line in topics), topics

    # echo: YAML in message field order, '---' after each message
    out = _ok(run("topic", "echo", "/agent_2/sync_error", "--once"))
    assert out.endswith("\n---\n") and out.count("---\n") == 1
    msg = yaml.safe_load(out.split("---\n")[0])
    assert list(msg) == ["header", "agent", "step", "e", "w", "w_dot", "eps", "z", "status"]
    assert msg["agent"] == 2 and len(msg["w"]) == 1 and isinstance(msg["w"][0], float)
    assert msg["header"]["stamp"]["sec"] * 10**9 + msg["header"]["stamp"]["nanosec"] == round(msg["step"] * DT * 1e9)
    steps = [
        yaml.safe_load(doc)
        for doc in _ok(run("topic", "echo", "/agent_1/sync_error", "-n", "3", "--field", "step")).split("---\n")[:-1]
    ]
    assert len(steps) == 3 and steps == sorted(steps) and len(set(steps)) == 3
    done = run("topic", "echo", "/agent_1/sync_error", "--once", "--field", "nope")
    assert done.returncode == 1 and "'nope' is not a field of SyncError" in done.stderr

    # hz: the rate at which the sim actually steps (at most 1 / dt = 100 Hz; a loaded machine
    # runs the realtime timer slower), measured independently from the step counter over the same span
    def step_now():
        return yaml.safe_load(
            _ok(run("topic", "echo", "/agent_1/sync_error", "--once", "--field", "step")).split("---\n")[0]
        ), time.monotonic()

    k0, t0 = step_now()
    out = _ok(run("topic", "hz", "/agent_1/state", "--duration", "4", "--window", "300"))
    k1, t1 = step_now()
    stepped = (k1 - k0) / (t1 - t0)
    rates = [float(r) for r in re.findall(r"average rate: ([\d.]+)", out)]
    assert re.search(r"\tmin: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: \d+", out), out
    assert stepped < 1.05 / DT and len(rates) >= 3, out
    assert abs(rates[-1] - stepped) < 0.25 * stepped, f"sim stepped at {stepped:.1f} Hz; hz said\n{out}"

    # param list / get / describe
    names = _ok(run("param", "list", "/agent_2/controller")).splitlines()
    assert "  alpha" in names and "  k_p" in names and names == sorted(names)
    everything = _ok(run("param", "list"))
    assert "/agent_4/controller:\n" in everything and "/sim:\n" in everything
    assert _ok(run("param", "get", "/agent_2/controller", "alpha")) == "Double value is: 0.5\n"
    described = _ok(run("param", "describe", "/agent_2/controller", "alpha"))
    assert described.startswith("Parameter name: alpha\n  Type: double\n  Description: coupling weight")
    assert "    Min value: 0.0\n    Max value: 10.0\n" in described
    assert "    Read only: true" in _ok(run("param", "describe", "/agent_2/controller", "index"))

    # param set: an integer for a double gain works; refusals give the node's reason and exit 1
    assert _ok(run("param", "set", "/agent_2/controller", "robust_width", "10")) == "Set parameter successful\n"
    assert _ok(run("param", "get", "/agent_2/controller", "robust_width")) == "Double value is: 10.0\n"
    refused = run("param", "set", "/agent_2/controller", "alpha", "20")
    assert refused.returncode == 1 and refused.stdout == ""
    assert refused.stderr.startswith("Setting parameter failed: ") and "10.0" in refused.stderr
    wrong_type = run("param", "set", "/agent_2/controller", "alpha", "abc")
    assert wrong_type.returncode == 1 and "Setting parameter failed: " in wrong_type.stderr
    assert "type" in wrong_type.stderr.lower()
    assert _ok(run("param", "get", "/agent_2/controller", "alpha")) == "Double value is: 0.5\n"
    read_only = run("param", "set", "/agent_2/controller", "index", "3")
    assert read_only.returncode == 1 and "read-only" in read_only.stderr
    unknown = run("param", "get", "/agent_2/controller", "nope")
    assert unknown.returncode == 1 and len(unknown.stderr.splitlines()) == 1
    assert "has no parameter 'nope'; parameters: alpha," in unknown.stderr
    missing = run("--timeout", "1", "param", "get", "/agent_9/controller", "alpha")
    assert missing.returncode == 1 and "node /agent_9/controller not found" in missing.stderr
    assert run("param", "set", "/agent_2/controller").returncode == 2

    # --all-agents: every controller, reported per node; one refusal anywhere means exit 1
    out = _ok(run("param", "set", "--all-agents", "alpha", "0.8"))
    assert out.splitlines() == [f"/agent_{i}/controller: Set parameter successful" for i in range(1, N + 1)]
    # the per-node lines above are each node's own answer; one read-back (agent 4, no neighbour of 2) confirms
    assert _ok(run("param", "get", "/agent_4/controller", "alpha")) == "Double value is: 0.8\n"
    refused = run("param", "set", "--all-agents", "alpha", "-1")
    assert refused.returncode == 1 and refused.stderr.count("Setting parameter failed") == N

    # ring: agent i reads the sync_error of i-1 and i+1 only
    out = _ok(run("ring")).splitlines()
    assert out[0].startswith(f"ring: {N} agents, closed ring (/ring); /clock ")
    rows = {int(line.split()[0]): line for line in out[2:]}
    assert sorted(rows) == list(range(1, N + 1))
    for i, line in rows.items():
        neighbours = sorted({(i - 2) % N + 1, i % N + 1})
        fields = re.match(r"(\d+)\s+(\S+)\s+([\d, ]+?)\s+(RUNNING|DEGRADED)\s+step (\d+), age (-?[\d.]+) s", line)
        assert fields, line
        assert fields[2] == f"/agent_{i}/controller"
        assert [int(j) for j in fields[3].split(",")] == neighbours, line
        assert 0.0 <= float(fields[6]) < 1.0, line
        # realtime: the sim's deadline accounting of the agent's commands
        deadline = re.search(r"s\s+(\d+), (\d+) of (\d+); ([\d.]+)/([\d.]+)$", line)
        assert deadline and int(deadline[3]) > 0 and int(deadline[2]) <= int(deadline[1]) <= int(deadline[3]), line

    # watch: one line per second with every agent's peak |eps|
    out = _ok(run("watch", "-n", "2")).splitlines()
    assert len(out) == 3 and out[0].startswith("peak |eps_i| over each 1 s")
    times = []
    for line in out[1:]:
        peaks = [float(v) for v in re.findall(r"eps_\d ([\d.e+-]+)", line)]
        assert len(peaks) == N and all(0.0 < p < math.inf for p in peaks), line
        assert int(re.search(r"steps\s+(\d+)", line)[1]) > 0, line
        times.append(float(re.match(r"t\s+([\d.]+) s", line)[1]))
    assert times[1] > times[0]


FROZEN_TIMEOUT_S = 2.0
# A listing names the frozen agent only once /ring (which announces it) has arrived: a new
# participant on a loaded machine may need more than 2 s to discover the planner.
LISTING_TIMEOUT_S = 8.0
# synctl's own start (Python, rclpy, a DDS participant) on a machine shared with parallel tests;
# a wait without bound would run into synctl()'s 120 s instead.
START_OVERHEAD_S = 15.0


def _until_running(domain: int, proc, log, n: int) -> None:
    """Wait until `synctl ring` sees every agent running (so /ring, which names them, is known)."""
    deadline = time.monotonic() + 90.0
    while True:
        ring = synctl("ring", domain=domain)
        if ring.returncode == 0 and ring.stdout.count("RUNNING") == n:
            return
        assert proc.poll() is None, log.read_text()[-3000:]
        assert time.monotonic() < deadline, f"graph not running after 90 s:\n{ring.stdout}{ring.stderr}"


def test_timeout_is_honoured_against_a_frozen_node(tmp_path, domain_id):
    # Lockstep, so the graph waits for the frozen agent instead of failing the run (realtime holds
    # the plants and fails after faults.hold_after_s); UDP only, as the frozen process would hold
    # shared-memory ports (support.child_env).
    log = tmp_path / "launch.log"
    proc = start_launch(
        SCENARIOS / "ch3_live_tuning.yaml",
        "--mode",
        "lockstep",
        "--set",
        "lockstep_timeout=300.0",
        domain=domain_id,
        log=log,
        udp_only=True,
    )
    try:
        _until_running(domain_id, proc, log, 3)
        frozen = child_pid(proc.pid, "/agent_1")
        os.kill(frozen, signal.SIGSTOP)
        try:
            for timeout, args in (
                (FROZEN_TIMEOUT_S, ("param", "get", "/agent_1/controller", "alpha")),
                (LISTING_TIMEOUT_S, ("node", "list")),
                (LISTING_TIMEOUT_S, ("ring",)),
            ):
                t0 = time.monotonic()
                done = synctl("--timeout", timeout, *args, domain=domain_id)
                took = time.monotonic() - t0
                print(
                    f"synctl --timeout {timeout:g} {' '.join(args)}, /agent_1 frozen: "
                    f"exit {done.returncode} after {took:.2f} s: {done.stderr.strip()}"
                )
                errors = done.stderr.strip().splitlines()
                assert done.returncode == 1 and len(errors) == 1, done.stderr
                assert errors[0].startswith("synctl: error: ") and "/agent_1/controller" in errors[0], done.stderr
                assert took < timeout + START_OVERHEAD_S, f"{' '.join(args)} took {took:.1f} s"
                if args == ("node", "list"):  # what was found is still listed
                    assert set(done.stdout.split()) == {
                        "/agent_2/controller",
                        "/agent_3/controller",
                        "/sim",
                        "/planner",
                    }, done.stdout
        finally:
            os.kill(frozen, signal.SIGCONT)
    finally:
        stop_process(proc)
