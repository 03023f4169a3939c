"""Plant models and their integration (numpy and Pinocchio only; no ROS).

A scenario's agent entry is resolved into a `PlantSpec` by its kind (`PLANT_KINDS`: `axis` in
axis.py, `arm` in arm.py, `mobile` in mobile.py, `prr` in parallel.py; a new kind is a new module
registering itself, imported below);
`SimSpec` holds every plant of a run with the disturbances, the integrator and the agents'
sensors (`sensors.py`: encoders), and `PlantSet` integrates all of them over one control period,
the plants of one batchable model class in one call, and reads the sensors. The sim node and the
in-process reference both step through `PlantSet.step` and read `PlantSet.measured`, so they
compute identical numbers.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from sync_control.core.params import Fields, check_fields
from sync_control.core.specs import freeze

from . import arm, axis, mobile, parallel  # noqa: F401  (plant kind registration)
from .arm import Manipulator, Payload, planar_arm_urdf, read_urdf
from .axis import AXIS_PRESETS, AxisParameters, MotionAxis, ch3_pcb_drill_axes, ch4_cnc_table_axes, ch6_five_axis_axes
from .base import PLANT_KINDS, Plant, PlantSpec, build_plant, resolve_plant
from .disturbances import ActuatorFault, EffortPulse, ForcePulse, disturbance_at, efficiency_at
from .integrators import step_rk4, step_rk4_tangent, step_semi_implicit_euler, step_semi_implicit_euler_tangent
from .mobile import MOBILE_PRESETS, DiffDriveRobot, MobileRobot, PointMassRobot, point_mass_config
from .sensors import SENSOR_FIELDS, Encoder, EncoderSpec, resolve_encoder

INTEGRATORS = {"rk4": step_rk4, "semi_implicit_euler": step_semi_implicit_euler}
TANGENTS = {"rk4": step_rk4_tangent, "semi_implicit_euler": step_semi_implicit_euler_tangent}

__all__ = ["AXIS_PRESETS", "ActuatorFault", "AxisParameters", "DISTURBANCE_FIELDS", "DISTURBANCE_NAMES",
           "DiffDriveRobot", "EffortPulse", "Encoder", "EncoderSpec", "ForcePulse",
           "INTEGRATORS", "MOBILE_PRESETS", "Manipulator", "MobileRobot", "MotionAxis", "PLANT_KINDS", "Payload",
           "Plant", "PlantSet", "PlantSpec", "PointMassRobot", "SENSOR_FIELDS", "SimSpec", "TANGENTS",
           "build_disturbances", "build_plant", "ch3_pcb_drill_axes", "ch4_cnc_table_axes", "ch6_five_axis_axes", "planar_arm_urdf",
           "point_mass_config", "read_urdf", "resolve_disturbances", "resolve_encoder", "resolve_plant"]

Disturbance = EffortPulse | ForcePulse | ActuatorFault
_DISTURBANCE_CLASSES = {"effort": EffortPulse, "force": ForcePulse, "fault": ActuatorFault}
_DISTURBANCE_KINDS = {cls: kind for kind, cls in _DISTURBANCE_CLASSES.items()}
_WINDOW: Fields = {
    "agent": "the agent it acts on (1..n, ring order)",
    "start": "when it starts (s)",
    "end": "when it ends (s, > start)",
}
DISTURBANCE_FIELDS: dict[str, Fields] = {
    "effort": {**_WINDOW, "amplitude": "effort added to the command before the drive's limit (the agent's "
                                       "effort units; one value or one per actuator)"},
    "force": {**_WINDOW, "force": "[fx, fy, fz] on the frame's origin (N, world axes; arms only)",
              "frame": "the frame pushed, default the arm's ee_frame"},
    "fault": {"agent": _WINDOW["agent"], "start": _WINDOW["start"],
              "efficiency": "the share of the commanded effort the drives deliver ([0, 1])",
              "end": "when it ends (s, > start), default inf (never)"},
}
"""A disturbance's fields, per kind; an entry is of the kind whose last required field it has."""
_REQUIRED = {"effort": ("agent", "start", "end", "amplitude"), "force": ("agent", "start", "end", "force"),
             "fault": ("agent", "start", "efficiency")}
DISTURBANCE_NAMES = {"effort": "an effort pulse", "force": "a force pulse", "fault": "an actuator fault"}
_NEED = ("need agent, start, end and either amplitude (effort) or force (arm), "
         "or agent, start, efficiency and optional end (actuator fault)")


def resolve_disturbances(raw: list, plants: list[Plant]) -> tuple[dict, ...]:
    """The scenario's `disturbances` list, checked against the agents' plants, as their fields.

    Each entry is an effort pulse {agent (1..n), start, end (s), amplitude (effort units, one value
    or one per actuator)}, on an arm a force pulse {agent, start, end, force: [fx, fy, fz] (N,
    world-aligned), frame (default: the arm's ee_frame)}, or on any plant an actuator fault {agent,
    start, efficiency in [0, 1], end (s, default inf)} (`DISTURBANCE_FIELDS`).
    """
    if not isinstance(raw, list):
        raise ValueError("disturbances: expected a list of {agent, start, end, amplitude or force} "
                         "or {agent, start, efficiency}")
    n = len(plants)
    out = []
    for j, d in enumerate(raw):
        where = f"disturbances.{j}"
        disturbance = _disturbance(d, where)
        if disturbance.agent > n:
            raise ValueError(f"{where}.agent: {disturbance.agent} outside 1..{n}")
        model = plants[disturbance.agent - 1].model
        if isinstance(disturbance, ForcePulse):
            if not isinstance(model, Manipulator):
                raise ValueError(f"{where}.force: agent {disturbance.agent} is not an arm; force pulses act on arms")
            if disturbance.frame is not None:
                model.frame_id(disturbance.frame, f"{where}.frame")
        elif isinstance(disturbance, EffortPulse) and isinstance(disturbance.amplitude, tuple):
            m = model.n_effort
            if len(disturbance.amplitude) != m:
                what = "DOF" if m == model.n_dof else "actuators"
                raise ValueError(f"{where}.amplitude: {len(disturbance.amplitude)} values for agent "
                                 f"{disturbance.agent}'s {m} {what} (give one value or {m})")
        out.append({"kind": _DISTURBANCE_KINDS[type(disturbance)], **asdict(disturbance)})
    return tuple(out)


def _disturbance(entry, where: str) -> Disturbance:
    """The disturbance of one scenario entry; ValueError naming where.<field>."""
    kinds = [kind for kind, need in _REQUIRED.items() if isinstance(entry, dict) and need[-1] in entry]
    if len(kinds) != 1:
        if isinstance(entry, dict) and not kinds:
            # A misspelt amplitude makes no kind: name it rather than what is missing.
            check_fields(entry, {k: doc for fields in DISTURBANCE_FIELDS.values() for k, doc in fields.items()}, where)
        raise ValueError(f"{where}: {_NEED}")
    kind = kinds[0]
    check_fields(entry, DISTURBANCE_FIELDS[kind], where, DISTURBANCE_NAMES[kind])
    missing = [name for name in _REQUIRED[kind] if name not in entry]
    if missing:
        raise ValueError(f"{where}.{missing[0]}: missing; {DISTURBANCE_NAMES[kind]} needs {', '.join(_REQUIRED[kind])}")
    # The classes' fields are the scenario's, with the times' unit in their names.
    args = {{"start": "start_s", "end": "end_s"}.get(name, name): value for name, value in entry.items()}
    try:
        return _DISTURBANCE_CLASSES[kind](**args)
    except ValueError as err:
        # ActuatorFault names the scenario's fields itself; the pulses name theirs by class.
        raise ValueError(f"{where}.{err}" if kind == "fault" else f"{where}: {err}") from None


def build_disturbances(resolved) -> list[Disturbance]:
    """The disturbances of `resolve_disturbances`'s fields."""
    out = []
    for fields in resolved:
        fields = dict(fields)
        out.append(_DISTURBANCE_CLASSES[fields.pop("kind")](**fields))
    return out


@dataclass(frozen=True)
class SimSpec:
    """What the sim integrates: every agent's plant, the disturbances, the integrator, the clock,
    and what it measures: `sensors`, per agent its encoders or None (the exact state); empty (a
    spec from before sensors) means none on any agent."""

    plants: tuple[PlantSpec, ...]
    disturbances: tuple[Mapping, ...]
    integrator: str
    substeps: int
    dt_ns: int
    steps: int
    mode: str
    lockstep_timeout: float
    # Realtime watch: the largest command delay (steps) the check found stable (None: unchecked),
    # and the share of a window of steps beyond it that makes the run DEGRADED.
    command_delay_limit: int | None = None
    delay_window_steps: int = 200
    delay_fraction: float = 0.05
    # Realtime safe reaction (scenario faults.hold_after_s): the sim holds every plant where it is
    # and fails the run once an agent's newest command is this old, or the watch above has found
    # too many commands too old for this long, rather than integrate a stale loop on.
    hold_after_s: float = 2.0
    sensors: tuple[EncoderSpec | None, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "plants", tuple(self.plants))
        object.__setattr__(self, "sensors", tuple(self.sensors))
        object.__setattr__(self, "disturbances", freeze(self.disturbances))

    @property
    def dt(self) -> float:
        return self.dt_ns * 1e-9


class PlantSet:
    """All agents' plants, their states, and one control period of integration.

    A model class that offers `batch(models)` (axes, mobile robots) is integrated as one stack: its
    plants' states are stacked row by row (agent order) and the integrator runs once on the stack,
    with the batch's elementwise acceleration. The others (arms: Pinocchio's dynamics are one model
    at a time) are integrated one by one. `q`, `v` and `applied` stay lists with one array per
    agent, which callers read and may rebind; a stacked agent's entries are rows of that step's new
    arrays, so a state kept from an earlier step is never overwritten.

    A batch that is `coupled` (the P-R-R manipulator: several agents' sliders are one mechanism)
    has rows that act on one another. What the per-agent questions of the start check need of a
    plant there, its inertia at a state, its bounds along a path, its parameters and its one-period
    Jacobians, depend on the other rows' states: `inertia`, `bounds`, `true_parameters` and
    `linearize` answer them for every agent, from the mechanism for a coupled one.

    `q`, `v` are the plants' true states. What the controllers see is `measured(i)`: the true
    state for an agent without a sensor, else what its `Encoder` read at the end of the last step
    (and the exact initial state at step 0).
    """

    def __init__(self, plants: list[Plant], pulses: list[Disturbance], integrator: str = "rk4",
                 substeps: int = 4, encoders: list[Encoder | None] | None = None):
        self.plants = plants
        self.pulses = [p for p in pulses if isinstance(p, EffortPulse)]
        self.faults = [p for p in pulses if isinstance(p, ActuatorFault)]
        # Per agent: its force pulses with the frame resolved to Pinocchio's index once.
        self.forces = [[(p, plant.model.frame_id(p.frame or plant.model.ee_frame)) for p in pulses
                        if isinstance(p, ForcePulse) and p.agent == i]
                       for i, plant in enumerate(plants, start=1)]
        self.integrate = INTEGRATORS[integrator]
        self.tangent = TANGENTS[integrator]
        self.substeps = substeps
        self.q = [p.q0.copy() for p in plants]
        self.v = [p.v0.copy() for p in plants]
        # The effort the drives delivered over the last period (sat(eta tau + d) at its start).
        self.applied = [np.zeros(p.n_effort) for p in plants]
        self.encoders = encoders or [None] * len(plants)
        self._encoded = [(i, e) for i, e in enumerate(self.encoders) if e is not None]
        stacks: dict[tuple[type, int], list[int]] = {}
        self._alone = []
        for i, plant in enumerate(plants):
            if hasattr(plant.model, "batch"):
                stacks.setdefault((type(plant.model), plant.n_dof), []).append(i)
            else:
                self._alone.append(i)
        # Per stack: its agents (0-based), its batch, and the (row, agent) pairs that have a fault or
        # an effort pulse at all, so that a step looks up eta and d only for those.
        self._stacks = [(rows, plants[rows[0]].model.batch([plants[i].model for i in rows]),
                         [(j, i) for j, i in enumerate(rows) if any(f.agent == i + 1 for f in self.faults)],
                         [(j, i) for j, i in enumerate(rows) if any(p.agent == i + 1 for p in self.pulses)])
                        for rows in stacks.values()]
        # Per agent of a coupled batch: (its stack's agents, its row there, the batch).
        self._coupled = {i: (rows, j, batch) for rows, batch, _, _ in self._stacks if getattr(batch, "coupled", False)
                         for j, i in enumerate(rows)}

    @classmethod
    def from_spec(cls, spec: SimSpec) -> "PlantSet":
        plants = [build_plant(p) for p in spec.plants]
        encoders = [None if s is None else Encoder(s, p.q0, p.v0, spec.dt) for s, p in zip(spec.sensors, plants)]
        return cls(plants, build_disturbances(spec.disturbances), spec.integrator, spec.substeps, encoders)

    def measured(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Agent i's (0-based) state as its controller sees it: (q, v), its encoders' reading (arrays
        they rewrite at the next step: copy to keep) or, without a sensor, the true state."""
        encoder = self.encoders[i]
        return (self.q[i], self.v[i]) if encoder is None else (encoder.q, encoder.v)

    def _inputs(self, i: int, t: float):
        """Agent i's (0-based) actuator efficiency, disturbance and active end-effector forces at t."""
        model = self.plants[i].model
        eta = efficiency_at(self.faults, i + 1, t) if self.faults else 1.0
        d = disturbance_at(self.pulses, i + 1, t, model.n_effort) if self.pulses else 0.0
        return eta, d, [(frame_id, np.array(p.force)) for p, frame_id in self.forces[i] if p.active(t)]

    def step(self, t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """Advance every plant from t to t + dt with its effort held (disturbances at t).

        A faulty agent's drives get eta tau (then + d, then saturated). An end-effector force is
        held over the period too; its joint torque J_v(q)^T f follows q at every integrator stage.
        The encoders read the new true positions (over the spec's period: `from_spec`'s dt).
        """
        for stack in self._stacks:
            self._step_stack(*stack, t, dt, efforts)
        for i in self._alone:
            model, tau = self.plants[i].model, efforts[i]
            eta, d, forces = self._inputs(i, t)
            if eta != 1.0:
                tau = eta * np.asarray(tau, dtype=float)
            self.applied[i] = np.array(model.applied_effort(tau, d), dtype=float, ndmin=1)
            if forces:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d, forces)
            else:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d)
            self.q[i], self.v[i] = self.integrate(accel, t, self.q[i], self.v[i], dt, self.substeps)
        for i, encoder in self._encoded:
            encoder.read(self.q[i])

    def _step_stack(self, rows: list[int], batch, faulted: list[tuple[int, int]], pulsed: list[tuple[int, int]],
                    t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """`step` for the agents `rows` of one batch: (m, n_effort) efforts, (m, n_dof) states."""
        m = len(rows)
        tau = np.array([efforts[i] for i in rows], dtype=float).reshape(m, batch.n_effort)
        for j, i in faulted:
            # With no fault active eta = 1, and 1.0 x == x exactly: the row is left as it was.
            tau[j] *= efficiency_at(self.faults, i + 1, t)
        d = 0.0
        if pulsed:
            d = np.zeros_like(tau)
            for j, i in pulsed:
                d[j] = disturbance_at(self.pulses, i + 1, t, batch.n_effort)
        u = batch.applied_effort(tau, d)
        q = np.array([self.q[i] for i in rows], dtype=float).reshape(m, batch.n_dof)
        v = np.array([self.v[i] for i in rows], dtype=float).reshape(m, batch.n_dof)
        q, v = self.integrate(batch.acceleration(u), t, q, v, dt, self.substeps)
        for i, u_i, q_i, v_i in zip(rows, u, q, v):
            self.applied[i], self.q[i], self.v[i] = u_i, q_i, v_i

    def diverged(self, k: int) -> str | None:
        """Why the plants' states after step k cannot go on (one is not finite), or None."""
        if np.isfinite(np.concatenate(self.q + self.v)).all():  # one check of every state, each step
            return None
        for _, batch, _, _ in self._stacks:
            if getattr(batch, "failure", None):
                return f"diverged at step {k}: {batch.failure}"
        for i, (q, v) in enumerate(zip(self.q, self.v), start=1):
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                return f"diverged at step {k}: the state of agent {i} is not finite (its plant blew up)"
        return None

    def linearize(self, t: float, dt: float, efforts: list[np.ndarray],
                  disturbed: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per agent, (Phi, Gamma) of the period from t at the current states with `efforts` held:
        d[q; v](t + dt) = Phi d[q; v](t) + Gamma d(tau) (Gamma: 2 n_dof x n_effort), exactly as
        `step` integrates (the drive unsaturated; without the disturbances and faults unless
        `disturbed`); the states are not changed."""
        out, coupled = [], {}
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            if i in self._coupled:
                rows, j, batch = self._coupled[i]
                if id(batch) not in coupled:
                    coupled[id(batch)] = self._linearize_coupled(rows, batch, t, dt, efforts, disturbed)
                phi, gamma = coupled[id(batch)]
                m = len(rows)
                out.append((phi[np.ix_([j, m + j], [j, m + j])], gamma[np.ix_([j, m + j], [j])]))
                continue
            model, (eta, d, forces) = plant.model, self._inputs(i, t) if disturbed else (1.0, 0.0, [])
            extra = (forces,) if forces else ()
            # The drives get eta tau; eta = 1 leaves every number as it was (1.0 x == x exactly).
            delivered = eta * np.asarray(tau, dtype=float)
            q, v = np.atleast_1d(self.q[i]).astype(float), np.atleast_1d(self.v[i]).astype(float)
            _, _, phi, gamma = self.tangent(
                lambda tk, qk, vk: np.atleast_1d(model.acceleration(tk, qk, vk, delivered, d, *extra)),
                lambda tk, qk, vk: _input_scaled(model.acceleration_jacobian(tk, qk, vk, delivered, d, *extra), eta),
                t, q, v, dt, self.substeps, model.n_effort)
            out.append((phi, gamma))
        return out


    def _linearize_coupled(self, rows: list[int], batch, t: float, dt: float, efforts, disturbed: bool):
        """(Phi, Gamma) of a coupled batch's whole period (2m x 2m, 2m x m: [q rows; v rows])."""
        inputs = [self._inputs(i, t) if disturbed else (1.0, 0.0, []) for i in rows]
        eta = np.array([e for e, _, _ in inputs])
        d = np.array([float(np.asarray(x).reshape(-1)[0]) for _, x, _ in inputs])
        u = eta * np.array([np.asarray(efforts[i], dtype=float).reshape(-1)[0] for i in rows]) + d
        q = np.array([self.q[i] for i in rows], dtype=float).reshape(-1)
        v = np.array([self.v[i] for i in rows], dtype=float).reshape(-1)
        accel = batch.acceleration(u.reshape(-1, 1))

        def jacobian(tk, qk, vk):
            a_q, a_v, a_u = batch.jacobian(qk, vk, u)
            return a_q, a_v, a_u * eta

        _, _, phi, gamma = self.tangent(lambda tk, qk, vk: accel(tk, qk, vk).reshape(-1), jacobian,
                                        t, q, v, dt, self.substeps, len(rows))
        return phi, gamma

    def inertia(self, i: int, q: list) -> np.ndarray:
        """Agent i's (0-based) inertia matrix with the agents at q (one array per agent)."""
        if i in self._coupled:
            rows, j, batch = self._coupled[i]
            return batch.inertia(np.array([q[k] for k in rows], dtype=float).reshape(-1))[j:j + 1, j:j + 1]
        return self.plants[i].model.inertia(q[i])

    def bounds(self, paths: list[np.ndarray]) -> list[dict]:
        """Per agent, its plant's bounds (`axis.MotionAxis.bounds`) along the agents' paths."""
        out, done = [None] * len(self.plants), {}
        for i, plant in enumerate(self.plants):
            if i in self._coupled:
                rows, j, batch = self._coupled[i]
                if id(batch) not in done:
                    done[id(batch)] = batch.bounds([paths[k] for k in rows])
                out[i] = done[id(batch)][j]
            else:
                out[i] = plant.model.bounds(paths[i])
        return out

    def true_parameters(self, i: int, regressor) -> np.ndarray:
        """Agent i's (0-based) own theta in `regressor`'s parameters, at the current states: for a
        coupled slider [H_ii, C] of the axis regressor (its diagonal inertia there)."""
        if i not in self._coupled:
            return self.plants[i].model.true_parameters(regressor)
        if regressor.name != "axis":
            raise ValueError(f"a slider of a coupled mechanism has no parameters in the {regressor.name} regressor")
        h = self.inertia(i, self.q)
        return np.array([float(h[0, 0]), self._coupled[i][2].mechanism.drive.C])


def _input_scaled(jacobians, eta: float):
    """(d acc/dq, d acc/dv, d acc/d(eta tau) eta): the input column per commanded effort."""
    a_q, a_v, a_u = jacobians
    return a_q, a_v, eta * a_u
