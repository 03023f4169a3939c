"""A condition of a theorem, evaluated: what the laws declare and `guarantees` reports."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Condition:
    """One condition of a theorem, lhs >= rhs or lhs > rhs, for one agent or the ring.

    Parameters
    ----------
    theorem : str
        The theorem, as the report names it ("Theorem 4.1").
    statement : str
        The condition as text.
    agent : int or None
        The agent it is about; None for the ring.
    lhs, rhs : float
        Its two sides, evaluated.
    strict : bool
        Whether it is lhs > rhs.
    uniform : bool
        Met only by changing every agent together, gains the proof needs equal on the ring: a
        live change of one agent is not refused for it, so such a change can be rolled out agent
        by agent.
    """

    theorem: str
    statement: str
    agent: int | None
    lhs: float
    rhs: float
    strict: bool = False
    uniform: bool = False

    @property
    def key(self) -> tuple:
        """What identifies the condition across evaluations: theorem, statement, agent."""
        return self.theorem, self.statement, self.agent

    @property
    def holds(self) -> bool:
        """Whether it holds: lhs > rhs if strict, else lhs >= rhs less 1e-12 of the larger |side|."""
        slack = 1e-12 * max(abs(self.lhs), abs(self.rhs))
        return self.lhs > self.rhs if self.strict else self.lhs >= self.rhs - slack

    def describe(self) -> str:
        """The condition as one line of the report.

        Returns
        -------
        str
            Theorem, agent or ring, statement, both sides, the verdict and the margin lhs - rhs.
        """
        who = "ring" if self.agent is None else f"agent {self.agent}"
        verdict = "holds" if self.holds else "VIOLATED"
        return (
            f"{self.theorem}, {who}: {self.statement}: {self.lhs:.4g} {'>' if self.strict else '>='} "
            f"{self.rhs:.4g}  {verdict} (margin {self.lhs - self.rhs:+.3g})"
        )
