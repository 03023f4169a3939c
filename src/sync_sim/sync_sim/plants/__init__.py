"""Plant models and their integration (numpy only; no ROS).

`build_plant` turns one entry of a scenario's `agents` list into a plant with its initial state;
`PlantSet` integrates all agents' plants over one control period. The sim node and the in-process
reference both step through `PlantSet.step`, so they compute identical numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .axis import AxisParameters, MotionAxis, ch3_pcb_drill_axes
from .disturbances import EffortPulse, disturbance_at
from .integrators import step_rk4, step_semi_implicit_euler

AXIS_PRESETS: dict[str, AxisParameters] = dict(zip(("pcb_drill_x", "pcb_drill_y", "pcb_drill_z"),
                                                   ch3_pcb_drill_axes()))
INTEGRATORS = {"rk4": step_rk4, "semi_implicit_euler": step_semi_implicit_euler}


@dataclass
class Plant:
    """One agent's plant model and its initial state (q0, v0 per DOF)."""

    model: MotionAxis
    q0: np.ndarray
    v0: np.ndarray

    @property
    def n_dof(self) -> int:
        return self.model.n_dof

    @property
    def initial_q(self) -> list[float]:
        return self.q0.tolist()


def _vector(raw: dict, key: str, n_dof: int, path: str) -> np.ndarray:
    value = raw.get(key, [0.0] * n_dof)
    value = [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else value
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        a = np.array([np.nan])
    if a.shape != (n_dof,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{path}{key}: need {n_dof} finite number(s), got {value!r}")
    return a


def build_plant(raw: dict, path: str = "") -> Plant:
    """The plant of one scenario agent entry; raises ValueError naming the bad field by `path`."""
    if not isinstance(raw, dict):
        raise ValueError(f"{path.rstrip('.')}: expected a mapping with kind, plant, initial")
    kind = raw.get("kind")
    if kind != "axis":
        raise ValueError(f"{path}kind: {kind!r} is not one of 'axis'")
    plant = raw.get("plant")
    if isinstance(plant, str):
        if plant not in AXIS_PRESETS:
            raise ValueError(f"{path}plant: unknown preset {plant!r}; presets: {', '.join(AXIS_PRESETS)}")
        params = AXIS_PRESETS[plant]
    elif isinstance(plant, dict):
        try:
            params = AxisParameters(**plant)
        except TypeError as err:
            raise ValueError(f"{path}plant: {err}") from None
        except ValueError as err:
            raise ValueError(f"{path}plant: {err}") from None
    else:
        raise ValueError(f"{path}plant: a preset name ({', '.join(AXIS_PRESETS)}) or a mapping of AxisParameters")
    model = MotionAxis(params)
    initial = raw.get("initial") or {}
    if not isinstance(initial, dict):
        raise ValueError(f"{path}initial: expected a mapping {{q: ..., v: ...}}")
    return Plant(model, _vector(initial, "q", model.n_dof, f"{path}initial."),
                 _vector(initial, "v", model.n_dof, f"{path}initial."))


def build_disturbances(raw: list, n: int) -> list[EffortPulse]:
    """The scenario's `disturbances` list: {agent (1..n), start, end (s), amplitude (effort units)}."""
    if not isinstance(raw, list):
        raise ValueError("disturbances: expected a list of {agent, start, end, amplitude}")
    pulses = []
    for j, d in enumerate(raw):
        where = f"disturbances.{j}"
        try:
            pulses.append(EffortPulse(agent=d["agent"], start_s=d["start"], end_s=d["end"], amplitude=d["amplitude"]))
        except (KeyError, TypeError) as err:
            raise ValueError(f"{where}: missing {err}; need agent, start, end, amplitude") from None
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None
        if pulses[-1].agent > n:
            raise ValueError(f"{where}.agent: {pulses[-1].agent} outside 1..{n}")
    return pulses


class PlantSet:
    """All agents' plants, their states, and one control period of integration."""

    def __init__(self, plants: list[Plant], pulses: list[EffortPulse], integrator: str = "rk4", substeps: int = 4):
        self.plants = plants
        self.pulses = pulses
        self.integrate = INTEGRATORS[integrator]
        self.substeps = substeps
        self.q = [p.q0.copy() for p in plants]
        self.v = [p.v0.copy() for p in plants]
        # The effort the drive delivered over the last period (sat(tau + d) at its start).
        self.applied = [np.zeros(p.n_dof) for p in plants]

    @classmethod
    def from_scenario(cls, raw: dict) -> "PlantSet":
        agents = raw["agents"]
        sim = raw.get("sim") or {}
        return cls([build_plant(a, f"agents.{i}.") for i, a in enumerate(agents)],
                   build_disturbances(raw.get("disturbances") or [], len(agents)),
                   sim.get("integrator", "rk4"), int(sim.get("substeps", 4)))

    def step(self, t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """Advance every plant from t to t + dt with its effort held (disturbances at t)."""
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            model = plant.model
            d = disturbance_at(self.pulses, i + 1, t, model.n_dof) if self.pulses else 0.0
            self.applied[i] = np.array([model.applied_current(tau, d)])
            self.q[i], self.v[i] = self.integrate(
                lambda tk, q, v: model.acceleration(tk, q, v, tau, d), t, self.q[i], self.v[i], dt, self.substeps)
