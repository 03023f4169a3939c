"""Ring topology of the agents (book §2.3, Figs 2.5 and 2.9).

Agents are numbered 1..n around the ring so that physically close agents are neighbours; agent i
exchanges errors with its predecessor i-1 and its successor i+1 only. A closed ring wraps around
(0 := n, n+1 := 1). An open chain is the book's line formation: agents n and 1 cannot sense each
other, so the synchronization error between them is set to zero (eps_n := 0) and agent n has no
successor, agent 1 no predecessor.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RingTopology:
    """n agents on a closed ring or an open chain (1-based indices)."""

    n: int
    closed: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.n, int) or self.n < 2:
            raise ValueError(f"ring size n must be an integer >= 2, got {self.n!r}")

    def _check(self, i: int) -> None:
        if not 1 <= i <= self.n:
            raise ValueError(f"agent index {i} outside 1..{self.n}")

    def successor(self, i: int) -> int | None:
        """Agent i+1, wrapping n -> 1 on a closed ring; None for agent n of an open chain."""
        self._check(i)
        if i < self.n:
            return i + 1
        return 1 if self.closed else None

    def predecessor(self, i: int) -> int | None:
        """Agent i-1, wrapping 1 -> n on a closed ring; None for agent 1 of an open chain."""
        self._check(i)
        if i > 1:
            return i - 1
        return self.n if self.closed else None

    def neighbours(self, i: int) -> tuple[int, ...]:
        """Distinct neighbours of agent i (for n = 2 on a ring, the predecessor is the successor)."""
        return tuple(dict.fromkeys(j for j in (self.predecessor(i), self.successor(i)) if j))

    def sync_matrix(self, c: np.ndarray) -> np.ndarray:
        """The dense T of eps = T e (3.11-3.12) for scalar coefficients c_1..c_n.

        Row i has c_i in column i and -c_{i+1} in column i+1; the last row is zero on an open chain.
        Only the in-process reference and tests use the dense form; agents never build it.
        """
        c = np.asarray(c, dtype=float)
        if c.shape != (self.n,):
            raise ValueError(f"need {self.n} coupling coefficients, got shape {c.shape}")
        t = np.zeros((self.n, self.n))
        for i in range(1, self.n + 1):
            j = self.successor(i)
            if j is not None:
                t[i - 1, i - 1] = c[i - 1]
                t[i - 1, j - 1] -= c[j - 1]
        return t
