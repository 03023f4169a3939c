"""Injected disturbances: effort pulses d_i(t), end-effector force pulses f_i(t), actuator faults.

An effort pulse is added to an agent's command before the drive saturates. The book's Fig
3.11/3.12 experiment adds +1 A to the current command of axis 3 from 90 to 130 ms:
``EffortPulse(agent=3, start_s=0.090, end_s=0.130, amplitude=1.0)``.

A force pulse pushes on a frame of an arm (the book's Ch.5 Figs 5.14-5.17 push robot 1 during
0.5 <= t < 0.75 s; magnitude and direction are not given): the plant maps it to joint torque
J_v(q)^T f, outside the drive's saturation since it is not the drive's doing.

An actuator fault scales what an agent's drives deliver: from `start_s` on, sat(eta tau + d)
instead of sat(tau + d), eta in [0, 1] (a weakened motor, a worn gear, a drive in current
foldback). It is one physical reading of the book's failure run (Fig 8.7: robot 18 "lags soon
after the start", mechanism unspecified; seeds/book-ch6-8.md §3) [ext]; scenarios/ch8_failure.yaml
has its drives fail: ``ActuatorFault(agent=18, start_s=0.1, efficiency=0.0)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from sync_control.core.fields import Fields, check_fields


@dataclass(frozen=True)
class EffortPulse:
    """A constant effort offset on one agent over the window start_s <= t < end_s.

    agent is the 1-based ring index. amplitude is in the agent's effort units (A for a motion
    axis, N m for a joint): one number for every DOF, or one per DOF.
    """

    agent: int
    start_s: float
    end_s: float
    amplitude: float | Sequence[float]

    def __post_init__(self) -> None:
        _check_window(self)
        per_dof = np.ndim(self.amplitude) > 0
        values = tuple(self.amplitude) if per_dof else (self.amplitude,)
        if not values or not all(_finite(a) for a in values):
            raise ValueError(
                f"EffortPulse.amplitude must be a finite number or a non-empty list "
                f"of finite numbers, got {self.amplitude!r}"
            )
        # Normalised so that equal pulses compare equal and hashing works on the frozen object.
        object.__setattr__(self, "amplitude", tuple(float(a) for a in values) if per_dof else float(values[0]))

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


@dataclass(frozen=True)
class ForcePulse:
    """A constant force on a frame of one arm over the window start_s <= t < end_s.

    agent is the 1-based ring index; force is (fx, fy, fz) in N in the arm's world-aligned axes
    (the URDF root frame's orientation); frame names the frame whose origin it acts on, None for
    the arm's end-effector frame.
    """

    agent: int
    start_s: float
    end_s: float
    force: Sequence[float]
    frame: str | None = None

    def __post_init__(self) -> None:
        _check_window(self)
        values = tuple(self.force) if np.ndim(self.force) == 1 else ()
        if len(values) != 3 or not all(_finite(f) for f in values):
            raise ValueError(f"ForcePulse.force must be 3 finite numbers [fx, fy, fz] in N, got {self.force!r}")
        if self.frame is not None and not isinstance(self.frame, str):
            raise ValueError(f"ForcePulse.frame must be a frame name, got {self.frame!r}")
        object.__setattr__(self, "force", tuple(float(f) for f in values))

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


@dataclass(frozen=True)
class ActuatorFault:
    """From start_s on, until end_s (inf: for the rest of the run), agent's drives deliver
    efficiency times the commanded effort, on every actuator.

    agent is the 1-based ring index. Its ValueErrors name the scenario's fields (agent, start,
    end, efficiency), so the scenario reader only prefixes the entry's path.
    """

    agent: int
    start_s: float
    efficiency: float
    end_s: float = math.inf

    def __post_init__(self) -> None:
        if isinstance(self.agent, bool) or not isinstance(self.agent, int) or self.agent < 1:
            raise ValueError(f"agent: {self.agent!r} must be a ring index >= 1")
        if not _finite(self.start_s):
            raise ValueError(f"start: {self.start_s!r} must be a finite time in s")
        end_ok = not isinstance(self.end_s, bool) and isinstance(self.end_s, (int, float))
        if not (end_ok and self.end_s > self.start_s):
            raise ValueError(f"end: {self.end_s!r} must be a time in s > start = {self.start_s!r}, or inf")
        eta = self.efficiency
        if not (_finite(eta) and 0.0 <= eta <= 1.0):
            raise ValueError(f"efficiency: {eta!r} must be in [0, 1] (share of the commanded effort delivered)")
        for field in ("start_s", "efficiency", "end_s"):
            object.__setattr__(self, field, float(getattr(self, field)))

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


def _check_window(pulse) -> None:
    """The fields both pulses share: a ring index >= 1 and a finite window with end > start."""
    name = type(pulse).__name__
    if isinstance(pulse.agent, bool) or not isinstance(pulse.agent, int) or pulse.agent < 1:
        raise ValueError(f"{name}.agent must be a ring index >= 1, got {pulse.agent!r}")
    for field in ("start_s", "end_s"):
        if not _finite(getattr(pulse, field)):
            raise ValueError(f"{name}.{field} must be a finite time in s, got {getattr(pulse, field)!r}")
    if not pulse.end_s > pulse.start_s:
        raise ValueError(f"{name}.end_s must be > start_s = {pulse.start_s!r}, got {pulse.end_s!r}")


def disturbance_at(pulses: Iterable[EffortPulse], agent: int, t: float, n_dof: int) -> np.ndarray:
    """d_agent(t): the sum of the agent's pulses active at t, zeros elsewhere (shape (n_dof,))."""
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


def _finite(x) -> bool:
    try:
        return not isinstance(x, bool) and math.isfinite(x)
    except TypeError:
        return False


Disturbance = EffortPulse | ForcePulse | ActuatorFault
_DISTURBANCE_CLASSES = {"effort": EffortPulse, "force": ForcePulse, "fault": ActuatorFault}
_DISTURBANCE_KINDS = {cls: kind for kind, cls in _DISTURBANCE_CLASSES.items()}
_WINDOW: Fields = {
    "agent": "the agent it acts on (1..n, ring order)",
    "start": "when it starts (s)",
    "end": "when it ends (s, > start)",
}
DISTURBANCE_FIELDS: dict[str, Fields] = {
    "effort": {
        **_WINDOW,
        "amplitude": "effort added to the command before the drive's limit (the agent's "
        "effort units; one value or one per actuator)",
    },
    "force": {
        **_WINDOW,
        "force": "[fx, fy, fz] on the frame's origin (N, world axes; arms only)",
        "frame": "the frame pushed, default the arm's ee_frame",
    },
    "fault": {
        "agent": _WINDOW["agent"],
        "start": _WINDOW["start"],
        "efficiency": "the share of the commanded effort the drives deliver ([0, 1])",
        "end": "when it ends (s, > start), default inf (never)",
    },
}
"""A disturbance's fields, per kind; an entry is of the kind whose last required field it has."""
_REQUIRED = {
    "effort": ("agent", "start", "end", "amplitude"),
    "force": ("agent", "start", "end", "force"),
    "fault": ("agent", "start", "efficiency"),
}
DISTURBANCE_NAMES = {"effort": "an effort pulse", "force": "a force pulse", "fault": "an actuator fault"}
_NEED = (
    "need agent, start, end and either amplitude (effort) or force (arm), "
    "or agent, start, efficiency and optional end (actuator fault)"
)


def resolve_disturbances(raw: list, plants: list) -> tuple[dict, ...]:
    """The scenario's `disturbances` list, checked against the agents' plants, as their fields.

    Each entry is an effort pulse {agent (1..n), start, end (s), amplitude (effort units, one value
    or one per actuator)}, on an arm a force pulse {agent, start, end, force: [fx, fy, fz] (N,
    world-aligned), frame (default: the arm's ee_frame)}, or on any plant an actuator fault {agent,
    start, efficiency in [0, 1], end (s, default inf)} (`DISTURBANCE_FIELDS`).
    """
    if not isinstance(raw, list):
        raise ValueError(
            "disturbances: expected a list of {agent, start, end, amplitude or force} or {agent, start, efficiency}"
        )
    n = len(plants)
    out = []
    for j, d in enumerate(raw):
        where = f"disturbances.{j}"
        disturbance = _disturbance(d, where)
        if disturbance.agent > n:
            raise ValueError(f"{where}.agent: {disturbance.agent} outside 1..{n}")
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


def _disturbance(entry, where: str) -> Disturbance:
    """The disturbance of one scenario entry; ValueError naming where.<field>."""
    kinds = [kind for kind, need in _REQUIRED.items() if isinstance(entry, dict) and need[-1] in entry]
    if len(kinds) != 1:
        if isinstance(entry, dict) and not kinds:
            # A misspelt amplitude makes no kind: name it rather than what is missing.
            check_fields(entry, {k: doc for fields in DISTURBANCE_FIELDS.values() for k, doc in fields.items()}, where)
        raise ValueError(f"{where}: {_NEED}")
    kind = kinds[0]
    check_fields(entry, DISTURBANCE_FIELDS[kind], where, DISTURBANCE_NAMES[kind])
    missing = [name for name in _REQUIRED[kind] if name not in entry]
    if missing:
        raise ValueError(f"{where}.{missing[0]}: missing; {DISTURBANCE_NAMES[kind]} needs {', '.join(_REQUIRED[kind])}")
    # The classes' fields are the scenario's, with the times' unit in their names.
    args = {{"start": "start_s", "end": "end_s"}.get(name, name): value for name, value in entry.items()}
    try:
        return _DISTURBANCE_CLASSES[kind](**args)
    except ValueError as err:
        # ActuatorFault names the scenario's fields itself; the pulses name theirs by class.
        raise ValueError(f"{where}.{err}" if kind == "fault" else f"{where}: {err}") from None


def build_disturbances(resolved) -> list[Disturbance]:
    """The disturbances of `resolve_disturbances`'s fields."""
    out = []
    for fields in resolved:
        fields = dict(fields)
        out.append(_DISTURBANCE_CLASSES[fields.pop("kind")](**fields))
    return out
