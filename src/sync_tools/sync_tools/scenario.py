"""Scenario files: load, override (--set), validate, and split into per-node parameters.

A scenario is a YAML mapping (format in the README). Validation happens here, before any process
starts, and reports the first bad field by its dotted path. Each section is validated by the
package that owns it (plans by sync_control.core, plants by sync_sim.plants), so the nodes and the
launcher share one definition of what is valid.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from sync_control.core.laws import LAWS, SynchronizationLaw, build_law
from sync_control.core.manipulator_laws import build_model
from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plan import BackAndForth, LinePlan, WaypointPlan, build_plan, repeat_plan
from sync_control.core.ring import RingTopology
from sync_control.core.tasks import CartesianSpace
from sync_control.core.timebase import step_time
from sync_sim.plants import Plant, build_disturbances, build_plant

MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold", "virtual")
TOP_LEVEL = {"name", "description", "mode", "dt", "duration", "topology", "agents", "law", "plan",
             "disturbances", "sim", "faults", "lockstep_timeout"}


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file and the field."""


def _number(raw: dict, key: str, low: float, high: float, default=None, path: str = "") -> float:
    value = raw.get(key, default)
    where = f"{path}{key}"
    if value is None:
        raise ScenarioError(f"{where}: missing (a number in [{low}, {high}])")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where}: expected a finite number, got {value!r}")
    if not low <= value <= high:
        raise ScenarioError(f"{where}: {value} outside the allowed range [{low}, {high}]")
    return float(value)


def _choice(raw: dict, key: str, choices, default, path: str = "") -> str:
    value = raw.get(key, default)
    if value not in choices:
        raise ScenarioError(f"{path}{key}: {value!r} is not one of {', '.join(map(str, choices))}")
    return value


def apply_override(raw: dict, assignment: str) -> None:
    """Apply one `dotted.key=value` (value parsed as YAML; list indices are 0-based integers)."""
    key, sep, text = assignment.partition("=")
    if not sep or not key:
        raise ScenarioError(f"--set {assignment!r}: expected dotted.key=value")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ScenarioError(f"--set {assignment!r}: value is not valid YAML ({err})") from None
    parts = key.split(".")
    node = raw
    for depth, part in enumerate(parts[:-1]):
        where = ".".join(parts[:depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ScenarioError(f"--set {key}: {where} is not an index of a list of {len(node)}")
            node = node[int(part)]
        elif isinstance(node, dict):
            node = node.setdefault(part, {})
        else:
            raise ScenarioError(f"--set {key}: {where} is not a mapping or list")
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise ScenarioError(f"--set {key}: {last} is not an index of a list of {len(node)}")
        node[int(last)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"--set {key}: parent is not a mapping or list")


@dataclass
class Scenario:
    """A validated scenario and the core objects it describes."""

    raw: dict
    name: str
    mode: str
    dt: float
    duration: float
    topology: RingTopology
    law_name: str
    lockstep_timeout: float
    stale_after_steps: int
    fault_policy: str

    @property
    def n(self) -> int:
        return self.topology.n

    @property
    def dt_ns(self) -> int:
        return round(self.dt * 1e9)

    @property
    def steps(self) -> int:
        """Number of control steps k = 0 .. steps-1."""
        return round(self.duration / self.dt)

    def plants(self) -> list[Plant]:
        return [build_plant(a, f"agents.{i}.") for i, a in enumerate(self.raw["agents"])]

    def initial_positions(self) -> list[float]:
        return [q for p in self.plants() for q in p.initial_q]

    def plan(self) -> LinePlan | WaypointPlan | BackAndForth:
        return repeat_plan(build_plan(self.raw["plan"], self.initial_positions()), self.raw["plan"])

    def gains(self, index: int) -> dict:
        """Gains of agent `index` (1-based): law.gains, overridden by agents[i-1].gains."""
        gains = dict(self.raw["law"].get("gains") or {})
        gains.update(self.raw["agents"][index - 1].get("gains") or {})
        return gains

    def law_model(self, index: int, plant: Plant) -> dict | None:
        """The manipulator model config of agent `index`: law.model, overridden by agents[i-1].model.

        `base: auto` (Cartesian task) places the robot's base so that its frame starts on the
        plan's first point: base = x^d(0) - x(q_0) in the task axes (book Table 5.2: the bases are
        where the tools start). None for laws without a model.
        """
        config = dict(self.raw["law"].get("model") or {})
        config.update(self.raw["agents"][index - 1].get("model") or {})
        if not config:
            return None
        if config.get("base") == "auto":
            if config.get("task") != "cartesian" or not plant.robot_description:
                raise ValueError(f"agents.{index - 1}.model.base: auto needs task cartesian on an arm")
            try:
                task = CartesianSpace(pin.buildModelFromXML(plant.robot_description), config.get("frame"),
                                      config.get("axes", list(range(plant.n_dof))))
            except (TypeError, ValueError) as err:
                raise ValueError(f"law.model.{err}") from None
            x0, _ = task.update(plant.q0, np.zeros(plant.n_dof))
            base = np.zeros(3)
            base[task.axes] = self.plan().desired(index, 0.0).x - x0
            config["base"] = base.tolist()
        return config

    def law(self, index: int, plant: Plant) -> SynchronizationLaw:
        """Agent `index`'s law, built exactly as its controller node builds it."""
        config = self.law_model(index, plant)
        model = None if config is None else build_model(config, plant.robot_description, plant.n_dof)
        return build_law(self.law_name, index, self.topology, plant.n_dof, self.gains(index),
                         dt=step_time(1, self.dt_ns), model=model)

    def laws(self) -> list[SynchronizationLaw]:
        return [self.law(i, p) for i, p in enumerate(self.plants(), start=1)]

    def task_unit(self) -> str:
        """The unit of the agents' task coordinates (x^d, e, and eps for c = 1): "rad" or "m".

        An axis is in motor rad or carriage m (its position_unit); an arm in joint rad, or m for a
        Cartesian task. "state units" if the agents differ.
        """
        units = set()
        for i, plant in enumerate(self.plants(), start=1):
            if plant.robot_description is None:
                units.add("m" if plant.model.params.position_unit == "carriage_m" else "rad")
            else:
                units.add("m" if (self.law_model(i, plant) or {}).get("task") == "cartesian" else "rad")
        return units.pop() if len(units) == 1 else "state units"

    def disturbances(self):
        return build_disturbances(self.raw.get("disturbances") or [], self.plants())

    def integrator(self) -> tuple[str, int]:
        sim = self.raw.get("sim") or {}
        return sim.get("integrator", "rk4"), int(sim.get("substeps", 4))


def validate(raw: dict) -> Scenario:
    """Check every field; returns the Scenario or raises ScenarioError naming the first bad field."""
    if not isinstance(raw, dict):
        raise ScenarioError("the scenario must be a YAML mapping")
    unknown = sorted(set(raw) - TOP_LEVEL)
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown field; allowed: {', '.join(sorted(TOP_LEVEL))}")
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise ScenarioError("name: missing (a non-empty string)")
    mode = _choice(raw, "mode", MODES, "lockstep")
    dt = _number(raw, "dt", 1e-5, 0.1)
    duration = _number(raw, "duration", dt, 3600.0)
    topology_raw = raw.get("topology") or {}
    if not isinstance(topology_raw.get("closed", True), bool):
        raise ScenarioError("topology.closed: expected true (closed ring) or false (open chain)")
    agents = raw.get("agents")
    if not isinstance(agents, list) or len(agents) < 2:
        raise ScenarioError("agents: need a list of at least 2 agents")
    topology = RingTopology(len(agents), topology_raw.get("closed", True))
    law_raw = raw.get("law")
    if not isinstance(law_raw, dict) or not isinstance(law_raw.get("gains", {}), dict):
        raise ScenarioError("law: need a mapping with name and gains")
    faults = raw.get("faults") or {}
    stale = _number(faults, "stale_after_steps", 1, 1e6, 10, "faults.")
    scenario = Scenario(
        raw=raw, name=name, mode=mode, dt=dt, duration=duration, topology=topology,
        law_name=law_raw.get("name"), lockstep_timeout=_number(raw, "lockstep_timeout", 0.1, 600.0, 10.0),
        stale_after_steps=int(stale), fault_policy=_choice(faults, "policy", FAULT_POLICIES, "hold", "faults."))
    sim = raw.get("sim") or {}
    _choice(sim, "integrator", ("rk4", "semi_implicit_euler"), "rk4", "sim.")
    _number(sim, "substeps", 1, 100, 4, "sim.")
    try:
        scenario.plants()
        scenario.plan()
        laws = scenario.laws()
        scenario.disturbances()
    except ValueError as err:
        raise ScenarioError(str(err)) from None
    _check_ring_uniform(scenario, laws)
    return scenario


def _check_ring_uniform(scenario: Scenario, laws: list[SynchronizationLaw]) -> None:
    """Refuse agents whose ring-uniform gains differ: the Ch.4-5 proofs need equal beta, Lambda, K_eps."""
    uniform = [spec.name for spec in LAWS[scenario.law_name].parameters if spec.ring_uniform]
    values = {i: {name: getattr(law.gains, name) for name in uniform} for i, law in enumerate(laws, start=1)}
    found = ring_uniform_mismatch(values)
    if found is not None:
        name, i = found
        raise ScenarioError(
            f"agents.{i - 1}.gains.{name}: {values[i][name].tolist()} differs from agent 1's "
            f"{values[1][name].tolist()}; the stability proof (Theorems 4.1, 5.1) needs "
            f"{', '.join(uniform)} equal on every agent")


def load(path: str | Path, overrides: list[str] = ()) -> Scenario:
    """Read, override and validate a scenario file; errors are prefixed with the file name."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except yaml.YAMLError as err:
        raise ScenarioError(f"{path}: not valid YAML ({err})") from None
    raw = copy.deepcopy(raw)
    try:
        for assignment in overrides:
            apply_override(raw, assignment)
        return validate(raw)
    except ScenarioError as err:
        raise ScenarioError(f"{path}: {err}") from None
