"""Injected disturbances: effort pulses d_i(t), end-effector force pulses f_i(t), actuator faults.

An effort pulse is added to an agent's command before the drive saturates. The book's Fig
3.11/3.12 experiment adds +1 A to the current command of axis 3 from 90 to 130 ms:
``EffortPulse(agent=3, start_s=0.090, end_s=0.130, amplitude=1.0)``.

A force pulse pushes on a frame of an arm, as the book's Ch.5 Figs 5.14-5.17 push robot 1 during
0.5 <= t < 0.75 s without giving magnitude or direction. The plant maps it to joint torque
J_v(q)^T f, outside the drive's saturation since it is not the drive's doing.

An actuator fault scales what an agent's drives deliver: from `start_s` on, sat(eta tau + d)
instead of sat(tau + d), eta in [0, 1], as a weakened motor, a worn gear or a drive in current
foldback would. It is one physical reading [ext] of the book's failure run, Fig 8.7, where robot
18 "lags soon after the start" by a mechanism the book leaves open; scenarios/ch8_failure.yaml has
its drives fail: ``ActuatorFault(agent=18, start_s=0.1, efficiency=0.0)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from sync_control.core.fields import REQUIRED, Field, Fields, check_fields, read_fields

_AGENT = Field("the agent it acts on, by its ring index", "integer", "", 1, "n", default=REQUIRED)
_START = Field("when it starts", "number", "s", default=REQUIRED)
_END = Field("when it ends", "number", "s", "start", open_low=True, default=REQUIRED)
DISTURBANCE_FIELDS: dict[str, Fields] = {
    "effort": {
        "agent": _AGENT,
        "start": _START,
        "end": _END,
        "amplitude": Field(
            "effort added to the command before the drive's limit: one value, or one per actuator",
            "numbers",
            "effort units",
            default=REQUIRED,
        ),
    },
    "force": {
        "agent": _AGENT,
        "start": _START,
        "end": _END,
        "force": Field(
            "[fx, fy, fz] on the frame's origin, in world axes; arms only", "numbers", "N", size=3, default=REQUIRED
        ),
        "frame": Field("the frame pushed; default the arm's ee_frame", "text"),
    },
    "fault": {
        "agent": _AGENT,
        "start": _START,
        "efficiency": Field(
            "the share of the commanded effort the drives deliver", "number", "", 0.0, 1.0, default=REQUIRED
        ),
        "end": replace(_END, meaning="when it ends; inf: never", high=math.inf, default=math.inf),
    },
}
"""A disturbance's fields per kind (`resolve_disturbances`); the classes name the times start_s, end_s."""
_KIND_MARK = {"effort": "amplitude", "force": "force", "fault": "efficiency"}
"""The field that tells an entry's kind."""
_CLASS_NAMES = {"start": "start_s", "end": "end_s"}
_SCENARIO_NAMES = {name: field for field, name in _CLASS_NAMES.items()}


@dataclass(frozen=True)
class EffortPulse:
    """A constant effort offset on one agent over the window start_s <= t < end_s.

    agent is the 1-based ring index. amplitude is in the agent's effort units, A for a motion axis
    and N m for a joint: one number for every actuator, or one per actuator.
    """

    agent: int
    start_s: float
    end_s: float
    amplitude: float | Sequence[float]

    def __post_init__(self) -> None:
        _normalize(self, "effort")

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


@dataclass(frozen=True)
class ForcePulse:
    """A constant force on a frame of one arm over the window start_s <= t < end_s.

    agent is the 1-based ring index; force is (fx, fy, fz) in N in the arm's world-aligned axes,
    those of the URDF root frame; frame names the frame whose origin it acts on, None for the arm's
    end-effector frame.
    """

    agent: int
    start_s: float
    end_s: float
    force: Sequence[float]
    frame: str | None = None

    def __post_init__(self) -> None:
        _normalize(self, "force")

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


@dataclass(frozen=True)
class ActuatorFault:
    """From start_s until end_s, the agent's drives deliver efficiency times the commanded effort.

    The fault acts on every actuator; end_s None or inf lasts the rest of the run. agent is the
    1-based ring index.
    """

    agent: int
    start_s: float
    efficiency: float
    end_s: float | None = None  # None: DISTURBANCE_FIELDS' default, inf

    def __post_init__(self) -> None:
        _normalize(self, "fault")

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


def efficiency_at(faults: Iterable[ActuatorFault], agent: int, t: float) -> float:
    """eta_agent(t): the product of the agent's faults active at t (independent losses), else 1."""
    eta = 1.0
    for f in faults:
        if f.agent == agent and f.active(t):
            eta *= f.efficiency
    return eta


def _read(kind: str, entry: Mapping, where: str, n: float = math.inf) -> dict:
    """The fields of a `kind` disturbance entry, checked, renamed from the scenario's names to the classes'.

    A bad field is a ValueError naming where.<field>. n is the number of agents; a disturbance
    alone, not yet in a run, may be on any ring index >= 1.
    """
    values = read_fields(entry, DISTURBANCE_FIELDS[kind], where, {"n": n}, DISTURBANCE_NAMES[kind])
    if kind == "effort":
        amplitude = values["amplitude"]
        if amplitude.ndim > 1 or amplitude.size == 0:
            raise ValueError(f"{where}.amplitude: need one number or a list of numbers, got {entry['amplitude']!r}")
        # One number stays one (for every DOF): the spec keeps the form it was given in.
        values["amplitude"] = float(amplitude) if amplitude.ndim == 0 else tuple(amplitude.tolist())
    if kind == "force":
        values["force"] = tuple(values["force"].tolist())
    return {_CLASS_NAMES.get(name, name): value for name, value in values.items()}


def _normalize(disturbance, kind: str) -> None:
    """A disturbance's fields checked (`_read`) and stored as read, floats and tuples.

    Equal disturbances then compare equal, and the frozen object hashes.
    """
    given = {_SCENARIO_NAMES.get(name, name): value for name, value in asdict(disturbance).items()}
    for name, value in _read(kind, given, type(disturbance).__name__).items():
        object.__setattr__(disturbance, name, value)


def disturbance_at(pulses: Iterable[EffortPulse], agent: int, t: float, n_dof: int) -> np.ndarray:
    """d_agent(t): the sum of the agent's pulses active at t, else zeros, of length n_dof.

    n_dof is the length of the agent's effort vector, its n_effort. A pulse with another number of
    amplitudes is a ValueError, at every call.
    """
    d = np.zeros(n_dof)
    for p in pulses:
        if p.agent != agent:
            continue
        # Checked on every call, not only inside the window, so a bad scenario fails at t = 0.
        if isinstance(p.amplitude, tuple) and len(p.amplitude) != n_dof:
            raise ValueError(f"EffortPulse on agent {agent} has {len(p.amplitude)} amplitudes for {n_dof} DOF")
        if p.active(t):
            d += p.amplitude
    return d


Disturbance = EffortPulse | ForcePulse | ActuatorFault
_DISTURBANCE_CLASSES = {"effort": EffortPulse, "force": ForcePulse, "fault": ActuatorFault}
_DISTURBANCE_KINDS = {cls: kind for kind, cls in _DISTURBANCE_CLASSES.items()}
DISTURBANCE_NAMES = {"effort": "an effort pulse", "force": "a force pulse", "fault": "an actuator fault"}
_NEED = (
    "need agent, start, end and either amplitude (effort) or force (arm), "
    "or agent, start, efficiency and optional end (actuator fault)"
)


def resolve_disturbances(raw: list, plants: list) -> tuple[dict, ...]:
    """The scenario's `disturbances` list, checked against the agents' plants, as their fields.

    Each entry is an effort pulse {agent, start, end, amplitude}, on an arm a force pulse {agent,
    start, end, force, frame}, or on any plant an actuator fault {agent, start, efficiency, end}
    (`DISTURBANCE_FIELDS`).

    Parameters
    ----------
    raw : list
        The entries. agent is 1..n; start and end are in s; amplitude is in effort units, one value
        or one per actuator; force is [fx, fy, fz] in N, world-aligned, on frame, by default the
        arm's ee_frame; efficiency is in [0, 1], and a fault's end is inf by default.
    plants : list of Plant
        The run's plants in agent order (`resolve_plant`).

    Returns
    -------
    tuple of dict
        Per entry, its class's fields and its `kind` (effort, force or fault): what travels in the
        spec and `build_disturbances` takes back.

    Raises
    ------
    ValueError
        Naming disturbances, or disturbances.<j>.<field>.
    """
    if not isinstance(raw, list):
        raise ValueError(
            "disturbances: expected a list of {agent, start, end, amplitude or force} or {agent, start, efficiency}"
        )
    out = []
    for j, d in enumerate(raw):
        where = f"disturbances.{j}"
        disturbance = _disturbance(d, where, len(plants))
        model = plants[disturbance.agent - 1].model
        if isinstance(disturbance, ForcePulse):
            if not hasattr(model, "frame_id"):
                raise ValueError(f"{where}.force: agent {disturbance.agent} is not an arm; force pulses act on arms")
            if disturbance.frame is not None:
                model.frame_id(disturbance.frame, f"{where}.frame")
        elif isinstance(disturbance, EffortPulse) and isinstance(disturbance.amplitude, tuple):
            m = model.n_effort
            if len(disturbance.amplitude) != m:
                what = "DOF" if m == model.n_dof else "actuators"
                raise ValueError(
                    f"{where}.amplitude: {len(disturbance.amplitude)} values for agent "
                    f"{disturbance.agent}'s {m} {what} (give one value or {m})"
                )
        out.append({"kind": _DISTURBANCE_KINDS[type(disturbance)], **asdict(disturbance)})
    return tuple(out)


def _disturbance(entry, where: str, n: int) -> Disturbance:
    """The disturbance of one scenario entry in a run of n agents; ValueError naming where.<field>."""
    kinds = [kind for kind, mark in _KIND_MARK.items() if isinstance(entry, dict) and mark in entry]
    if len(kinds) != 1:
        if isinstance(entry, dict) and not kinds:
            # A misspelt amplitude makes no kind: name it rather than what is missing.
            check_fields(entry, {k: f for fields in DISTURBANCE_FIELDS.values() for k, f in fields.items()}, where)
        raise ValueError(f"{where}: {_NEED}")
    kind = kinds[0]
    check_fields(entry, DISTURBANCE_FIELDS[kind], where, DISTURBANCE_NAMES[kind])
    # Named here with all the kind needs, which says what the entry was taken for.
    required = [name for name, field in DISTURBANCE_FIELDS[kind].items() if field.required]
    missing = [name for name in required if entry.get(name) is None]
    if missing:
        raise ValueError(f"{where}.{missing[0]}: missing; {DISTURBANCE_NAMES[kind]} needs {', '.join(required)}")
    return _DISTURBANCE_CLASSES[kind](**_read(kind, entry, where, n))


def build_disturbances(resolved) -> list[Disturbance]:
    """The disturbances of `resolve_disturbances`'s fields, as the sim builds them from the spec.

    Parameters
    ----------
    resolved : iterable of mapping
        `resolve_disturbances`'s entries, as `SimSpec.disturbances` holds them.

    Returns
    -------
    list
        The `EffortPulse`, `ForcePulse` and `ActuatorFault` objects, in order.
    """
    out = []
    for fields in resolved:
        fields = dict(fields)
        out.append(_DISTURBANCE_CLASSES[fields.pop("kind")](**fields))
    return out
