"""Who couples with whom: the closed ring, the open chain and the leader-follower pair (book §2.3).

Agents are numbered 1..n so that physically close agents are neighbours. Every synchronization
error of the stack is computed here, from the weighted errors w_j = c_j e_j the agents publish:

    eps_i = w_i - w_{i+1}                    (2.9, 3.10, 4.7)
    eps_i - eps_{i-1} = 2 w_i - w_{i+1} - w_{i-1}    the ring's Laplacian term (4.8-4.12)

- ring: closed, index wrap (0 := n, n+1 := 1), book Fig 2.5;
- chain: the book's line formation (Fig 2.9): agents n and 1 cannot sense each other, so
  eps_n := 0, agent n has no successor and agent 1 no predecessor;
- leader_follower: agent 1 is the leader (master) and follows its own plan alone; every other
  agent follows it and reads only its error, eps_i = w_i - w_1 (the master-slave topology of the
  nonlinear-dynamics paper).

Members marked `virtual` are stand-ins whose w is 0 (book Ch.8 Remark 8.3: a robot that left the
formation is replaced by a virtual one on its desired path); the agents' steppers use
`SyncSignal.virtual` for them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

KINDS = ("ring", "chain", "leader_follower")


@dataclass(frozen=True)
class Topology:
    """n agents (1-based) coupled as a ring, a chain or a leader with followers."""

    n: int
    kind: str = "ring"
    virtual: frozenset[int] = field(default_factory=frozenset)

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 2:
            raise ValueError(f"topology: n must be an integer >= 2, got {self.n!r}")
        if self.kind not in KINDS:
            raise ValueError(f"topology.kind: {self.kind!r} is not one of {', '.join(KINDS)}")
        object.__setattr__(self, "virtual", frozenset(self.virtual))
        outside = sorted(j for j in self.virtual if not 1 <= j <= self.n)
        if outside:
            raise ValueError(f"topology.virtual: agent {outside[0]} outside 1..{self.n}")

    @classmethod
    def ring(cls, n: int) -> Topology:
        """The closed ring of n agents (book Fig 2.5)."""
        return cls(n, "ring")

    @classmethod
    def chain(cls, n: int) -> Topology:
        """The open chain of n agents (book Fig 2.9)."""
        return cls(n, "chain")

    @property
    def closed(self) -> bool:
        """A closed ring (the only topology whose eps_n couples agent n back to agent 1)."""
        return self.kind == "ring"

    def _check(self, i: int) -> None:
        if not 1 <= i <= self.n:
            raise ValueError(f"agent index {i} outside 1..{self.n}")

    def successor(self, i: int) -> int | None:
        """Whose w enters eps_i: i+1 (wrapping on a ring), the leader for a follower; None if nobody."""
        self._check(i)
        if self.kind == "leader_follower":
            return None if i == 1 else 1
        if i < self.n:
            return i + 1
        return 1 if self.closed else None

    def predecessor(self, i: int) -> int | None:
        """Whose eps_{i-1} agent i also drives: i-1 (wrapping on a ring); None on a chain's first
        agent and in a leader-follower pair (a follower's only coupling is to its leader).
        """
        self._check(i)
        if self.kind == "leader_follower":
            return None
        if i > 1:
            return i - 1
        return self.n if self.closed else None

    def neighbours(self, i: int) -> tuple[int, ...]:
        """Distinct agents whose errors agent i reads (n = 2 on a ring: one, both sides)."""
        return tuple(dict.fromkeys(j for j in (self.predecessor(i), self.successor(i)) if j))

    def readers(self, i: int) -> tuple[int, ...]:
        """Agents that read agent i's errors: its neighbours on a ring or chain; every follower for
        the leader and nobody for a follower.
        """
        self._check(i)
        return tuple(j for j in range(1, self.n + 1) if j != i and i in self.neighbours(j))

    @staticmethod
    def eps(w_own: np.ndarray, w_successor: np.ndarray | None) -> np.ndarray:
        """eps_i = w_i - w_{i+1}; 0 where there is no successor (eps_n := 0 on a chain)."""
        return w_own - w_successor if w_successor is not None else np.zeros_like(w_own)

    @classmethod
    def laplacian(
        cls, w_predecessor: np.ndarray | None, w_own: np.ndarray, w_successor: np.ndarray | None
    ) -> np.ndarray:
        """eps_i - eps_{i-1}, with eps_{i-1} = w_{i-1} - w_i = 0 where there is no predecessor.

        The same form with w' in place of w gives eps_i' - eps_{i-1}'.
        """
        if w_predecessor is None:
            return cls.eps(w_own, w_successor)
        return cls.eps(w_own, w_successor) - (w_predecessor - w_own)

    def eps_all(self, w: np.ndarray) -> np.ndarray:
        """eps of every agent from every agent's w, agents along axis 1: w of shape (steps, n[, m])."""
        w = np.asarray(w, dtype=float)
        eps = np.zeros_like(w)
        for i in range(1, self.n + 1):
            j = self.successor(i)
            if j is not None:
                eps[:, i - 1] = w[:, i - 1] - w[:, j - 1]
        return eps

    def laplacian_all(self, w: np.ndarray) -> np.ndarray:
        """eps_i - eps_{i-1} of every agent, from every agent's w (agents along axis 1)."""
        eps = self.eps_all(w)
        out = eps.copy()
        for i in range(1, self.n + 1):
            p = self.predecessor(i)
            if p is not None:
                out[:, i - 1] -= eps[:, p - 1]
        return out

    def sync_matrix(self, c: np.ndarray) -> np.ndarray:
        """The dense T of eps = T e (3.11-3.12) for scalar coefficients c_1..c_n.

        Row i has c_i in column i and -c_{j} in the column of i's successor j; a row without a
        successor is zero. Only analysis and tests use the dense form; agents never build it.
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
