"""The run's ROS domain (`sync_tools.domain`): checked, locked, a live graph found by its ports."""

import subprocess
import sys
import time

import pytest

from sync_tools.domain import DomainError, _is_participant, claim, discovery_env, live_graph, parse_domain, participants


@pytest.mark.parametrize("text", ["241", "-1", "abc", "1.5", ""])
def test_a_domain_outside_0_232_is_refused_before_anything_starts(text):
    with pytest.raises(DomainError, match=r"^ROS_DOMAIN_ID: .*\[0, 232\].*--domain auto for a free one$"):
        parse_domain(text, "ROS_DOMAIN_ID")


def test_two_launches_cannot_hold_one_domain_and_auto_takes_another():
    first = claim("231", "test first")
    try:
        with pytest.raises(DomainError, match="another launch runs on it"):
            claim("231", "test second")
        other = claim("auto", "test auto")
        assert other.domain != 231
        other.release()
    finally:
        first.release()
    claim("231", "test again").release()


def test_a_process_of_a_graph_on_the_domain_is_found_by_its_port():
    domain = 230
    port = 7400 + 250 * domain + 10 + 2 * 3  # participant 3's unicast pair
    # A stand-in whose command line names the sim's module and which holds a participant's port pair.
    code = (
        f"import socket, time; a, b = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in '..'); "
        f"a.bind(('127.0.0.1', {port})); b.bind(('127.0.0.1', {port + 1})); print('bound', flush=True); "
        "time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, "sync_sim.nodes.sim"], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "bound"
        assert proc.pid in participants(domain)
        assert any(f"pid {proc.pid} sync_sim.nodes.sim" in line for line in live_graph(domain))
        with pytest.raises(DomainError, match="a graph is live on it"):
            claim(str(domain), "test")
    finally:
        proc.kill()
        proc.wait()
    deadline = time.monotonic() + 5.0
    while participants(domain) and time.monotonic() < deadline:
        time.sleep(0.05)
    claim(str(domain), "test").release()


def test_discovery_is_this_host_unless_told():
    assert discovery_env({}, None) == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert discovery_env({}, "subnet") == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert discovery_env({"ROS_STATIC_PEERS": "10.0.0.2"}, None) == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert discovery_env({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, None) == {}


def test_a_random_socket_in_the_range_is_not_a_participant():
    base = 7400 + 250 * 5
    assert not _is_participant({base + 37}, 5) and not _is_participant({base + 11, base + 12}, 5)
    assert _is_participant({base}, 5) and _is_participant({base + 12, base + 13}, 5)
