"""The topology object: neighbours, eps and the Laplacian term for ring, chain and leader-follower."""

import numpy as np
import pytest

from sync_control.core.topology import Topology


def test_ring_and_chain_neighbours():
    ring, chain = Topology.ring(4), Topology.chain(4)
    assert [ring.successor(i) for i in range(1, 5)] == [2, 3, 4, 1]
    assert [ring.predecessor(i) for i in range(1, 5)] == [4, 1, 2, 3]
    assert chain.successor(4) is None and chain.predecessor(1) is None
    assert Topology.ring(2).neighbours(1) == (2,)
    t = chain.sync_matrix(np.array([1.0, 2.0, 3.0, 4.0]))
    assert t.tolist() == [[1, -2, 0, 0], [0, 2, -3, 0], [0, 0, 3, -4], [0, 0, 0, 0]]
    with pytest.raises(ValueError):
        Topology.ring(1)


def test_leader_follower_reads_only_the_leader():
    pair = Topology(3, "leader_follower")
    assert [pair.neighbours(i) for i in (1, 2, 3)] == [(), (1,), (1,)]
    assert pair.successor(1) is None and pair.predecessor(2) is None
    t = pair.sync_matrix(np.array([1.0, 2.0, 3.0]))
    assert t.tolist() == [[0, 0, 0], [-1, 2, 0], [-1, 0, 3]]


@pytest.mark.parametrize("kind", ["ring", "chain", "leader_follower"])
def test_eps_and_laplacian_agree_with_the_dense_forms(kind):
    """eps = T e (3.11) for c = 1; the Laplacian term eps_i - eps_{i-1} from each agent's own view."""
    top = Topology(5, kind)
    w = np.random.default_rng(3).normal(size=(7, 5))
    eps = top.eps_all(w)
    assert eps == pytest.approx(w @ top.sync_matrix(np.ones(5)).T, abs=1e-15)
    for i in range(1, 6):
        p, s = top.predecessor(i), top.successor(i)
        own = top.eps(w[:, i - 1], None if s is None else w[:, s - 1])
        assert own == pytest.approx(eps[:, i - 1], abs=0.0)
        lap = top.laplacian(None if p is None else w[:, p - 1], w[:, i - 1], None if s is None else w[:, s - 1])
        eps_prev = 0.0 if p is None else eps[:, p - 1]
        assert lap == pytest.approx(eps[:, i - 1] - eps_prev, abs=1e-15)
        assert top.laplacian_all(w)[:, i - 1] == pytest.approx(lap, abs=1e-15)


def test_ring_laplacian_terms_sum_to_zero():
    """sum_i (eps_i - eps_{i-1}) = 0 on a ring: the agents' integrals (4.8) cancel, as Theorem 4.1 needs."""
    top, w = Topology.ring(6), np.random.default_rng(4).normal(size=6)
    total = sum(top.laplacian(w[top.predecessor(i) - 1], w[i - 1], w[top.successor(i) - 1]) for i in range(1, 7))
    assert abs(total) < 1e-14


def test_bad_topologies_are_refused():
    with pytest.raises(ValueError, match="topology.kind: 'star'"):
        Topology(3, "star")
    with pytest.raises(ValueError, match="topology.virtual: agent 4 outside 1..3"):
        Topology(3, virtual={4})
