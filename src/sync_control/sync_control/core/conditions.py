"""A condition of a theorem, evaluated: what the laws declare and `guarantees` reports."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Condition:
    """One condition of a theorem: `lhs >= rhs` (or > with strict), for one agent or the ring (None)."""

    theorem: str
    statement: str
    agent: int | None
    lhs: float
    rhs: float
    strict: bool = False
    # Met only by changing every agent together (gains the proof needs equal on the ring): a live
    # change of one agent is not refused for it, so such a change can be rolled out agent by agent.
    uniform: bool = False

    @property
    def key(self) -> tuple:
        return self.theorem, self.statement, self.agent

    @property
    def holds(self) -> bool:
        slack = 1e-12 * max(abs(self.lhs), abs(self.rhs))
        return self.lhs > self.rhs if self.strict else self.lhs >= self.rhs - slack

    def describe(self) -> str:
        who = "ring" if self.agent is None else f"agent {self.agent}"
        verdict = "holds" if self.holds else "VIOLATED"
        return (
            f"{self.theorem}, {who}: {self.statement}: {self.lhs:.4g} {'>' if self.strict else '>='} "
            f"{self.rhs:.4g}  {verdict} (margin {self.lhs - self.rhs:+.3g})"
        )
