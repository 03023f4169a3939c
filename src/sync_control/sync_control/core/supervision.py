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
k once every live agent's error of k is in, and an abandonment decided there takes effect at the
first step whose desired motion is not yet published, k + lookahead_steps (the planner's
lookahead), in the graph and in the
in-process reference alike (the set travels with each step's DesiredState).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SupervisionSpec:
    """The abandonment policy (module docstring); None disables a rule."""

    error_bound: float | None = None
    error_time_s: float = 0.1
    silence_s: float | None = None
    min_live: int = 2
    # The error rule measures e's first error_dof entries (the coupled DOF; None: all).
    error_dof: int | None = None


@dataclass(frozen=True)
class Abandonment:
    agent: int
    from_step: int
    reason: str


class Supervisor:
    """The policy's state over a run: error streaks per agent and the abandonments so far."""

    def __init__(self, spec: SupervisionSpec, n: int, dt: float):
        self.spec, self.n, self.dt = spec, n, dt
        self.abandoned: dict[int, Abandonment] = {}
        self._over_since: dict[int, int] = {}  # agent -> first step of its current streak above the bound

    def live(self) -> list[int]:
        return [i for i in range(1, self.n + 1) if i not in self.abandoned]

    def abandoned_at(self, k: int) -> frozenset[int]:
        """The agents abandoned as of step k."""
        return frozenset(a.agent for a in self.abandoned.values() if a.from_step <= k)

    def refusal(self, agent: int) -> str | None:
        """Why `agent` cannot be abandoned now, or None."""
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
        """Record an abandonment (the caller checked `refusal`)."""
        found = Abandonment(agent, from_step, reason)
        self.abandoned[agent] = found
        return found

    def judge(self, k: int, errors: dict[int, np.ndarray], from_step: int) -> list[Abandonment]:
        """Step k, with every live agent's error e of the step: the abandonments the error rule
        decides there (effective from `from_step`).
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
        """Realtime: abandonments for agents silent longer than silence_s (seconds since each live
        agent's last message).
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
