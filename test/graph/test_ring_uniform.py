"""The proofs of Ch.4-5 need beta, Lambda, K_eps equal on every agent: checked at start and live."""
import os
import subprocess
import sys
import time

from support import SCENARIOS, launch
from sync_tools.launch import stop_process

SCENARIO = SCENARIOS / "ch4_cnc_sync.yaml"


def test_a_scenario_with_differing_ring_uniform_gains_is_refused_before_start(domain_id):
    done = launch(SCENARIO, "--set", "agents.1.gains={beta: 100.0}", domain=domain_id)
    assert done.returncode == 2
    assert "agents.1.gains.beta: [100.0] differs from agent 1's [170.0]" in done.stderr
    assert "needs beta, lam, k_eps equal on every agent" in done.stderr


def _synctl(env, *args):
    return subprocess.run([sys.executable, "-m", "sync_tools.synctl", "--timeout", "10", *args],
                          env=env, capture_output=True, text=True, timeout=60)


def _planner_status(env):
    return _synctl(env, "topic", "echo", "/planner/status", "--once").stdout


def _wait_for(env, text, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = _planner_status(env)
        if text in status:
            return status
    raise AssertionError(f"planner status never showed {text!r}; last: {status}")


def test_a_live_change_on_one_agent_is_reported_and_cleared_when_all_agree(domain_id, tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    # A long lockstep run, so it is still going while the test changes gains.
    graph = subprocess.Popen([sys.executable, "-m", "sync_tools.launch", str(SCENARIO), "--set", "duration=60.0"],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(env, "state: 1")  # READY
        assert "Set parameter successful" in _synctl(env, "param", "set", "/agent_1/controller", "beta", "100.0").stdout
        status = _wait_for(env, "beta differs")
        assert "agent 1: [100.0], agent 2: [170.0]" in status
        done = _synctl(env, "param", "set", "--all-agents", "beta", "100.0")
        assert done.returncode == 0, done.stdout + done.stderr
        assert "ring-uniform gains agree" in _wait_for(env, "agree")
    finally:
        stop_process(graph)
