"""Realtime under a CPU load the test makes: the run is supervised, never integrated to divergence.

Where this machine was tried with a load of 17-31 on 2 cores, the realtime live-tuning graph
diverged (an axis at 7,113 rad) while every node said RUNNING, and the agents' statuses flapped
every millisecond. Here 16 busy processes (a load of about 16, ended after LOAD_S at the latest)
run beside the same graph. Whatever the machine manages, the run must end one of two ways: done,
or FAILED by the sim's safe reaction (plants held, the reason naming the deadline); its errors
must stay within the bound of a stable loop; each node's status must change a few times, not
every step; and the bag must hold the sim's deadline accounting (late, missed, command age).
"""

import subprocess
import sys

import numpy as np
import pytest

from support import SCENARIOS, start_launch, wait_for_line
from sync_tools.bag.reader import read_decoded
from sync_tools.launch import DEGRADED_EXIT, stop_process, stop_processes
from sync_tools.reference import run_reference
from sync_tools.rundir import read_outcome, recorded_run_dir
from sync_tools.runs import load_bag
from sync_tools.scenario import load

pytestmark = pytest.mark.exclusive  # it loads the whole machine on purpose

SCENARIO = SCENARIOS / "ch3_live_tuning.yaml"
DURATION_S = 8.0
BUSY = 16
LOAD_S = 40.0


# Rerun once (README, Tests): realtime under a load the test makes fails now and then (open,
# issue 23).
@pytest.mark.flaky(reruns=1)
def test_a_realtime_run_under_load_ends_done_or_held_never_diverged(tmp_path, domain_id):
    bag, log = tmp_path / "bag", tmp_path / "launch.log"
    graph = start_launch(SCENARIO, "--record", bag, "--set", f"duration={DURATION_S}", domain=domain_id, log=log)
    busy = []
    try:
        wait_for_line(log, "running:", graph)
        busy = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    f"import time\nend = time.monotonic() + {LOAD_S}\nwhile time.monotonic() < end: pass",
                ]
            )
            for _ in range(BUSY)
        ]
        code = graph.wait(timeout=DURATION_S + 60)
    finally:
        stop_processes(busy)
        stop_process(graph)
    text = log.read_text()
    outcome = read_outcome(recorded_run_dir(bag))
    # done, degraded (data older than the checked delay on more than DEGRADED_SHARE of the steps) or
    # held by the safe reaction; never diverged
    assert code in (0, 1, DEGRADED_EXIT), text[-3000:]
    if code == 1:
        assert outcome["reason"].startswith("/sim exited 1 first:") and "plants held" in outcome["reason"], outcome
    if code == DEGRADED_EXIT:
        assert outcome["outcome"] == "degraded" and "older than the delay" in outcome["degraded"][0], outcome
    run = load_bag(bag)
    reference = run_reference(load(SCENARIO, [f"duration={DURATION_S}"]))
    e = np.abs(run.run.e[np.isfinite(run.run.e)])
    bound = 10 * np.abs(reference.e).max()
    assert e.max() < bound, f"|e| reached {e.max():.3g} rad, beyond {bound:.3g} (10x the unloaded run's peak)"

    changes: dict[str, int] = {}
    diagnostics = []
    for topic, _type, _t, msg in read_decoded(bag, lambda t: t.endswith("/status") or t == "/diagnostics"):
        if topic == "/diagnostics":
            diagnostics.append(msg)
        else:
            changes[msg.node] = changes.get(msg.node, 0) + 1
            assert msg.state != 3 or msg.detail, f"{msg.node}: DEGRADED without a reason"
    seconds = run.run.t[-1] + 1.0
    assert max(changes.values()) <= 4 + 2 * seconds / 0.5, changes  # at most one DEGRADED/RUNNING pair per hold
    assert diagnostics, "no deadline accounting in the bag"
    sim = [msg for msg in diagnostics if msg.status and msg.status[0].name.startswith("/sim: ")]
    assert sim, "no accounting of the sim in the bag"
    last = {kv.key: kv.value for kv in sim[-1].status[0].values}
    assert {
        "late",
        "missed",
        "age_p50_ms",
        "age_p99_ms",
        "tick_jitter_p99_ms",
        "tick_overruns",
        "behind_wall_clock_s",
    } <= set(last)
    print(
        f"load test: exit {code}, {outcome['reason'] or 'done'}; |e| max {e.max():.3g} rad (bound {bound:.3g}); "
        f"status messages {changes}; last accounting of agent 1: {last}"
    )
