"""Book Ch.8 as a graph: 20 mobile robots in lockstep, robot 18's drives fail and the planner
abandons it by its error rule (Fig 8.7, Remark 8.3). Every robot is its own node, hosted ten to a
process (layout grouped): a lockstep run's numbers do not depend on the layout, and one process per
robot is test_formation_realtime's.

Checked on the live graph through the ROS graph API (`synctl ring`): every controller subscribes
to its two ring neighbours' sync_error and nothing else. From the bag: the run equals the
in-process reference bit for bit, abandonment included (decided at a step, not a wall-clock
instant), and after it the other 19 recover.
"""

import re
import time

import numpy as np
import pytest

from support import SCENARIOS, launch, start_launch, synctl
from sync_tools.launch import stop_process
from sync_tools.reference import run_reference
from sync_tools.runs import load_bag
from sync_tools.scenario import load

pytestmark = pytest.mark.heavy  # 20 robots in lockstep: no graph beside it (conftest)
N = 20
FAILED = 18
DOMAIN = 214


@pytest.fixture(scope="module")
def failure_run(tmp_path_factory):
    """Launch ch8_failure with --record; while it runs, `synctl ring` of the live graph."""
    base = tmp_path_factory.mktemp("ch8")
    bag, log = base / "failure", base / "launch.log"
    proc = start_launch(SCENARIOS / "ch8_failure.yaml", "--record", bag, "--layout", "grouped", domain=DOMAIN, log=log)
    rows, deadline = {}, time.monotonic() + 240.0
    try:
        while len(rows) < N and proc.poll() is None and time.monotonic() < deadline:
            out = synctl("--timeout", "5", "ring", domain=DOMAIN).stdout.splitlines()
            rows = {int(line.split()[0]): line for line in out[2:] if re.match(r"\d+\s", line)}
        code = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        if proc.poll() is None:
            stop_process(proc)
    assert code == 0, log.read_text()[-3000:]
    return rows, load_bag(bag), log.read_text()


def test_every_controller_subscribes_to_its_two_ring_neighbours_only(failure_run):
    rows, _, _ = failure_run
    assert sorted(rows) == list(range(1, N + 1)), rows
    for i, line in rows.items():
        sources = re.match(r"\d+\s+\S+\s+([\d, ]+?)\s{2,}", line)
        assert sources, line
        assert [int(j) for j in sources[1].split(",")] == sorted({(i - 2) % N + 1, i % N + 1}), line


def test_the_graph_run_with_its_abandonment_equals_the_reference_bit_for_bit(failure_run):
    _, bag, out = failure_run
    ref = run_reference(load(SCENARIOS / "ch8_failure.yaml"))
    assert bag.complete and bag.run.abandoned == ref.abandoned and list(ref.abandoned) == [FAILED]
    for name in ("q", "e", "w", "w_dot", "tau"):
        assert np.array_equal(getattr(bag.run, name), getattr(ref, name)), name
    assert "error rule" in bag.abandon_reasons[FAILED]
    assert f"abandoned: agent {FAILED} from step {ref.abandoned[FAILED]}" in out


def test_after_the_abandonment_the_other_robots_recover_and_the_failed_one_no_longer_disturbs_them(failure_run):
    _, bag, _ = failure_run
    run, k = bag.run, bag.run.abandoned[FAILED]
    others = np.delete(np.linalg.norm(run.e[:, :, :2], axis=2), FAILED - 1, axis=1)
    # the failed robot: its error keeps growing (it coasts) after it was abandoned
    assert np.linalg.norm(run.e[-1, FAILED - 1, :2]) > 10.0
    # the others: their peak before the abandonment, then 10x smaller over the last second
    before, last_second = others[:k].max(), others[-200:].max()
    assert last_second < 0.1 * before, (before, last_second)


@pytest.mark.parametrize("failing", [(1, 10)])
def test_the_failing_robots_are_found_on_the_graph_as_in_the_reference(failing, tmp_path):
    """Positions where judging |e| abandoned a healthy neighbour first (robots 1 and 10 failing
    together: robots 2 and 9; each alone: the same): the graph abandons the failing ones only, at the
    reference's steps."""
    drives = ", ".join(f"{{agent: {i}, start: 0.1, efficiency: 0.0}}" for i in failing)
    overrides = [f"disturbances=[{drives}]", "duration=1.0"]
    bag = tmp_path / "bag"
    done = launch(
        SCENARIOS / "ch8_failure.yaml",
        "--record",
        bag,
        "--layout",
        "composed",
        *(a for o in overrides for a in ("--set", o)),
        domain=DOMAIN,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    ref = run_reference(load(SCENARIOS / "ch8_failure.yaml", overrides))
    run = load_bag(bag).run
    assert set(ref.abandoned) == set(failing) and run.abandoned == ref.abandoned
    assert np.array_equal(run.e, ref.e)
