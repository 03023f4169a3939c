"""Who couples with whom: the closed ring, the open chain and the leader-follower pair (book §2.3).

Agents are numbered 1..n so that physically close agents are neighbours. Every synchronization
error of the stack is computed here, from the weighted errors w_j = c_j e_j the agents publish:

    eps_i = w_i - w_{i+1}                    (2.9, 3.10, 4.7)
    eps_i - eps_{i-1} = 2 w_i - w_{i+1} - w_{i-1}    the ring's Laplacian term (4.8-4.12)

- ring: closed, index wrap (0 := n, n+1 := 1), book Fig 2.5;
- chain: the book's line formation (Fig 2.9): agents n and 1 cannot sense each other, so
  eps_n := 0, agent n has no successor and agent 1 no predecessor;
- leader_follower: agent 1 is the leader (master) and follows its own plan alone, eps_1 := 0;
  every other agent follows it and reads only its error, eps_i = w_i - w_1. It is the
  master-slave topology of the nonlinear-dynamics paper.

Members marked `virtual` are stand-ins whose w is 0: a robot that left the formation is replaced
by a virtual one on its desired path (book Ch.8 Remark 8.3). The agents' steppers use
`SyncSignal.virtual` for them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .fields import Field

KINDS = ("ring", "chain", "leader_follower")
AGENT_INDEX = Field("ring index i of this agent (1..n)", "integer", "", 1, 1000)
"""An agent's index: its node's read-only `index` parameter, the launcher's limit on n, synctl's
agent arguments."""


@dataclass(frozen=True)
class Topology:
    """n agents, numbered 1..n, coupled as a ring, a chain or a leader with followers.

    Parameters
    ----------
    n : int
        The number of agents, >= 2.
    kind : str
        "ring", "chain" or "leader_follower" (`KINDS`).
    virtual : frozenset of int
        The agents that are virtual stand-ins (w = 0).

    Raises
    ------
    ValueError
        If n is no integer >= 2, the kind is unknown or a virtual agent is outside 1..n.
    """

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
        """The closed ring of n agents (book Fig 2.5).

        Parameters
        ----------
        n : int
            The number of agents, >= 2.

        Returns
        -------
        Topology
            The ring.
        """
        return cls(n, "ring")

    @classmethod
    def chain(cls, n: int) -> Topology:
        """The open chain of n agents (book Fig 2.9).

        Parameters
        ----------
        n : int
            The number of agents, >= 2.

        Returns
        -------
        Topology
            The chain.
        """
        return cls(n, "chain")

    @property
    def closed(self) -> bool:
        """Whether it is a closed ring, the only topology whose eps_n couples agent n back to agent 1."""
        return self.kind == "ring"

    def _check(self, i: int) -> None:
        if not 1 <= i <= self.n:
            raise ValueError(f"agent index {i} outside 1..{self.n}")

    def successor(self, i: int) -> int | None:
        """Whose w enters eps_i.

        Parameters
        ----------
        i : int
            The agent, 1..n.

        Returns
        -------
        int or None
            i+1, wrapping to 1 on a ring; the leader 1 for a follower; None for a chain's last
            agent and for the leader.

        Raises
        ------
        ValueError
            If i is outside 1..n.
        """
        self._check(i)
        if self.kind == "leader_follower":
            return None if i == 1 else 1
        if i < self.n:
            return i + 1
        return 1 if self.closed else None

    def predecessor(self, i: int) -> int | None:
        """Whose eps_{i-1} agent i also drives.

        Parameters
        ----------
        i : int
            The agent, 1..n.

        Returns
        -------
        int or None
            i-1, wrapping to n on a ring; None for a chain's first agent and for every agent of a
            leader-follower topology, where a follower's only coupling is to its leader.

        Raises
        ------
        ValueError
            If i is outside 1..n.
        """
        self._check(i)
        if self.kind == "leader_follower":
            return None
        if i > 1:
            return i - 1
        return self.n if self.closed else None

    def neighbours(self, i: int) -> tuple[int, ...]:
        """The distinct agents whose errors agent i reads.

        Parameters
        ----------
        i : int
            The agent, 1..n.

        Returns
        -------
        tuple of int
            Predecessor, then successor, those that exist; one agent on a ring of 2.

        Raises
        ------
        ValueError
            If i is outside 1..n.
        """
        return tuple(dict.fromkeys(j for j in (self.predecessor(i), self.successor(i)) if j))

    def readers(self, i: int) -> tuple[int, ...]:
        """The agents that read agent i's errors.

        Parameters
        ----------
        i : int
            The agent, 1..n.

        Returns
        -------
        tuple of int
            Its neighbours on a ring or chain; every follower for the leader, none for a follower.

        Raises
        ------
        ValueError
            If i is outside 1..n.
        """
        self._check(i)
        return tuple(j for j in range(1, self.n + 1) if j != i and i in self.neighbours(j))

    @staticmethod
    def eps(w_own: np.ndarray, w_successor: np.ndarray | None) -> np.ndarray:
        """eps_i = w_i - w_{i+1} (2.9).

        Parameters
        ----------
        w_own : numpy.ndarray
            w_i.
        w_successor : numpy.ndarray or None
            w of the successor; None where there is none.

        Returns
        -------
        numpy.ndarray
            eps_i; zeros without a successor (eps_n := 0 on a chain).
        """
        return w_own - w_successor if w_successor is not None else np.zeros_like(w_own)

    @classmethod
    def laplacian(
        cls, w_predecessor: np.ndarray | None, w_own: np.ndarray, w_successor: np.ndarray | None
    ) -> np.ndarray:
        """The Laplacian term eps_i - eps_{i-1} = 2 w_i - w_{i+1} - w_{i-1} (4.8-4.12).

        The same form with w' in place of w gives eps_i' - eps_{i-1}'.

        Parameters
        ----------
        w_predecessor : numpy.ndarray or None
            w_{i-1}; None where there is no predecessor, and then eps_{i-1} = 0.
        w_own : numpy.ndarray
            w_i.
        w_successor : numpy.ndarray or None
            w_{i+1}; None where there is no successor, and then eps_i = 0.

        Returns
        -------
        numpy.ndarray
            eps_i - eps_{i-1}.
        """
        if w_predecessor is None:
            return cls.eps(w_own, w_successor)
        return cls.eps(w_own, w_successor) - (w_predecessor - w_own)

    def eps_all(self, w: np.ndarray) -> np.ndarray:
        """eps_i of every agent from every agent's w.

        Parameters
        ----------
        w : array_like
            Shape (steps, n) or (steps, n, m): agents along axis 1.

        Returns
        -------
        numpy.ndarray
            eps of w's shape; 0 for an agent without a successor.
        """
        w = np.asarray(w, dtype=float)
        eps = np.zeros_like(w)
        for i in range(1, self.n + 1):
            j = self.successor(i)
            if j is not None:
                eps[:, i - 1] = w[:, i - 1] - w[:, j - 1]
        return eps

    def laplacian_all(self, w: np.ndarray) -> np.ndarray:
        """eps_i - eps_{i-1} of every agent from every agent's w.

        Parameters
        ----------
        w : array_like
            Shape (steps, n) or (steps, n, m): agents along axis 1.

        Returns
        -------
        numpy.ndarray
            The Laplacian terms, of w's shape.
        """
        eps = self.eps_all(w)
        out = eps.copy()
        for i in range(1, self.n + 1):
            p = self.predecessor(i)
            if p is not None:
                out[:, i - 1] -= eps[:, p - 1]
        return out

    def sync_matrix(self, c: np.ndarray) -> np.ndarray:
        """The dense T of eps = T e (3.11-3.12), for analysis and tests; agents never build it.

        Row i has c_i in column i and -c_j in the column of i's successor j; a row without a
        successor is zero.

        Parameters
        ----------
        c : array_like
            The scalar coupling coefficients c_1..c_n.

        Returns
        -------
        numpy.ndarray
            T, n x n.

        Raises
        ------
        ValueError
            If c is not of shape (n,).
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
