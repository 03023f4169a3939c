"""The graph as a graph: real node processes over DDS, started by the launcher."""

import os
import subprocess
import sys

import numpy as np
import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters

from support import SCENARIOS, call_service, interrupt, launch, neighbour_topics, ring_subscriptions
from sync_tools.reference import run_reference
from sync_tools.report import metrics
from sync_tools.runs import load_bag, run_from_bag
from sync_tools.scenario import load

SHORT = ["--set", "duration=0.1"]


def test_lockstep_runs_are_identical_and_equal_the_reference(tmp_path, domain_id):
    runs = []
    for name in ("a", "b"):
        done = launch(SCENARIOS / "ch3_disturbed_sync.yaml", "--record", tmp_path / name, *SHORT, domain=domain_id)
        assert done.returncode == 0, done.stderr[-2000:]
        runs.append(run_from_bag(tmp_path / name))
    reference = run_reference(load(SCENARIOS / "ch3_disturbed_sync.yaml", ["duration=0.1"]))
    assert runs[0].e.shape == reference.e.shape == (400, 3)
    for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d"):
        a, b, ref = getattr(runs[0], field), getattr(runs[1], field), getattr(reference, field)
        assert np.array_equal(a, b), field
        assert np.abs(a - ref).max() <= 1e-9, field


def test_a_lockstep_run_through_encoders_equals_the_reference_in_both_states(tmp_path, domain_id):
    """The sim publishes the encoders' reading on /agent_<i>/state and the plant's on
    /agent_<i>/true_state; the bag gives both, bit for bit the reference's, and the report scores
    the true state unless asked for the measured one."""
    scenario, short = SCENARIOS / "ch4_cnc_encoder.yaml", ["duration=0.3"]
    done = launch(scenario, "--record", tmp_path / "bag", *[a for s in short for a in ("--set", s)], domain=domain_id)
    assert done.returncode == 0, done.stderr[-2000:]
    bag = load_bag(tmp_path / "bag")
    reference = run_reference(load(scenario, short))
    assert bag.run.e.shape == (300, 2) and bag.sensed == [1, 2] and not bag.warnings, bag.warnings
    for field in ("e", "w", "w_dot", "z", "tau", "q", "x_d", "c", "q_true", "e_true", "w_true"):
        assert np.array_equal(getattr(bag.run, field), getattr(reference, field)), field
    assert 0.0 < (bag.run.q_true - bag.run.q).max() < 1e-6  # one count: 1 um of carriage
    true, measured = metrics(bag.run), metrics(bag.run, measured=True)
    assert true.peak_eps.max() != measured.peak_eps.max()


def test_bad_scenario_is_refused_before_any_process_starts(tmp_path, domain_id):
    done = launch(SCENARIOS / "ch3_tracking_sync.yaml", "--set", "law.gains.alpha=-1", domain=domain_id)
    assert done.returncode == 2
    assert "law.gains" in done.stderr and "alpha" in done.stderr and "[0, 10]" in done.stderr
    done = launch(SCENARIOS / "ch3_tracking_sync.yaml", "--set", "dt=zero", domain=domain_id)
    assert done.returncode == 2 and "dt:" in done.stderr
    done = launch(tmp_path / "missing.yaml", domain=domain_id)
    assert done.returncode == 2 and "no such scenario file" in done.stderr


def _ring6(tmp_path) -> str:
    text = (SCENARIOS / "ch3_tracking_sync.yaml").read_text()
    agents = "\n".join(f"  - {{kind: axis, plant: pcb_drill_{'xyz'[i % 3]}}}" for i in range(6))
    head, rest = text.split("agents:\n", 1)
    rest = rest.split("law:", 1)[1]
    text = head + "agents:\n" + agents + "\nlaw:" + rest
    text = text.replace("[6.28, 6.28, 6.28]", "[6.28, 6.28, 6.28, 6.28, 6.28, 6.28]")
    path = tmp_path / "ring6.yaml"
    path.write_text(text.replace("duration: 0.4", "duration: 60.0"))
    return str(path)


def _set(node, client, name, value):
    request = SetParameters.Request(
        parameters=[Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))]
    )
    return call_service(node, client, request).results[0]


def test_ring_of_six_agents_subscribes_to_neighbours_only_and_tunes_live(tmp_path, domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    proc = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.launch", _ring6(tmp_path)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("graph_probe", context=context)
    try:
        topics = ring_subscriptions(node, 6, proc)
        for i in range(1, 7):
            neighbours = {f"agent_{(i - 2) % 6 + 1}", f"agent_{i % 6 + 1}"}
            assert neighbour_topics(topics, i) == {f"/{j}/sync_error" for j in neighbours}, (i, topics[i])
        # Live tuning through the standard parameter services: refused values change nothing.
        set_client = node.create_client(SetParameters, "/agent_1/controller/set_parameters")
        get_client = node.create_client(GetParameters, "/agent_1/controller/get_parameters")
        for bad in (float("nan"), -0.5, 11.0):
            result = _set(node, set_client, "alpha", bad)
            assert not result.successful and result.reason
        assert call_service(node, get_client, GetParameters.Request(names=["alpha"])).values[0].double_value == 0.5
        assert _set(node, set_client, "alpha", 0.3).successful
        assert call_service(node, get_client, GetParameters.Request(names=["alpha"])).values[0].double_value == 0.3
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
        code = interrupt(proc, timeout=30)
    assert code == 130, "Ctrl-C must stop every node and exit 130"
