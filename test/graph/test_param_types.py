"""Integers for double gains, as the real `ros2 param set` sends them, on a running graph.

`ros2 param set /agent_1/controller k_p 2` sends an INTEGER (and `k_r "[90, 90, 100]"` an
INTEGER_ARRAY); rclpy would refuse it against the declared DOUBLE before any callback of ours.
Here the test itself is that client: a plain rclpy node calling the agent's standard
`set_parameters` and `get_parameters` services with exactly those messages (no synctl, which
converts on its own). An accepted integer is stored as the double it names; an out-of-range one and
a string are refused with a reason.
"""

import time
from contextlib import contextmanager

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor

from support import SCENARIOS, start_launch
from sync_tools.launch import stop_process

NODE = "/agent_1/controller"
START_TIMEOUT_S = 120.0  # the launcher's start check and the nodes' start, on a loaded machine
CALL_TIMEOUT_S = 30.0


def integer(v: int) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)


def integers(*v: int) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_INTEGER_ARRAY, integer_array_value=list(v))


def string(v: str) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)


class ParameterClient:
    """The parameter services of one node, called as any ROS 2 client does (the ros2 CLI's requests)."""

    def __init__(self, domain: int, node_name: str):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("param_types_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.set_client = self.node.create_client(SetParameters, f"{node_name}/set_parameters")
        self.get_client = self.node.create_client(GetParameters, f"{node_name}/get_parameters")

    def wait(self, alive) -> None:
        """Poll discovery until both services are there; `alive()` says why not if the graph died."""
        deadline = time.monotonic() + START_TIMEOUT_S
        for client in (self.set_client, self.get_client):
            while not client.wait_for_service(timeout_sec=0.5):
                alive()
                assert time.monotonic() < deadline, f"{client.srv_name} not up after {START_TIMEOUT_S} s"

    def _call(self, client, request):
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=CALL_TIMEOUT_S)
        assert future.done(), f"{client.srv_name}: no answer within {CALL_TIMEOUT_S} s"
        return future.result()

    def set(self, name: str, value: ParameterValue):
        request = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
        return self._call(self.set_client, request).results[0]

    def get(self, name: str) -> ParameterValue:
        return self._call(self.get_client, GetParameters.Request(names=[name])).values[0]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@contextmanager
def running_graph(scenario, *args, tmp_path, domain: int):
    """The launcher on `scenario` and a ParameterClient of agent 1 once its services are up; both
    ended in the end (the launcher by its PID, and it must have been running until then)."""
    log = tmp_path / "launch.log"
    proc = start_launch(scenario, *args, domain=domain, log=log)
    client = None
    try:

        def alive():
            assert proc.poll() is None, f"the launcher exited {proc.returncode}:\n{log.read_text()[-3000:]}"

        client = ParameterClient(domain, NODE)
        client.wait(alive)
        yield client
        alive()
    finally:
        if client is not None:
            client.close()
        code = stop_process(proc)
    assert code == 130, log.read_text()[-3000:]


def test_integers_for_a_scalar_double_gain(tmp_path, domain_id):
    # The live-tuning ring (realtime, until stopped) with its guard: k_p = 2 is inside its guarantees.
    # a realtime graph the test talks to for a while: not held by the sim when the loaded machine runs it late
    with running_graph(
        SCENARIOS / "ch3_live_tuning.yaml", "--set", "faults.hold_after_s=600", tmp_path=tmp_path, domain=domain_id
    ) as client:
        done = client.set("k_p", integer(2))
        assert done.successful, done.reason
        got = client.get("k_p")
        assert got.type == ParameterType.PARAMETER_DOUBLE and got.double_value == 2.0
        refused = client.set("k_p", integer(2_000_000))  # range [0, 1e6]
        assert not refused.successful and "out of range" in refused.reason, refused.reason
        refused = client.set("k_p", string("2"))
        assert not refused.successful, refused.reason
        assert "Wrong parameter type" in refused.reason and "Type.STRING" in refused.reason, refused.reason
        got = client.get("k_p")
        assert got.type == ParameterType.PARAMETER_DOUBLE and got.double_value == 2.0


def test_integers_for_a_per_dof_gain(tmp_path, domain_id):
    # Two 3-DOF arms in lockstep, long enough to be running throughout: k_r is a DOUBLE_ARRAY gain.
    with running_graph(
        SCENARIOS / "ch5_crs_sync.yaml", "--set", "duration=600", tmp_path=tmp_path, domain=domain_id
    ) as client:
        done = client.set("k_r", integers(90, 90, 100))
        assert done.successful, done.reason
        got = client.get("k_r")
        assert got.type == ParameterType.PARAMETER_DOUBLE_ARRAY and list(got.double_array_value) == [90.0, 90.0, 100.0]
        done = client.set("k_r", integer(100))  # one value for every DOF
        assert done.successful, done.reason
        got = client.get("k_r")
        assert got.type == ParameterType.PARAMETER_DOUBLE and got.double_value == 100.0
        refused = client.set("k_r", integers(90, 100))
        assert not refused.successful and "3 values (one per DOF) or one" in refused.reason, refused.reason
        refused = client.set("k_r", integers(90, 2_000_000, 100))
        assert not refused.successful and "outside the allowed range" in refused.reason, refused.reason
        refused = client.set("k_r", string("100"))
        assert not refused.successful and refused.reason.startswith("k_r: expected "), refused.reason
        got = client.get("k_r")
        assert got.type == ParameterType.PARAMETER_DOUBLE and got.double_value == 100.0
