"""The planner's supervision of the ring (book Ch.8, Fig 8.2 level 1 and Remark 8.3).

The planner watches every agent's published error and abandons an agent that cannot drive its
error down or cannot communicate; from then on its neighbours treat it as a virtual robot (w = 0)
and the ring topology is kept. The policy (scenario section `supervision`, every threshold with
a range):

- **error**: |e_i| (the norm over the coupled DOF) above `error_bound` on every step for longer
  than `error_time_s`;
- **silence** (realtime): no message from the agent for longer than `silence_s` of wall time;
- **request**: `/planner/abandon` with a reason.

The last `min_live` agents are never abandoned. Decisions are made at a step: lockstep judges step
k once every live agent's error of k is in. An abandonment decided there takes effect at the
first step whose desired motion is not yet published, k + lookahead_steps, in the graph and in
the in-process reference alike: the abandoned set travels with each step's DesiredState.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        The silence rule's limit (s of wall time).
    min_live : int
        How many agents stay live: the last min_live are never abandoned.
    error_dof : int or None
        The error rule measures e's first error_dof entries, the coupled DOF; None for all.
    """

    error_bound: float | None = None
    error_time_s: float = 0.1
    silence_s: float | None = None
    min_live: int = 2
    error_dof: int | None = None


@dataclass(frozen=True)
class Abandonment:
    """An agent abandoned from step `from_step` on, and why."""

    agent: int
    from_step: int
    reason: str


class Supervisor:
    """The policy's state over a run: error streaks per agent and the abandonments so far.

    Parameters
    ----------
    spec : SupervisionSpec
        The policy.
    n : int
        The number of agents.
    dt : float
        The control period (s).
    """

    def __init__(self, spec: SupervisionSpec, n: int, dt: float):
        self.spec, self.n, self.dt = spec, n, dt
        self.abandoned: dict[int, Abandonment] = {}
        self._over_since: dict[int, int] = {}  # agent -> first step of its current streak above the bound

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
            The agents whose abandonment takes effect at k or earlier.
        """
        return frozenset(a.agent for a in self.abandoned.values() if a.from_step <= k)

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

    def abandon(self, agent: int, from_step: int, reason: str) -> Abandonment:
        """Record an abandonment; the caller has checked `refusal`.

        Parameters
        ----------
        agent : int
            The agent.
        from_step : int
            The first step it is abandoned at.
        reason : str
            Why, for the log and /ring.

        Returns
        -------
        Abandonment
            The record.
        """
        found = Abandonment(agent, from_step, reason)
        self.abandoned[agent] = found
        return found

    def judge(self, k: int, errors: dict[int, np.ndarray], from_step: int) -> list[Abandonment]:
        """The abandonments the error rule decides at step k.

        Parameters
        ----------
        k : int
            The step judged; call it for every step in order, since a streak counts steps.
        errors : dict of int to numpy.ndarray
            Every live agent's error e of step k, its first `error_dof` entries.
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
        out = []
        for agent in sorted(errors):
            if agent in self.abandoned:
                continue
            size = float(np.linalg.norm(errors[agent]))
            if size <= bound:
                self._over_since.pop(agent, None)
                continue
            first = self._over_since.setdefault(agent, k)
            if (k - first + 1) * self.dt > self.spec.error_time_s and self.refusal(agent) is None:
                out.append(
                    self.abandon(
                        agent,
                        from_step,
                        f"|e| = {size:.3g} above {bound:g} for {(k - first + 1) * self.dt:.3g} s (error rule)",
                    )
                )
        return out

    def silent(self, seconds_since: dict[int, float], from_step: int) -> list[Abandonment]:
        """The abandonments the silence rule decides now (realtime).

        Parameters
        ----------
        seconds_since : dict of int to float
            Each live agent's wall time since its last message (s).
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
        out = []
        for agent, seconds in sorted(seconds_since.items()):
            if agent not in self.abandoned and seconds > limit and self.refusal(agent) is None:
                out.append(
                    self.abandon(
                        agent, from_step, f"no message for {seconds:.2f} s, more than {limit:g} s (silence rule)"
                    )
                )
        return out
