"""Conversions between ROS messages and the core's plain data.

Float64 arrays cross DDS bit-exactly, so a lockstep graph computes the same numbers as the
in-process reference. Every inbound message is checked: wrong lengths or NaN/inf are refused with
a reason (the caller drops and counts it), never used.

They run several times per agent and step, so they are kept cheap. An outbound converter fills
the message `out` that the node keeps for its publisher: publish serializes at once, so one object
per publisher does. The inbound checks run on the message's own array.array before one copy to
numpy.
"""

from __future__ import annotations

import math
from array import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from sync_control.core.signals import AgentState, Desired, SyncSignal
from sync_control.core.topology import Topology
from sync_msgs.msg import DesiredState, FormationShape, SyncError

FORMATION_FRAME = "odom"  # the robots' odometry frame: shape, paths and poses share it


def topology_from_ring(msg) -> Topology:
    """The ring's `Topology` from a RingStatus; one recorded before its `topology` field by `closed`.

    Parameters
    ----------
    msg : sync_msgs/RingStatus
        The message, or an older bag's stored form of it.

    Returns
    -------
    Topology
        Its kind and n (the abandoned agents are the message's, not the topology's).
    """
    kind = getattr(msg, "topology", "") or ("ring" if msg.closed else "chain")
    return Topology(int(msg.n), kind)


def ring_records(msg) -> list[tuple[int, int, int | None, str]]:
    """Every abandonment a RingStatus lists: (agent, from step, readmitted at or None, reason).

    Parameters
    ----------
    msg : sync_msgs/RingStatus
        The message, or an older bag's stored form of it (no readmissions).

    Returns
    -------
    list of tuple
        In the planner's order.
    """
    until = list(getattr(msg, "readmitted_at_step", ())) or [0] * len(msg.abandoned)
    return [
        (int(a), int(k), int(r) or None, why)
        for a, k, r, why in zip(msg.abandoned, msg.abandoned_from_step, until, msg.reasons)
    ]


def ring_abandoned(msg) -> frozenset[int]:
    """The agents a RingStatus says are abandoned now (not readmitted since)."""
    return frozenset(a for a, _, back, _ in ring_records(msg) if back is None)


def time_msg(t_ns: int) -> Time:
    return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def set_stamp(header, t_ns: int) -> None:
    """header.stamp = t_ns, in place (no new Time)."""
    header.stamp.sec, header.stamp.nanosec = divmod(t_ns, 1_000_000_000)


def _array(values, n: int, field: str) -> np.ndarray:
    if len(values) != n:
        raise ValueError(f"{field}: {len(values)} values, expected {n}")
    if not all(map(math.isfinite, values)):
        raise ValueError(f"{field}: not finite")
    return np.array(values, dtype=float)


def _doubles(a: np.ndarray) -> array:
    """Numbers (a numpy array, as float64) as the array.array a message's float64[] field holds (bit-exact)."""
    return array("d", np.asarray(a, dtype=float).tobytes())


def state_from_msg(msg: JointState, n_dof: int) -> AgentState:
    return AgentState(q=_array(msg.position, n_dof, "position"), v=_array(msg.velocity, n_dof, "velocity"))


DESIRED_FIELDS = ("x", "x_dot", "x_ddot", "c", "c_dot", "c_ddot")  # Desired's, in order
MAX_DESIRED_STEPS = 1000  # samples in one DesiredState: more is refused as malformed


def desired_from_msg(msg: DesiredState, n_dof: int) -> list[Desired]:
    """The samples of a DesiredState, one per period from its stamp (`steps` of them)."""
    steps = msg.steps or 1
    if steps > MAX_DESIRED_STEPS:
        raise ValueError(f"steps: {steps}, at most {MAX_DESIRED_STEPS}")
    rows = [_array(getattr(msg, name), steps * n_dof, name).reshape(steps, n_dof) for name in DESIRED_FIELDS]
    return [Desired(*(a[j] for a in rows)) for j in range(steps)]


def desired_to_msg(
    agent: int, t_ns: int, samples: list[Desired], abandoned=(), out: DesiredState | None = None
) -> DesiredState:
    """`samples` of consecutive periods from t_ns (one or a block) as one DesiredState."""
    msg = DesiredState() if out is None else out
    msg.agent, msg.steps, msg.abandoned = agent, len(samples), sorted(abandoned)
    for name in DESIRED_FIELDS:
        setattr(msg, name, _doubles(np.concatenate([getattr(d, name) for d in samples])))
    set_stamp(msg.header, t_ns)
    return msg


def signal_from_msg(msg: SyncError, n_dof: int) -> SyncSignal:
    # z is empty for laws that publish none (PD), else one value per DOF, or per DOF and quantity
    # (the master-slave law's q, q', a_r: 3 per DOF).
    width = len(msg.z) if len(msg.z) in (n_dof, 2 * n_dof, 3 * n_dof) else n_dof
    z = _array(msg.z, 0, "z") if len(msg.z) == 0 else _array(msg.z, width, "z")
    return SyncSignal(
        e=_array(msg.e, n_dof, "e"), w=_array(msg.w, n_dof, "w"), w_dot=_array(msg.w_dot, n_dof, "w_dot"), z=z
    )


def signal_to_msg(
    agent: int, step: int, t_ns: int, s: SyncSignal, eps: np.ndarray, status: int, out: SyncError | None = None
) -> SyncError:
    msg = SyncError() if out is None else out
    msg.agent, msg.step, msg.status = agent, step, status
    msg.e, msg.w, msg.w_dot, msg.eps, msg.z = (
        _doubles(s.e),
        _doubles(s.w),
        _doubles(s.w_dot),
        _doubles(eps),
        _doubles(s.z),
    )
    set_stamp(msg.header, t_ns)
    return msg


def state_to_msg(
    t_ns: int, names: list[str], q: np.ndarray, v: np.ndarray, effort: np.ndarray, out: JointState | None = None
) -> JointState:
    msg = JointState() if out is None else out
    msg.name, msg.position, msg.velocity, msg.effort = names, _doubles(q), _doubles(v), _doubles(effort)
    set_stamp(msg.header, t_ns)
    return msg


def effort_to_msg(t_ns: int, names: list[str], tau: np.ndarray, out: JointState | None = None) -> JointState:
    msg = JointState() if out is None else out
    msg.name, msg.effort = names, _doubles(tau)
    set_stamp(msg.header, t_ns)
    return msg


def effort_from_msg(msg: JointState, n_dof: int) -> np.ndarray:
    return _array(msg.effort, n_dof, "effort")


def odom_to_msg(t_ns: int, frame_id: str, child_frame_id: str, q, v) -> Odometry:
    """A mobile robot's q = [x, y, theta], v = [x', y', theta'] as nav_msgs/Odometry.

    The pose is in `frame_id`, the twist in the robot's own frame as REP 105 has it: forward,
    lateral, yaw rate.
    """
    msg = Odometry()
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id, msg.child_frame_id = frame_id, child_frame_id
    x, y, theta = (float(a) for a in q[:3])
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(0.5 * theta), math.cos(0.5 * theta)
    c, s = math.cos(theta), math.sin(theta)
    msg.twist.twist.linear.x = float(v[0]) * c + float(v[1]) * s
    msg.twist.twist.linear.y = -float(v[0]) * s + float(v[1]) * c
    msg.twist.twist.angular.z = float(v[2])
    return msg


def shape_to_msg(t_ns: int, sample) -> FormationShape:
    """A formation plan's `ShapeSample` at t as sync_msgs/FormationShape."""
    msg = FormationShape(
        kind=sample.kind,
        parameter_names=list(sample.parameters),
        parameter_values=[float(v) for v in sample.parameters.values()],
        center_x=float(sample.center[0]),
        center_y=float(sample.center[1]),
        angles=[float(a) for a in sample.angles_rad],
    )
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id = FORMATION_FRAME
    return msg


def shape_markers(t_ns: int, outline: np.ndarray, targets, abandoned) -> MarkerArray:
    """The shape's outline and every robot's desired position on it as a MarkerArray, for RViz and Foxglove.

    The outline is a line strip, the positions are spheres, an abandoned robot's grey.
    """
    line = Marker(ns="formation", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.scale.x = 0.02 * max(1.0, float(np.ptp(outline[:, 0])) / 10.0)
    line.color = ColorRGBA(r=0.2, g=0.4, b=1.0, a=1.0)
    line.points = [Point(x=float(x), y=float(y)) for x, y in outline]
    dots = Marker(ns="formation", id=1, type=Marker.SPHERE_LIST, action=Marker.ADD)
    dots.scale.x = dots.scale.y = dots.scale.z = 4.0 * line.scale.x
    dots.pose.orientation.w = line.pose.orientation.w = 1.0
    dots.points = [Point(x=float(x[0]), y=float(x[1])) for x in targets]
    dots.colors = [
        ColorRGBA(r=0.5, g=0.5, b=0.5, a=1.0) if i in abandoned else ColorRGBA(r=1.0, g=0.3, b=0.1, a=1.0)
        for i in range(1, len(targets) + 1)
    ]
    for m in (line, dots):
        m.header.stamp = time_msg(t_ns)
        m.header.frame_id = FORMATION_FRAME
    return MarkerArray(markers=[line, dots])
