"""Scenario files: load, override (--set), validate, and resolve into one spec per node.

A scenario is a YAML mapping (format in the README). It is read and checked once, here, before
any process starts; the first bad field is reported by its dotted path. Each section is checked
by the package that owns it (plans and laws by sync_control.core, plants by sync_sim.plants), and
resolved into the `RunSpec`: the sim's `SimSpec`, the planner's `PlannerSpec` and every agent's
`AgentSpec`, with every default explicit. Nodes and the in-process reference start from those.

    from sync_tools.scenario import load
    from sync_tools.reference import run_reference
    run = run_reference(load("scenarios/ch3_tracking_sync.yaml", ["law.gains.alpha=0.3"]))
"""
from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from sync_control.core.laws import LAWS, build_law
from sync_control.core.guarantees import CheckSpec
from sync_control.core.monitor import MonitorSpec
from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plan import build_plan
from sync_control.core.specs import AgentSpec, PlannerSpec, freeze, from_data, read_json, write_json
from sync_control.core.supervision import SupervisionSpec
from sync_control.core.topology import Topology
from sync_control.core.urdf import robot_model
from sync_sim.plants import Plant, SimSpec, resolve_disturbances, resolve_plant

MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold", "virtual")
INTEGRATORS = ("rk4", "semi_implicit_euler")
TOP_LEVEL = {"name", "description", "mode", "dt", "duration", "topology", "agents", "law", "plan",
             "disturbances", "sim", "faults", "lockstep_timeout", "allow_unproven", "check", "monitor",
             "supervision"}
LAW_FIELDS = {"name", "gains", "model", "normalize_alpha"}
CHECK_FIELDS = {"points", "horizon", "neighbour_delay_steps", "command_delay_steps", "max_delay_steps"}
MONITOR_FIELDS = {"window_steps", "max_limit_reversals", "error_bound", "delay_fraction"}
SUPERVISION_FIELDS = {"error_bound", "error_time_s", "silence_s", "lookahead_steps", "min_live"}
UNKNOWN_UNIT = "state units"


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


def _mapping(raw: dict, key: str, path: str = "") -> dict:
    value = raw.get(key) or {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{path}{key}: expected a mapping, got {value!r}")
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


@dataclass(frozen=True)
class CheckSettings:
    """The scenario's `check` section: operating points of the sampled-loop check, the in-process
    run's horizon (s; None: the plan's, see `check.prepare`), the delays (steps) the run must
    tolerate (realtime; lockstep has none): of neighbour data (default 1: a neighbour's signal of
    the same step has usually not arrived yet) and of commands (default 0: a command that arrives
    within the period is applied at the next tick), and how far the delay scans go."""

    points: int = 24
    horizon: float | None = None
    neighbour_delay_steps: int = 0
    command_delay_steps: int = 0
    max_delay_steps: int = 4


@dataclass(frozen=True)
class RunSpec:
    """A checked scenario resolved into the specs of its nodes; `scenario` is the raw mapping.

    `check` holds what the start check computed (`check.prepare`), for the nodes' live checks;
    None before it ran."""

    name: str
    description: str
    mode: str
    dt_ns: int
    steps: int
    lockstep_timeout: float
    sim: SimSpec
    planner: PlannerSpec
    agents: tuple[AgentSpec, ...]
    scenario: Mapping
    allow_unproven: tuple[str, ...] = ()
    check_settings: CheckSettings = CheckSettings()
    check: CheckSpec | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))
        object.__setattr__(self, "scenario", freeze(self.scenario))

    @property
    def n(self) -> int:
        return len(self.agents)

    @property
    def dt(self) -> float:
        return self.dt_ns * 1e-9

    @property
    def topology(self) -> Topology:
        return self.planner.ring()

    @property
    def coupled_dof(self) -> int | None:
        """How many leading DOF of e and w the ring couples (`coupled_dof`)."""
        return coupled_dof(p.kind for p in self.sim.plants)

    @property
    def unit(self) -> str:
        """The agents' task unit ("rad" or "m"; UNKNOWN_UNIT if the agents differ)."""
        units = {a.unit for a in self.agents}
        return units.pop() if len(units) == 1 else UNKNOWN_UNIT

    def write(self, path: Path) -> None:
        """The run spec file every node reads its section of (JSON, floats exact)."""
        write_json(path, self)

    @classmethod
    def read(cls, path: Path) -> "RunSpec":
        return from_data(cls, read_json(path))


def _float_gains(gains: dict) -> dict:
    """Gains as doubles (YAML integers like k_r: [80, 80, 100] would declare integer parameters)."""
    return {k: ([float(x) for x in v] if isinstance(v, (list, tuple)) else float(v)) if not isinstance(v, bool) else v
            for k, v in gains.items()}


def _agent_gains(raw: dict, i: int) -> dict:
    """law.gains, overridden by agents[i].gains (0-based i)."""
    gains = dict(_mapping(raw["law"], "gains", "law."))
    gains.update(_mapping(raw["agents"][i], "gains", f"agents.{i}."))
    return gains


def _agent_model(raw: dict, i: int) -> dict:
    """law.model, overridden by agents[i].model (0-based i)."""
    config = dict(_mapping(raw["law"], "model", "law."))
    config.update(_mapping(raw["agents"][i], "model", f"agents.{i}."))
    return config


def _unit(law, plant: Plant, model_config: dict | None, robot) -> str:
    """The agent's task unit: the law's task coordinates' (Cartesian: m) or else the plant's state unit."""
    return law.task_unit(model_config, robot, plant.n_dof) or plant.model.unit


def _section(raw: dict, key: str, fields: set) -> dict:
    section = _mapping(raw, key)
    unknown = sorted(set(section) - fields)
    if unknown:
        raise ScenarioError(f"{key}.{unknown[0]}: unknown field; allowed: {', '.join(sorted(fields))}")
    return section


ALLOWABLE = ("Theorem", "sampled loop", "in-process run")


def _allow_unproven(value) -> tuple[str, ...]:
    """allow_unproven: false, true (every violation may stand), or a list of what may: theorem names
    ("Theorem 3.2"), "sampled loop", "in-process run" (each a prefix of the violations it allows)."""
    if value is False:
        return ()
    if value is True:
        return ("",)
    if isinstance(value, list) and value and all(isinstance(v, str) and v.startswith(ALLOWABLE) for v in value):
        return tuple(value)
    raise ScenarioError(f"allow_unproven: expected true, false or a list of theorem names ('Theorem 3.2'), "
                        f"'sampled loop', 'in-process run'; got {value!r}")


def _check_settings(raw: dict, mode: str, dt: float) -> CheckSettings:
    check = _section(raw, "check", CHECK_FIELDS)
    horizon = check.get("horizon")
    if horizon is not None:
        horizon = _number(check, "horizon", 10 * dt, 3600.0, path="check.")
    realtime = mode == "realtime"
    delays = [int(_number(check, key, 0, 50, default if realtime else 0, "check."))
              for key, default in (("neighbour_delay_steps", 1), ("command_delay_steps", 0))]
    for key, d in zip(("neighbour_delay_steps", "command_delay_steps"), delays):
        if d and not realtime:
            raise ScenarioError(f"check.{key}: lockstep runs have no delay; only mode realtime takes one")
    return CheckSettings(points=int(_number(check, "points", 1, 500, 24, "check.")), horizon=horizon,
                         neighbour_delay_steps=delays[0], command_delay_steps=delays[1],
                         max_delay_steps=int(_number(check, "max_delay_steps", max(delays), 50, max(4, *delays),
                                                     "check.")))


def _monitor(raw: dict, plant: Plant) -> MonitorSpec:
    monitor = _section(raw, "monitor", MONITOR_FIELDS)
    window = int(_number(monitor, "window_steps", 10, 1e6, 200, "monitor."))
    return MonitorSpec(window_steps=window,
                       max_limit_reversals=int(_number(monitor, "max_limit_reversals", 0, window, 20, "monitor.")),
                       error_bound=_number(monitor, "error_bound", 0.0, 1e12, 1e12, "monitor."),
                       delay_fraction=_number(monitor, "delay_fraction", 0.0, 1.0, 0.05, "monitor."),
                       effort_limit=plant.model.effort_limit)


def coupled_dof(plant_kinds) -> int | None:
    """How many leading DOF of e and w the ring couples, from the agents' plant kinds: 2 (x, y) when
    every agent is a mobile robot (the third is its heading, which no law couples); None (all)."""
    return 2 if all(kind == "mobile" for kind in plant_kinds) else None


def _supervision(raw: dict, n: int, plants: list[Plant]) -> tuple[SupervisionSpec, int, bool]:
    """The `supervision` section (core.supervision): the policy, the planner's lookahead (steps) and
    whether a policy is given. The error rule measures a mobile robot's x and y only."""
    if "supervision" not in raw:
        return SupervisionSpec(), 50, False
    section = _section(raw, "supervision", SUPERVISION_FIELDS)
    if not section:
        raise ScenarioError("supervision: give error_bound (and error_time_s) and/or silence_s")
    bound = _number(section, "error_bound", 1e-12, 1e6, path="supervision.") if "error_bound" in section else None
    silence = _number(section, "silence_s", 0.01, 600.0, path="supervision.") if "silence_s" in section else None
    if bound is None and silence is None:
        raise ScenarioError("supervision: give error_bound (and error_time_s) and/or silence_s")
    spec = SupervisionSpec(error_bound=bound, error_time_s=_number(section, "error_time_s", 0.0, 600.0, 0.1,
                                                                   "supervision."),
                           silence_s=silence, min_live=int(_number(section, "min_live", 1, n, min(2, n), "supervision.")),
                           error_dof=coupled_dof(p.spec.kind for p in plants))
    return spec, int(_number(section, "lookahead_steps", 1, 1000, 4, "supervision.")), True


def validate(raw: dict) -> RunSpec:
    """Check every field and resolve; returns the RunSpec or raises ScenarioError naming the first bad field."""
    if not isinstance(raw, dict):
        raise ScenarioError("the scenario must be a YAML mapping")
    unknown = sorted(set(raw) - TOP_LEVEL)
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown field; allowed: {', '.join(sorted(TOP_LEVEL))}")
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise ScenarioError("name: missing (a non-empty string)")
    mode = _choice(raw, "mode", MODES, "lockstep")
    dt = _number(raw, "dt", 1e-5, 1.0)
    duration = _number(raw, "duration", dt, 3600.0)
    dt_ns, steps = round(dt * 1e9), round(duration / dt)
    topology_raw = _mapping(raw, "topology")
    if not isinstance(topology_raw.get("closed", True), bool):
        raise ScenarioError("topology.closed: expected true (closed ring) or false (open chain)")
    agents = raw.get("agents")
    if not isinstance(agents, list) or len(agents) < 2:
        raise ScenarioError("agents: need a list of at least 2 agents")
    topology = Topology.ring(len(agents), topology_raw.get("closed", True))
    law_raw = raw.get("law")
    if not isinstance(law_raw, dict) or not isinstance(law_raw.get("gains", {}), dict):
        raise ScenarioError("law: need a mapping with name and gains")
    _section(raw, "law", LAW_FIELDS)
    normalize = law_raw.get("normalize_alpha", False)
    if not isinstance(normalize, bool):
        raise ScenarioError(f"law.normalize_alpha: expected true or false, got {normalize!r}")
    faults = _mapping(raw, "faults")
    stale = int(_number(faults, "stale_after_steps", 1, 1e6, 10, "faults."))
    policy = _choice(faults, "policy", FAULT_POLICIES, "hold", "faults.")
    timeout = _number(raw, "lockstep_timeout", 0.1, 600.0, 10.0)
    sim = _mapping(raw, "sim")
    integrator = _choice(sim, "integrator", INTEGRATORS, "rk4", "sim.")
    substeps = int(_number(sim, "substeps", 1, 100, 4, "sim."))
    allow_unproven = _allow_unproven(raw.get("allow_unproven", False))
    check_settings = _check_settings(raw, mode, dt)
    try:
        plants = [resolve_plant(a, f"agents.{i}.") for i, a in enumerate(agents)]
        start = [q for p in plants for q in p.spec.q0]
        plan = build_plan(raw.get("plan"), start)
        law = LAWS.get(law_raw.get("name"))
        if law is None:
            raise ValueError(f"law.name: {law_raw.get('name')!r} is not one of {', '.join(sorted(LAWS))}")
        agent_specs, uniform = [], {}
        for i, plant in enumerate(plants, start=1):
            robot = robot_model(plant.robot_description) if plant.robot_description else None
            gains = _float_gains(_agent_gains(raw, i - 1))
            if normalize:
                gains["alpha"] = _normalized_alpha(raw, law, gains, plan, i, steps, dt)
            config = _agent_model(raw, i - 1) or None
            if config is not None and not law.uses_model:
                raise ValueError(f"law.model: law {law.name} takes no model (only the manipulator laws do)")
            model = None
            if law.uses_model:
                config = law.resolve_model(config or {}, plant.model, robot, plant.q0, plan.desired(i, 0.0).x)
                model = law.build_model(config, robot, plant.n_dof)
            built = build_law(law.name, i, topology, plant.n_dof, gains, dt=dt_ns * 1e-9, model=model)
            complete = {name: gains.get(name, spec.default) for name, spec in built.gains.specs.items()}
            uniform[i] = {spec.name: getattr(built.gains, spec.name) for spec in law.parameters if spec.ring_uniform}
            agent_specs.append(AgentSpec(
                index=i, n=topology.n, topology=topology.kind, virtual=topology.virtual, law=law.name,
                gains=complete, model=config, n_dof=plant.n_dof, effort_names=plant.effort_names(i),
                robot_description=plant.robot_description, unit=_unit(law, plant, config, robot), dt_ns=dt_ns,
                mode=mode, stale_after_steps=stale, fault_policy=policy, lockstep_timeout=timeout,
                monitor=_monitor(raw, plant)))
        disturbances = resolve_disturbances(raw.get("disturbances") or [], plants)
        supervision, lookahead, supervised = _supervision(raw, topology.n, plants)
    except ValueError as err:
        raise ScenarioError(str(err)) from None
    _check_ring_uniform(law, uniform)
    return RunSpec(
        name=name, description=str(raw.get("description") or ""), mode=mode, dt_ns=dt_ns, steps=steps,
        lockstep_timeout=timeout,
        sim=SimSpec(plants=tuple(p.spec for p in plants), disturbances=disturbances, integrator=integrator,
                    substeps=substeps, dt_ns=dt_ns, steps=steps, mode=mode, lockstep_timeout=timeout),
        planner=PlannerSpec(n=topology.n, topology=topology.kind, virtual=topology.virtual, dt_ns=dt_ns, steps=steps,
                            plan=raw["plan"], start=start, law=law.name,
                            ring_uniform=tuple({name: a.gains[name] for name in uniform[a.index]} for a in agent_specs),
                            lookahead_steps=lookahead, supervision=supervision, supervised=supervised),
        agents=tuple(agent_specs), scenario=raw, allow_unproven=allow_unproven, check_settings=check_settings)


def _normalized_alpha(raw: dict, law, gains: dict, plan, i: int, steps: int, dt: float) -> list[float]:
    """alpha_i = alpha / c_i per DOF (law.normalize_alpha): every agent's own error gain in E_i is
    then 1 + alpha, whatever its c_i (the book's (3.13) with alpha diagonal, as it allows). Needs
    the Ch.3 laws' constant c and one common alpha."""
    if "alpha" not in {p.name for p in law.parameters}:
        raise ValueError(f"law.normalize_alpha: law {law.name} has no alpha")
    if "alpha" in _mapping(raw["agents"][i - 1], "gains", f"agents.{i - 1}."):
        raise ValueError(f"agents.{i - 1}.gains.alpha: law.normalize_alpha sets each agent's alpha from c_i; "
                         "give one alpha in law.gains")
    start, end = plan.desired(i, 0.0), plan.desired(i, (steps - 1) * dt)
    if np.any(start.c_dot) or np.any(start.c != end.c):
        raise ValueError("law.normalize_alpha: needs a constant c_i (the Ch.3 laws' plans)")
    alpha = np.broadcast_to(np.asarray(gains.get("alpha", next(p.default for p in law.parameters
                                                                if p.name == "alpha")), dtype=float), start.c.shape)
    return (alpha / np.abs(start.c)).tolist()


def _check_ring_uniform(law, values: dict[int, dict[str, np.ndarray]]) -> None:
    """Refuse agents whose ring-uniform gains differ: the Ch.4-5 proofs need equal beta, Lambda, K_eps."""
    found = ring_uniform_mismatch(values)
    if found is not None:
        name, i = found
        uniform = [spec.name for spec in law.parameters if spec.ring_uniform]
        raise ScenarioError(
            f"agents.{i - 1}.gains.{name}: {values[i][name].tolist()} differs from agent 1's "
            f"{values[1][name].tolist()}; the stability proof (Theorems 4.1, 5.1) needs "
            f"{', '.join(uniform)} equal on every agent")


def load(path: str | Path, overrides: list[str] = ()) -> RunSpec:
    """Read, override and resolve a scenario file; errors are prefixed with the file name."""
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
