"""A run as per-step arrays, from the in-process reference or read back from a recorded bag.

Both sources fill the same `Run`, so a lockstep graph run and its reference compare field by field.
`load_bag` also gathers what a report needs around the arrays: the resolved scenario the launcher
wrote beside the bag, the ring topology, and whether the recorder closed the bag.

An agent whose controller measures through a sensor (`sync_sim.plants.sensors`) has two states:
the measured one its controller saw, on /agent_<i>/state with the e and w it published, and the
plant's true one, on /agent_<i>/true_state. `score_true_state` gives every run the errors of the
true state, e = x^d - x(q_true) and w = c e, by the same code for both sources.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml

from sync_control.core.laws.manipulator import task_map
from sync_control.core.plans import build_plan
from sync_control.core.plans.formation import FormationPlan
from sync_control.core.specs import thaw
from sync_control.core.topology import Topology
from sync_control.core.urdf import robot_model
from sync_control.ros.convert import DESIRED_FIELDS, ring_records, stamp_ns, time_msg, topology_from_ring
from sync_control.ros.names import SCENARIO_TOPIC
from sync_control.ros.runtime import STATE_NAMES
from sync_msgs.msg import DesiredState, NodeStatus

from .bag.reader import bag_info, mcap_files, read_decoded
from .contouring import ContourErrors, contour_errors
from .platform_pose import PlatformErrors, platform_errors
from .rundir import RUN_SPEC_FILE, recorded_run_dir
from .scenario import UNKNOWN_UNIT, RunSpec, ScenarioError, validate

# The per-step quantities of a graph run: Run field -> (agent topic suffix, message field, indexed by).
# sync_error carries its step index; the other topics are matched to steps by their stamp.
_FIELDS = {
    "e": ("sync_error", "e", "step"),
    "w": ("sync_error", "w", "step"),
    "w_dot": ("sync_error", "w_dot", "step"),
    "z": ("sync_error", "z", "step"),
    "tau": ("command", "effort", "stamp"),
    "q": ("state", "position", "stamp"),
    "q_true": ("true_state", "position", "stamp"),
    "x_d": ("desired", "x", "stamp"),
    "c": ("desired", "c", "stamp"),
}
_MCAP_MAGIC = b"\x89MCAP0\r\n"
# SI state units that tables and plots show in thousandths: Ch.3 errors are fractions of a mrad.
_MILLI = ("rad", "m")


def display_unit(unit: str, peak: float = 0.0) -> tuple[float, str]:
    """(factor, label) to show errors of a state `unit`: mrad for rad, mm for m, else unscaled.

    Unscaled too if their `peak` reaches one unit: a plot of a 6 rad step reads better in rad.
    """
    return (1e3, "m" + unit) if unit in _MILLI and peak < 1.0 else (1.0, unit)


@dataclass
class Run:
    """Per-step records: arrays of shape (steps, n) for one-DOF agents, (steps, n, m) for m DOF.

    t: the step times (s). q: measured positions, what the controllers saw; x_d: desired;
    c: coupling; e = x_d - x(q), x(q) = q unless the law has a task map; w = c e; w_dot;
    z: the law's signal; tau: command; all as the agents had them. q_true, e_true, w_true: the same
    of the plants' true state (`score_true_state`); without sensors they are q, e and w themselves.
    abandoned: agent -> the step from which the planner abandoned it (Remark 8.3). A topic a bag
    did not record leaves its array NaN.
    """

    t: np.ndarray
    q: np.ndarray
    x_d: np.ndarray
    e: np.ndarray
    w: np.ndarray
    w_dot: np.ndarray
    z: np.ndarray
    tau: np.ndarray
    abandoned: dict[int, int] = field(default_factory=dict)
    q_true: np.ndarray | None = None
    c: np.ndarray | None = None
    e_true: np.ndarray | None = None
    w_true: np.ndarray | None = None

    def __post_init__(self) -> None:
        for true, measured in (("q_true", "q"), ("e_true", "e"), ("w_true", "w")):
            if getattr(self, true) is None:
                setattr(self, true, getattr(self, measured))

    @property
    def n(self) -> int:
        """The number of agents."""
        return self.e.shape[1]

    def eps(self, topology: bool | str = True, true_state: bool = False) -> np.ndarray:
        """eps_i = w_i - w_{i+1} (2.9) of every step, as the ring computed it.

        From every agent's published w, or with `true_state` from the w of the plants' true state.
        An abandoned agent's w is 0 from its step on, a virtual robot; eps_n := 0 on an open chain;
        eps_i = w_i - w_1 for a follower. `topology` is a `Topology` kind, or True for a closed ring
        and False for an open chain.
        """
        w = self.w_true if true_state else self.w
        if self.abandoned:
            w = w.copy()
            for agent, k in self.abandoned.items():
                w[k:, agent - 1] = 0.0
        kind = topology if isinstance(topology, str) else ("ring" if topology else "chain")
        return Topology(self.n, kind).eps_all(w)

    def e_on_ring(self, true_state: bool = False) -> np.ndarray:
        """e of every agent while it is on the ring, NaN from the step it was abandoned on.

        With `true_state`, e of the plants' true state.
        """
        e = self.e_true if true_state else self.e
        if not self.abandoned:
            return e
        e = e.copy()
        for agent, k in self.abandoned.items():
            e[k:, agent - 1] = np.nan
        return e


@dataclass
class BagRun:
    """A recorded run and its context, as `load_bag` reads it.

    scenario: the resolved scenario the launcher wrote beside the bag, a raw mapping, or None.
    closed: a closed ring, from /ring, else the scenario, else True. complete: the recorder closed
    the bag, every .mcap has its summary. messages: agent messages read. warnings: for the reader.
    statuses: each node's last recorded NodeStatus, {node: (state name, detail)}. degraded: every
    distinct (node, detail) a node reported DEGRADED with during the run. abandon_reasons: agent ->
    why the planner abandoned it. readmitted: (agent, from step, readmitted at, reason) of each
    abandonment that ended in a readmission (`run.abandoned` has the agents abandoned at the end).
    topology: the `Topology` kind, ring, chain or leader_follower.
    outcome, outcome_reason: how the launcher found the run ended, done, degraded, failed or interrupted, from
    the bag's custom_data; None for a bag it did not record.
    """

    path: Path
    run: Run
    scenario: dict | None
    closed: bool
    complete: bool
    messages: int
    warnings: list[str] = field(default_factory=list)
    statuses: dict[str, tuple[str, str]] = field(default_factory=dict)
    degraded: list[tuple[str, str]] = field(default_factory=list)
    abandon_reasons: dict[int, str] = field(default_factory=dict)
    readmitted: list[tuple[int, int, int, str]] = field(default_factory=list)
    topology: str = "ring"
    outcome: str | None = None
    outcome_reason: str = ""

    @property
    def failure(self) -> str | None:
        """Why the run failed, from the recorded statuses; None if no node failed.

        The first node that failed for its own reason counts, one whose detail does not just pass on
        another's failure.
        """
        failed = [(node, detail) for node, (state, detail) in self.statuses.items() if state == "FAILED"]
        failed.sort(key=lambda f: " failed: " in f[1])
        return f"{failed[0][0]}: {failed[0][1]}" if failed else None

    @property
    def unproven(self) -> str | None:
        """What the start check found outside the guarantees of a run started with allow_unproven."""
        for _node, detail in self.degraded:
            if detail.startswith("unproven: "):
                return detail[len("unproven: ") :]
        return None

    @property
    def name(self) -> str:
        """The scenario's name, else the bag directory's."""
        return self.scenario["name"] if self.scenario and self.scenario.get("name") else self.path.name

    @cached_property
    def spec(self) -> RunSpec | None:
        """The run spec beside the bag, else the one its scenario resolves into; None if neither.

        Bags recorded before run specs have only the scenario. Cached: plots ask once per agent.
        """
        spec_file = recorded_run_dir(self.path.resolve()) / RUN_SPEC_FILE
        try:
            if spec_file.is_file():
                return RunSpec.read(spec_file)
            return validate(self.scenario) if self.scenario else None
        except (ScenarioError, ValueError):
            return None

    @cached_property
    def plan(self):
        """The run's plan (`core.plans`), rebuilt from its spec; None without a spec."""
        spec = self.spec
        return None if spec is None else build_plan(thaw(spec.planner.plan), list(spec.planner.start))

    @cached_property
    def contour_errors(self) -> ContourErrors | None:
        """The contour errors of a Ch.6 contour run (`contouring.contour_errors`), None for other plans.

        Cached: the report and two figures read them.
        """
        return contour_errors(self.plan, self.run)

    @cached_property
    def platform_errors(self) -> PlatformErrors | None:
        """The pose and pose error of a Ch.7 platform run (`platform_pose.platform_errors`), or None.

        None for other plans. Cached: the report and two figures read them.
        """
        return platform_errors(self.plan, self.run)

    def guard_activity(self) -> np.ndarray | None:
        """The fraction of the steps on which a formation's c_i guard clamped each robot's x and y c_i.

        Shape (n, 2); None for a plan without a guard.
        """
        plan = self.plan
        if not isinstance(plan, FormationPlan) or plan.p_min is None:
            return None
        active = np.array([[plan.guard_active(i, t) for i in range(1, self.run.n + 1)] for t in self.run.t])
        return active.mean(axis=0)

    @property
    def sensed(self) -> list[int]:
        """The agents (1-based) whose controllers measured through a sensor (`spec.sim.sensors`)."""
        spec = self.spec
        return [] if spec is None else [i for i, s in enumerate(spec.sim.sensors, start=1) if s is not None]

    @property
    def unit(self) -> str:
        """The agents' task unit (RunSpec.unit); UNKNOWN_UNIT without a spec."""
        return self.spec.unit if self.spec is not None else UNKNOWN_UNIT

    @property
    def coupled_dof(self) -> int | None:
        """How many leading DOF of e and w the ring couples; None for all.

        2, x and y, for mobile robots, whose third DOF is the heading.
        """
        return self.spec.coupled_dof if self.spec is not None else None


def score_true_state(run: Run, spec: RunSpec | None) -> Run:
    """`run` with q_true, e_true and w_true set to those of the plants' true state.

    For an agent measured through a sensor (`spec.sim.sensors`): the recorded true positions,
    e = x^d - x(q_true) (2.1) and w = c e, x() its law's task map: the state itself for the Ch.3
    laws and joint tasks, the tool position for a Cartesian one. For every other agent, and without
    a spec, the measured arrays, which are then the true state.
    """
    sensed = [i for i, sensor in enumerate(spec.sim.sensors) if sensor is not None] if spec is not None else []
    if not sensed:
        run.q_true, run.e_true, run.w_true = run.q, run.e, run.w
        return run
    q_true, e, w = run.q.copy(), run.e.copy(), run.w.copy()
    for i in sensed:
        q_true[:, i] = run.q_true[:, i]
        e[:, i] = run.x_d[:, i] - _task_position(spec.agents[i], q_true[:, i])
        w[:, i] = run.c[:, i] * e[:, i]
    run.q_true, run.e_true, run.w_true = q_true, e, w
    return run


def _task_position(agent, q: np.ndarray) -> np.ndarray:
    """x(q) of every step's q, a row each, in the task of the agent's law; NaN rows stay NaN.

    x(q) = q unless its law.model maps it (`core.tasks`).
    """
    if agent.model is None:
        return q
    robot = robot_model(agent.robot_description) if agent.robot_description else None
    task = task_map(thaw(agent.model), robot, agent.n_dof)
    rows, zero = q.reshape(q.shape[0], -1), np.zeros(agent.n_dof)
    x = np.full_like(rows, np.nan)
    for k, row in enumerate(rows):
        if np.all(np.isfinite(row)):
            x[k] = task.update(row, zero).x
    return x.reshape(q.shape)


def _float_arrays(msg) -> list[str]:
    """The float64[] fields of a message.

    By its type, or for a message decoded by a bag's stored definition, an older release's type as
    a plain namespace, the fields that hold lists of floats.
    """
    fields = getattr(type(msg), "get_fields_and_field_types", None)
    if fields is not None:
        return [name for name, kind in fields().items() if kind == "sequence<double>"]
    return [
        name
        for name, value in vars(msg).items()
        if isinstance(value, (list, tuple)) and all(isinstance(v, float) for v in value)
    ]


def _usable(messages: list, agent: int, index: str, steps: int, dt_ns: int) -> tuple[dict, int]:
    """The message of each step 0..steps-1 the nodes would have used, and how many others there were.

    That is a step's first message that is whole: every float array finite and as long as in most
    of the topic's messages, and its `agent` field, if it has one, the topic's agent.
    """
    if not messages:
        return {}, 0
    names = _float_arrays(messages[0])
    lengths = [tuple(len(getattr(msg, name)) for name in names) for msg in messages]
    shape = Counter(lengths).most_common(1)[0][0]
    chosen, skipped = {}, 0
    for msg, length in zip(messages, lengths):
        k = msg.step if index == "step" else stamp_ns(msg.header.stamp) // dt_ns
        if not 0 <= k < steps:
            continue
        if (
            k in chosen
            or length != shape
            or getattr(msg, "agent", agent) != agent
            or not all(np.all(np.isfinite(getattr(msg, name))) for name in names)
        ):
            skipped += 1
            continue
        chosen[k] = msg
    return chosen, skipped


def _desired_samples(messages: list, dt_ns: int) -> list:
    """DesiredStates one per step, a block of `steps` > 1 split into its samples.

    Each sample is stamped with its own period. A block whose arrays do not divide into its steps is
    kept whole, and skipped as malformed like any message of the wrong length.
    """
    out = []
    for msg in messages:
        steps = getattr(msg, "steps", 0) or 1
        m, rest = divmod(len(msg.x), steps)
        if steps == 1 or rest:
            out.append(msg)
            continue
        first = stamp_ns(msg.header.stamp)
        for j in range(steps):
            sample = DesiredState(
                agent=msg.agent,
                steps=1,
                abandoned=msg.abandoned,
                **{name: getattr(msg, name)[j * m : (j + 1) * m] for name in DESIRED_FIELDS},
            )
            sample.header.stamp, sample.header.frame_id = time_msg(first + j * dt_ns), msg.header.frame_id
            out.append(sample)
    return out


def _run_from_messages(by_topic: dict[str, list], n: int, steps: int, dt_ns: int) -> tuple[Run, int]:
    """Stack the messages into (steps, n[, m]) arrays; m is taken from each field's first message.

    Per topic and step only the message the nodes would have used counts (`_usable`); the nodes
    drop the others, and how many there were is returned with the run.
    """
    fields, skipped = {}, 0
    usable = {}
    for topic, messages in by_topic.items():
        agent = int(topic.split("/")[1][len("agent_") :]) if topic.startswith("/agent_") else 0
        index = "step" if topic.endswith("/sync_error") else "stamp"
        usable[topic], count = _usable(messages, agent, index, steps, dt_ns)
        skipped += count
    for name, (suffix, attr, _index) in _FIELDS.items():
        per_agent = []
        for i in range(1, n + 1):
            messages = usable.get(f"/agent_{i}/{suffix}", {})
            first = next(iter(messages.values()), None)
            m = max(1, len(getattr(first, attr))) if first is not None else 1
            out = np.full((steps, m), np.nan)
            for k, msg in messages.items():
                values = getattr(msg, attr)
                # A law without z publishes it empty: zero, as in the reference.
                out[k] = values if len(values) else 0.0
            per_agent.append(out)
        width = max(a.shape[1] for a in per_agent)
        stacked = np.full((steps, n, width), np.nan)
        for i, a in enumerate(per_agent):
            stacked[:, i, : a.shape[1]] = a
        fields[name] = stacked[:, :, 0] if width == 1 else stacked
    return Run(t=np.arange(steps) * dt_ns * 1e-9, **fields), skipped


def _check_readable(bag: Path) -> list[Path]:
    """The bag's .mcap files; a one-line ValueError if `bag` is not a readable MCAP bag."""
    if not bag.exists():
        raise ValueError("no such file or directory")
    try:
        paths = mcap_files(bag)
    except FileNotFoundError:
        raise ValueError("not a rosbag2 bag: no .mcap file in it") from None
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        raise ValueError(f"not a rosbag2 bag: unreadable metadata.yaml ({err})") from None
    for path in paths:
        try:
            with open(path, "rb") as stream:
                magic = stream.read(len(_MCAP_MAGIC))
        except OSError as err:
            raise ValueError(f"cannot read {path.name}: {err.strerror}") from None
        if magic != _MCAP_MAGIC:
            raise ValueError(f"{path.name} is not an MCAP file (bad magic bytes)")
    return paths


def load_bag(bag: str | Path) -> BagRun:
    """Read a recorded graph run and what a report needs around it.

    A bag whose recorder was killed is read up to its last complete chunk; the steps every agent
    has are kept, and the warnings say how many messages that was.

    Parameters
    ----------
    bag : str or Path
        The bag directory of a recorded graph run (`launch.sh --record`).

    Returns
    -------
    BagRun
        The per-step arrays (`BagRun.run`, the true state scored) and their context: scenario,
        topology, node statuses, outcome and warnings.

    Raises
    ------
    ValueError
        With a one-line reason, if the bag is not readable or holds no graph run.
    """
    bag = Path(bag)
    _check_readable(bag)
    by_topic: dict[str, list] = {}
    ring = None
    statuses: dict[str, tuple[str, str]] = {}
    degraded: list[tuple[str, str]] = []
    scenario_text = None

    def wanted(topic: str) -> bool:
        return (
            topic in ("/ring", SCENARIO_TOPIC)
            or topic.endswith("/status")
            or topic.startswith("/agent_")
            and topic.rsplit("/", 1)[1] in ("sync_error", "command", "state", "true_state", "desired")
        )

    for topic, type_name, _t, msg in read_decoded(bag, wanted):
        if topic == "/ring":
            ring = msg
        elif topic == SCENARIO_TOPIC:
            scenario_text = msg.data
        elif topic.endswith("/status"):
            if type_name == "sync_msgs/msg/NodeStatus":
                statuses[msg.node] = (STATE_NAMES.get(msg.state, str(msg.state)), msg.detail)
                if msg.state == NodeStatus.DEGRADED and (msg.node, msg.detail) not in degraded:
                    degraded.append((msg.node, msg.detail))
        else:
            by_topic.setdefault(topic, []).append(msg)
    n = sum(1 for t in by_topic if t.endswith("/sync_error"))
    if n == 0 or any(f"/agent_{i}/sync_error" not in by_topic for i in range(1, n + 1)):
        found = ", ".join(sorted(by_topic)) or "none"
        raise ValueError(
            f"no /agent_1..n/sync_error topics (agent topics found: {found}); "
            "record a graph run with launch.sh --record"
        )
    errors = [by_topic[f"/agent_{i}/sync_error"] for i in range(1, n + 1)]
    # Steps 0..steps-1 that every agent still on the ring has (a killed recorder leaves the last
    # ones ragged; an abandoned agent whose process ended has none after it, NaN in the arrays).
    # a RingStatus recorded before abandonment existed (an older bag) has no abandoned fields; an
    # agent readmitted is back on the ring at the end
    records = ring_records(ring) if hasattr(ring, "abandoned") else []
    abandoned = {a: k for a, k, back, _ in records if back is None}
    gone = set(abandoned)
    steps = min(1 + max(m.step for m in msgs) for i, msgs in enumerate(errors, start=1) if i not in gone)
    sample = next((m for m in errors[0] if m.step > 0), None)
    if sample is None:
        raise ValueError("fewer than two control steps recorded; nothing to report")
    dt_ns = stamp_ns(sample.header.stamp) // sample.step
    for topic in [t for t in by_topic if t.endswith("/desired")]:
        by_topic[topic] = _desired_samples(by_topic[topic], dt_ns)
    run, skipped = _run_from_messages(by_topic, n, steps, dt_ns)
    run.abandoned = abandoned
    reasons = {a: why for a, _, back, why in records if back is None}
    # The run directory beside the bag, else the scenario the planner latched into it (a bag
    # recorded from a replay has no run directory of its own).
    scenario_file = recorded_run_dir(bag.resolve()) / "scenario.yaml"
    scenario = yaml.safe_load(scenario_file.read_text() if scenario_file.is_file() else scenario_text or "null")
    closed = (
        bool(ring.closed) if ring is not None else bool(((scenario or {}).get("topology") or {}).get("closed", True))
    )
    topology = (
        topology_from_ring(ring).kind
        if ring is not None and getattr(ring, "topology", "")
        else ((scenario or {}).get("topology") or {}).get("kind") or ("ring" if closed else "chain")
    )
    info = bag_info(bag)
    messages = sum(len(v) for v in by_topic.values())
    warnings = []
    if info["cut_short"]:
        warnings.append(f"the recording is incomplete, {info['cut_short']}: {steps} steps recorded")
    elif not info["complete"]:
        warnings.append(
            f"the recorder did not close this bag (killed?): read {info['message_count']} messages "
            f"({messages} of agents) up to its last complete chunk, {steps} steps"
        )
    if skipped:
        warnings.append(
            f"{skipped} recorded agent messages skipped: a wrong length, values not finite, or a "
            "second message for a step (the nodes drop such messages too)"
        )
    missing = int(np.isnan(run.e_on_ring()).any(axis=tuple(range(1, run.e.ndim))).sum())
    if missing:
        warnings.append(f"{missing} of {steps} steps lack some agent's sync_error; metrics skip them")
    if scenario is None:
        warnings.append(f"no scenario at {scenario_file} nor on {SCENARIO_TOPIC} in the bag; units unknown")
    custom = info["custom_data"]
    result = BagRun(
        bag,
        run,
        scenario,
        closed,
        info["complete"],
        messages,
        warnings,
        statuses,
        degraded,
        reasons,
        outcome=custom.get("sync_control.outcome"),
        outcome_reason=custom.get("sync_control.reason", ""),
        topology=topology,
        readmitted=[r for r in records if r[2] is not None],
    )
    score_true_state(run, result.spec)
    for i in result.sensed:
        if f"/agent_{i}/true_state" not in by_topic:
            warnings.append(
                f"agent {i} measured through a sensor, but its /agent_{i}/true_state was not recorded: "
                "its true-state errors are unknown (NaN); --measured scores what its controller saw"
            )
    if result.failure:
        warnings.append(f"the run FAILED: {result.failure}")
    elif result.outcome not in (None, "done"):
        warnings.append(
            f"the run {result.outcome.upper()}" + (f": {result.outcome_reason}" if result.outcome_reason else "")
        )
    if result.unproven:
        warnings.append(f"the run was started outside its guarantees (allow_unproven): {result.unproven}")
    return result


def run_from_bag(bag: str | Path) -> Run:
    """The per-step arrays of a recorded graph run, rebuilt from its agents' topics.

    Parameters
    ----------
    bag : str or Path
        The bag, as for `load_bag`.

    Returns
    -------
    Run
        `load_bag(bag).run`.

    Raises
    ------
    ValueError
        As `load_bag`.
    """
    return load_bag(bag).run
