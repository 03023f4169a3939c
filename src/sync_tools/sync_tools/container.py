"""The node container: several graph nodes in one process (the grouped and composed layouts).

    python -m sync_tools.container --params-file FILE NODE [NODE ...]

Each NODE is a node's full name: /sim, /planner or /agent_<i>/controller. Each is built as its own
rclpy node with its own name, parameters from its section of FILE, topics, services and status, as
in its own process, and all spin in one executor (`sync_control.ros.runtime.run_nodes`).
`ros2 node list` and `ros2 param` see the same graph in every layout, and an agent still
subscribes only to its ring neighbours.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from sync_control.nodes.agent import ControllerNode
from sync_control.nodes.planner import PlannerNode
from sync_control.ros.runtime import GraphNode, run_nodes
from sync_sim.nodes.sim import SimNode

NODE_CLASSES: dict[str, type[GraphNode]] = {"sim": SimNode, "planner": PlannerNode, "controller": ControllerNode}


def node_maker(full_name: str, params_file: str) -> Callable[[], GraphNode]:
    """The constructor of node `full_name` (namespace and base name) with its parameters from `params_file`."""
    namespace, _, name = full_name.rpartition("/")
    if name not in NODE_CLASSES or not full_name.startswith("/"):
        raise ValueError(f"node {full_name!r}: not a graph node (expected /sim, /planner or /agent_<i>/controller)")
    cls = NODE_CLASSES[name]
    return lambda: cls(namespace=namespace or "/", cli_args=["--ros-args", "--params-file", params_file])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="container", description=__doc__.split("\n\n")[0])
    parser.add_argument("--params-file", required=True, help="the run's ROS 2 parameter file (the launcher's)")
    parser.add_argument("nodes", nargs="+", metavar="NODE", help="full node names, e.g. /agent_1/controller")
    args = parser.parse_args(argv)
    try:
        makers = [node_maker(name, args.params_file) for name in args.nodes]
    except ValueError as err:
        parser.error(str(err))
    return run_nodes(makers, [sys.argv[0]])


if __name__ == "__main__":
    sys.exit(main())
