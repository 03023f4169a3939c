"""synctl's view of the ring from the core: the topology a RingStatus names, and eps through it.

A leader-follower graph once read as an open chain (RingStatus carried only `closed`), and an
abandoned agent's w entered eps where the ring uses w = 0.
"""

from types import SimpleNamespace

import numpy as np
from sync_msgs.msg import RingStatus

from sync_control.ros.convert import ring_abandoned, ring_records, topology_from_ring
from sync_tools.synctl import ring_eps


def test_the_topology_is_the_one_the_ring_names_and_an_older_bag_s_is_read_from_closed():
    assert topology_from_ring(RingStatus(n=4, closed=False, topology="leader_follower")).kind == "leader_follower"
    # a RingStatus of an older bag: the stored fields only
    assert topology_from_ring(SimpleNamespace(n=3, closed=False)).kind == "chain"
    assert topology_from_ring(SimpleNamespace(n=3, closed=True)).kind == "ring"


def test_eps_uses_w_0_for_an_abandoned_agent_and_the_leader_for_a_follower():
    w = {1: np.array([1.0]), 2: np.array([3.0]), 3: np.array([7.0])}
    ring = topology_from_ring(RingStatus(n=3, closed=True, topology="ring"))
    assert {i: e.tolist() for i, e in ring_eps(w, ring).items()} == {1: [-2.0], 2: [-4.0], 3: [6.0]}
    # agent 3 abandoned: agent 2 sees w_3 = 0, and agent 3 has no eps of its own
    assert {i: e.tolist() for i, e in ring_eps(w, ring, frozenset({3})).items()} == {1: [-2.0], 2: [3.0]}
    chain = topology_from_ring(RingStatus(n=3, closed=False, topology="chain"))
    assert ring_eps(w, chain)[3].tolist() == [0.0]
    followers = topology_from_ring(RingStatus(n=3, closed=False, topology="leader_follower"))
    expected = {i: (w[i] - w[followers.successor(i)]).tolist() for i in (2, 3)}
    assert {i: ring_eps(w, followers)[i].tolist() for i in (2, 3)} == expected


def test_the_records_of_a_ring_with_a_readmission_and_of_an_older_bag():
    ring = SimpleNamespace(
        abandoned=[12, 7, 12],
        abandoned_from_step=[40, 97, 150],
        reasons=["silence", "silence", "silence again"],
        readmitted_at_step=[80, 0, 0],
    )
    assert ring_records(ring) == [(12, 40, 80, "silence"), (7, 97, None, "silence"), (12, 150, None, "silence again")]
    assert ring_abandoned(ring) == {7, 12}
    ring.readmitted_at_step = [80, 0, 170]
    assert ring_abandoned(ring) == {7}
    older = SimpleNamespace(abandoned=[3], abandoned_from_step=[9], reasons=["error rule"])
    assert ring_records(older) == [(3, 9, None, "error rule")] and ring_abandoned(older) == {3}
