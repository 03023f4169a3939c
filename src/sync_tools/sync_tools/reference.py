"""The in-process reference run: the same run spec and core objects as the graph, no ROS.

`run_reference` drives every agent's `AgentStepper` as the graph does: offer the state and desired
motion of step k, publish, hand each signal to the agent's neighbours, complete; then
`PlantSet.step`. Each agent is offered what the sim publishes (`PlantSet.measured`: an encoder's
reading, or the true state), so a lockstep graph run reproduces its numbers to round-off.
`Delivery` says which signals reach the neighbours when, and the planner's supervision
(`core.supervision`) runs on the graph planner's steps, so a lockstep run in which an agent is
abandoned is reproduced bit for bit too.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from sync_control.core.plans import build_plan
from sync_control.core.signals import AgentState
from sync_control.core.specs import build_stepper, thaw
from sync_control.core.supervision import Supervisor, error_sample
from sync_control.core.timebase import step_time
from sync_sim.plants import PlantSet

from .runs import Run, score_true_state
from .scenario import RunSpec


@dataclass(frozen=True)
class Delivery:
    """Which signals reach the neighbours, and when.

    delay_steps: a signal of step k reaches the neighbours before step k + d, in realtime mode
    only. 0 is the graph's ideal: each step sees its neighbours' signals of step k itself.
    silent: agent -> (first, last + 1), the steps whose signals never arrive.
    abandoned: agent -> the step from which it is abandoned, as a request to /planner/abandon
    would, besides what the run's supervision policy decides.
    """

    delay_steps: int = 0
    silent: Mapping[int, tuple[int, int]] = field(default_factory=dict)
    abandoned: Mapping[int, int] = field(default_factory=dict)

    def delivered(self, agent: int, step: int) -> bool:
        """Whether the signal of `agent` (1-based) at `step` reaches the neighbours."""
        first, end = self.silent.get(agent, (0, 0))
        return not first <= step < end


class StepWaits(RuntimeError):
    """A lockstep step cannot complete: an agent waits for a signal that never comes."""


class Diverged(RuntimeError):
    """A plant's state stopped being finite; the sim fails the graph run with the same reason."""


def run_reference(spec: RunSpec, delivery: Delivery = Delivery(), on_step=None, steps: int | None = None) -> Run:
    """Run `spec` in-process, without ROS, as a lockstep or realtime graph would.

    Parameters
    ----------
    spec : RunSpec
        The resolved run spec (`scenario.validate`).
    delivery : Delivery
        Which signals reach the neighbours, and when; by default every one at once.
    on_step : callable, optional
        `on_step(k, t, plants, steppers, desired, results)`, called at every step k (time t in s)
        after the commands and before the plants move: `results` holds each agent's StepResult,
        `desired` its desired motion.
    steps : int, optional
        How many steps to run from step 0; by default all of the spec's.

    Returns
    -------
    Run
        The per-step arrays, the true state scored (`runs.score_true_state`).

    Raises
    ------
    ValueError
        `delivery.delay_steps` in a lockstep run.
    StepWaits
        A lockstep step cannot complete: an agent waits for a signal that never comes.
    Diverged
        A plant's state stopped being finite.
    """
    plants = PlantSet.from_spec(spec.sim)
    steppers = [build_stepper(a) for a in spec.agents]
    plan = build_plan(thaw(spec.planner.plan), list(spec.planner.start))
    if delivery.delay_steps and spec.mode == "lockstep":
        raise ValueError("Delivery.delay_steps: lockstep steps wait for each step's signals; delays need mode realtime")
    n, dt_ns = spec.n, spec.dt_ns
    steps = spec.steps if steps is None else steps
    shape = (steps, n, plants.plants[0].n_dof)
    rec = {name: np.zeros(shape) for name in ("q", "q_true", "x_d", "c", "e", "w", "w_dot", "z")}
    rec["tau"] = np.full((steps, n, max(p.model.n_effort for p in plants.plants)), np.nan)
    supervision = spec.planner.supervision
    supervisor = Supervisor(supervision, spec.planner.build_topology(), spec.dt)
    for j, first in delivery.abandoned.items():
        supervisor.abandon(j, first, "requested")
    sent: dict[int, list] = {}  # step -> [(agent, signal)] not yet delivered
    for k in range(steps):
        t = step_time(k, dt_ns)
        abandoned = supervisor.abandoned_at(k)
        signals, desired_k = [], []
        for i, stepper in enumerate(steppers, start=1):
            desired = plan.desired(i, t)
            desired_k.append(desired)
            q, v = plants.measured(i - 1)
            stepper.offer_state(k, AgentState(q=q.copy(), v=v.copy()))
            stepper.offer_desired(k, desired, abandoned)
            signal = stepper.publish()
            signals.append(signal)
            rec["x_d"][k, i - 1] = desired.x
            rec["c"][k, i - 1] = desired.c
            if delivery.delivered(i, k):
                sent.setdefault(k + delivery.delay_steps, []).append((i, signal))
        for j, signal in sent.pop(k, []):
            for stepper in steppers:
                stepper.offer_signal(j, k - delivery.delay_steps, signal)
        results = []
        for i, stepper in enumerate(steppers, start=1):
            result = stepper.complete()
            if result is None:
                raise StepWaits(
                    f"step {k}: agent {i} waits for a neighbour's signal that never comes "
                    "(a lockstep graph would time out)"
                )
            results.append(result)
        efforts = [r.tau for r in results]
        # What the planner judges at step k takes effect at the first step it has not published.
        supervisor.judge(
            k,
            {i: error_sample(signals[i - 1], desired_k[i - 1].c, supervision.error_dof) for i in supervisor.live()},
            k + spec.planner.lookahead_steps,
        )
        if k == 0 and max(s.z.size for s in signals) > shape[2]:
            # a law whose signal z is wider than the state (the master-slave law's q, q', a_r)
            rec["z"] = np.zeros((steps, n, max(s.z.size for s in signals)))
        for i, signal in enumerate(signals):
            rec["q"][k, i] = plants.measured(i)[0]
            rec["q_true"][k, i] = plants.q[i]
            rec["e"][k, i] = signal.e
            rec["w"][k, i] = signal.w
            rec["w_dot"][k, i] = signal.w_dot
            rec["z"][k, i, : signal.z.size] = signal.z
            rec["tau"][k, i, : efforts[i].size] = efforts[i]
        if on_step is not None:
            on_step(k, t, plants, steppers, desired_k, results)
        plants.step(t, step_time(1, dt_ns), efforts)
        reason = plants.diverged(k)
        if reason:
            raise Diverged(reason)
    squeeze = shape[2] == 1 and rec["tau"].shape[2] == 1
    abandoned = {a.agent: a.from_step for a in supervisor.abandoned.values()}
    run = Run(
        t=np.arange(steps) * dt_ns * 1e-9,
        abandoned=abandoned,
        **{k: (v[:, :, 0] if squeeze and v.shape[2] == 1 else v) for k, v in rec.items()},
    )
    return score_true_state(run, spec)
