"""Plant models and their integration (numpy and Pinocchio only; no ROS).

A scenario's agent entry is resolved into a `PlantSpec` by its kind (`PLANT_KINDS`: `axis` in
axis.py, `arm` in arm.py; a new kind is a new module registering itself, imported below);
`SimSpec` holds every plant of a run with the disturbances and the integrator, and `PlantSet`
integrates all of them over one control period. The sim node and the in-process reference both
step through `PlantSet.step`, so they compute identical numbers.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from sync_control.core.specs import freeze

from . import arm, axis  # noqa: F401  (plant kind registration)
from .arm import Manipulator, Payload, planar_arm_urdf, read_urdf
from .axis import AXIS_PRESETS, AxisParameters, MotionAxis, ch3_pcb_drill_axes, ch4_cnc_table_axes
from .base import PLANT_KINDS, Plant, PlantSpec, build_plant, resolve_plant
from .disturbances import EffortPulse, ForcePulse, disturbance_at
from .integrators import step_rk4, step_rk4_tangent, step_semi_implicit_euler, step_semi_implicit_euler_tangent

INTEGRATORS = {"rk4": step_rk4, "semi_implicit_euler": step_semi_implicit_euler}
TANGENTS = {"rk4": step_rk4_tangent, "semi_implicit_euler": step_semi_implicit_euler_tangent}

__all__ = ["AXIS_PRESETS", "AxisParameters", "EffortPulse", "ForcePulse", "INTEGRATORS", "Manipulator", "MotionAxis",
           "PLANT_KINDS", "Payload", "Plant", "PlantSet", "PlantSpec", "SimSpec", "TANGENTS", "build_disturbances", "build_plant", "ch3_pcb_drill_axes",
           "ch4_cnc_table_axes", "planar_arm_urdf", "read_urdf", "resolve_disturbances", "resolve_plant"]


def resolve_disturbances(raw: list, plants: list[Plant]) -> tuple[dict, ...]:
    """The scenario's `disturbances` list, checked against the agents' plants, as pulse fields.

    Each entry is an effort pulse {agent (1..n), start, end (s), amplitude (effort units, one value
    or one per DOF)} or, on an arm, a force pulse {agent, start, end, force: [fx, fy, fz] (N,
    world-aligned), frame (default: the arm's ee_frame)}.
    """
    if not isinstance(raw, list):
        raise ValueError("disturbances: expected a list of {agent, start, end, amplitude or force}")
    n = len(plants)
    pulses = []
    for j, d in enumerate(raw):
        where = f"disturbances.{j}"
        if not isinstance(d, dict) or ("amplitude" in d) == ("force" in d):
            raise ValueError(f"{where}: need agent, start, end and either amplitude (effort) or force (arm)")
        try:
            if "force" in d:
                pulse = ForcePulse(agent=d["agent"], start_s=d["start"], end_s=d["end"], force=d["force"],
                                   frame=d.get("frame"))
            else:
                pulse = EffortPulse(agent=d["agent"], start_s=d["start"], end_s=d["end"], amplitude=d["amplitude"])
        except KeyError as err:
            raise ValueError(f"{where}: missing {err}; need agent, start, end, amplitude or force") from None
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None
        if pulse.agent > n:
            raise ValueError(f"{where}.agent: {pulse.agent} outside 1..{n}")
        model = plants[pulse.agent - 1].model
        if isinstance(pulse, ForcePulse):
            if not isinstance(model, Manipulator):
                raise ValueError(f"{where}.force: agent {pulse.agent} is not an arm; force pulses act on arms")
            if pulse.frame is not None:
                model.frame_id(pulse.frame, f"{where}.frame")
        elif isinstance(pulse.amplitude, tuple) and len(pulse.amplitude) != model.n_dof:
            raise ValueError(f"{where}.amplitude: {len(pulse.amplitude)} values for agent {pulse.agent}'s "
                             f"{model.n_dof} DOF (give one value or {model.n_dof})")
        pulses.append({"kind": "force" if isinstance(pulse, ForcePulse) else "effort", **asdict(pulse)})
    return tuple(pulses)


def build_disturbances(resolved) -> list[EffortPulse | ForcePulse]:
    """The pulses of `resolve_disturbances`'s fields."""
    pulses = []
    for fields in resolved:
        fields = dict(fields)
        pulses.append((ForcePulse if fields.pop("kind") == "force" else EffortPulse)(**fields))
    return pulses


@dataclass(frozen=True)
class SimSpec:
    """What the sim integrates: every agent's plant, the disturbances, the integrator, the clock."""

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

    def __post_init__(self) -> None:
        object.__setattr__(self, "plants", tuple(self.plants))
        object.__setattr__(self, "disturbances", freeze(self.disturbances))

    @property
    def dt(self) -> float:
        return self.dt_ns * 1e-9


class PlantSet:
    """All agents' plants, their states, and one control period of integration."""

    def __init__(self, plants: list[Plant], pulses: list[EffortPulse | ForcePulse], integrator: str = "rk4",
                 substeps: int = 4):
        self.plants = plants
        self.pulses = [p for p in pulses if isinstance(p, EffortPulse)]
        # Per agent: its force pulses with the frame resolved to Pinocchio's index once.
        self.forces = [[(p, plant.model.frame_id(p.frame or plant.model.ee_frame)) for p in pulses
                        if isinstance(p, ForcePulse) and p.agent == i]
                       for i, plant in enumerate(plants, start=1)]
        self.integrate = INTEGRATORS[integrator]
        self.tangent = TANGENTS[integrator]
        self.substeps = substeps
        self.q = [p.q0.copy() for p in plants]
        self.v = [p.v0.copy() for p in plants]
        # The effort the drive delivered over the last period (sat(tau + d) at its start).
        self.applied = [np.zeros(p.n_dof) for p in plants]

    @classmethod
    def from_spec(cls, spec: SimSpec) -> "PlantSet":
        return cls([build_plant(p) for p in spec.plants], build_disturbances(spec.disturbances),
                   spec.integrator, spec.substeps)

    def _inputs(self, i: int, t: float):
        """Agent i's (0-based) disturbance and active end-effector forces at t."""
        model = self.plants[i].model
        d = disturbance_at(self.pulses, i + 1, t, model.n_dof) if self.pulses else 0.0
        return d, [(frame_id, np.array(p.force)) for p, frame_id in self.forces[i] if p.active(t)]

    def step(self, t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """Advance every plant from t to t + dt with its effort held (disturbances at t).

        An end-effector force is held over the period too; its joint torque J_v(q)^T f follows q
        at every integrator stage.
        """
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            model = plant.model
            d, forces = self._inputs(i, t)
            self.applied[i] = np.array(model.applied_effort(tau, d), dtype=float, ndmin=1)
            if forces:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d, forces)
            else:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d)
            self.q[i], self.v[i] = self.integrate(accel, t, self.q[i], self.v[i], dt, self.substeps)

    def diverged(self, k: int) -> str | None:
        """Why the plants' states after step k cannot go on (one is not finite), or None."""
        for i, (q, v) in enumerate(zip(self.q, self.v), start=1):
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                return f"diverged at step {k}: the state of agent {i} is not finite (its plant blew up)"
        return None

    def linearize(self, t: float, dt: float, efforts: list[np.ndarray],
                  disturbed: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per agent, (Phi, Gamma) of the period from t at the current states with `efforts` held:
        d[q; v](t + dt) = Phi d[q; v](t) + Gamma d(tau), exactly as `step` integrates (the drive
        unsaturated; without the disturbances unless `disturbed`); the states are not changed."""
        out = []
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            model, (d, forces) = plant.model, self._inputs(i, t) if disturbed else (0.0, [])
            extra = (forces,) if forces else ()
            q, v = np.atleast_1d(self.q[i]).astype(float), np.atleast_1d(self.v[i]).astype(float)
            _, _, phi, gamma = self.tangent(
                lambda tk, qk, vk: np.atleast_1d(model.acceleration(tk, qk, vk, tau, d, *extra)),
                lambda tk, qk, vk: model.acceleration_jacobian(tk, qk, vk, tau, d, *extra),
                t, q, v, dt, self.substeps, model.n_dof)
            out.append((phi, gamma))
        return out
