"""The guarantees in the launcher, the nodes and synctl: refused before start, named when a run
diverges (last line, report), checked on every live gain change, reported on request, and a run
that a live change took outside them ends degraded."""

import subprocess
import sys
import time

from support import SCENARIOS, child_env, launch, start_launch, synctl
from sync_tools.launch import DEGRADED_EXIT, stop_process
from sync_tools.rundir import read_outcome, recorded_run_dir

UNEQUAL = SCENARIOS / "ch3_unequal_sync.yaml"


def test_check_prints_conditions_and_margins_without_running(domain_id):
    done = launch(UNEQUAL, "--check", domain=domain_id)
    assert done.returncode == 1, done.stderr
    out = done.stdout
    assert "Theorem 3.2, agent 1: Delta_C >= |K_C - C_i|" in out and "VIOLATED" in out
    assert "sampled loop: spectral radius 1.003" in out and "UNSTABLE" in out
    assert "in-process run: agent 2 diverged at step 300" in out
    assert "largest stable alpha (every agent): 0.49" in out and "verdict: OUTSIDE its guarantees" in out
    done = launch(SCENARIOS / "ch3_live_tuning.yaml", "--check", domain=domain_id)
    assert done.returncode == 0 and "verdict: inside its guarantees" in done.stdout
    assert "neighbour data up to 4 step(s) old" in done.stdout and "commands up to 1 step(s) late" in done.stdout


def test_a_scenario_outside_its_guarantees_is_refused_before_start(domain_id, tmp_path):
    done = launch(UNEQUAL, "--set", "allow_unproven=[Theorem 3.2]", "--record", tmp_path / "bag", domain=domain_id)
    assert done.returncode == 2
    assert "outside its guarantees: sampled loop" in done.stderr and "agent 2 diverged at step 300" in done.stderr
    assert "Delta_C" not in done.stderr  # allowed by name, so not among the reasons
    assert not (tmp_path / "bag").exists()


def test_a_run_that_diverges_is_named_by_the_launcher_and_the_report(domain_id, tmp_path):
    bag = tmp_path / "bag"
    done = launch(UNEQUAL, "--record", bag, domain=domain_id)
    assert done.returncode == 1
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("launch: failed: /agent_2/controller exited 1 first: diverged at step 300"), last
    assert "limit cycle" in last
    report = subprocess.run(
        [sys.executable, "-m", "sync_tools.report", "--no-plots", str(bag)],
        capture_output=True,
        text=True,
        env=child_env(domain_id),
        timeout=120,
    )
    assert report.returncode == 0, report.stderr
    assert "RUN FAILED: /agent_2/controller: diverged at step 300" in report.stdout
    assert "unproven (started outside its guarantees): Theorem 3.2" in report.stdout


def _wait(predicate, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        result = predicate()
        if result:
            return result
    raise AssertionError("timed out")


def test_live_changes_are_checked_and_synctl_check_reports(domain_id, tmp_path):
    graph = start_launch(
        SCENARIOS / "ch3_live_tuning.yaml",
        "--mode",
        "lockstep",
        "--set",
        "duration=60.0",
        domain=domain_id,
        log=tmp_path / "launch.log",
    )
    try:
        checked = _wait(lambda: (r := synctl("--timeout", "10", "check", domain=domain_id)).returncode == 0 and r)
        assert "verdict: inside its guarantees" in checked.stdout and "sampled loop" in checked.stdout
        refused = synctl("param", "set", "/agent_2/controller", "k_d", "0.5", domain=domain_id)
        assert refused.returncode == 1
        assert "Setting parameter failed: outside the run's guarantees: sampled loop" in refused.stderr
        assert (
            synctl("param", "get", "/agent_2/controller", "k_d", domain=domain_id).stdout == "Double value is: 0.01\n"
        )
        accepted = synctl("param", "set", "/agent_2/controller", "k_d", "0.012", domain=domain_id)
        assert accepted.stdout == "Set parameter successful\n", accepted.stderr
        status = synctl("--timeout", "10", "topic", "echo", "/planner/status", "--once", domain=domain_id).stdout
        assert "state: 1" in status  # READY: the ring is inside its guarantees with the change
        assert graph.poll() is None, (tmp_path / "launch.log").read_text()[-2000:]
    finally:
        stop_process(graph)


def test_a_live_change_that_leaves_the_guarantees_ends_the_run_degraded(domain_id, tmp_path):
    """ch4_cnc_sync with beta 100 set live on agent 1 only (the ring's is 170): each agent accepts
    its own change, the proof needs beta equal on every agent. Once this ended `done`, exit 0."""
    bag, log = tmp_path / "bag", tmp_path / "launch.log"
    graph = start_launch(SCENARIOS / "ch4_cnc_sync.yaml", "--record", bag, domain=domain_id, log=log)
    try:
        _wait(lambda: "RUNNING" in synctl("--timeout", "5", "ring", domain=domain_id).stdout, timeout=120.0)
        accepted = synctl("param", "set", "/agent_1/controller", "beta", "100", domain=domain_id)
        assert accepted.stdout == "Set parameter successful\n", accepted.stderr
        assert graph.poll() is None, "the run ended before the change: make it longer"
        code = graph.wait(timeout=300)
    finally:
        stop_process(graph)
    text = log.read_text()
    assert code == DEGRADED_EXIT, text[-3000:]
    assert "launch: degraded: /planner: outside its guarantees after a live change: ring-uniform gain beta" in text
    outcome = read_outcome(recorded_run_dir(bag))
    assert outcome["outcome"] == "degraded" and outcome["recording"] == "complete"
    assert "beta differs" in outcome["degraded"][0]
    report = subprocess.run([sys.executable, "-m", "sync_tools.report", str(bag)], capture_output=True, text=True)
    assert "RUN DEGRADED: /planner: outside its guarantees after a live change" in report.stdout, report.stdout
