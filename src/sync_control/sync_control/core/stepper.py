"""One agent's control step, the same for the agent node and the in-process reference.

The step protocol (src/ARCHITECTURE.md): for step k the agent needs its own state and desired motion
of k; it then publishes its `SyncSignal` of k (phase 1), gets its neighbours' signals of k under
the neighbour rule below, computes tau_i (phase 2) and moves its law's state to k+1.

The neighbour rule:
- a neighbour marked virtual in the topology, or abandoned by the supervisor, stands in with
  w = 0 (book Ch.8 Remark 8.3), never waited for;
- lockstep: the neighbour's signal of exactly step k, waited for;
- realtime: its newest signal, whatever its step; older than `stale_after_steps` (or none yet)
  it is stale: the last one is held, or (policy virtual) w = 0 is used, and the step is degraded.

The abandoned set travels with each step's desired motion (the planner decides it at a step), so
every agent applies an abandonment from the same step. An abandoned agent still publishes its
signal (marked abandoned, which its neighbours ignore) and commands no effort: its drives are off.

`AgentStepper` is transport-free: the caller offers what arrives (`offer_state`,
`offer_desired`, `offer_signal`) and asks for the two phases (`publish`, `complete`), each of
which does its work only once its inputs are there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fields import Field
from .laws import LawState, SynchronizationLaw
from .signals import AgentState, Desired, SyncSignal
from .topology import Topology

STALE_AFTER_STEPS = Field(
    "realtime: a neighbour's signal older than this is stale", "integer", "steps", 1, 1e6, default=10
)
"""The field `faults.stale_after_steps`, which a policy is checked against."""


@dataclass(frozen=True)
class NeighbourPolicy:
    """How a step gets its neighbours' data (the scenario's `mode` and `faults`)."""

    lockstep: bool = True
    stale_after_steps: int = 10
    virtual_when_stale: bool = False  # faults.policy: virtual (w = 0) instead of hold

    def __post_init__(self) -> None:
        STALE_AFTER_STEPS.check(self.stale_after_steps, "faults.stale_after_steps")


@dataclass(frozen=True, slots=True)
class StepResult:
    """What phase 2 of step k produced: the command, the agent's own error e and eps_i of the step,
    and stale neighbours.
    """

    k: int
    tau: np.ndarray
    e: np.ndarray
    eps: np.ndarray
    stale: tuple[int, ...] = ()
    # Steps between k and the step of each neighbour signal used (0 in lockstep), by neighbour.
    ages: tuple[tuple[int, int], ...] = ()


class AgentStepper:
    """Agent i's step: signal -> neighbour data (the rule above) -> effort -> state update."""

    def __init__(self, law: SynchronizationLaw, topology: Topology, policy: NeighbourPolicy = NeighbourPolicy()):
        self.law = law
        self.index = law.index
        self.topology = topology
        self.policy = policy
        self.predecessor = topology.predecessor(self.index)
        self.successor = topology.successor(self.index)
        self.neighbours = topology.neighbours(self.index)
        self.state: LawState = law.initial_state()
        self.k = 0
        self.abandoned: frozenset[int] = frozenset(topology.virtual)
        self.eps = np.zeros(law.n_dof)  # eps_i of the last completed step
        self.degraded = False
        self._states: dict[int, AgentState] = {}
        self._desired: dict[int, Desired] = {}
        self._abandoned_at: dict[int, frozenset[int]] = {}
        self._signals: dict[tuple[int, int], SyncSignal] = {}  # lockstep: (agent, step)
        self._newest: dict[int, tuple[int, SyncSignal]] = {}  # realtime: agent -> (step, signal)
        self._own: SyncSignal | None = None
        self._virtual = SyncSignal.virtual(law.n_dof)

    def offer_state(self, k: int, state: AgentState) -> None:
        """The measured state of step k. Realtime: the newest state starts its step at once."""
        if self.policy.lockstep:
            if k >= self.k:
                self._states[k] = state
        elif k >= self.k:
            self._states = {k: state}
            self._desired = {s: d for s, d in self._desired.items() if s >= k}
            self._abandoned_at = {s: a for s, a in self._abandoned_at.items() if s >= k}
            self.k = k
            self._own = None

    def offer_desired(self, k: int, desired: Desired, abandoned: frozenset[int] = frozenset()) -> None:
        """The desired motion of step k and the agents abandoned as of k."""
        if k >= self.k:
            self._desired[k] = desired
            self._abandoned_at[k] = frozenset(abandoned)

    def offer_signal(self, j: int, step: int, signal: SyncSignal) -> None:
        """Neighbour j's signal of `step`; ignored from agents that are not neighbours or abandoned."""
        if j not in self.neighbours or j in self.abandoned:
            return
        if not self.policy.lockstep:
            if step >= self._newest.get(j, (-1, None))[0]:
                self._newest[j] = (step, signal)
        elif step >= self.k:
            self._signals[(j, step)] = signal

    def publish(self) -> SyncSignal | None:
        """Phase 1 of step k: this agent's signal, once its state and desired motion of k are in."""
        if self._own is not None:
            return None
        state, desired = self._states.get(self.k), self._desired.get(self.k)
        if state is None or desired is None:
            return None
        self.abandoned = self._abandoned_at[self.k] | self.topology.virtual
        # The law's view of the state, kept for phase 2 of the step.
        self._states[self.k] = state = self.law.observe(state)
        self._own = self.law.signal(self.state, state, desired)
        return self._own

    def neighbour(self, j: int | None) -> tuple[bool, SyncSignal | None, bool, int]:
        """(available, signal, stale, age in steps) of neighbour j for the current step."""
        if j is None:
            return True, None, False, 0
        if j in self.abandoned:
            return True, self._virtual, False, 0
        if self.policy.lockstep:
            signal = self._signals.get((j, self.k))
            return signal is not None, signal, False, 0
        step, signal = self._newest.get(j, (None, None))
        if signal is None:
            return True, self._virtual, True, self.k + 1
        age = self.k - step
        if age > self.policy.stale_after_steps:
            return True, self._virtual if self.policy.virtual_when_stale else signal, True, age
        return True, signal, False, age

    def complete(self) -> StepResult | None:
        """Phase 2 of step k, once the neighbours' data are available: tau_i, then the state
        moves to k+1 and the step's inputs are dropped. None while waiting (lockstep).
        """
        if self._own is None:
            return None
        ok_p, pred, stale_p, age_p = self.neighbour(self.predecessor)
        ok_s, succ, stale_s, age_s = self.neighbour(self.successor)
        if not (ok_p and ok_s):
            return None
        k, own = self.k, self._own
        effort = self.law.effort(self.state, self._states[k], self._desired[k], own, pred, succ)
        self.state = self.law.update(self.state, effort)
        tau = np.zeros_like(effort.tau) if self.index in self.abandoned else effort.tau
        self.eps = Topology.eps(own.w, succ.w if succ is not None else None)
        stale = tuple(j for j, s in ((self.predecessor, stale_p), (self.successor, stale_s)) if s)
        self.degraded = bool(stale)
        ages = tuple((j, a) for j, a in ((self.predecessor, age_p), (self.successor, age_s)) if j is not None)
        del self._states[k], self._desired[k], self._abandoned_at[k]
        for j in self.neighbours:
            self._signals.pop((j, k), None)
        self._own = None
        self.k = k + 1
        return StepResult(k, tau, own.e, self.eps, stale, ages)
