"""Plant models and their integration (numpy only; no ROS).

`build_plant` turns one entry of a scenario's `agents` list into a plant with its initial state;
`PlantSet` integrates all agents' plants over one control period. The sim node and the in-process
reference both step through `PlantSet.step`, so they compute identical numbers.

Every plant model offers `n_dof`, `applied_effort(tau, d)` (what the drive delivers, recorded as
JointState.effort) and `acceleration(t, q, v, tau, d)`; a `Manipulator` also takes the active
end-effector forces, `acceleration(t, q, v, tau, d, forces)`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import Manipulator, Payload, planar_arm_urdf, read_urdf
from .axis import AxisParameters, MotionAxis, ch3_pcb_drill_axes, ch4_cnc_table_axes
from .disturbances import EffortPulse, ForcePulse, disturbance_at
from .integrators import step_rk4, step_semi_implicit_euler

AXIS_PRESETS: dict[str, AxisParameters] = {
    **dict(zip(("pcb_drill_x", "pcb_drill_y", "pcb_drill_z"), ch3_pcb_drill_axes())),
    **dict(zip(("cnc_table_x", "cnc_table_y"), ch4_cnc_table_axes())),
}
INTEGRATORS = {"rk4": step_rk4, "semi_implicit_euler": step_semi_implicit_euler}
KINDS = ("axis", "arm")
ARM_OPTIONS = ("gravity", "viscous", "coulomb", "coulomb_velocity", "torque_limit", "payload", "ee_frame")
ARM_FIELDS = ("urdf", "model", "lengths", "masses") + ARM_OPTIONS


@dataclass
class Plant:
    """One agent's plant model and its initial state (q0, v0 per DOF).

    robot_description is the URDF XML an arm was built from (None for an axis): the sim publishes
    it and the launcher hands it to the controller.
    """

    model: MotionAxis | Manipulator
    q0: np.ndarray
    v0: np.ndarray
    robot_description: str | None = None

    @property
    def n_dof(self) -> int:
        return self.model.n_dof

    @property
    def initial_q(self) -> list[float]:
        return self.q0.tolist()

    def joint_names(self, index: int) -> list[str]:
        """JointState names of agent `index` (1-based): the URDF's joints, or agent_<i>_joint_<j>."""
        if self.robot_description is not None:
            return list(self.model.joint_names)
        return [f"agent_{index}_joint_{j + 1}" for j in range(self.n_dof)]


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


def _arm_urdf(plant: dict, path: str) -> str:
    """The URDF XML of an arm entry: a shipped name or file (`urdf`) or a generated model."""
    if ("urdf" in plant) == ("model" in plant):
        raise ValueError(f"{path}plant: give either urdf (a shipped name or a .urdf path) or model: planar_arm")
    try:
        if "urdf" in plant:
            if "lengths" in plant or "masses" in plant:
                raise ValueError("lengths: only with model: planar_arm")
            return read_urdf(plant["urdf"])
        if plant["model"] != "planar_arm":
            raise ValueError(f"model: {plant['model']!r} is not one of 'planar_arm'")
        if "lengths" not in plant or "masses" not in plant:
            raise ValueError("lengths: model planar_arm needs lengths and masses (one per link)")
        return planar_arm_urdf(plant["lengths"], plant["masses"])
    except ValueError as err:
        raise ValueError(f"{path}plant.{err}") from None


def _build_arm(plant, path: str) -> tuple[Manipulator, str]:
    if not isinstance(plant, dict):
        raise ValueError(f"{path}plant: an arm needs a mapping with urdf (or model: planar_arm) and options")
    unknown = sorted(set(plant) - set(ARM_FIELDS))
    if unknown:
        raise ValueError(f"{path}plant.{unknown[0]}: unknown field; allowed: {', '.join(ARM_FIELDS)}")
    xml = _arm_urdf(plant, path)
    options = {k: plant[k] for k in ARM_OPTIONS if k in plant}
    try:
        if "payload" in options:
            payload = options["payload"]
            if not isinstance(payload, dict) or not set(payload) <= {"mass", "frame", "offset", "inertia"}:
                raise ValueError(f"payload: need a mapping with mass and optional frame, offset, inertia, got {payload!r}")
            if "mass" not in payload:
                raise ValueError("payload.mass: missing (kg, > 0)")
            options["payload"] = Payload(**payload)
        return Manipulator(xml, **options), xml
    except ValueError as err:
        raise ValueError(f"{path}plant.{err}") from None


def _build_axis(plant, path: str) -> MotionAxis:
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
    return MotionAxis(params)


def build_plant(raw: dict, path: str = "") -> Plant:
    """The plant of one scenario agent entry; raises ValueError naming the bad field by `path`."""
    if not isinstance(raw, dict):
        raise ValueError(f"{path.rstrip('.')}: expected a mapping with kind, plant, initial")
    kind = raw.get("kind")
    if kind not in KINDS:
        raise ValueError(f"{path}kind: {kind!r} is not one of {', '.join(map(repr, KINDS))}")
    if kind == "arm":
        model, description = _build_arm(raw.get("plant"), path)
    else:
        model, description = _build_axis(raw.get("plant"), path), None
    initial = raw.get("initial") or {}
    if not isinstance(initial, dict):
        raise ValueError(f"{path}initial: expected a mapping {{q: ..., v: ...}}")
    return Plant(model, _vector(initial, "q", model.n_dof, f"{path}initial."),
                 _vector(initial, "v", model.n_dof, f"{path}initial."), description)


def build_disturbances(raw: list, plants: list[Plant]) -> list[EffortPulse | ForcePulse]:
    """The scenario's `disturbances` list, checked against the agents' plants.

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
        pulses.append(pulse)
    return pulses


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
        self.substeps = substeps
        self.q = [p.q0.copy() for p in plants]
        self.v = [p.v0.copy() for p in plants]
        # The effort the drive delivered over the last period (sat(tau + d) at its start).
        self.applied = [np.zeros(p.n_dof) for p in plants]

    @classmethod
    def from_scenario(cls, raw: dict) -> "PlantSet":
        plants = [build_plant(a, f"agents.{i}.") for i, a in enumerate(raw["agents"])]
        sim = raw.get("sim") or {}
        return cls(plants, build_disturbances(raw.get("disturbances") or [], plants),
                   sim.get("integrator", "rk4"), int(sim.get("substeps", 4)))

    def step(self, t: float, dt: float, efforts: list[np.ndarray]) -> None:
        """Advance every plant from t to t + dt with its effort held (disturbances at t).

        An end-effector force is held over the period too; its joint torque J_v(q)^T f follows q
        at every integrator stage.
        """
        for i, (plant, tau) in enumerate(zip(self.plants, efforts)):
            model = plant.model
            d = disturbance_at(self.pulses, i + 1, t, model.n_dof) if self.pulses else 0.0
            self.applied[i] = np.array(model.applied_effort(tau, d), dtype=float, ndmin=1)
            forces = [(frame_id, np.array(p.force)) for p, frame_id in self.forces[i] if p.active(t)]
            if forces:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d, forces)
            else:
                accel = lambda tk, q, v: model.acceleration(tk, q, v, tau, d)
            self.q[i], self.v[i] = self.integrate(accel, t, self.q[i], self.v[i], dt, self.substeps)
