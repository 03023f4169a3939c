"""The in-process reference: the same scenario, the same core objects, no ROS at all.

It runs each step exactly as the lockstep graph does (every agent's `signal`, then every agent's
`effort` with its neighbours' signals of the step, then `PlantSet.step`), so a lockstep graph run
must reproduce its numbers to round-off. It is also the fast way to study a law.
"""
from __future__ import annotations

import numpy as np

from sync_control.core.signals import AgentState
from sync_control.core.timebase import step_time
from sync_sim.plants import PlantSet

from .runs import Run
from .scenario import Scenario


def run_reference(scenario: Scenario) -> Run:
    plants = PlantSet.from_scenario(scenario.raw)
    laws = scenario.laws()
    plan = scenario.plan()
    topology = scenario.topology
    n, steps, dt_ns = scenario.n, scenario.steps, scenario.dt_ns
    shape = (steps, n, plants.plants[0].n_dof)
    rec = {name: np.zeros(shape) for name in ("q", "x_d", "e", "w", "w_dot", "z", "tau")}
    pred = [topology.predecessor(i) for i in range(1, n + 1)]
    succ = [topology.successor(i) for i in range(1, n + 1)]
    for k in range(steps):
        t = step_time(k, dt_ns)
        desired = [plan.desired(i, t) for i in range(1, n + 1)]
        states = [AgentState(q=plants.q[i].copy(), v=plants.v[i].copy()) for i in range(n)]
        signals = [law.signal(s, d) for law, s, d in zip(laws, states, desired)]
        efforts = [law.effort(states[i], desired[i], signals[i],
                              signals[pred[i] - 1] if pred[i] else None,
                              signals[succ[i] - 1] if succ[i] else None) for i, law in enumerate(laws)]
        for i in range(n):
            rec["q"][k, i] = states[i].q
            rec["x_d"][k, i] = desired[i].x
            rec["e"][k, i] = signals[i].e
            rec["w"][k, i] = signals[i].w
            rec["w_dot"][k, i] = signals[i].w_dot
            rec["z"][k, i] = signals[i].z if signals[i].z.size else 0.0
            rec["tau"][k, i] = efforts[i]
        plants.step(t, step_time(1, dt_ns), efforts)
    squeeze = shape[2] == 1
    return Run(t=np.arange(steps) * dt_ns * 1e-9,
               **{k: (v[:, :, 0] if squeeze else v) for k, v in rec.items()})
