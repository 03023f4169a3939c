"""A gain changed mid-run through the parameter service applies from the next step on; a refused one changes nothing.

The live-tuning scenario runs in lockstep (so every step is recorded) while synctl sets k_p on
agent 2 and then tries an out-of-range value. From the bag, each step's command of agent 2 is
recomputed offline with sync_control.core.laws from what the agent had at that step: its state,
its desired motion, its own published signal and both neighbours' signals of the step (the
ring-solve term z_2 uses agent 3's z of the same step, which the law takes from the successor's
signal, so every step replays exactly). The commands must split at one step k*: the old gain
before it, the new one from it on, bit for bit.
"""

import subprocess
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from support import SCENARIOS, start_launch, synctl
from sync_control.core.laws import build_law
from sync_control.core.specs import thaw
from sync_control.ros import convert
from sync_tools.bag.reader import decode, read_messages
from sync_tools.launch import DEGRADED_EXIT, stop_process
from sync_tools.scenario import load

AGENT, SUCCESSOR, PREDECESSOR = 2, 3, 1
NEW_K_P = 1  # typed as an integer: synctl sends it as the double 1.0
REFUSED_K_P = 2e6  # above the range [0, 1e6]
# Long enough (7500 lockstep steps, tens of seconds here) that both synctl calls land mid-run.
OVERRIDES = ["mode=lockstep", "duration=30.0"]
RTOL = 1e-9


class ClockProbe:
    """The newest /clock of the graph, as a step index (best effort: it never slows the sim down)."""

    def __init__(self, domain: int, dt_ns: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("live_tuning_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.dt_ns, self.received = dt_ns, []
        self.node.create_subscription(
            Clock,
            "/clock",
            lambda m: self.received.append(convert.stamp_ns(m.clock)),
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
        )

    def step_at_least(self, k: int, timeout: float) -> int:
        """Spin until a /clock arriving from now on reaches step k; returns that step."""
        deadline = time.monotonic() + timeout
        self.received.clear()
        while not self.received or self.received[-1] // self.dt_ns < k:
            assert time.monotonic() < deadline, f"/clock did not reach step {k} within {timeout} s"
            self.executor.spin_once(timeout_sec=0.05)
        return self.received[-1] // self.dt_ns

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def test_gain_change_applies_from_the_next_step_and_a_refused_one_changes_nothing(tmp_path, domain_id):
    scenario = load(SCENARIOS / "ch3_live_tuning.yaml", OVERRIDES)
    bag = tmp_path / "bag"
    proc = start_launch(
        SCENARIOS / "ch3_live_tuning.yaml",
        "--record",
        bag,
        *[a for o in OVERRIDES for a in ("--set", o)],
        domain=domain_id,
        log=tmp_path / "launch.log",
    )
    probe = ClockProbe(domain_id, scenario.dt_ns)
    try:
        probe.step_at_least(250, timeout=120.0)
        # Every command of a step before this one was in before the sim published its clock.
        k_before = probe.step_at_least(0, timeout=10.0)
        done = synctl("param", "set", f"/agent_{AGENT}/controller", "k_p", NEW_K_P, domain=domain_id)
        assert done.returncode == 0 and done.stdout == "Set parameter successful\n", done.stderr
        refused = synctl("param", "set", f"/agent_{AGENT}/controller", "k_p", REFUSED_K_P, domain=domain_id)
        assert refused.returncode == 1 and refused.stderr.startswith("Setting parameter failed: "), refused.stderr
        got = synctl("param", "get", f"/agent_{AGENT}/controller", "k_p", domain=domain_id)
        assert got.stdout == "Double value is: 1.0\n", got.stderr
        assert proc.poll() is None, "the run ended before the refused set: make it longer"
        k_after = probe.step_at_least(0, timeout=10.0)
    finally:
        probe.close()
        try:
            code = proc.wait(timeout=600)
        except subprocess.TimeoutExpired:
            code = stop_process(proc)
    # a realtime run on a busy host may end degraded (late data); the change under test is exact either way
    assert code in (0, DEGRADED_EXIT), (tmp_path / "launch.log").read_text()[-3000:]

    topics = [f"/agent_{AGENT}/state", f"/agent_{AGENT}/desired", f"/agent_{AGENT}/command"] + [
        f"/agent_{i}/sync_error" for i in (PREDECESSOR, AGENT, SUCCESSOR)
    ]
    msgs = {t: {} for t in topics}
    for topic, type_name, _t, raw in read_messages(bag, topics=topics):
        m = decode(type_name, raw)
        k = m.step if topic.endswith("sync_error") else convert.stamp_ns(m.header.stamp) // scenario.dt_ns
        msgs[topic][k] = m
    steps = scenario.steps
    # The planner sends blocks of desired states: each message's samples, from its stamp's step on.
    desired_samples = {
        k + j: d
        for k, m in msgs[f"/agent_{AGENT}/desired"].items()
        for j, d in enumerate(convert.desired_from_msg(m, 1))
    }
    assert len(desired_samples) == steps
    assert all(len(msgs[t]) == steps for t in topics if not t.endswith("/desired")), {
        t: len(v) for t, v in msgs.items()
    }

    spec = scenario.agents[AGENT - 1]
    gains = thaw(spec.gains)
    old = build_law(spec.law, AGENT, spec.build_topology(), 1, gains)
    new = build_law(spec.law, AGENT, spec.build_topology(), 1, {**gains, "k_p": float(NEW_K_P)})
    # With a successor, (3.26)'s damping share uses the successor's y of the step itself, so the
    # law's state does not enter the command.
    law_state = old.initial_state()
    alpha = old.gains.alpha[0]
    recorded, effort_old, effort_new, coupled_error = (np.empty(steps) for _ in range(4))
    for k in range(steps):
        state = convert.state_from_msg(msgs[f"/agent_{AGENT}/state"][k], 1)
        desired = desired_samples[k]
        own, pred, succ = (
            convert.signal_from_msg(msgs[f"/agent_{i}/sync_error"][k], 1) for i in (AGENT, PREDECESSOR, SUCCESSOR)
        )
        recorded[k] = msgs[f"/agent_{AGENT}/command"][k].effort[0]
        effort_old[k] = old.effort(law_state, state, desired, own, pred, succ).tau[0]
        effort_new[k] = new.effort(law_state, state, desired, own, pred, succ).tau[0]
        coupled_error[k] = (own.e + alpha * (own.w - succ.w))[0]  # E of (3.13): tau is linear in k_p E

    def matches(model):
        return np.abs(recorded - model) <= RTOL * np.maximum(np.abs(recorded), 1e-300)

    is_old, is_new = matches(effort_old), matches(effort_new)
    assert (is_old | is_new).all(), f"steps matching neither gain: {np.flatnonzero(~(is_old | is_new))[:10]}"
    switch = np.flatnonzero(is_new & ~is_old)
    assert switch.size, "the new gain was never used"
    k_star = switch[0]
    assert is_old[:k_star].all() and is_new[k_star:].all(), "more than one switch between the gains"
    # Steps where both gains give the same command (E = 0 exactly) cannot tell them apart; few here.
    assert (is_old & is_new).sum() < 0.01 * steps
    assert k_before <= k_star < steps - 1, (k_before, k_star, k_after, steps)
    assert (~is_old[k_star:]).sum() > 1000, "too few steps after the switch to show the new gain holds"
    refused_effort = effort_old + (REFUSED_K_P - old.gains.k_p[0]) * coupled_error
    assert not (matches(refused_effort) & ~(is_old & is_new)).any(), "a command used the refused k_p"
    print(
        f"set started at step >= {k_before}, new k_p from step {k_star} on, clock at {k_after} after "
        f"the refused set, {steps} steps"
    )
