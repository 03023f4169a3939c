"""The proofs of Ch.4-5 need beta, Lambda, K_eps equal on every agent: checked at start and live."""

import time

from support import SCENARIOS, launch, start_launch, synctl
from sync_tools.launch import stop_process

SCENARIO = SCENARIOS / "ch4_cnc_sync.yaml"


def test_a_scenario_with_differing_ring_uniform_gains_is_refused_before_start(domain_id):
    done = launch(SCENARIO, "--set", "agents.1.gains={beta: 100.0}", domain=domain_id)
    assert done.returncode == 2
    assert "agents.1.gains.beta: [100.0] differs from agent 1's [170.0]" in done.stderr
    assert "needs beta, lam, k_eps equal on every agent" in done.stderr


def _synctl(domain, *args):
    return synctl("--timeout", "10", *args, domain=domain)


def _wait_for(domain, text, timeout=30.0):
    deadline = time.monotonic() + timeout
    status = ""
    while time.monotonic() < deadline:
        status = _synctl(domain, "topic", "echo", "/planner/status", "--once").stdout
        if text in status:
            return status
    raise AssertionError(f"planner status never showed {text!r}; last: {status}")


def test_a_live_change_on_one_agent_is_reported_and_cleared_when_all_agree(domain_id, tmp_path):
    # A long lockstep run, so it is still going while the test changes gains.
    graph = start_launch(SCENARIO, "--set", "duration=60.0", domain=domain_id, log=tmp_path / "launch.log")
    try:
        _wait_for(domain_id, "state: 1")  # READY
        assert (
            "Set parameter successful"
            in _synctl(domain_id, "param", "set", "/agent_1/controller", "beta", "100.0").stdout
        )
        status = _wait_for(domain_id, "beta differs")
        assert "agent 1: [100.0], agent 2: [170.0]" in status
        done = _synctl(domain_id, "param", "set", "--all-agents", "beta", "100.0")
        assert done.returncode == 0, done.stdout + done.stderr
        assert "ring-uniform gains agree" in _wait_for(domain_id, "agree")
    finally:
        stop_process(graph)
