"""Resolved, immutable descriptions of the nodes of a run, and their JSON form.

The launcher reads and checks a scenario once (`sync_tools.scenario`) and resolves it into one
spec per node: every default made explicit, gains merged, presets and URDFs expanded, `base:
auto` and fitted parameters turned into numbers. Nodes and the in-process reference build their
objects from these specs and never see the scenario file. A spec is a frozen dataclass whose
containers are frozen too (`freeze`); `to_data` / `from_data` give and take its JSON form, with
floats written so that they read back bit for bit.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .laws import LAWS, build_law
from .monitor import MonitorSpec
from .stepper import AgentStepper, NeighbourPolicy
from .supervision import SupervisionSpec
from .topology import Topology
from .urdf import robot_model


def freeze(value):
    """A value made immutable all the way down.

    Parameters
    ----------
    value : object
        A mapping, list, tuple, array or plain value, nested.

    Returns
    -------
    object
        Mappings as read-only mappings (types.MappingProxyType), lists, tuples and arrays as
        tuples, other values as they are.
    """
    if isinstance(value, Mapping):
        return types.MappingProxyType({k: freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    if isinstance(value, np.ndarray):
        return freeze(value.tolist())
    return value


def thaw(value):
    """The plain form of a frozen value, for builders that take scenario sections.

    Parameters
    ----------
    value : object
        A frozen value (`freeze`).

    Returns
    -------
    object
        Mappings as dicts and tuples as lists, all the way down.
    """
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [thaw(v) for v in value]
    return value


def to_data(value):
    """A spec, or anything in one, as JSON-ready data.

    Parameters
    ----------
    value : object
        A spec dataclass, mapping, tuple, frozenset or plain value.

    Returns
    -------
    object
        Dataclasses as dicts of their fields, mappings as dicts with str keys, frozensets as
        sorted lists, tuples as lists.
    """
    if dataclasses.is_dataclass(value):
        return {f.name: to_data(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_data(v) for k, v in value.items()}
    if isinstance(value, frozenset):
        return sorted(value)
    if isinstance(value, (list, tuple)):
        return [to_data(v) for v in value]
    return value


def from_data(cls, data):
    """A spec from `to_data`'s form, nested specs, tuples, frozensets and mappings converted back.

    Parameters
    ----------
    cls : type
        The spec's dataclass.
    data : dict
        Its JSON form; an absent field takes its default.

    Returns
    -------
    object
        The spec, an instance of `cls`.
    """
    return cls(**{name: _convert(hint, data[name]) for name, hint in _field_hints(cls) if name in data})


@functools.cache
def _field_hints(cls) -> tuple[tuple[str, object], ...]:
    """(field name, type) of a spec class; resolving the annotations is most of a conversion's cost."""
    hints = typing.get_type_hints(cls)
    return tuple((f.name, hints[f.name]) for f in dataclasses.fields(cls))


def _convert(hint, value):
    if value is None:
        return None
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        hint = next(a for a in args if a is not type(None))
        return _convert(hint, value)
    if dataclasses.is_dataclass(hint):
        return from_data(hint, value)
    if origin is tuple and args and args[-1] is Ellipsis:
        return tuple(_convert(args[0], v) for v in value)
    if origin is frozenset:
        return frozenset(value)
    return freeze(value)


def write_json(path: Path, spec) -> None:
    """Write a spec's JSON form (`to_data`), its floats as they read back bit for bit.

    Parameters
    ----------
    path : Path
        The file to write.
    spec : object
        The spec.
    """
    Path(path).write_text(json.dumps(to_data(spec), indent=1))


def read_json(path: Path) -> dict:
    """Read a spec file's JSON.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    dict
        The parsed JSON, for `from_data`.

    Raises
    ------
    ValueError
        Naming the file, if it cannot be read or is not valid JSON.
    """
    try:
        return json.loads(Path(path).read_text())
    except OSError as err:
        raise ValueError(f"spec file {path}: {err.strerror}") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"spec file {path}: not valid JSON ({err})") from None


@dataclass(frozen=True)
class AgentSpec:
    """Everything agent i's controller needs, resolved."""

    index: int
    n: int
    topology: str  # topology.KINDS
    virtual: frozenset[int]
    law: str
    gains: Mapping  # every parameter of the law: a number, or one per DOF
    model: Mapping | None  # the resolved law.model of a manipulator law, else None
    n_dof: int
    effort_names: tuple[str, ...]  # of its commands (joints, or a mobile robot's forces or wheels)
    robot_description: str | None
    unit: str  # of the task coordinates x^d, e (and eps for c = 1)
    dt_ns: int
    mode: str
    stale_after_steps: int
    fault_policy: str
    lockstep_timeout: float
    monitor: MonitorSpec = MonitorSpec()
    hold_after_s: float = 2.0  # faults.hold_after_s: realtime, how long a late desired motion is held

    def __post_init__(self) -> None:
        for name in ("gains", "model", "effort_names", "virtual"):
            object.__setattr__(
                self, name, freeze(getattr(self, name)) if name != "virtual" else frozenset(getattr(self, name))
            )

    def build_topology(self) -> Topology:
        """The ring's topology.

        Returns
        -------
        Topology
            n agents of kind `topology`, with the `virtual` ones.
        """
        return Topology(self.n, self.topology, self.virtual)

    def policy(self) -> NeighbourPolicy:
        """How the agent's steps get their neighbours' data.

        Returns
        -------
        NeighbourPolicy
            From `mode`, `stale_after_steps`, `fault_policy` and `hold_after_s`.
        """
        return NeighbourPolicy(
            lockstep=self.mode == "lockstep",
            stale_after_steps=self.stale_after_steps,
            virtual_when_stale=self.fault_policy == "virtual",
            desired_hold_steps=max(1, round(self.hold_after_s * 1e9 / self.dt_ns)),
        )


def build_stepper(spec: AgentSpec) -> AgentStepper:
    """The agent's law inside its stepper.

    Parameters
    ----------
    spec : AgentSpec
        The agent's resolved spec; its URDF is parsed once per process (`urdf.robot_model`).

    Returns
    -------
    AgentStepper
        The stepper of the law, its model built from `spec.model`, at period dt_ns * 1e-9 s.
    """
    robot = robot_model(spec.robot_description) if spec.robot_description else None
    model = None if spec.model is None else LAWS[spec.law].build_model(thaw(spec.model), robot, spec.n_dof)
    law = build_law(
        spec.law, spec.index, spec.build_topology(), spec.n_dof, thaw(spec.gains), dt=spec.dt_ns * 1e-9, model=model
    )
    return AgentStepper(law, spec.build_topology(), spec.policy())


@dataclass(frozen=True)
class PlannerSpec:
    """What the planner needs: the plan, the ring, and each agent's ring-uniform gains."""

    n: int
    topology: str
    virtual: frozenset[int]
    dt_ns: int
    steps: int
    plan: Mapping  # the scenario's plan section, checked
    start: tuple[float, ...]  # the agents' initial positions, agent by agent (the plan's start)
    law: str
    ring_uniform: tuple[Mapping, ...]  # per agent 1..n: {gain: value} of the ring-uniform gains
    lookahead_steps: int = 50
    unproven: tuple[str, ...] = ()  # what the start check found outside the guarantees (allow_unproven)
    # The abandonment policy (Ch.8); the default has no rule, only requests to /planner/abandon.
    supervision: SupervisionSpec = SupervisionSpec()
    supervised: bool = False  # the scenario has a policy: lockstep publishes only steps it judged

    def __post_init__(self) -> None:
        object.__setattr__(self, "plan", freeze(self.plan))
        object.__setattr__(self, "ring_uniform", freeze(self.ring_uniform))
        object.__setattr__(self, "start", tuple(float(q) for q in self.start))
        object.__setattr__(self, "virtual", frozenset(self.virtual))
        object.__setattr__(self, "unproven", tuple(self.unproven))

    def build_topology(self) -> Topology:
        """The ring's topology.

        Returns
        -------
        Topology
            n agents of kind `topology`, with the `virtual` ones.
        """
        return Topology(self.n, self.topology, self.virtual)
