"""The graph across hosts: three test hosts made as Linux network namespaces on one bridge, the
nodes spread over them (`launch.sh --exec-prefix`), DDS discovery by explicit unicast peers only
(ROS_STATIC_PEERS, this host's range otherwise: no multicast), UDP only.

- A lockstep run across the three hosts equals the in-process reference bit for bit.
- With 5 % of the UDP packets dropped at two hosts' inputs (`nft` numgen rules; this kernel has no
  netem), the lockstep run still equals it (reliable QoS retransmits) and its cost is measured:
  the steps per second against the lossless run and the packets dropped, with the shipped profile
  scripts/fastdds/lossy_links.xml (a heartbeat every 5 ms; Fast DDS's default of 3 s made a manual
  run 100 times slower).
- A realtime run with the same loss degrades as the README documents: late commands in the sim's
  accounting, and it ends done or held by the safe reaction, never diverged.
Needs root (namespaces, nft), as CI here has.
"""

import contextlib
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

from support import ROOT, SCENARIOS, child_env
from sync_tools.bag.reader import read_decoded
from sync_tools.launch import DEGRADED_EXIT
from sync_tools.reference import run_reference
from sync_tools.rundir import read_outcome, recorded_run_dir
from sync_tools.runs import load_bag
from sync_tools.scenario import load

LOCKSTEP = SCENARIOS / "ch3_disturbed_sync.yaml"
REALTIME = SCENARIOS / "ch3_live_tuning.yaml"
LOSS_PERCENT = 5
HOSTS = 3
PROFILE = ROOT / "scripts" / "fastdds" / "lossy_links.xml"
PLACES = {"/agent_1/*": 1, "/agent_2/*": 2, "/agent_3/*": 3, "*": 1}  # sim, planner and recorder on host 1


def sh(*args: str) -> str:
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="module")
def hosts():
    """HOSTS namespaces 10.77.<n>.1..HOSTS/24 on a bridge in a hub namespace; their names."""
    tag = f"s{os.getpid() % 100000}"
    subnet = os.getpid() % 200 + 20
    names = [f"{tag}h{i}" for i in range(1, HOSTS + 1)]
    hub = f"{tag}hub"
    try:
        sh("ip", "netns", "add", hub)
        sh("ip", "netns", "exec", hub, "ip", "link", "add", "br0", "type", "bridge")
        sh("ip", "netns", "exec", hub, "ip", "link", "set", "br0", "up")
        for i, name in enumerate(names, start=1):
            sh("ip", "netns", "add", name)
            sh("ip", "link", "add", f"{tag}v{i}", "type", "veth", "peer", "name", f"{tag}p{i}")
            sh("ip", "link", "set", f"{tag}v{i}", "netns", name)
            sh("ip", "link", "set", f"{tag}p{i}", "netns", hub)
            sh("ip", "netns", "exec", hub, "ip", "link", "set", f"{tag}p{i}", "master", "br0")
            sh("ip", "netns", "exec", hub, "ip", "link", "set", f"{tag}p{i}", "up")
            sh("ip", "netns", "exec", name, "ip", "addr", "add", f"10.77.{subnet}.{i}/24", "dev", f"{tag}v{i}")
            sh("ip", "netns", "exec", name, "ip", "link", "set", f"{tag}v{i}", "up")
            sh("ip", "netns", "exec", name, "ip", "link", "set", "lo", "up")
        yield names, [f"10.77.{subnet}.{i}" for i in range(1, HOSTS + 1)]
    finally:
        for name in names + [hub]:
            subprocess.run(["ip", "netns", "delete", name], capture_output=True)


def run_across(hosts, scenario, bag, domain, *extra, profile=False, timeout=300.0):
    names, addresses = hosts
    prefixes = [
        arg for pattern, i in PLACES.items() for arg in ("--exec-prefix", f"{pattern}=ip netns exec {names[i - 1]}")
    ]
    env = dict(child_env(domain, udp_only=True), ROS_STATIC_PEERS=";".join(addresses))
    if profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    t0 = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "sync_tools.launch", str(scenario), "--record", str(bag), *prefixes, *extra],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return done, time.monotonic() - t0


def steps_per_s(stderr: str) -> float:
    return float(re.search(r"done: \d+ steps in [\d.]+ s \((\d+) steps/s\)", stderr).group(1))


@contextlib.contextmanager
def udp_loss(names, percent: int):
    """percent % of the UDP packets dropped at the hosts' inputs while inside; the rule is gone after,
    so that a rerun, or the next test on the module's hosts, starts lossless."""
    try:
        drop_udp(names, percent)
        yield
    finally:
        for name in names:
            subprocess.run(["ip", "netns", "exec", name, "nft", "delete", "table", "inet", "loss"], capture_output=True)


def drop_udp(names, percent: int) -> None:
    for name in names:
        sh("ip", "netns", "exec", name, "nft", "add", "table", "inet", "loss")
        sh(
            "ip",
            "netns",
            "exec",
            name,
            "nft",
            "add",
            "chain",
            "inet",
            "loss",
            "input",
            "{ type filter hook input priority 0 ; }",
        )
        sh(
            "ip",
            "netns",
            "exec",
            name,
            "nft",
            "add",
            "rule",
            "inet",
            "loss",
            "input",
            "meta",
            "l4proto",
            "udp",
            "numgen",
            "random",
            "mod",
            "100",
            "<",
            str(percent),
            "counter",
            "drop",
        )


def dropped(names) -> int:
    total = 0
    for name in names:
        listing = sh("ip", "netns", "exec", name, "nft", "list", "table", "inet", "loss")
        total += sum(int(n) for n in re.findall(r"counter packets (\d+)", listing))
    return total


# Rerun once (README, Tests): the recorder once kept only the first 50 of 400 SyncErrors of the
# remote agents while the run was right (2026-12-25; open, issue 22).
@pytest.mark.flaky(reruns=1)
def test_a_graph_across_three_hosts_equals_one_host_and_survives_loss(hosts, tmp_path, domain_id):
    reference = run_reference(load(LOCKSTEP, ["duration=0.1"]))
    done, _ = run_across(hosts, LOCKSTEP, tmp_path / "clean", domain_id, "--set", "duration=0.1")
    assert done.returncode == 0, done.stderr[-3000:]
    for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d"):
        assert np.array_equal(getattr(load_bag(tmp_path / "clean").run, field), getattr(reference, field)), field
    clean_rate = steps_per_s(done.stderr)

    lossy_hosts = hosts[0][1:]
    with udp_loss(lossy_hosts, LOSS_PERCENT):
        # With Fast DDS's default reliability a lost sample waits for the next heartbeat (every 3 s): a
        # manual run made 1 step/s (README "Faults and limits"), too slow and too uneven for the suite.
        bag = tmp_path / "lossy"
        done, _ = run_across(
            hosts, LOCKSTEP, bag, domain_id, "--set", "duration=0.1", "--set", "lockstep_timeout=60", profile=True
        )
        assert done.returncode == 0, done.stderr[-3000:]
        for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d"):
            assert np.array_equal(getattr(load_bag(bag).run, field), getattr(reference, field)), field
        lost = dropped(lossy_hosts)
        assert lost > 5, f"only {lost} packets dropped: the loss rule did not bite"
        lossy_rate = steps_per_s(done.stderr)
        print(
            f"multi-host lockstep: {clean_rate:.0f} steps/s lossless; with {LOSS_PERCENT} % UDP loss at 2 of 3 hosts "
            f"{lossy_rate:.0f} steps/s with {PROFILE.name} ({lost} packets dropped)"
        )
        assert lossy_rate > 0.2 * clean_rate, (clean_rate, lossy_rate)


# Rerun once (README, Tests): a realtime run on a busy host may be held by the safe reaction.
@pytest.mark.flaky(reruns=1)
def test_a_realtime_graph_across_hosts_with_loss_degrades_and_never_diverges(hosts, tmp_path, domain_id):
    with udp_loss(hosts[0][1:], LOSS_PERCENT):
        done, _ = run_across(hosts, REALTIME, tmp_path / "realtime", domain_id, "--set", "duration=5.0", profile=True)
        assert done.returncode in (0, 1, DEGRADED_EXIT), done.stderr[-3000:]
        outcome = read_outcome(recorded_run_dir(tmp_path / "realtime"))
        if done.returncode == 1:
            assert "plants held" in outcome["reason"], outcome
        late = [
            int(next(kv.value for kv in status.values if kv.key == "late"))
            for _t, _type, _s, msg in read_decoded(tmp_path / "realtime", lambda t: t == "/diagnostics")
            for status in msg.status
        ]
        assert late and max(late) > 0, "the sim's accounting saw no late command under loss"
        run = load_bag(tmp_path / "realtime").run
        bound = 10 * np.abs(run_reference(load(REALTIME, ["duration=5.0"])).e).max()
        assert np.nanmax(np.abs(run.e)) < bound
        print(f"multi-host realtime with loss: {outcome['outcome']} {outcome['reason']}; late commands {max(late)}")
