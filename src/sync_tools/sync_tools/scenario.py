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
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from sync_control.core.fields import Fields, check_fields, field_path, is_number, one_of
from sync_control.core.guarantees import CheckSpec
from sync_control.core.laws import LAWS, build_law
from sync_control.core.monitor import MonitorSpec
from sync_control.core.parallel import resolve_geometry
from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plans import build_plan
from sync_control.core.plans.platform import PlatformPlan
from sync_control.core.specs import AgentSpec, PlannerSpec, freeze, from_data, read_json, write_json
from sync_control.core.supervision import SupervisionSpec
from sync_control.core.topology import KINDS, Topology
from sync_control.core.urdf import robot_model
from sync_sim.plants import Plant, SimSpec, resolve_disturbances, resolve_encoder, resolve_plant
from sync_sim.plants.base import ENTRY_FIELDS
from sync_sim.plants.parallel import PRRChain

MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold", "virtual")
INTEGRATORS = ("rk4", "semi_implicit_euler")
UNKNOWN_UNIT = "state units"

# The fields of each section read here; the other sections' are declared by the code that reads
# them (plans, plants, laws, disturbances). `sync_tools.schema.describe` prints them all.
TOP_LEVEL: Fields = {
    "name": "the run's name (a non-empty string; it names the run directory)",
    "description": "what the run shows (text)",
    "mode": "lockstep (default: every step waits for every agent's data) or realtime (wall-clock steps)",
    "dt": "the control period (s, [1e-5, 1])",
    "duration": "the run's length (s, [dt, 3600])",
    "topology": "the ring of agents (a mapping, below)",
    "agents": "one entry per agent (>= 2), in ring order (a mapping each, below)",
    "law": "the synchronization law every agent runs (a mapping, below)",
    "plan": "the desired motion (a mapping, per kind below)",
    "disturbances": "a list of effort pulses, force pulses and actuator faults (below)",
    "sim": "how the plants are integrated (a mapping, below)",
    "faults": "how an agent treats a late neighbour, and when the sim holds the plants (a mapping, below)",
    "lockstep_timeout": "how long a lockstep node waits for a step's data before it fails (s, [0.1, 600]), default 10",
    "allow_unproven": "false (default), true, or a list of what may stand unproven: theorem names "
    "('Theorem 3.2'), 'sampled loop', 'in-process run'",
    "check": "the start check's settings (a mapping, below)",
    "monitor": "the run-time watch's thresholds (a mapping, below)",
    "supervision": "the planner's abandonment policy (a mapping, below; none by default)",
    "layout": "how the nodes are hosted in processes (a mapping, below; launch.sh --layout overrides it)",
}
TOPOLOGY_FIELDS: Fields = {
    "closed": "true (default): a closed ring; false: an open chain",
    "kind": "ring (default), chain (as closed: false) or leader_follower: agent 1 is the master and every "
    "other agent reads only its signal (the master-slave paper)",
}
AGENT_FIELDS: Fields = {
    **ENTRY_FIELDS,
    "gains": "this agent's gains, over law.gains (the law's gains, below)",
    "model": "this agent's law.model fields, over law.model",
    "sensor": "what its controller measures: encoders (a mapping, below); default none, the exact state",
}
LAW_FIELDS: Fields = {
    "name": "the law (a registered law, below)",
    "gains": "the law's gains for every agent (per law, below); unset ones take their default",
    "model": "the plant model of a law that has one (per law, below)",
    "normalize_alpha": "true: alpha_i = alpha / c_i, each agent's own error gain 1 + alpha (laws with alpha, "
    "constant c); default false",
}
SIM_FIELDS: Fields = {
    "integrator": "rk4 (default) or semi_implicit_euler",
    "substeps": "integrator steps per control period (an integer in [1, 100]), default 4",
}
FAULTS_FIELDS: Fields = {
    "stale_after_steps": "realtime: a neighbour's signal older than this is stale (steps, an integer in [1, 1e6]), "
    "default 10",
    "policy": "a stale neighbour is held (hold, default) or taken as virtual, w = 0 (virtual)",
    "hold_after_s": "realtime: the sim holds the plants and fails the run when an agent's newest command is this "
    "old, or more than half the steps ran beyond the checked delay this long (s, [0.05, 3600]), "
    "default 2",
}
CHECK_FIELDS: Fields = {
    "points": "operating points of the sampled-loop check (an integer in [1, 500]), default 24",
    "horizon": "the in-process run's length (s, [10 dt, 3600]), default the plan's",
    "neighbour_delay_steps": "delay of neighbour data the run must tolerate (steps, [0, 50]; realtime only), "
    "default 1 in realtime",
    "command_delay_steps": "delay of commands the run must tolerate (steps, [0, 50]; realtime only), default 0",
    "max_delay_steps": "how far the delay scans go (steps, [the delays, 50]), default 4",
}
MONITOR_FIELDS: Fields = {
    "window_steps": "the watch's window (steps, an integer in [10, 1e6]), default 200",
    "max_limit_reversals": "reversals between the drive limits within a window that mean divergence "
    "([0, window_steps]), default 20",
    "error_bound": "an error beyond this means divergence (task units, [0, 1e12]), default 1e12",
    "delay_fraction": "realtime: the share of a window's steps with neighbour data older than the checked "
    "delay that makes the run DEGRADED ([0, 1]), default 0.05",
}
SUPERVISION_FIELDS: Fields = {
    "error_bound": "abandon an agent whose |e| stays above this (task units, [1e-12, 1e6])",
    "error_time_s": "how long |e| must stay above error_bound (s, [0, 600]), default 0.1",
    "silence_s": "realtime: abandon an agent silent for longer than this (s, [0.01, 600])",
    "lookahead_steps": "how many steps ahead the planner publishes the desired motion ([1, 1000]), default 4",
    "min_live": "the last agents never abandoned ([1, n]), default 2",
}
LAYOUT_FIELDS: Fields = {
    "hosting": "process (default: one process per node, the distributed graph), grouped (group_size agents per "
    "process; the sim and the planner alone) or composed (every node in one process)",
    "group_size": "grouped: agents per process (an integer in [1, 1000]), default n / cores rounded up",
}
HOSTINGS = ("process", "grouped", "composed")
MAX_VALUES = 100_000
"""More values than any scenario has (a few thousand): YAML aliases can repeat a list endlessly."""


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file and the field."""


class ScenarioLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats: YAML 1.1 reads an exponent without a dot or
    without a sign (1e9, 1E-3, -2e5, 1.5e3) as a string, which no number field takes.
    """


ScenarioLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def parse_yaml(text: str, where: str):
    """The value of YAML `text` (ScenarioLoader), or a one-line ScenarioError: `where`, then the line
    and column of the problem, then what PyYAML found.
    """
    try:
        return yaml.load(text, Loader=ScenarioLoader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        what = ": ".join(x for x in (err.context, err.problem) if x)
        raise ScenarioError(
            f"{where}:{mark.line + 1}:{mark.column + 1}: not valid YAML: {' '.join(what.split())}"
        ) from None
    except yaml.reader.ReaderError as err:  # a character YAML does not allow; it has a position, no mark
        line = text.count("\n", 0, err.position) + 1
        column = err.position - text.rfind("\n", 0, err.position)
        raise ScenarioError(f"{where}:{line}:{column}: not valid YAML: {err.reason} (#x{err.character:04x})") from None
    # ValueError: PyYAML's constructors (an integer of > 4300 digits, a date like 2024-13-01);
    # RecursionError: nesting deeper than its recursive parser goes.
    except (yaml.YAMLError, ValueError, RecursionError) as err:
        raise ScenarioError(f"{where}: not valid YAML: {' '.join(str(err).split()) or type(err).__name__}") from None


def _check_values(raw) -> None:
    """Refuse what no field takes before any field is read: integers beyond a double (every number
    is read as one), a YAML alias inside itself, and more than MAX_VALUES values.
    """
    count = 0

    def walk(value, path: str, inside: frozenset) -> None:
        nonlocal count
        count += 1
        if count > MAX_VALUES:
            raise ScenarioError(f"{path or 'the scenario'}: more than {MAX_VALUES} values (a YAML alias repeated?)")
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > sys.float_info.max:
            raise ScenarioError(f"{path}: an integer beyond the range of a double")
        if isinstance(value, (dict, list, tuple)):  # tuples: YAML's !!pairs
            if id(value) in inside:
                raise ScenarioError(f"{path}: a YAML alias that contains itself")
            items = value.items() if isinstance(value, dict) else enumerate(value)
            for key, item in items:
                walk(item, field_path(path, key), inside | {id(value)})

    walk(raw, "", frozenset())


def _number(raw: dict, key: str, low: float, high: float, default=None, path: str = "") -> float:
    value = raw.get(key, default)
    where = f"{path}{key}"
    if value is None:
        raise ScenarioError(f"{where}: missing (a number in [{low}, {high}])")
    if not is_number(value):
        raise ScenarioError(f"{where}: expected a finite number, got {value!r}")
    if not low <= value <= high:
        raise ScenarioError(f"{where}: {value} outside the allowed range [{low}, {high}]")
    return float(value)


def _integer(raw: dict, key: str, low: float, high: float, default=None, path: str = "") -> int:
    value = _number(raw, key, low, high, default, path)
    if not value.is_integer():
        raise ScenarioError(f"{path}{key}: {raw[key]!r} is not an integer")
    return int(value)


def _choice(raw: dict, key: str, choices, default, path: str = "") -> str:
    value = raw.get(key, default)
    if value not in choices:
        raise ScenarioError(f"{path}{key}: {value!r} is not one of {', '.join(map(str, choices))}")
    return value


def _mapping(raw: dict, key: str, path: str = "") -> dict:
    """raw[key], a mapping whose fields its reader checks ({} when absent or empty)."""
    value = raw.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{path}{key}: expected a mapping, got {value!r}")
    return value


def _section(raw: dict, key: str, fields: Fields, path: str = "", owner: str = "") -> dict:
    """raw[key], a mapping of `fields` only ({} when absent or empty)."""
    value = raw.get(key)
    return {} if value is None else check_fields(value, fields, f"{path}{key}", owner)


def apply_override(raw: dict, assignment: str) -> None:
    """Apply one `dotted.key=value` (value parsed as YAML; list indices are 0-based integers)."""
    key, sep, text = assignment.partition("=")
    if not sep or not key:
        raise ScenarioError(f"--set {assignment!r}: expected dotted.key=value")
    if not key.isprintable():  # a newline would break the one-line messages that quote the key
        raise ScenarioError(f"--set {key!r}: the key has a character that is not printable")
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(f"--set {key}: an empty name between dots")
    value = parse_yaml(text, f"--set {key} value {text!r}")
    node = raw
    for depth, part in enumerate(parts):
        where = ".".join(parts[: depth + 1])
        last = depth == len(parts) - 1
        if isinstance(node, list):
            # ASCII digits only: "²".isdigit() is true, but it is no index.
            if not (part.isascii() and part.isdigit()) or int(part) >= len(node):
                raise ScenarioError(f"--set {key}: {where} is not an index of a list of {len(node)}")
            part = int(part)
        elif isinstance(node, dict):
            if not last:
                node.setdefault(part, {})
        else:
            raise ScenarioError(f"--set {key}: {'.'.join(parts[:depth]) or 'the scenario'} is not a mapping or list")
        if last:
            node[part] = value
        else:
            node = node[part]


@dataclass(frozen=True)
class CheckSettings:
    """The scenario's `check` section: operating points of the sampled-loop check, the in-process
    run's horizon (s; None: the plan's, see `check.prepare`), the delays (steps) the run must
    tolerate (realtime; lockstep has none): of neighbour data (default 1: a neighbour's signal of
    the same step has usually not arrived yet) and of commands (default 0: a command that arrives
    within the period is applied at the next tick), and how far the delay scans go.
    """

    points: int = 24
    horizon: float | None = None
    neighbour_delay_steps: int = 0
    command_delay_steps: int = 0
    max_delay_steps: int = 4


@dataclass(frozen=True)
class Layout:
    """How the launcher hosts the nodes (scenario `layout`): one process per node, agents in groups
    of `group_size` (None: n / cores rounded up, chosen by the launcher), or all in one process.
    Every agent stays its own rclpy node in every layout; lockstep results do not depend on it.
    """

    hosting: str = "process"
    group_size: int | None = None


@dataclass(frozen=True)
class RunSpec:
    """A checked scenario resolved into the specs of its nodes; `scenario` is the raw mapping.

    `check` holds what the start check computed (`check.prepare`), for the nodes' live checks;
    None before it ran.
    """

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
    layout: Layout = Layout()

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
    def read(cls, path: Path) -> RunSpec:
        return from_data(cls, read_json(path))


def _float_gains(gains: dict) -> dict:
    """Gains as doubles (YAML integers like k_r: [80, 80, 100] would declare integer parameters)."""
    return {
        k: ([float(x) for x in v] if isinstance(v, (list, tuple)) else float(v)) if not isinstance(v, bool) else v
        for k, v in gains.items()
    }


def _agent_gains(raw: dict, law, i: int, n_dof: int) -> dict:
    """law.gains, overridden by agents[i].gains (0-based i), each checked against the law's gain
    (`ParameterSpec.check`, for agent i's n_dof) where it is given.
    """
    specs = {spec.name: spec for spec in law.parameters}
    fields = {spec.name: spec.doc() for spec in law.parameters}
    gains = {}
    for path, section in (("law.", raw["law"]), (f"agents.{i}.", raw["agents"][i])):
        given = _section(section, "gains", fields, path, f"law {law.name}")
        for name, value in given.items():
            try:
                specs[name].check(value, n_dof)
            except ValueError as err:  # its message starts with the gain's name
                raise ScenarioError(f"{path}gains.{err}") from None
        gains.update(given)
    return gains


def _agent_model(raw: dict, i: int) -> dict:
    """law.model, overridden by agents[i].model (0-based i)."""
    config = dict(_mapping(raw["law"], "model", "law."))
    config.update(_mapping(raw["agents"][i], "model", f"agents.{i}."))
    return config


def _unit(law, plant: Plant, model_config: dict | None, robot) -> str:
    """The agent's task unit: the law's task coordinates' (Cartesian: m) or else the plant's state unit."""
    return law.task_unit(model_config, robot, plant.n_dof) or plant.model.unit


ALLOWABLE = ("Theorem", "sampled loop", "in-process run")


def _allow_unproven(value) -> tuple[str, ...]:
    """allow_unproven: false, true (every violation may stand), or a list of what may: theorem names
    ("Theorem 3.2"), "sampled loop", "in-process run" (each a prefix of the violations it allows).
    """
    if value is False:
        return ()
    if value is True:
        return ("",)
    if isinstance(value, list) and value and all(isinstance(v, str) and v.startswith(ALLOWABLE) for v in value):
        return tuple(value)
    raise ScenarioError(
        f"allow_unproven: expected true, false or a list of theorem names ('Theorem 3.2'), "
        f"'sampled loop', 'in-process run'; got {value!r}"
    )


def _check_settings(raw: dict, mode: str, dt: float) -> CheckSettings:
    check = _section(raw, "check", CHECK_FIELDS)
    horizon = check.get("horizon")
    if horizon is not None:
        horizon = _number(check, "horizon", 10 * dt, 3600.0, path="check.")
    realtime = mode == "realtime"
    delays = [
        _integer(check, key, 0, 50, default if realtime else 0, "check.")
        for key, default in (("neighbour_delay_steps", 1), ("command_delay_steps", 0))
    ]
    for key, d in zip(("neighbour_delay_steps", "command_delay_steps"), delays):
        if d and not realtime:
            raise ScenarioError(f"check.{key}: lockstep runs have no delay; only mode realtime takes one")
    return CheckSettings(
        points=_integer(check, "points", 1, 500, 24, "check."),
        horizon=horizon,
        neighbour_delay_steps=delays[0],
        command_delay_steps=delays[1],
        max_delay_steps=_integer(check, "max_delay_steps", max(delays), 50, max(4, *delays), "check."),
    )


def _monitor(raw: dict, plant: Plant) -> MonitorSpec:
    monitor = _section(raw, "monitor", MONITOR_FIELDS)
    window = _integer(monitor, "window_steps", 10, 1e6, 200, "monitor.")
    return MonitorSpec(
        window_steps=window,
        max_limit_reversals=_integer(monitor, "max_limit_reversals", 0, window, 20, "monitor."),
        error_bound=_number(monitor, "error_bound", 0.0, 1e12, 1e12, "monitor."),
        delay_fraction=_number(monitor, "delay_fraction", 0.0, 1.0, 0.05, "monitor."),
        effort_limit=plant.model.effort_limit,
    )


def coupled_dof(plant_kinds) -> int | None:
    """How many leading DOF of e and w the ring couples, from the agents' plant kinds: 2 (x, y) when
    every agent is a mobile robot (the third is its heading, which no law couples); None (all).
    """
    return 2 if all(kind == "mobile" for kind in plant_kinds) else None


def _supervision(raw: dict, n: int, plants: list[Plant]) -> tuple[SupervisionSpec, int, bool]:
    """The `supervision` section (core.supervision): the policy, the planner's lookahead (steps) and
    whether a policy is given. The error rule measures a mobile robot's x and y only.
    """
    if "supervision" not in raw:
        return SupervisionSpec(), 50, False
    section = _section(raw, "supervision", SUPERVISION_FIELDS)
    if not section:
        raise ScenarioError("supervision: give error_bound (and error_time_s) and/or silence_s")
    bound = _number(section, "error_bound", 1e-12, 1e6, path="supervision.") if "error_bound" in section else None
    silence = _number(section, "silence_s", 0.01, 600.0, path="supervision.") if "silence_s" in section else None
    if bound is None and silence is None:
        raise ScenarioError("supervision: give error_bound (and error_time_s) and/or silence_s")
    spec = SupervisionSpec(
        error_bound=bound,
        error_time_s=_number(section, "error_time_s", 0.0, 600.0, 0.1, "supervision."),
        silence_s=silence,
        min_live=_integer(section, "min_live", 1, n, min(2, n), "supervision."),
        error_dof=coupled_dof(p.spec.kind for p in plants),
    )
    return spec, _integer(section, "lookahead_steps", 1, 1000, 4, "supervision."), True


def validate(raw: dict) -> RunSpec:
    """Check every field and resolve; returns the RunSpec or raises ScenarioError naming the first bad field."""
    try:
        return _resolve(raw)
    except ValueError as err:  # the readers' (plans, plants, laws), whose messages name the field
        raise ScenarioError(str(err)) from None


def _resolve(raw: dict) -> RunSpec:
    if not isinstance(raw, dict):
        raise ScenarioError("the scenario must be a YAML mapping")
    _check_values(raw)
    check_fields(raw, TOP_LEVEL, "")
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise ScenarioError("name: missing (a non-empty string)")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(f"description: expected text, got {description!r}")
    mode = _choice(raw, "mode", MODES, "lockstep")
    dt = _number(raw, "dt", 1e-5, 1.0)
    duration = _number(raw, "duration", dt, 3600.0)
    dt_ns, steps = round(dt * 1e9), round(duration / dt)
    topology_raw = _section(raw, "topology", TOPOLOGY_FIELDS)
    closed = topology_raw.get("closed", True)
    if not isinstance(closed, bool):
        raise ScenarioError("topology.closed: expected true (closed ring) or false (open chain)")
    kind = _choice(topology_raw, "kind", KINDS, "ring" if closed else "chain", "topology.")
    if "closed" in topology_raw and kind != ("ring" if closed else "chain"):
        raise ScenarioError(f"topology.closed: {closed} contradicts topology.kind {kind}; give one of them")
    agents = raw.get("agents")
    if not isinstance(agents, list) or len(agents) < 2:
        raise ScenarioError("agents: need a list of at least 2 agents")
    for i, agent in enumerate(agents):
        check_fields(agent, AGENT_FIELDS, f"agents.{i}")
    topology = Topology(len(agents), kind)
    law_raw = _section(raw, "law", LAW_FIELDS)
    law = one_of(LAWS, law_raw.get("name"), "law.name")
    normalize = law_raw.get("normalize_alpha", False)
    if not isinstance(normalize, bool):
        raise ScenarioError(f"law.normalize_alpha: expected true or false, got {normalize!r}")
    faults = _section(raw, "faults", FAULTS_FIELDS)
    stale = _integer(faults, "stale_after_steps", 1, 1e6, 10, "faults.")
    policy = _choice(faults, "policy", FAULT_POLICIES, "hold", "faults.")
    hold_after = _number(faults, "hold_after_s", 0.05, 3600.0, 2.0, "faults.")
    timeout = _number(raw, "lockstep_timeout", 0.1, 600.0, 10.0)
    sim = _section(raw, "sim", SIM_FIELDS)
    integrator = _choice(sim, "integrator", INTEGRATORS, "rk4", "sim.")
    substeps = _integer(sim, "substeps", 1, 100, 4, "sim.")
    allow_unproven = _allow_unproven(raw.get("allow_unproven", False))
    check_settings = _check_settings(raw, mode, dt)
    plants = [resolve_plant(a, f"agents.{i}.") for i, a in enumerate(agents)]
    sensors = tuple(
        resolve_encoder(a.get("sensor"), p.model, dt_ns * 1e-9, f"agents.{i}.sensor")
        for i, (a, p) in enumerate(zip(agents, plants))
    )
    start = [q for p in plants for q in p.spec.q0]
    _check_mechanism(raw.get("plan"), plants)
    plan = build_plan(raw.get("plan"), start)
    _check_plan_size(plan, plants)
    agent_specs, uniform = [], {}
    for i, plant in enumerate(plants, start=1):
        robot = robot_model(plant.robot_description) if plant.robot_description else None
        gains = _float_gains(_agent_gains(raw, law, i - 1, plant.n_dof))
        if normalize:
            gains["alpha"] = _normalized_alpha(raw, law, gains, plan, i, steps, dt)
        config = _agent_model(raw, i - 1) or None
        if config is not None and not law.uses_model:
            raise ScenarioError(f"law.model: law {law.name} takes no model (only the manipulator laws do)")
        model = None
        if law.uses_model:
            config = law.resolve_model(config or {}, plant.model, robot, plant.q0, plan.desired(i, 0.0).x)
            model = law.build_model(config, robot, plant.n_dof)
        built = build_law(law.name, i, topology, plant.n_dof, gains, dt=dt_ns * 1e-9, model=model)
        complete = {name: gains.get(name, spec.default) for name, spec in built.gains.specs.items()}
        uniform[i] = {spec.name: getattr(built.gains, spec.name) for spec in law.parameters if spec.ring_uniform}
        agent_specs.append(
            AgentSpec(
                index=i,
                n=topology.n,
                topology=topology.kind,
                virtual=topology.virtual,
                law=law.name,
                gains=complete,
                model=config,
                n_dof=plant.n_dof,
                effort_names=plant.effort_names(i),
                robot_description=plant.robot_description,
                unit=_unit(law, plant, config, robot),
                dt_ns=dt_ns,
                mode=mode,
                stale_after_steps=stale,
                fault_policy=policy,
                lockstep_timeout=timeout,
                monitor=_monitor(raw, plant),
            )
        )
    disturbances = raw.get("disturbances")
    disturbances = resolve_disturbances([] if disturbances is None else disturbances, plants)
    supervision, lookahead, supervised = _supervision(raw, topology.n, plants)
    _check_ring_uniform(law, uniform)
    layout = _section(raw, "layout", LAYOUT_FIELDS)
    group_size = layout.get("group_size")
    layout = Layout(
        _choice(layout, "hosting", HOSTINGS, "process", "layout."),
        None if group_size is None else _integer(layout, "group_size", 1, 1000, path="layout."),
    )
    return RunSpec(
        name=name,
        description=description,
        mode=mode,
        dt_ns=dt_ns,
        steps=steps,
        lockstep_timeout=timeout,
        sim=SimSpec(
            plants=tuple(p.spec for p in plants),
            disturbances=disturbances,
            integrator=integrator,
            substeps=substeps,
            dt_ns=dt_ns,
            steps=steps,
            mode=mode,
            lockstep_timeout=timeout,
            hold_after_s=hold_after,
            sensors=sensors,
        ),
        planner=PlannerSpec(
            n=topology.n,
            topology=topology.kind,
            virtual=topology.virtual,
            dt_ns=dt_ns,
            steps=steps,
            plan=raw["plan"],
            start=start,
            law=law.name,
            ring_uniform=tuple({name: a.gains[name] for name in uniform[a.index]} for a in agent_specs),
            lookahead_steps=lookahead,
            supervision=supervision,
            supervised=supervised,
        ),
        agents=tuple(agent_specs),
        scenario=raw,
        allow_unproven=allow_unproven,
        check_settings=check_settings,
        layout=layout,
    )


def _check_plan_size(plan, plants: list[Plant]) -> None:
    """Refuse a plan for another number of agents, or with task coordinates an agent does not have
    (every law's task has one coordinate per DOF).
    """
    if plan.n != len(plants):
        raise ScenarioError(f"plan: describes {plan.n} agents; the scenario has {len(plants)}")
    for i, plant in enumerate(plants, start=1):
        size = plan.desired(i, 0.0).x.size
        if size != plant.n_dof:
            raise ScenarioError(f"plan: gives agent {i} {size} task coordinates; its plant has {plant.n_dof} DOF")


def _check_mechanism(plan: dict | None, plants: list[Plant]) -> None:
    """A P-R-R manipulator is three agents of kind prr, its chains 1-3, under a platform plan of
    the same geometry (the planner's inverse kinematics must be the plant's); checked before the
    plan, whose start check would otherwise report the other geometry's start.
    """
    chains = [(i, p) for i, p in enumerate(plants) if isinstance(p.model, PRRChain)]
    platform = isinstance(plan, Mapping) and plan.get("kind") == PlatformPlan.kind
    if not chains and not platform:
        return
    if len(chains) != len(plants) or not platform:
        raise ScenarioError(
            "plan: kind platform drives the three sliders of a P-R-R manipulator, agents of kind prr, "
            "and agents of kind prr need a platform plan"
        )
    first = chains[0][1].model
    for i, p in chains:
        if p.model.mechanism_config != first.mechanism_config:
            raise ScenarioError(
                f"agents.{i}.plant.mechanism: not the mechanism of agents.0; the three sliders are one machine"
            )
    seen = set()
    for i, p in chains:
        if p.model.chain in seen:
            raise ScenarioError(
                f"agents.{i}.plant.chain: chain {p.model.chain} is driven by an earlier agent too; "
                "each of chains 1, 2, 3 needs one"
            )
        seen.add(p.model.chain)
    if "mechanism" in plan and not _same_geometry(
        resolve_geometry(plan["mechanism"], "plan.mechanism"), first.geometry
    ):
        raise ScenarioError(
            "plan.mechanism: not the agents' geometry (agents.0.plant.mechanism.geometry); the planner's "
            "inverse kinematics must be the plant's"
        )


def _same_geometry(a, b) -> bool:
    """Equal to rounding: a preset and its written-out mapping differ by the degrees' conversion."""
    numbers = [
        [
            float(x)
            for c in g.config()["chains"]
            for x in (*c["home"], c["angle_deg"], c["link"], *c["attach"], c["branch"])
        ]
        for g in (a, b)
    ]
    return bool(np.allclose(numbers[0], numbers[1], rtol=0.0, atol=1e-12))


def _normalized_alpha(raw: dict, law, gains: dict, plan, i: int, steps: int, dt: float) -> list[float]:
    """alpha_i = alpha / c_i per DOF (law.normalize_alpha): every agent's own error gain in E_i is
    then 1 + alpha, whatever its c_i (the book's (3.13) with alpha diagonal, as it allows). Needs
    the Ch.3 laws' constant c and one common alpha.
    """
    if "alpha" not in {p.name for p in law.parameters}:
        raise ValueError(f"law.normalize_alpha: law {law.name} has no alpha")
    if "alpha" in _mapping(raw["agents"][i - 1], "gains", f"agents.{i - 1}."):
        raise ValueError(
            f"agents.{i - 1}.gains.alpha: law.normalize_alpha sets each agent's alpha from c_i; "
            "give one alpha in law.gains"
        )
    start, end = plan.desired(i, 0.0), plan.desired(i, (steps - 1) * dt)
    if np.any(start.c_dot) or np.any(start.c != end.c):
        raise ValueError("law.normalize_alpha: needs a constant c_i (the Ch.3 laws' plans)")
    alpha = np.broadcast_to(
        np.asarray(gains.get("alpha", next(p.default for p in law.parameters if p.name == "alpha")), dtype=float),
        start.c.shape,
    )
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
            f"{', '.join(uniform)} equal on every agent"
        )


def load(path: str | Path, overrides: list[str] = ()) -> RunSpec:
    """Read, override and resolve a scenario file; errors are prefixed with the file name."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read it as UTF-8 text ({err})") from None
    raw = parse_yaml(text, str(path))
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path}: the scenario must be a YAML mapping")
    raw = copy.deepcopy(raw)
    try:
        for assignment in overrides:
            apply_override(raw, assignment)
        return validate(raw)
    except ScenarioError as err:
        raise ScenarioError(f"{path}: {err}") from None
