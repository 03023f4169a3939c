"""The start check of a run (`launch.sh --check`, and before every launch): conditions, sampled loop.

`prepare` collects what the checks need (`guarantees.CheckSpec`). It walks the plan over the check
horizon for operating points at evenly spaced steps, for c and c', and for the plant bounds along
it: the inertia's diagonal and viscous range from the plant models, and the task-space term of
Theorems 4.1 and 5.1 from c'. It also runs the scenario in-process over the same horizon with every
agent's run-time watch on; a lockstep graph run equals that run bit for bit. `evaluate` checks the
conditions and the sampled loop with the agents' laws; `margins`, for --check, finds the largest
stable coupling gain, gain scale and control period.

An operating point is the loop's equilibrium on its plan at that step: every agent on its desired
motion with e = 0 (inverse kinematics for a Cartesian task, `nominal_state`), the law at rest there
(`equilibrium_state`: integrals zero, an adaptive estimate equal to the plant's own theta), the
laws' commands there, and the plants' exact one-period Jacobians about it. Large deviations are
the in-process run's and its watch's to find.

The horizon is the plan's, until x^d rests for good or one period of a repeated plan, times 1.25
plus 0.1 s, and past the last disturbance; at least 200 steps, at most the run. `check.horizon`
sets it.

With sensors (`sync_sim.plants.sensors`), the sampled loop is linearized with the velocity from
differenced positions and its low-pass filter (`AgentPoint.velocity_estimate`) but with the exact
position. The in-process run measures through the sensors like the graph. The check's report names
every agent's sensor among the terms outside the theorems' models.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from sync_control.core.guarantees import (
    AgentPoint,
    CheckReport,
    CheckSpec,
    OperatingPoint,
    PlantBounds,
    check_run,
    sampled_margin,
    stable_delays,
)
from sync_control.core.laws import LAWS
from sync_control.core.monitor import LoopMonitor
from sync_control.core.plans import build_plan
from sync_control.core.signals import AgentState
from sync_control.core.specs import build_stepper, thaw
from sync_control.core.tasks import SingularConfiguration
from sync_sim.plants import PlantSet

from .reference import Diverged, run_reference
from .scenario import RunSpec

BOUND_SAMPLES = 200


class _Stop(Exception):
    """The run-time watch found the in-process run diverged; the message is the reason."""


@dataclass
class Snapshot:
    """An operating point as plain lists, enough to linearize it again, at another period too.

    Every agent on its plan at step k (q, v), the laws' states at rest there, the desired motion and
    the laws' commands.
    """

    k: int
    t: float
    q: list
    v: list
    law_states: list
    desired: list
    efforts: list


@dataclass
class Prepared:
    """What `prepare` found: the CheckSpec and the snapshots of its points (for `margins`)."""

    check: CheckSpec
    snapshots: list[Snapshot] = field(default_factory=list)


def horizon_steps(spec: RunSpec) -> int:
    """Steps of the check horizon and of the in-process check run (module docstring)."""
    settings = spec.check_settings
    if settings.horizon is not None:
        seconds = settings.horizon
    else:
        plan = build_plan(thaw(spec.planner.plan), list(spec.planner.start))
        ends = [1.25 * plan.horizon + 0.1] + [d["end_s"] + 0.1 for d in spec.sim.disturbances]
        seconds = max(ends)
    steps = round(seconds / spec.dt) if math.isfinite(seconds) else spec.steps
    return min(spec.steps, max(steps, 200))


def _point_steps(spec: RunSpec, steps: int) -> set[int]:
    return {int(k) for k in np.linspace(0, steps - 1, spec.check_settings.points).round()}


def _desired_values(d) -> list:
    return [d.x.tolist(), d.x_dot.tolist(), d.x_ddot.tolist(), d.c.tolist(), d.c_dot.tolist(), d.c_ddot.tolist()]


def _points(spec: RunSpec, snapshots: list[Snapshot], dt_ns: int | None = None) -> tuple[OperatingPoint, ...]:
    """Operating points of the snapshots, the plants linearized over a period of dt_ns, by default the run's."""
    plants = PlantSet.from_spec(spec.sim)
    dt = (spec.dt_ns if dt_ns is None else dt_ns) * 1e-9
    sensors = spec.sim.sensors or (None,) * spec.n
    estimates = [() if s is None else s.velocity_estimate(dt) for s in sensors]
    points = []
    for snap in snapshots:
        plants.q, plants.v = [np.array(q) for q in snap.q], [np.array(v) for v in snap.v]
        with np.errstate(all="ignore"):
            # Disturbances are inputs to the loop, not part of it (a push's J(q)^T f has a geometric
            # stiffness of its own); what they do is the in-process run's to show.
            jac = plants.linearize(snap.t, dt, snap.efforts, disturbed=False)
        points.append(
            OperatingPoint(
                snap.k,
                tuple(
                    AgentPoint(
                        q=snap.q[i],
                        v=snap.v[i],
                        law_state=snap.law_states[i],
                        desired=snap.desired[i],
                        phi=phi,
                        gamma=gamma,
                        velocity_estimate=estimates[i],
                    )
                    for i, (phi, gamma) in enumerate(jac)
                ),
            )
        )
    return tuple(points)


def _nominal_efforts(laws, states, nominal, desired, topology) -> list:
    """The commands of the laws with every agent on its desired motion."""
    signals = [law.signal(s, x, d) for law, s, x, d in zip(laws, states, nominal, desired)]
    out = []
    for i, (law, s, x, d) in enumerate(zip(laws, states, nominal, desired), start=1):
        p, n = topology.predecessor(i), topology.successor(i)
        out.append(
            law.effort(
                s, x, d, signals[i - 1], None if p is None else signals[p - 1], None if n is None else signals[n - 1]
            ).tau
        )
    return out


def _along_plan(spec: RunSpec, steps: int):
    """The plan walked step by step, every agent on its desired motion.

    Returns the snapshots at the point steps, the plant bounds along the nominal paths with the
    coupling-rate term of Theorems 4.1 and 5.1, c and c' at sampled steps, and each agent's largest
    |x^d'| and |x^d''|. Inverse kinematics is seeded at the previous sample, from the initial state.
    """
    plant_set = PlantSet.from_spec(spec.sim)
    plants = plant_set.plants
    laws = laws_of(spec)
    plan = build_plan(thaw(spec.planner.plan), list(spec.planner.start))
    equilibrium = [
        law.equilibrium_state(plant_set.true_parameters(i, law.regressor) if law.regressor else None)
        for i, law in enumerate(laws)
    ]
    chosen = _point_steps(spec, steps)
    stride = max(1, steps // BOUND_SAMPLES)
    near = [AgentState(q=p.q0, v=p.v0) for p in plants]
    snapshots, paths, coupling, rate, inertia_rate = [], [[] for _ in plants], [], [], [0.0] * spec.n
    motion = [[np.zeros(p.n_dof), np.zeros(p.n_dof)] for p in plants]
    for k in sorted(chosen | set(range(0, steps, stride))):
        t = k * spec.dt_ns * 1e-9
        desired = [plan.desired(i, t) for i in range(1, spec.n + 1)]
        near = [law.nominal_state(d, x) for law, d, x in zip(laws, desired, near)]
        if k in chosen:
            efforts = _nominal_efforts(laws, equilibrium, near, desired, spec.topology)
            snapshots.append(
                Snapshot(
                    k,
                    t,
                    [x.q.tolist() for x in near],
                    [x.v.tolist() for x in near],
                    [s.vector().tolist() for s in equilibrium],
                    [_desired_values(d) for d in desired],
                    efforts,
                )
            )
        if k % stride == 0:
            coupling.append([d.c.tolist() for d in desired])
            rate.append([d.c_dot.tolist() for d in desired])
            for i, (law, d, x) in enumerate(zip(laws, desired, near)):
                paths[i].append(x.q)
                motion[i] = [np.maximum(motion[i][0], np.abs(d.x_dot)), np.maximum(motion[i][1], np.abs(d.x_ddot))]
                if np.any(d.c_dot):
                    inertia = plant_set.inertia(i, [y.q for y in near])
                    inertia_rate[i] = max(inertia_rate[i], _task_inertia_rate(inertia, law, x, d))
    sensors = spec.sim.sensors or (None,) * spec.n
    plant_bounds = plant_set.bounds([np.array(path) for path in paths])
    bounds = tuple(
        PlantBounds(task_inertia_rate=rate_i, **_with_sensor(b, sensor, plant.model.unit))
        for plant, b, rate_i, sensor in zip(plants, plant_bounds, inertia_rate, sensors)
    )
    return snapshots, bounds, coupling, rate, [[m.tolist() for m in pair] for pair in motion]


def _with_sensor(bounds: dict, sensor, unit: str) -> dict:
    """A plant's bounds with its sensor, if any, among the terms outside the checks (module docstring)."""
    if sensor is None:
        return bounds
    text = (
        f"{sensor.describe(unit)}: the sampled loop is checked with the estimated velocity but the exact "
        "position (quantization is not linear); the in-process run measures through it"
    )
    return {**bounds, "outside": {**bounds["outside"], "sensor": text}}


def _watched_run(spec: RunSpec, steps: int) -> str | None:
    """Why the in-process run of `steps` steps failed with every agent's run-time watch on, or None."""
    monitors = [LoopMonitor(a.monitor) for a in spec.agents]
    last = [0]

    def on_step(k, t, plants, steppers, desired, results):
        last[0] = k
        for i, (monitor, result, stepper) in enumerate(zip(monitors, results, steppers), start=1):
            if i in stepper.abandoned:  # an abandoned robot coasts off: not watched, as in the agent node
                continue
            reason = monitor.observe(k, result.tau, result.e)  # as the agent node does
            if reason:
                raise _Stop(f"agent {i} {reason}")

    try:
        with np.errstate(all="ignore"):
            run_reference(spec, on_step=on_step, steps=steps)
    except (_Stop, Diverged) as stop:
        return str(stop)
    except (SingularConfiguration, np.linalg.LinAlgError) as err:  # a state the law has no answer for
        return f"fails at step {last[0] + 1}: {err}"
    return None


def prepare(spec: RunSpec) -> Prepared:
    """What the start check of a run needs (module docstring).

    Parameters
    ----------
    spec : RunSpec
        The resolved run spec (`scenario.validate`).

    Returns
    -------
    Prepared
        The CheckSpec, from the plan walked for the operating points and bounds and from the
        in-process run with the watch on, and the points' snapshots for `margins`.
    """
    steps = horizon_steps(spec)
    snapshots, bounds, coupling, rate, motion = _along_plan(spec, steps)
    failure = _watched_run(spec, steps)
    settings = spec.check_settings
    check = CheckSpec(
        points=_points(spec, snapshots),
        bounds=bounds,
        coupling=coupling,
        coupling_rate=rate,
        motion=motion,
        neighbour_delay_steps=settings.neighbour_delay_steps,
        command_delay_steps=settings.command_delay_steps,
        max_delay_steps=settings.max_delay_steps,
        reference_failure=failure,
        reference_steps=steps,
        allow_unproven=spec.allow_unproven,
    )
    return Prepared(check, snapshots)


def _task_inertia_rate(inertia: np.ndarray, law, state: AgentState, desired) -> float:
    """lambda_max(sym(H_s diag(-c'/c))), H_s the joint inertia `inertia` in the space of c^-1 r.

    The task-space term of Theorems 4.1, 5.1, 6.1 and 7.1.
    """
    m = law.task_inertia(inertia, state) @ np.diag(-desired.c_dot / desired.c)
    return float(np.linalg.eigvalsh(0.5 * (m + m.T)).max())


def laws_of(spec: RunSpec, gains: dict | None = None, dt_ns: int | None = None) -> list:
    """Every agent's law from the spec, gains overridden per agent by {index: {name: value}}, period dt_ns."""
    out = []
    for a in spec.agents:
        changes = (gains or {}).get(a.index, {})
        a = dataclasses.replace(a, gains={**thaw(a.gains), **changes}, dt_ns=dt_ns or a.dt_ns)
        out.append(build_stepper(a).law)
    return out


def evaluate(spec: RunSpec, check: CheckSpec, gains: dict | None = None) -> CheckReport:
    """The conditions and the sampled loop of the run, with its gains or the given ones.

    Parameters
    ----------
    spec : RunSpec
        The resolved run spec.
    check : CheckSpec
        What `prepare` found (`Prepared.check`).
    gains : dict, optional
        Gains that replace the spec's, per agent: {index: {name: value}}.

    Returns
    -------
    CheckReport
        The report. In realtime mode its `delay_limits` are the largest stable neighbour-data age
        and command lateness in steps, None where even the smallest is unstable.
    """
    laws, cache = laws_of(spec, gains), {}
    report = check_run(laws, spec.topology, check, cache=cache)
    if spec.mode == "realtime":
        neighbour, command = stable_delays(laws, spec.topology, check, cache)
        dn, dc = check.delays

        def most(d):
            return "none" if d is None else f"{d} step(s)"

        report.extra.append(
            f"realtime: stable with neighbour data up to {most(neighbour)} old (commands {dc} late) "
            f"and commands up to {most(command)} late (neighbour data {dn} old); "
            f"scanned to {check.max_delay_steps}"
        )
        report.delay_limits = (neighbour, command)
    return report


def attach(spec: RunSpec, check: CheckSpec, report: CheckReport) -> RunSpec:
    """The run spec the nodes start from, with the check's results in it.

    These are the check data for the nodes' live checks, the violations the planner reports for an
    unproven run, and the delay limits of the run-time watch.
    """
    neighbour, command = report.delay_limits or (None, None)
    agents = tuple(
        dataclasses.replace(a, monitor=dataclasses.replace(a.monitor, delay_limit=neighbour)) for a in spec.agents
    )
    return dataclasses.replace(
        spec,
        check=check,
        agents=agents,
        planner=dataclasses.replace(spec.planner, unproven=tuple(report.violations())),
        sim=dataclasses.replace(spec.sim, command_delay_limit=command),
    )


def _largest(stable, start: float, low: float, high: float, iterations: int = 12) -> float | None:
    """The largest x in [low, high] with stable(x), searching out from `start` and bisecting."""
    if stable(start):
        lo, hi = start, None
        x = start
        while hi is None:
            x = min(high, 2.0 * x if x > 0 else 1e-3 * high)
            if not stable(x):
                hi = x
            elif x >= high:
                return high
            else:
                lo = x
    else:
        lo, hi = low, start
        if not stable(lo):
            return None
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def margins(spec: RunSpec, prepared: Prepared) -> list[str]:
    """Report lines: the largest stable coupling gain, scale of every gain and control period."""
    check, top = prepared.check, spec.topology
    if not check.points:
        return []
    law_class = LAWS[spec.agents[0].law]
    out = []
    name = law_class.coupling_gain
    if name:
        spec_range = next(p for p in law_class.parameters if p.name == name)
        now = {a.index: np.atleast_1d(np.asarray(a.gains[name], dtype=float)) for a in spec.agents}
        current = float(max(v.max() for v in now.values()))

        def coupling(x):
            # Every agent's value scaled together (so a normalized alpha_i = alpha / c_i stays so);
            # from zero, one value on every agent.
            def value(v):
                v = v * (x / current) if current > 0 else np.full_like(v, x)
                return v.tolist() if spec_range.per_dof else float(v[0])

            return {i: {name: value(v)} for i, v in now.items()}

        found = _largest(lambda x: _stable_gains(spec, check, coupling(x)), current, 0.0, spec_range.high)
        together = (
            "; the agents' values scaled together" if current > 0 and len({tuple(v) for v in now.values()}) > 1 else ""
        )
        out.append(
            f"largest stable {name} (every agent): "
            + ("none" if found is None else f"{found:.4g}")
            + f" (now {current:g}{together})"
        )

    def scaled(s):
        return {
            a.index: {
                g: (np.asarray(v, dtype=float) * s).tolist() for g, v in thaw(a.gains).items() if g != "robust_width"
            }
            for a in spec.agents
        }

    found = _largest(lambda s: _stable_gains(spec, check, scaled(s)), 1.0, 0.0, 1e3)
    out.append("largest stable scale of every gain: " + ("none" if found is None else f"{found:.4g} x"))

    def stable_dt(dt):
        dt_ns = max(1, round(dt * 1e9))
        points = _points(spec, prepared.snapshots, dt_ns)
        return sampled_margin(laws_of(spec, dt_ns=dt_ns), top, dataclasses.replace(check, points=points)).stable

    found = _largest(stable_dt, spec.dt, 0.0, 100 * spec.dt, iterations=10)
    out.append(
        "largest stable control period (same gains): "
        + ("none" if found is None else f"{found * 1e3:.4g} ms")
        + f" (now {spec.dt * 1e3:g} ms)"
    )
    return out


def _stable_gains(spec, check, gains) -> bool:
    """Whether the sampled loop is stable with `gains`; False for a gain beyond its range."""
    try:
        return sampled_margin(laws_of(spec, gains), spec.topology, check).stable
    except ValueError:  # a scaled gain beyond its range: not a setting the user could make
        return False
