"""The planner's supervision of the ring (book Ch.8, Fig 8.2 level 1 and Remark 8.3).

The planner watches every agent's published error and abandons an agent that cannot drive its
error down or cannot communicate; from then on its neighbours treat it as a virtual robot (w = 0)
and the ring topology is kept. The policy (scenario section `supervision`, every threshold with
a range):

- **error**: the robot's own share of its error above `error_bound` on every step for longer
  than `error_time_s`. For a law built on the cross-coupled error (4.8, 8.8),

      E_i = c_i e_i + beta Int_0^t (eps_i - eps_{i-1}),

  that share is |c_i^-1 E_i| (state units, the norm over the coupled DOF): the planner integrates
  eps_i - eps_{i-1} from the w every robot publishes, as the laws do, with w = 0 for an abandoned
  robot. A healthy robot that the coupling drags after a failing neighbour carries a large e, even
  larger than the failing one's where its c is smaller, but its controller keeps E_i small: the
  part of e that the coupling asks for is subtracted. A robot whose drives fail cannot keep its
  E_i small. For a law without E (Ch.3), it is |e_i|;
- **silence** (realtime): no message from the agent while the sim advanced more than `silence_s`
  (sim time: a host that stalls as a whole stalls the sim too);
- **request**: `/planner/abandon` with a reason.

**Readmission** (`readmit_after_s`): an agent the silence rule abandoned that then publishes again,
every message within `silence_s` of the sim's progress of the one before, for `readmit_after_s` of
sim time, is taken back into the ring, from the first step not yet published: the silence was a
stall of its process, not a fault of its robot. Agents abandoned by the error rule or on request
stay abandoned: their robot, or an operator, is the reason.

The last `min_live` agents are never abandoned. Decisions are made at a step: lockstep judges step
k once every live agent's error of k is in. An abandonment decided there takes effect at the
first step whose desired motion is not yet published, k + lookahead_steps, in the graph and in
the in-process reference alike: the abandoned set travels with each step's DesiredState.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .topology import Topology


@dataclass(frozen=True)
class SupervisionSpec:
    """The abandonment policy of the module docstring; None disables a rule.

    Parameters
    ----------
    error_bound : float or None
        The error rule's bound on |e| (state units).
    error_time_s : float
        How long |e| must stay above it (s).
    silence_s : float or None
        The silence rule's limit (s of sim time).
    min_live : int
        How many agents stay live: the last min_live are never abandoned.
    error_dof : int or None
        The error rule measures e's first error_dof entries, the coupled DOF; None for all.
    coupling_beta : tuple of float or None
        beta of the law's cross-coupled error E (module docstring), one value or one per coupled
        DOF; None for a law without E, whose error rule judges |e|.
    readmit_after_s : float or None
        Readmission (module docstring): how long an agent abandoned for silence must publish
        again (s of sim time); None: never.
    """

    error_bound: float | None = None
    error_time_s: float = 0.1
    silence_s: float | None = None
    min_live: int = 2
    error_dof: int | None = None
    coupling_beta: tuple[float, ...] | None = None
    readmit_after_s: float | None = None


@dataclass(frozen=True, slots=True)
class ErrorSample:
    """What the error rule reads of agent i at a step: its coupled DOF's e, w = c e and c."""

    e: np.ndarray
    w: np.ndarray
    c: np.ndarray


@dataclass(frozen=True)
class Abandonment:
    """An agent abandoned from step `from_step` on (up to `until_step`, if readmitted), and why.

    `rule` is the one that decided it: error, silence or request.
    """

    agent: int
    from_step: int
    reason: str
    rule: str = "request"
    until_step: int | None = None

    def covers(self, k: int) -> bool:
        """Whether the agent is abandoned at step k by this record.

        Parameters
        ----------
        k : int
            The step.

        Returns
        -------
        bool
            from_step <= k, and k < until_step if it was readmitted.
        """
        return self.from_step <= k and (self.until_step is None or k < self.until_step)


def error_sample(signal, c: np.ndarray, dof: int | None) -> ErrorSample:
    """An agent's ErrorSample from its published signal (e, w) and its c, the first `dof` entries.

    Parameters
    ----------
    signal : SyncSignal or sync_msgs/SyncError
        What the agent published of the step.
    c : array_like
        Its c of the step.
    dof : int or None
        The coupled DOF, `SupervisionSpec.error_dof`.

    Returns
    -------
    ErrorSample
        Copies, so that a message reused by its sender cannot change them.
    """
    return ErrorSample(
        np.array(signal.e[:dof], dtype=float), np.array(signal.w[:dof], dtype=float), np.array(c[:dof], dtype=float)
    )


class Supervisor:
    """The policy's state over a run: error streaks per agent and the abandonments so far.

    Parameters
    ----------
    spec : SupervisionSpec
        The policy.
    topology : Topology
        The ring or chain, for the coupled error's eps.
    dt : float
        The control period (s).
    """

    def __init__(self, spec: SupervisionSpec, topology: Topology, dt: float):
        self.spec, self.topology, self.n, self.dt = spec, topology, topology.n, dt
        self.abandoned: dict[int, Abandonment] = {}  # agent -> the record that abandons it now
        self.records: list[Abandonment] = []  # every abandonment of the run, readmitted ones closed
        self._over_since: dict[int, int] = {}  # agent -> first step of its current streak above the bound
        self._heard: dict[int, tuple[int, int]] = {}  # silenced agent -> (progress of its return, of its newest)
        self._integral: dict[int, np.ndarray] = {}  # agent -> Int (eps_i - eps_{i-1}) up to the step judged

    def live(self) -> list[int]:
        """The agents not abandoned.

        Returns
        -------
        list of int
            In ascending order.
        """
        return [i for i in range(1, self.n + 1) if i not in self.abandoned]

    def abandoned_at(self, k: int) -> frozenset[int]:
        """The agents abandoned as of a step.

        Parameters
        ----------
        k : int
            The step.

        Returns
        -------
        frozenset of int
            The agents abandoned at step k: from an abandonment that took effect at k or earlier,
            and not readmitted by k.
        """
        return frozenset(a.agent for a in self.records if a.covers(k))

    def refusal(self, agent: int) -> str | None:
        """Why an agent cannot be abandoned now, or None.

        Parameters
        ----------
        agent : int
            The agent.

        Returns
        -------
        str or None
            Off the ring, already abandoned, or one of the last `min_live`; None if it can be.
        """
        if not 1 <= agent <= self.n:
            return f"agent {agent} is not on the ring (1..{self.n})"
        if agent in self.abandoned:
            return f"agent {agent} is already abandoned (from step {self.abandoned[agent].from_step})"
        if len(self.live()) <= self.spec.min_live:
            return (
                f"agent {agent} is one of the last {self.spec.min_live} live agents; "
                "the ring needs them (supervision.min_live)"
            )
        return None

    def abandon(self, agent: int, from_step: int, reason: str, rule: str = "request") -> Abandonment:
        """Record an abandonment; the caller has checked `refusal`.

        Parameters
        ----------
        agent : int
            The agent.
        from_step : int
            The first step it is abandoned at.
        reason : str
            Why, for the log and /ring.
        rule : str
            The rule that decided it: error, silence or request.

        Returns
        -------
        Abandonment
            The record.
        """
        found = Abandonment(agent, from_step, reason, rule)
        self.abandoned[agent] = found
        self.records.append(found)
        self._over_since.pop(agent, None)
        return found

    def silence_steps(self) -> int:
        """The steps `silence_s` spans: more steps without a message are silence.

        Rounded down with a margin, so that 6 x 0.05 s (0.30000000000000004 s) is not more than 0.3 s.

        Returns
        -------
        int
            floor(silence_s / dt).
        """
        return math.floor(self.spec.silence_s / self.dt + 1e-9)

    def heard(self, agent: int, progress: int, from_step: int) -> Abandonment | None:
        """Readmission (module docstring): a message of an abandoned agent, as the sim had gone `progress` steps.

        Parameters
        ----------
        agent : int
            The agent that published.
        progress : int
            The sim steps the planner has seen pass since the start.
        from_step : int
            The step a readmission takes effect at.

        Returns
        -------
        Abandonment or None
            The closed record if the agent is readmitted now, else None.
        """
        record, spec = self.abandoned.get(agent), self.spec
        if record is None or record.rule != "silence" or spec.readmit_after_s is None:
            return None
        back, newest = self._heard.get(agent, (progress, progress))
        back = back if progress - newest <= self.silence_steps() else progress
        self._heard[agent] = (back, progress)
        if progress - back < math.ceil(spec.readmit_after_s / self.dt - 1e-9):
            return None
        closed = dataclasses.replace(record, until_step=max(from_step, record.from_step))
        self.records[self.records.index(record)] = closed
        del self.abandoned[agent], self._heard[agent]
        return closed

    def judge(self, k: int, samples: dict[int, ErrorSample], from_step: int) -> list[Abandonment]:
        """The abandonments the error rule decides at step k.

        Parameters
        ----------
        k : int
            The step judged; call it for every step in order, since a streak counts steps and
            the coupled error integrates.
        samples : dict of int to ErrorSample
            Every live agent's e, w and c of step k, their first `error_dof` entries.
        from_step : int
            The step an abandonment takes effect at.

        Returns
        -------
        list of Abandonment
            The new abandonments; none without an `error_bound`.
        """
        bound = self.spec.error_bound
        if bound is None:
            return []
        shares = self.own_errors(k, samples)
        out = []
        for agent in sorted(shares):
            if agent in self.abandoned:
                continue
            size = float(np.linalg.norm(shares[agent]))
            if size <= bound:
                self._over_since.pop(agent, None)
                continue
            first = self._over_since.setdefault(agent, k)
            if (k - first + 1) * self.dt > self.spec.error_time_s and self.refusal(agent) is None:
                what = "|e|" if self.spec.coupling_beta is None else "|c^-1 E|"
                out.append(
                    self.abandon(
                        agent,
                        from_step,
                        f"{what} = {size:.3g} above {bound:g} for {(k - first + 1) * self.dt:.3g} s (error rule)",
                        "error",
                    )
                )
        return out

    def own_errors(self, k: int, samples: dict[int, ErrorSample]) -> dict[int, np.ndarray]:
        """Each agent's own share of its error at step k (module docstring), and the integral moved on.

        Parameters
        ----------
        k : int
            The step.
        samples : dict of int to ErrorSample
            Every live agent's sample of step k.

        Returns
        -------
        dict of int to numpy.ndarray
            c_i^-1 E_i per agent, or e_i for a law without E.
        """
        if self.spec.coupling_beta is None:
            return {i: sample.e for i, sample in samples.items()}
        beta = np.asarray(self.spec.coupling_beta)
        virtual = self.abandoned_at(k) | self.topology.virtual

        def w(j: int | None) -> np.ndarray | None:
            if j is None:
                return None
            return samples[j].w if j in samples and j not in virtual else np.zeros_like(next(iter(samples.values())).w)

        shares = {}
        for i, sample in samples.items():
            integral = self._integral.get(i, np.zeros_like(sample.w))
            c = np.where(sample.c == 0.0, 1.0, sample.c)
            shares[i] = (sample.w + beta * integral) / c
            laplacian = Topology.laplacian(w(self.topology.predecessor(i)), sample.w, w(self.topology.successor(i)))
            self._integral[i] = integral + self.dt * laplacian
        return shares

    def silent(self, steps_since: dict[int, int], from_step: int) -> list[Abandonment]:
        """The abandonments the silence rule decides now (realtime).

        Silence is counted in the graph's progress, not in wall time: a stall of the whole host
        stops the sim with the agents, and so abandons nobody.

        Parameters
        ----------
        steps_since : dict of int to int
            Each live agent's silence: the sim steps the planner has seen pass since the agent's
            newest message.
        from_step : int
            The step an abandonment takes effect at.

        Returns
        -------
        list of Abandonment
            The new abandonments; none without a `silence_s`.
        """
        limit = self.spec.silence_s
        if limit is None:
            return []
        most = self.silence_steps()
        out = []
        for agent, steps in sorted(steps_since.items()):
            if agent not in self.abandoned and steps > most and self.refusal(agent) is None:
                out.append(
                    self.abandon(
                        agent,
                        from_step,
                        f"no message for {steps * self.dt:.2f} s of sim time ({steps} steps), "
                        f"more than {limit:g} s (silence rule)",
                        "silence",
                    )
                )
        return out
