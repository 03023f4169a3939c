"""Topic, node and service names of the graph: one place, so nodes and tools agree."""


def agent_namespace(i: int) -> str:
    return f"/agent_{i}"


def controller_node(i: int) -> str:
    return f"{agent_namespace(i)}/controller"


def state_topic(i: int) -> str:
    return f"{agent_namespace(i)}/state"


def true_state_topic(i: int) -> str:
    """The plant's true state, sensor_msgs/JointState, of an agent measured through a sensor.

    The sim publishes it beside the measured /agent_<i>/state, for bags and reports. An agent
    without a sensor has none: its state is the true one.
    """
    return f"{agent_namespace(i)}/true_state"


def command_topic(i: int) -> str:
    return f"{agent_namespace(i)}/command"


def desired_topic(i: int) -> str:
    return f"{agent_namespace(i)}/desired"


def sync_error_topic(i: int) -> str:
    return f"{agent_namespace(i)}/sync_error"


def odom_topic(i: int) -> str:
    """A mobile robot's pose and twist (nav_msgs/Odometry), published by the sim."""
    return f"{agent_namespace(i)}/odom"


def robot_description_topic(i: int) -> str:
    """An arm agent's URDF (std_msgs/String, latched), published by the sim."""
    return f"{agent_namespace(i)}/robot_description"


def status_topic(node_name: str) -> str:
    """Each node's latched life-cycle status, e.g. /agent_1/controller/status, /sim/status."""
    return f"{node_name}/status"


SIM_NODE = "/sim"
PLANNER_NODE = "/planner"
RECORDER_NODE = "/recorder"
RING_TOPIC = "/ring"
SCENARIO_TOPIC = "/scenario"  # std_msgs/String, latched: the scenario as run (YAML), so a bag carries it
FORMATION_TOPIC = "/formation"  # sync_msgs/FormationShape, latched
FORMATION_MARKERS_TOPIC = "/formation/markers"  # visualization_msgs/MarkerArray of the shape
ABANDON_SERVICE = "abandon"  # the planner's (/planner/abandon): sync_msgs/srv/Abandon

CLOCK_TOPIC = "/clock"
DIAGNOSTICS_TOPIC = "/diagnostics"  # diagnostic_msgs/DiagnosticArray: the sim's realtime deadline accounting
