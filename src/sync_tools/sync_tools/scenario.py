"""Scenario files: load, override (--set), validate, and resolve into one spec per node.

A scenario is a YAML mapping; the README gives the format. It is read and checked once, here,
before any process starts, and the first bad field is reported by its dotted path. Each section is
checked by the package that owns it: plans and laws by sync_control.core, plants by
sync_sim.plants. The scenario resolves into the `RunSpec`: the sim's `SimSpec`, the planner's
`PlannerSpec` and every agent's `AgentSpec`, with every default explicit. Nodes and the in-process
reference start from those.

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

from sync_control.core.fields import REQUIRED, Field, Fields, check_fields, field_path, read_fields
from sync_control.core.guarantees import CheckSpec
from sync_control.core.laws import LAWS, build_law
from sync_control.core.monitor import MonitorSpec
from sync_control.core.parallel import resolve_geometry
from sync_control.core.params import ring_uniform_mismatch
from sync_control.core.plans import build_plan
from sync_control.core.plans.platform import PlatformPlan
from sync_control.core.specs import AgentSpec, PlannerSpec, freeze, from_data, read_json, write_json
from sync_control.core.stepper import STALE_AFTER_STEPS
from sync_control.core.supervision import SupervisionSpec
from sync_control.core.topology import KINDS, Topology
from sync_control.core.urdf import robot_model
from sync_sim.plants import Plant, SimSpec, resolve_disturbances, resolve_encoder, resolve_plant
from sync_sim.plants.base import ENTRY_FIELDS
from sync_sim.plants.integrators import INTEGRATORS
from sync_sim.plants.parallel import PRRChain

from .scheduling import POLICIES, Scheduling

MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold", "virtual")
HOSTINGS = ("process", "grouped", "composed")
UNKNOWN_UNIT = "state units"
UNSUPERVISED_LOOKAHEAD_STEPS = 50
"""The planner's lead without a policy: no decision waits on it, so it runs far ahead of the ring."""

# The fields of each section read here; the other sections' are declared by the code that reads
# them (plans, plants, laws, disturbances). `sync_tools.schema.describe` prints them all.
TOP_LEVEL: Fields = {
    "name": Field("the run's name; it names the run directory", "text", default=REQUIRED),
    "description": Field("what the run shows", "text", default=""),
    "mode": Field(
        "lockstep: every step waits for every agent's data; realtime: wall-clock steps",
        "choice",
        choices=MODES,
        default="lockstep",
    ),
    "dt": Field("the control period", "number", "s", 1e-5, 1.0, default=REQUIRED),
    "duration": Field("the run's length", "number", "s", "dt", 3600.0, default=REQUIRED),
    "topology": Field("the graph of neighbours (a mapping, below)", "mapping"),
    "agents": Field("one entry per agent (>= 2), in ring order (a mapping each, below)", "list", default=REQUIRED),
    "law": Field("the synchronization law every agent runs (a mapping, below)", "mapping", default=REQUIRED),
    "plan": Field("the desired motion (a mapping, per kind below)", "mapping", default=REQUIRED),
    "disturbances": Field("effort pulses, force pulses and actuator faults (below)", "list", default=[]),
    "sim": Field("how the plants are integrated (a mapping, below)", "mapping"),
    "faults": Field("how an agent treats a late neighbour, and when the sim holds the plants (below)", "mapping"),
    "lockstep_timeout": Field(
        "how long a lockstep node waits for a step's data before it fails", "number", "s", 0.1, 600.0, default=10.0
    ),
    "allow_unproven": Field(
        "true, or a list of what may stand unproven: theorem names ('Theorem 3.2'), 'sampled loop', 'in-process run'",
        default=False,
    ),
    "check": Field("the start check's settings (a mapping, below)", "mapping"),
    "monitor": Field("the run-time watch's thresholds (a mapping, below)", "mapping"),
    "supervision": Field("the planner's abandonment policy (a mapping, below); none by default", "mapping"),
    "layout": Field(
        "how the nodes are hosted in processes (a mapping, below; launch.sh --layout overrides it)", "mapping"
    ),
    "scheduling": Field(
        "realtime scheduling of the sim's and the controllers' processes (a mapping, below; launch.sh "
        "--realtime-priority sets it)",
        "mapping",
    ),
}
TOPOLOGY_FIELDS: Fields = {
    "closed": Field("true: a closed ring; false: an open chain (as kind chain)", "flag"),
    "kind": Field(
        "ring, chain, or leader_follower: agent 1 is the master and every other agent reads only its signal "
        "(the master-slave paper)",
        "choice",
        choices=KINDS,
        default="ring",
    ),
}
AGENT_FIELDS: Fields = {
    **ENTRY_FIELDS,
    "gains": Field("this agent's gains, over law.gains (the law's gains, below)", "mapping"),
    "model": Field("this agent's law.model fields, over law.model", "mapping"),
    # Any value: `resolve_encoder` reads it and names the fields a sensor takes.
    "sensor": Field("what its controller measures: encoders (a mapping, below); none: the exact state"),
}
LAW_FIELDS: Fields = {
    "name": Field("the law (a registered law, below)", "choice", choices=LAWS, default=REQUIRED),
    "gains": Field("the law's gains for every agent (per law, below); unset ones take their default", "mapping"),
    "model": Field("the plant model of a law that has one (per law, below)", "mapping"),
    "normalize_alpha": Field(
        "true: alpha_i = alpha / c_i, each agent's own error gain 1 + alpha (laws with alpha, constant c)",
        "flag",
        default=False,
    ),
}
SIM_FIELDS: Fields = {
    "integrator": Field("the integration rule", "choice", choices=INTEGRATORS, default="rk4"),
    "substeps": Field("integrator steps per control period", "integer", "", 1, 100, default=4),
}
FAULTS_FIELDS: Fields = {
    "stale_after_steps": STALE_AFTER_STEPS,
    "policy": Field(
        "a stale neighbour is held (hold) or taken as virtual, w = 0 (virtual)",
        "choice",
        choices=FAULT_POLICIES,
        default="hold",
    ),
    "hold_after_s": Field(
        "realtime: the sim holds the plants and fails the run when an agent's newest command is this old, or more "
        "than half the steps ran beyond the checked delay this long",
        "number",
        "s",
        0.05,
        3600.0,
        default=2.0,
    ),
}
CHECK_FIELDS: Fields = {
    "points": Field("operating points of the sampled-loop check", "integer", "", 1, 500, default=24),
    "horizon": Field("the in-process run's length; default the plan's", "number", "s", "10 dt", 3600.0),
    "neighbour_delay_steps": Field(
        "realtime: delay of neighbour data the run must tolerate; default 1 in realtime", "integer", "steps", 0, 50
    ),
    "command_delay_steps": Field(
        "realtime: delay of commands the run must tolerate; default 0", "integer", "steps", 0, 50
    ),
    "max_delay_steps": Field(
        "how far the delay scans go; default 4, or the larger delay", "integer", "steps", "the delays", 50
    ),
}
MONITOR_FIELDS: Fields = {
    "window_steps": Field("the watch's window", "integer", "steps", 10, 1e6, default=200),
    "max_limit_reversals": Field(
        "reversals between the drive limits within a window that mean divergence",
        "integer",
        "",
        0,
        "window_steps",
        default=20,
    ),
    "error_bound": Field(
        "an error beyond this means divergence; by default DIVERGENCE_FACTOR times the largest |x^d| of the "
        "agent's plan over the run, at least DIVERGENCE_FACTOR task units",
        "number",
        "task units",
        0.0,
        1e12,
    ),
    "delay_fraction": Field(
        "realtime: the share of a window's steps with neighbour data older than the checked delay that makes the "
        "run DEGRADED",
        "number",
        "",
        0.0,
        1.0,
        default=0.05,
    ),
}
SUPERVISION_FIELDS: Fields = {
    "error_bound": Field(
        "abandon an agent whose own share of its error, |c^-1 E| (|e| for a law without E), stays above this",
        "number",
        "task units",
        1e-12,
        1e6,
    ),
    "error_time_s": Field("how long it must stay above error_bound", "number", "s", 0.0, 600.0, default=0.1),
    "silence_s": Field(
        "realtime: abandon an agent silent while the sim advanced longer than this",
        "number",
        "s (sim time)",
        0.01,
        600.0,
    ),
    "readmit": Field(
        "realtime: take an agent the silence rule abandoned back into the ring once it publishes again "
        "(core.supervision; needs silence_s)",
        "flag",
        default=True,
    ),
    "readmit_after_s": Field(
        "how long it must publish again, every message within silence_s of the one before",
        "number",
        "s (sim time)",
        0.01,
        600.0,
        default=1.0,
    ),
    "lookahead_steps": Field(
        "how many steps ahead the planner publishes the desired motion; a decision takes effect that many steps "
        f"later (without a policy the planner runs {UNSUPERVISED_LOOKAHEAD_STEPS} ahead)",
        "integer",
        "steps",
        1,
        1000,
        default=4,
    ),
    "min_live": Field("the last agents never abandoned", "integer", "", 1, "n", default=2),
}
LAYOUT_FIELDS: Fields = {
    "hosting": Field(
        "process: one process per node, the distributed graph; grouped: group_size agents per process (the sim "
        "and the planner alone); composed: every node in one process",
        "choice",
        choices=HOSTINGS,
        default="process",
    ),
    "group_size": Field("grouped: agents per process; default n / cores rounded up", "integer", "", 1, 1000),
}
SCHEDULING_FIELDS: Fields = {
    "policy": Field(
        "other: the OS's normal scheduling; fifo or rr: SCHED_FIFO or SCHED_RR, the sim's process at priority "
        "and the controllers' one below (sync_tools.scheduling)",
        "choice",
        choices=("other", *POLICIES),
        default="other",
    ),
    "priority": Field("the sim's process's realtime priority", "integer", "", 2, 99, default=50),
    "lock_memory": Field("the scheduled processes lock their memory (mlockall)", "flag", default=True),
    "cpus": Field(
        "the CPUs the scheduled processes are pinned to; default any",
        "list",
        entry=Field("a CPU", "integer", "", 0, 4095),
    ),
}
MAX_VALUES = 100_000
"""More values than any scenario has (a few thousand): YAML aliases can repeat a list endlessly."""


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file and the field."""


class ScenarioLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats.

    YAML 1.1 reads an exponent without a dot or without a sign, as in 1e9, 1E-3, -2e5 and 1.5e3, as a
    string, which no number field takes.
    """


ScenarioLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def parse_yaml(text: str, where: str):
    """The value of YAML `text`, read by ScenarioLoader.

    Raises a one-line ScenarioError: `where`, then the line and column of the problem, then what
    PyYAML found.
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
    """Refuse what no field takes, before any field is read.

    That is an integer beyond a double, as every number is read as one, a YAML alias inside itself,
    and more than MAX_VALUES values.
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


def apply_override(raw: dict, assignment: str) -> None:
    """Apply one `dotted.key=value` to `raw`: the value parsed as YAML, list indices 0-based."""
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
    """The scenario's `check` section.

    points: operating points of the sampled-loop check. horizon: the in-process run's length (s),
    None for the plan's (`check.prepare`). neighbour_delay_steps, command_delay_steps: the delays
    the run must tolerate, in steps, realtime only; 1 and 0 there by default. max_delay_steps: how
    far the delay scans go.
    """

    points: int = 24
    horizon: float | None = None
    neighbour_delay_steps: int = 0
    command_delay_steps: int = 0
    max_delay_steps: int = 4


@dataclass(frozen=True)
class Layout:
    """How the launcher hosts the nodes, the scenario's `layout`.

    hosting: process, one process per node; grouped, agents in groups of `group_size`, None for
    n / cores rounded up; composed, all in one process. Every agent stays its own rclpy node in
    every layout, and lockstep results do not depend on it.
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
    scheduling: Scheduling = Scheduling()

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))
        object.__setattr__(self, "scenario", freeze(self.scenario))

    @property
    def n(self) -> int:
        """The number of agents."""
        return len(self.agents)

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self.dt_ns * 1e-9

    @property
    def topology(self) -> Topology:
        """The graph of neighbours."""
        return self.planner.build_topology()

    @property
    def coupled_dof(self) -> int | None:
        """How many leading DOF of e and w the ring couples (`coupled_dof`)."""
        return coupled_dof(p.kind for p in self.sim.plants)

    @property
    def unit(self) -> str:
        """The agents' task unit, "rad" or "m"; UNKNOWN_UNIT if the agents differ."""
        units = {a.unit for a in self.agents}
        return units.pop() if len(units) == 1 else UNKNOWN_UNIT

    def write(self, path: Path) -> None:
        """Write the run spec file every node reads its section of: JSON, floats exact."""
        write_json(path, self)

    @classmethod
    def read(cls, path: Path) -> RunSpec:
        """The run spec of a file `write` wrote."""
        return from_data(cls, read_json(path))


def _float_gains(gains: dict) -> dict:
    """Gains as doubles: YAML integers like k_r: [80, 80, 100] would declare integer parameters."""
    return {
        k: ([float(x) for x in v] if isinstance(v, (list, tuple)) else float(v)) if not isinstance(v, bool) else v
        for k, v in gains.items()
    }


def _agent_gains(law, sections: list[tuple[str, Mapping]], n_dof: int) -> dict:
    """The gains of one agent: law.gains, overridden by its own.

    Each is checked against the law's gain (`ParameterSpec.check`) for its n_dof where it is given.
    `sections` are (path, section) pairs.
    """
    specs = {spec.name: spec for spec in law.parameters}
    gains = {}
    for path, section in sections:
        given = check_fields(section.get("gains") or {}, specs, f"{path}gains", f"law {law.name}")
        for name, value in given.items():
            try:
                specs[name].check(value, n_dof)
            except ValueError as err:  # its message starts with the gain's name
                raise ScenarioError(f"{path}gains.{err}") from None
        gains.update(given)
    return gains


def _unit(law, plant: Plant, model_config: dict | None, robot) -> str:
    """The agent's task unit: the law's task coordinates', m if Cartesian, else the plant's state unit."""
    return law.task_unit(model_config, robot, plant.n_dof) or plant.model.unit


ALLOWABLE = ("Theorem", "sampled loop", "in-process run")


def _allow_unproven(value) -> tuple[str, ...]:
    """The scenario's allow_unproven as prefixes of the violations that may stand.

    false: none; true: every one; or a list of theorem names ("Theorem 3.2"), "sampled loop" and
    "in-process run", each a prefix of the violations it allows.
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


def _check_settings(section, mode: str, dt: float) -> CheckSettings:
    """The `check` section; delays only in realtime, where neighbour data default to 1 step late."""
    realtime = mode == "realtime"
    check = read_fields(section, CHECK_FIELDS, "check", {"10 dt": 10 * dt, "the delays": 0})
    defaults = {"neighbour_delay_steps": 1 if realtime else 0, "command_delay_steps": 0}
    delays = {}
    for key, default in defaults.items():
        if check[key] and not realtime:
            raise ScenarioError(f"check.{key}: lockstep runs have no delay; only mode realtime takes one")
        delays[key] = default if check[key] is None else check[key]
    largest = max(delays.values())
    scan = CHECK_FIELDS["max_delay_steps"].read(section or {}, "max_delay_steps", "check", {"the delays": largest})
    return CheckSettings(
        points=check["points"],
        horizon=check["horizon"],
        max_delay_steps=max(4, largest) if scan is None else scan,
        **delays,
    )


DIVERGENCE_FACTOR = 10.0
"""The default `monitor.error_bound`: this many times the plan's scale (`divergence_bound`)."""


def divergence_bound(plan, i: int, duration_s: float) -> float:
    """Agent i's default `monitor.error_bound`: DIVERGENCE_FACTOR x max(1, max_t |x^d_i(t)|).

    An error ten times the size of everything the plan asks for is divergence whatever the law; the
    floor of one task unit (m or rad) serves plans that stay near 0.

    Parameters
    ----------
    plan : Plan
        The run's plan.
    i : int
        The agent, 1-based.
    duration_s : float
        The run's length; x^d is sampled at 65 instants over it.

    Returns
    -------
    float
        The bound (task units).
    """
    scale = max(float(np.max(np.abs(plan.desired(i, t).x))) for t in np.linspace(0.0, duration_s, 65))
    return DIVERGENCE_FACTOR * max(1.0, scale)


def _monitor(section, plant: Plant, plan, i: int, duration_s: float) -> MonitorSpec:
    """The `monitor` section, with the plant's effort limit and the default divergence bound."""
    monitor = read_fields(section, MONITOR_FIELDS, "monitor")
    if monitor["error_bound"] is None:
        monitor["error_bound"] = divergence_bound(plan, i, duration_s)
    return MonitorSpec(**monitor, effort_limit=plant.model.effort_limit)


def coupled_dof(plant_kinds) -> int | None:
    """How many leading DOF of e and w the ring couples, from the agents' plant kinds; None for all.

    2, x and y, when every agent is a mobile robot: no law couples the third, its heading.
    """
    return 2 if all(kind == "mobile" for kind in plant_kinds) else None


def _supervision(section, n: int, plants: list[Plant], beta) -> tuple[SupervisionSpec, int, bool]:
    """The `supervision` section: the policy, the planner's lookahead in steps, and whether one is given.

    The policy is `core.supervision`'s; its error rule measures a mobile robot's x and y only, and
    judges the cross-coupled error with `beta` (None for a law without one).
    """
    if section is None:
        return SupervisionSpec(), UNSUPERVISED_LOOKAHEAD_STEPS, False
    policy = read_fields(section, SUPERVISION_FIELDS, "supervision", {"n": n})
    if policy["error_bound"] is None and policy["silence_s"] is None:
        raise ScenarioError("supervision: give error_bound (and error_time_s) and/or silence_s")
    given = [key for key in ("readmit", "readmit_after_s") if section.get(key) is not None]
    if policy["silence_s"] is None and given:
        raise ScenarioError(
            f"supervision.{given[0]}: readmission takes back agents the silence rule abandoned; "
            f"give silence_s, or leave {given[0]} out"
        )
    if not policy.pop("readmit") or policy["silence_s"] is None:
        policy["readmit_after_s"] = None
    lookahead = policy.pop("lookahead_steps")
    dof = coupled_dof(p.spec.kind for p in plants)
    coupling = None if beta is None else tuple(float(b) for b in np.atleast_1d(beta)[:dof])
    return SupervisionSpec(**policy, error_dof=dof, coupling_beta=coupling), lookahead, True


def _topology(section, n: int) -> Topology:
    """The `topology` section: its kind, or closed: false for a chain; both only if they agree."""
    topology = read_fields(section, TOPOLOGY_FIELDS, "topology")
    closed = topology["closed"]
    kind = topology["kind"] if "kind" in (section or {}) else "chain" if closed is False else "ring"
    if closed is not None and kind != ("ring" if closed else "chain"):
        raise ScenarioError(f"topology.closed: {closed} contradicts topology.kind {kind}; give one of them")
    return Topology(n, kind)


def _plants(agents: list, dt: float) -> tuple[list[Plant], tuple]:
    """Every agent's plant and its sensor, None for the exact state."""
    plants = [resolve_plant(a, f"agents.{i}.") for i, a in enumerate(agents)]
    sensors = tuple(
        resolve_encoder(a.get("sensor"), p.model, dt, f"agents.{i}.sensor")
        for i, (a, p) in enumerate(zip(agents, plants))
    )
    return plants, sensors


def _law_config(raw: dict, i: int, key: str) -> dict:
    """law.<key>, overridden by agents[i].<key> (0-based i): the mappings of gains or a model."""
    config = dict(raw["law"].get(key) or {})
    config.update(raw["agents"][i].get(key) or {})
    return config


def _agent_spec(raw: dict, law, i: int, plant: Plant, plan, topology: Topology, common: dict):
    """Agent i's (1-based) spec, and its ring-uniform gains as built."""
    robot = robot_model(plant.robot_description) if plant.robot_description else None
    sections = [("law.", raw["law"]), (f"agents.{i - 1}.", raw["agents"][i - 1])]
    gains = _float_gains(_agent_gains(law, sections, plant.n_dof))
    if raw["law"].get("normalize_alpha"):
        gains["alpha"] = _normalized_alpha(raw, law, gains, plan, i, common["steps"], common["dt"])
    config = _law_config(raw, i - 1, "model") or None
    if config is not None and not law.uses_model:
        raise ScenarioError(f"law.model: law {law.name} takes no model (only the manipulator laws do)")
    model = None
    if law.uses_model:
        config = law.resolve_model(config or {}, plant.model, robot, plant.q0, plan.desired(i, 0.0).x)
        model = law.build_model(config, robot, plant.n_dof)
    built = build_law(law.name, i, topology, plant.n_dof, gains, dt=common["dt"], model=model)
    uniform = {spec.name: getattr(built.gains, spec.name) for spec in law.parameters if spec.ring_uniform}
    spec = AgentSpec(
        index=i,
        n=topology.n,
        topology=topology.kind,
        virtual=topology.virtual,
        law=law.name,
        gains={name: gains.get(name, spec.default) for name, spec in built.gains.specs.items()},
        model=config,
        n_dof=plant.n_dof,
        effort_names=plant.effort_names(i),
        robot_description=plant.robot_description,
        unit=_unit(law, plant, config, robot),
        dt_ns=common["dt_ns"],
        mode=common["mode"],
        stale_after_steps=common["stale_after_steps"],
        hold_after_s=common["hold_after_s"],
        fault_policy=common["policy"],
        lockstep_timeout=common["lockstep_timeout"],
        monitor=_monitor(raw.get("monitor"), plant, plan, i, common["steps"] * common["dt"]),
    )
    return spec, uniform


def validate(raw: dict) -> RunSpec:
    """Check every field of a scenario and resolve it into a RunSpec.

    Parameters
    ----------
    raw : dict
        The scenario, a YAML mapping, overrides applied.

    Returns
    -------
    RunSpec
        The specs of the run's nodes, every default explicit.

    Raises
    ------
    ScenarioError
        The first bad field, named by its dotted path.
    """
    try:
        return _resolve(raw)
    except ValueError as err:  # the readers' (plans, plants, laws), whose messages name the field
        raise ScenarioError(str(err)) from None


def _resolve(raw: dict) -> RunSpec:
    """The phases of a scenario's resolution, each section read once, in the order they depend."""
    if not isinstance(raw, dict):
        raise ScenarioError("the scenario must be a YAML mapping")
    _check_values(raw)
    top = read_fields(raw, TOP_LEVEL)
    if not top["name"]:
        raise ScenarioError("name: missing (a non-empty string)")
    agents = top["agents"]
    if len(agents) < 2:
        raise ScenarioError("agents: need a list of at least 2 agents")
    for i, agent in enumerate(agents):
        read_fields(agent, AGENT_FIELDS, f"agents.{i}")
    dt_ns, steps = round(top["dt"] * 1e9), round(top["duration"] / top["dt"])
    topology = _topology(top["topology"], len(agents))
    law = LAWS[read_fields(top["law"], LAW_FIELDS, "law")["name"]]
    faults = read_fields(top["faults"], FAULTS_FIELDS, "faults")
    sim = read_fields(top["sim"], SIM_FIELDS, "sim")
    allow_unproven = _allow_unproven(top["allow_unproven"])
    check_settings = _check_settings(top["check"], top["mode"], top["dt"])
    plants, sensors = _plants(agents, dt_ns * 1e-9)
    start = [q for p in plants for q in p.spec.q0]
    _check_mechanism(top["plan"], plants)
    plan = build_plan(top["plan"], start)
    _check_plan_size(plan, plants)
    common = {
        "dt": dt_ns * 1e-9,
        "dt_ns": dt_ns,
        "steps": steps,
        "mode": top["mode"],
        "lockstep_timeout": top["lockstep_timeout"],
        **faults,
    }
    built = [_agent_spec(raw, law, i, plant, plan, topology, common) for i, plant in enumerate(plants, start=1)]
    agent_specs, uniform = [spec for spec, _ in built], {i: u for i, (_, u) in enumerate(built, start=1)}
    disturbances = resolve_disturbances(top["disturbances"], plants)
    # beta is ring-uniform (checked next): agent 1's is every agent's
    beta = uniform[1][law.coupling_gain] if law.cross_coupled_error else None
    supervision, lookahead, supervised = _supervision(top["supervision"], topology.n, plants, beta)
    _check_ring_uniform(law, uniform)
    layout = Layout(**read_fields(top["layout"], LAYOUT_FIELDS, "layout"))
    scheduling = read_fields(top["scheduling"], SCHEDULING_FIELDS, "scheduling")
    scheduling = Scheduling(**{**scheduling, "cpus": None if scheduling["cpus"] is None else tuple(scheduling["cpus"])})
    return RunSpec(
        name=top["name"],
        description=top["description"],
        mode=top["mode"],
        dt_ns=dt_ns,
        steps=steps,
        lockstep_timeout=top["lockstep_timeout"],
        sim=SimSpec(
            plants=tuple(p.spec for p in plants),
            disturbances=disturbances,
            dt_ns=dt_ns,
            steps=steps,
            mode=top["mode"],
            lockstep_timeout=top["lockstep_timeout"],
            hold_after_s=faults["hold_after_s"],
            sensors=sensors,
            **sim,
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
        scheduling=scheduling,
    )


def _check_plan_size(plan, plants: list[Plant]) -> None:
    """Refuse a plan for another number of agents, or with task coordinates an agent does not have.

    Every law's task has one coordinate per DOF.
    """
    if plan.n != len(plants):
        raise ScenarioError(f"plan: describes {plan.n} agents; the scenario has {len(plants)}")
    for i, plant in enumerate(plants, start=1):
        size = plan.desired(i, 0.0).x.size
        if size != plant.n_dof:
            raise ScenarioError(f"plan: gives agent {i} {size} task coordinates; its plant has {plant.n_dof} DOF")


def _check_mechanism(plan: dict | None, plants: list[Plant]) -> None:
    """Refuse prr agents that are not one P-R-R manipulator under a platform plan of its geometry.

    A P-R-R manipulator is three agents of kind prr, its chains 1-3, under a platform plan of the
    same geometry: the planner's inverse kinematics must be the plant's. Checked before the plan is
    built, whose start check would otherwise report the other geometry's start.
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
    """Whether two geometries are equal to rounding, as a preset and its written-out mapping are."""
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
    """alpha_i = alpha / c_i per DOF, for law.normalize_alpha.

    Every agent's own error gain in E_i is then 1 + alpha, whatever its c_i: the book's (3.13) with
    alpha diagonal, as it allows. Needs the Ch.3 laws' constant c and one common alpha.
    """
    if "alpha" not in {p.name for p in law.parameters}:
        raise ValueError(f"law.normalize_alpha: law {law.name} has no alpha")
    if "alpha" in (raw["agents"][i - 1].get("gains") or {}):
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
    """Read a scenario file, apply overrides and resolve it into a RunSpec.

    Parameters
    ----------
    path : str or Path
        The scenario's YAML file.
    overrides : list of str
        `dotted.key=value` assignments, as `launch.sh --set` gives them, applied in order: values
        read as YAML, list indices 0-based.

    Returns
    -------
    RunSpec
        As `validate`.

    Raises
    ------
    ScenarioError
        One line prefixed with the file name: the file unreadable, not YAML, a bad override or a bad
        field.
    """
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
