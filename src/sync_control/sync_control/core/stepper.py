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

Which step a realtime agent runs: the newest state that has its desired motion. A state whose
desired motion is still missing when the next state arrives is not waited for: the newer state
runs with the newest desired motion at hand (held, the step marked degraded), and so does every
state after a held step until one arrives with its own, so that a planner running late never
stops an agent. A desired motion is held for at most `desired_hold_steps`, the sim's
`faults.hold_after_s`: past that the planner is silent, the agent waits, and the sim's hold ends
the run.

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
    desired_hold_steps: int = 10  # realtime: how long a late desired motion is held (faults.hold_after_s)

    def __post_init__(self) -> None:
        STALE_AFTER_STEPS.check(self.stale_after_steps, "faults.stale_after_steps")


@dataclass(frozen=True, slots=True)
class StepResult:
    """What phase 2 of step k produced.

    Parameters
    ----------
    k : int
        The step.
    tau : numpy.ndarray
        The command; zero for an abandoned agent.
    e, eps : numpy.ndarray
        The agent's own error e = x^d - x and its eps_i of the step.
    stale : tuple of int
        The neighbours whose data was stale.
    ages : tuple of (int, int)
        (neighbour, age): the steps between k and the step of each neighbour signal used, 0 in
        lockstep.
    desired_age : int
        Realtime: the steps between k and the step of the desired motion used, 0 unless it was
        held (module docstring).
    """

    k: int
    tau: np.ndarray
    e: np.ndarray
    eps: np.ndarray
    stale: tuple[int, ...] = ()
    ages: tuple[tuple[int, int], ...] = ()
    desired_age: int = 0


class AgentStepper:
    """Agent i's step: signal, neighbour data by the rule of the module docstring, effort, update.

    Parameters
    ----------
    law : SynchronizationLaw
        Agent i's law; its `index` is i.
    topology : Topology
        Who couples with whom; its virtual agents count as abandoned from the start.
    policy : NeighbourPolicy
        How a step gets its neighbours' data.
    """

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
        self._latest: tuple[int, Desired, frozenset[int]] | None = None  # realtime: the newest desired motion
        self._desired_age = 0
        self._signals: dict[tuple[int, int], SyncSignal] = {}  # lockstep: (agent, step)
        self._newest: dict[int, tuple[int, SyncSignal]] = {}  # realtime: agent -> (step, signal)
        self._own: SyncSignal | None = None
        self._virtual = SyncSignal.virtual(law.n_dof)

    def offer_state(self, k: int, state: AgentState) -> None:
        """Offer the measured state of step k; a state of a step already done is ignored.

        In realtime a state is pending until its step runs (module docstring); of the pending
        states the newest two are kept.

        Parameters
        ----------
        k : int
            The step.
        state : AgentState
            The measured q, v.
        """
        if k < self.k or self._own is not None and k == self.k:
            return
        self._states[k] = state
        if not self.policy.lockstep and len(self._states) > 2:
            del self._states[min(self._states)]

    def offer_desired(self, k: int, desired: Desired, abandoned: frozenset[int] = frozenset()) -> None:
        """Offer the desired motion of step k; one of a step already done is ignored.

        Parameters
        ----------
        k : int
            The step.
        desired : Desired
            The desired motion x^d, x^d', x^d'' and the coupling c, c', c''.
        abandoned : frozenset of int
            The agents abandoned as of step k.
        """
        if k >= self.k:
            self._desired[k] = desired
            self._abandoned_at[k] = frozenset(abandoned)
        if not self.policy.lockstep and (self._latest is None or k > self._latest[0]):
            self._latest = (k, desired, frozenset(abandoned))

    def offer_signal(self, j: int, step: int, signal: SyncSignal) -> None:
        """Offer a neighbour's signal; one from an agent that is no neighbour or is abandoned is ignored.

        Parameters
        ----------
        j : int
            The agent that sent it.
        step : int
            The step it belongs to.
        signal : SyncSignal
            The signal.
        """
        if j not in self.neighbours or j in self.abandoned:
            return
        if not self.policy.lockstep:
            if step >= self._newest.get(j, (-1, None))[0]:
                self._newest[j] = (step, signal)
        elif step >= self.k:
            self._signals[(j, step)] = signal

    def publish(self) -> SyncSignal | None:
        """Phase 1 of step k: this agent's signal, once its state and desired motion of k are in.

        Returns
        -------
        SyncSignal or None
            The signal to publish; None if an input is missing or the step's signal is out already.

        Raises
        ------
        SingularConfiguration
            If the law's task map has no inverse at the state.
        """
        if self._own is not None:
            return None
        if not self.policy.lockstep and not self._realtime_step():
            return None
        state, desired = self._states.get(self.k), self._desired.get(self.k)
        if state is None or desired is None:
            return None
        self.abandoned = self._abandoned_at[self.k] | self.topology.virtual
        # The law's view of the state, kept for phase 2 of the step.
        self._states[self.k] = state = self.law.observe(state)
        self._own = self.law.signal(self.state, state, desired)
        return self._own

    def _realtime_step(self) -> bool:
        """Realtime: move to the step to run by the module docstring's rule; False to wait.

        The inputs of the steps before it are dropped.
        """
        if not self._states:
            return False
        ready = [k for k in self._states if k in self._desired]
        newest, behind = max(self._states), len(self._states) == 2 or self._desired_age > 0
        if ready:
            k, self._desired_age = max(ready), 0
        elif behind and self._latest is not None and 0 < newest - self._latest[0] <= self.policy.desired_hold_steps:
            k, (held, desired, abandoned) = newest, self._latest
            self._desired[k], self._abandoned_at[k], self._desired_age = desired, abandoned, k - held
        else:
            return False
        self._states = {s: x for s, x in self._states.items() if s >= k}
        self._desired = {s: d for s, d in self._desired.items() if s >= k}
        self._abandoned_at = {s: a for s, a in self._abandoned_at.items() if s >= k}
        self.k = k
        return True

    def neighbour(self, j: int | None) -> tuple[bool, SyncSignal | None, bool, int]:
        """The data of neighbour j for the current step, by the neighbour rule.

        Parameters
        ----------
        j : int or None
            The neighbour; None where there is none.

        Returns
        -------
        tuple
            (available, signal, stale, age): whether the step may go on (False while lockstep
            waits), the signal to use (None for no neighbour, `SyncSignal.virtual` for an
            abandoned one), whether it is stale, and its age in steps.
        """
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
        """Phase 2 of step k, once the neighbours' data are available: tau_i, and the move to k+1.

        The law's state moves to step k+1 and the step's inputs are dropped.

        Returns
        -------
        StepResult or None
            The step's command and errors; None before phase 1 and while lockstep waits.

        Raises
        ------
        SingularConfiguration
            If the law's task map has no inverse at the state.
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
        return StepResult(k, tau, own.e, self.eps, stale, ages, self._desired_age)
