"""The same graph in every layout: one process per node, agents grouped k per process, all nodes in
one process. Every agent stays its own node (own name, parameters, neighbour-only subscriptions),
and a lockstep run gives the same numbers bit for bit in each, equal to the in-process reference."""

import os

import numpy as np
import pytest
import rclpy
import yaml
from rcl_interfaces.srv import GetParameters

from support import SCENARIOS, call_service, interrupt, launch, neighbour_topics, ring_subscriptions, start_launch
from sync_bench.bench import ring_scenario
from sync_tools.launch import MAX_PROCESSES_PER_CORE
from sync_tools.reference import run_reference
from sync_tools.rundir import read_outcome
from sync_tools.runs import run_from_bag
from sync_tools.scenario import load

# layout -> processes for the 3 agents of ch3_disturbed_sync (the planner and the sim alone unless composed)
LAYOUTS = {"process": 5, "grouped:2": 4, "composed": 1}


def test_lockstep_results_are_the_same_in_every_layout(tmp_path, domain_id):
    runs = {}
    for layout, processes in LAYOUTS.items():
        bag, run_dir = tmp_path / layout.replace(":", "_"), tmp_path / f"{layout.replace(':', '_')}.run"
        done = launch(
            SCENARIOS / "ch3_disturbed_sync.yaml",
            "--record",
            bag,
            "--run-dir",
            run_dir,
            "--layout",
            layout,
            "--set",
            "duration=0.1",
            domain=domain_id,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        outcome = read_outcome(run_dir)
        assert (outcome["layout"], outcome["processes"]) == (layout.split(":")[0], processes)
        assert outcome["timing"]["steps"] == 400 and outcome["timing"]["cpu_s"] > 0
        assert sorted(outcome["nodes"]) == [
            "/agent_1/controller",
            "/agent_2/controller",
            "/agent_3/controller",
            "/planner",
            "/sim",
        ]
        runs[layout] = run_from_bag(bag)
    reference = run_reference(load(SCENARIOS / "ch3_disturbed_sync.yaml", ["duration=0.1"]))
    for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d"):
        first = getattr(runs["process"], field)
        assert first.shape[0] == 400, field
        for layout in LAYOUTS:
            assert np.array_equal(getattr(runs[layout], field), first), (layout, field)
        assert np.array_equal(first, getattr(reference, field)), field


@pytest.mark.parametrize("layout", ["grouped:4", "composed"])
def test_every_agent_is_its_own_node_with_neighbour_only_subscriptions(tmp_path, domain_id, layout):
    n = 8
    scenario = tmp_path / "ring8.yaml"
    scenario.write_text(yaml.safe_dump(ring_scenario(n, 400_000)))
    proc = start_launch(scenario, "--layout", layout, domain=domain_id, log=tmp_path / "launch.log")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("layout_probe", context=context)
    try:
        topics = ring_subscriptions(node, n, proc)
        for i in range(1, n + 1):
            neighbours = {(i - 2) % n + 1, i % n + 1}
            assert neighbour_topics(topics, i) == {f"/agent_{j}/sync_error" for j in neighbours}, (i, topics[i])
        # Each node answers its own parameter service with its own parameters.
        for i in (1, n):
            client = node.create_client(GetParameters, f"/agent_{i}/controller/get_parameters")
            index, sim_time = call_service(
                node, client, GetParameters.Request(names=["index", "use_sim_time"]), timeout=20.0
            ).values
            assert (index.integer_value, sim_time.bool_value) == (i, False)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        code = interrupt(proc, timeout=60)
    assert code == 130, (tmp_path / "launch.log").read_text()[-2000:]


def test_a_layout_the_machine_cannot_host_is_refused_with_the_way_out(tmp_path, domain_id):
    n = MAX_PROCESSES_PER_CORE * (os.cpu_count() or 1) + 1
    scenario = tmp_path / "ring.yaml"
    scenario.write_text(yaml.safe_dump(ring_scenario(n, 10)))
    done = launch(scenario, "--layout", "process", domain=domain_id)
    assert (
        done.returncode == 2 and f"{n + 2} processes" in done.stderr and "--layout grouped or composed" in done.stderr
    )
    done = launch(scenario, "--layout", "grouped:0", domain=domain_id)
    assert done.returncode == 2 and "--layout grouped:K: 0 outside the allowed range [1, 1000]" in done.stderr
