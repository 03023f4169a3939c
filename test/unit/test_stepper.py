"""The agent stepper: the step protocol and the neighbour rule (lockstep, stale, virtual, abandoned).

Agent 1 of a 3-ring runs (3.16) with K_P = alpha = 1 and no damping, so tau_1 = e_1 + (w_1 - w_2):
the command shows exactly which successor data the step used (agent 2's w, or 0 for a virtual one).
"""

import numpy as np
import pytest

from sync_control.core.laws.multiaxis import SetpointSynchronizationLaw
from sync_control.core.signals import AgentState, Desired, SyncSignal
from sync_control.core.stepper import AgentStepper, NeighbourPolicy
from sync_control.core.topology import Topology

ONE = np.ones(1)
ZERO = np.zeros(1)
GAINS = {"k_p": 1.0, "k_d": 0.0, "alpha": 1.0, "k_e": 0.0}


def stepper(policy=NeighbourPolicy(), topology=Topology.ring(3)):
    return AgentStepper(SetpointSynchronizationLaw(1, topology, gains=GAINS), topology, policy)


def signal(w):
    return SyncSignal(e=np.array([w]), w=np.array([w]), w_dot=ZERO, z=ZERO)


def offer_own(s, k, q=0.0, abandoned=frozenset()):
    """Agent 1 at q with x^d = 1: e_1 = w_1 = 1 - q; `abandoned` as of step k."""
    s.offer_state(k, AgentState(q=np.array([q]), v=ZERO))
    s.offer_desired(k, Desired(x=ONE, x_dot=ZERO, x_ddot=ZERO, c=ONE, c_dot=ZERO, c_ddot=ZERO), abandoned)


def test_lockstep_waits_for_both_neighbours_of_the_same_step():
    s = stepper()
    offer_own(s, 0)
    assert s.complete() is None  # nothing published yet
    own = s.publish()
    assert own.w.tolist() == [1.0] and s.publish() is None  # phase 1 runs once per step
    s.offer_signal(2, 1, signal(0.25))  # a later step's signal does not count for step 0
    s.offer_signal(2, 0, signal(0.5))
    assert s.complete() is None  # the predecessor (3) is still missing
    s.offer_signal(3, 0, signal(9.0))
    result = s.complete()
    assert result.k == 0 and result.tau.tolist() == [1.0 + (1.0 - 0.5)]
    assert result.eps.tolist() == [0.5] and result.stale == () and s.k == 1
    # Step 1 now uses the early signal of agent 2 that was kept for it.
    offer_own(s, 1, q=0.5)
    s.publish()
    s.offer_signal(3, 1, signal(0.0))
    assert s.complete().tau.tolist() == [0.5 + (0.5 - 0.25)]


def test_signals_from_non_neighbours_are_ignored():
    s = AgentStepper(SetpointSynchronizationLaw(1, Topology.ring(5), gains=GAINS), Topology.ring(5))
    offer_own(s, 0)
    s.publish()
    s.offer_signal(3, 0, signal(0.5))  # agent 3 is no neighbour of agent 1 on a 5-ring
    s.offer_signal(5, 0, signal(0.0))
    assert s.complete() is None


def test_an_abandoned_neighbour_is_virtual_and_not_waited_for():
    s = stepper()
    offer_own(s, 0, abandoned={2})
    s.publish()
    s.offer_signal(2, 0, signal(0.5))  # what an abandoned agent still sends is not used
    s.offer_signal(3, 0, signal(0.0))
    result = s.complete()
    assert result.tau.tolist() == [1.0 + (1.0 - 0.0)] and result.stale == ()
    offer_own(s, 1)  # a step whose set does not hold it: waited for again
    s.publish()
    s.offer_signal(3, 1, signal(0.0))
    assert s.complete() is None


def test_a_virtual_member_of_the_topology_stands_in_from_the_start():
    s = stepper(topology=Topology(3, "ring", virtual={2}))
    offer_own(s, 0)
    s.publish()
    s.offer_signal(3, 0, signal(0.0))
    assert s.complete().tau.tolist() == [2.0]
    offer_own(s, 1)  # the supervisor cannot bring a virtual member back
    s.publish()
    assert 2 in s.abandoned


def test_an_abandoned_agent_commands_no_effort_and_still_publishes():
    s = stepper()
    offer_own(s, 0, abandoned={1})
    assert s.publish().w.tolist() == [1.0]
    s.offer_signal(2, 0, signal(0.5))
    s.offer_signal(3, 0, signal(0.0))
    result = s.complete()
    assert result.tau.tolist() == [0.0] and result.e.tolist() == [1.0] and 1 in s.abandoned


@pytest.mark.parametrize("virtual", [False, True])
def test_realtime_uses_the_newest_signal_and_past_the_bound_holds_or_goes_virtual(virtual):
    s = stepper(NeighbourPolicy(lockstep=False, stale_after_steps=2, virtual_when_stale=virtual))
    s.offer_signal(2, 0, signal(0.5))
    s.offer_signal(3, 0, signal(0.0))
    taus, stale = [], []
    for k in range(5):
        offer_own(s, k)
        s.publish()
        if k == 0:
            s.offer_signal(2, 0, signal(0.75))  # same step again: the newer copy wins
        s.offer_signal(3, k, signal(0.0))  # agent 3 keeps answering, agent 2 went quiet after step 0
        result = s.complete()  # realtime never waits
        taus.append(result.tau[0])
        stale.append(result.stale)
    held = 1.0 + (1.0 - 0.75)
    assert taus[:3] == [held] * 3 and stale[:3] == [(), (), ()]  # ages 0, 1, 2: within the bound
    assert stale[3:] == [(2,), (2,)] and s.degraded
    assert taus[3:] == ([2.0] * 2 if virtual else [held] * 2)
    assert dict(result.ages) == {3: 0, 2: 4}


def test_realtime_a_neighbour_never_heard_is_virtual_and_stale():
    s = stepper(NeighbourPolicy(lockstep=False, stale_after_steps=5))
    offer_own(s, 0)
    s.publish()
    result = s.complete()
    assert result.tau.tolist() == [2.0] and set(result.stale) == {2, 3}


def desired_at(x):
    return Desired(x=np.array([x]), x_dot=ZERO, x_ddot=ZERO, c=ONE, c_dot=ZERO, c_ddot=ZERO)


def test_realtime_the_newest_state_with_its_desired_motion_runs_and_older_inputs_are_dropped():
    s = stepper(NeighbourPolicy(lockstep=False))
    s.offer_state(0, AgentState(q=ZERO, v=ZERO))  # no desired motion for step 0 yet
    assert s.publish() is None
    s.offer_state(3, AgentState(q=np.array([0.5]), v=ZERO))
    s.offer_desired(3, desired_at(1.0))
    assert s.publish().w.tolist() == [0.5]  # step 3, not step 0
    result = s.complete()
    assert (result.k, result.desired_age, s.k) == (3, 0, 4)
    s.offer_desired(0, desired_at(1.0))  # the skipped step's: ignored
    s.offer_state(2, AgentState(q=ZERO, v=ZERO))  # a state older than the step done: ignored
    assert s.publish() is None


def test_realtime_a_planner_a_step_late_never_stops_the_agent():
    """The desired motion of step k arrives only after the sim's state of k + 1, every step (issue:
    an agent once completed 117 of 159 steps). Each state after the first late one runs at once on
    the newest desired motion at hand, two steps old, marked by its age; none is lost."""
    s = stepper(NeighbourPolicy(lockstep=False))
    done = []
    for k in range(20):
        s.offer_state(k, AgentState(q=ZERO, v=ZERO))
        s.publish()
        if k:
            s.offer_desired(k - 1, desired_at(k - 1.0))
        for _ in range(2):  # after each arrival, as the node does
            s.publish()
            result = s.complete()
            if result is not None:
                done.append((result.k, result.desired_age, float(result.e[0])))
    assert [k for k, _, _ in done] == [0] + list(range(2, 20))
    assert [age for _, age, _ in done] == [0] + [2] * 18
    # step k ran on the desired motion of step k - 2: x^d = k - 2
    assert [e for _, _, e in done[1:]] == [k - 2.0 for k in range(2, 20)]


def test_realtime_the_agent_catches_up_once_the_desired_motion_is_early_again():
    s = stepper(NeighbourPolicy(lockstep=False))
    s.offer_state(0, AgentState(q=ZERO, v=ZERO))
    s.offer_desired(0, desired_at(0.0))
    s.publish(), s.complete()
    s.offer_state(1, AgentState(q=ZERO, v=ZERO))
    s.offer_state(2, AgentState(q=ZERO, v=ZERO))  # state 1 had no desired motion: step 2 runs on step 0's
    s.publish()
    assert s.complete().desired_age == 2
    s.offer_desired(3, desired_at(3.0))
    s.offer_state(3, AgentState(q=ZERO, v=ZERO))
    s.publish()
    assert s.complete().desired_age == 0
    s.offer_state(4, AgentState(q=ZERO, v=ZERO))  # back on time: a missing desired motion is waited for
    assert s.publish() is None


def test_realtime_a_desired_motion_is_held_no_longer_than_desired_hold_steps():
    """A planner that stops for good: the agent holds its last desired motion 3 steps, then waits
    (the sim's hold then ends the run, where before the agent stopped at once)."""
    s = stepper(NeighbourPolicy(lockstep=False, desired_hold_steps=3))
    s.offer_state(0, AgentState(q=ZERO, v=ZERO))
    s.offer_desired(0, desired_at(0.0))
    s.publish(), s.complete()
    ran = []
    for k in range(1, 8):
        s.offer_state(k, AgentState(q=ZERO, v=ZERO))
        if s.publish() is not None:
            ran.append(s.complete().k)
    assert ran == [2, 3]  # 1 waited for; 2 and 3 on step 0's; from 4 on it is older than 3 steps


def test_realtime_no_desired_motion_at_all_is_waited_for_with_the_newest_two_states_kept():
    s = stepper(NeighbourPolicy(lockstep=False))
    for k in range(5):
        s.offer_state(k, AgentState(q=np.array([float(k)]), v=ZERO))
        assert s.publish() is None
    s.offer_desired(3, desired_at(3.0))
    assert s.publish().e.tolist() == [0.0]  # state 3, the older of the two kept


def test_the_state_moves_only_when_a_step_completes():
    """(3.16) keeps the successor's y; it enters the next step's published z, not before."""
    law = SetpointSynchronizationLaw(1, Topology.ring(3), gains={"alpha": 1.0, "k_e": 1.0})
    s = AgentStepper(law, Topology.ring(3))
    offer_own(s, 0)
    first = s.publish()
    s.offer_signal(2, 0, SyncSignal(e=ZERO, w=ZERO, w_dot=ZERO, z=np.array([0.4])))
    assert s.state.successor_y.tolist() == [0.0]
    s.offer_signal(3, 0, signal(0.0))
    s.complete()
    assert s.state.successor_y.tolist() == [0.4]
    offer_own(s, 1)
    assert s.publish().z[0] == pytest.approx(first.z[0] + 0.4 / 2.0)  # (K_e e' + alpha y) / (1 + alpha c)
