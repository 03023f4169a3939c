"""Conversions between ROS messages and the core's plain data.

Float64 arrays cross DDS bit-exactly, so a lockstep graph computes the same numbers as the
in-process reference. Every inbound message is checked: wrong lengths or NaN/inf are refused with
a reason (the caller drops and counts it), never used.
"""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from sync_msgs.msg import DesiredState, SyncError

from sync_control.core.signals import AgentState, Desired, SyncSignal


def time_msg(t_ns: int) -> Time:
    return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _array(values, n: int, field: str) -> np.ndarray:
    if len(values) != n:
        raise ValueError(f"{field}: {len(values)} values, expected {n}")
    a = np.array(values, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{field}: not finite")
    return a


def state_from_msg(msg: JointState, n_dof: int) -> AgentState:
    return AgentState(q=_array(msg.position, n_dof, "position"), v=_array(msg.velocity, n_dof, "velocity"))


def desired_from_msg(msg: DesiredState, n_dof: int) -> Desired:
    return Desired(x=_array(msg.x, n_dof, "x"), x_dot=_array(msg.x_dot, n_dof, "x_dot"),
                   x_ddot=_array(msg.x_ddot, n_dof, "x_ddot"), c=_array(msg.c, n_dof, "c"),
                   c_dot=_array(msg.c_dot, n_dof, "c_dot"), c_ddot=_array(msg.c_ddot, n_dof, "c_ddot"))


def desired_to_msg(agent: int, t_ns: int, d: Desired) -> DesiredState:
    msg = DesiredState(agent=agent, x=d.x.tolist(), x_dot=d.x_dot.tolist(), x_ddot=d.x_ddot.tolist(),
                       c=d.c.tolist(), c_dot=d.c_dot.tolist(), c_ddot=d.c_ddot.tolist())
    msg.header.stamp = time_msg(t_ns)
    return msg


def signal_from_msg(msg: SyncError, n_dof: int) -> SyncSignal:
    # z is empty for laws that publish none (PD), else one value per DOF.
    z = _array(msg.z, 0, "z") if len(msg.z) == 0 else _array(msg.z, n_dof, "z")
    return SyncSignal(e=_array(msg.e, n_dof, "e"), w=_array(msg.w, n_dof, "w"),
                      w_dot=_array(msg.w_dot, n_dof, "w_dot"), z=z)


def signal_to_msg(agent: int, step: int, t_ns: int, s: SyncSignal, eps: np.ndarray, status: int) -> SyncError:
    msg = SyncError(agent=agent, step=step, e=s.e.tolist(), w=s.w.tolist(), w_dot=s.w_dot.tolist(),
                    eps=eps.tolist(), z=s.z.tolist(), status=status)
    msg.header.stamp = time_msg(t_ns)
    return msg


def state_to_msg(t_ns: int, names: list[str], q, v, effort) -> JointState:
    msg = JointState(name=names, position=list(q), velocity=list(v), effort=list(effort))
    msg.header.stamp = time_msg(t_ns)
    return msg


def effort_to_msg(t_ns: int, names: list[str], tau: np.ndarray) -> JointState:
    msg = JointState(name=names, effort=tau.tolist())
    msg.header.stamp = time_msg(t_ns)
    return msg


def effort_from_msg(msg: JointState, n_dof: int) -> np.ndarray:
    return _array(msg.effort, n_dof, "effort")
