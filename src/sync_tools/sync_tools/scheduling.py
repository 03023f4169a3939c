"""Realtime scheduling of a run's processes: the scenario's `scheduling` section.

With policy fifo or rr the launcher runs the process that hosts the sim under SCHED_FIFO or
SCHED_RR at `priority`, and every process that hosts controllers one below it, so that the sim's
tick, the time source, is never preempted by a controller's step, and neither by the ordinary
processes of the host (SCHED_OTHER). The planner and the recorder stay at normal priority: the
planner publishes ahead of the sim, and the recorder must not take the CPU from the loop. Threads
a process creates after it was scheduled (its DDS threads among them) inherit the policy. With
`lock_memory` each of those processes locks its memory (mlockall) before it creates its nodes, so
that no step waits for a page. `cpus` pins them to those CPUs.

`refusal` says in one line why this host cannot (a priority outside the OS's range, a process not
allowed to: not root, no CAP_SYS_NICE, RLIMIT_RTPRIO or RLIMIT_MEMLOCK too low, CPUs it may not
use), tried on a short-lived child process, so that nothing starts.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass

from sync_control.ros.memory import MCL_CURRENT

POLICIES = {"fifo": os.SCHED_FIFO, "rr": os.SCHED_RR}


@dataclass(frozen=True)
class Scheduling:
    """The scenario's `scheduling`: policy other (the OS's normal scheduling), fifo or rr.

    Parameters
    ----------
    policy : str
        other, fifo or rr.
    priority : int
        The sim's process's realtime priority; the controllers' processes run at priority - 1.
    lock_memory : bool
        Whether the scheduled processes lock their memory.
    cpus : tuple of int or None
        The CPUs the scheduled processes are pinned to; None for any.
    """

    policy: str = "other"
    priority: int = 50
    lock_memory: bool = True
    cpus: tuple[int, ...] | None = None

    @property
    def realtime(self) -> bool:
        return self.policy in POLICIES

    def priority_of(self, hosts_sim: bool) -> int:
        """The priority of a process that hosts the sim (`priority`) or controllers (one below)."""
        return self.priority if hosts_sim else self.priority - 1


def refusal(s: Scheduling) -> str | None:
    """Why this host cannot schedule the run so (one line), or None; tried on a child process."""
    if not s.realtime:
        return None
    policy = POLICIES[s.policy]
    low, high = os.sched_get_priority_min(policy), os.sched_get_priority_max(policy)
    if not low + 1 <= s.priority <= high:
        return (
            f"scheduling.priority {s.priority}: SCHED_{s.policy.upper()} takes {low}..{high} here, and the "
            f"controllers run one below the sim: give {low + 1}..{high}"
        )
    allowed = os.sched_getaffinity(0)
    if s.cpus is not None and not set(s.cpus) <= allowed:
        return f"scheduling.cpus {list(s.cpus)}: this process may use CPUs {sorted(allowed)} only"
    probe = f"import ctypes, os, sys\nos.sched_setscheduler(0, {policy}, os.sched_param({s.priority}))\n" + (
        f"sys.exit(ctypes.CDLL(None, use_errno=True).mlockall({MCL_CURRENT}) and 3)\n" if s.lock_memory else ""
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    if done.returncode == 3:
        return (
            "scheduling.lock_memory: this user may not lock memory (mlockall; RLIMIT_MEMLOCK): give false or raise it"
        )
    if done.returncode:
        return (
            f"scheduling.policy {s.policy}: this user may not run processes under SCHED_{s.policy.upper()} "
            f"at priority {s.priority} (needs root, CAP_SYS_NICE or RLIMIT_RTPRIO >= {s.priority})"
        )
    return None


def schedule(pid: int, s: Scheduling, hosts_sim: bool) -> None:
    """Put the process `pid` under the policy at its priority, on its CPUs (`refusal` passed)."""
    os.sched_setscheduler(pid, POLICIES[s.policy], os.sched_param(s.priority_of(hosts_sim)))
    if s.cpus is not None:
        os.sched_setaffinity(pid, s.cpus)
