"""Injected effort disturbances d_i(t) added to an agent's command before the drive saturates.

The book's Fig 3.11/3.12 experiment adds +1 A to the current command of axis 3 from 90 to 130 ms:
``EffortPulse(agent=3, start_s=0.090, end_s=0.130, amplitude=1.0)``.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np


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
        if isinstance(self.agent, bool) or not isinstance(self.agent, int) or self.agent < 1:
            raise ValueError(f"EffortPulse.agent must be a ring index >= 1, got {self.agent!r}")
        for name in ("start_s", "end_s"):
            if not _finite(getattr(self, name)):
                raise ValueError(f"EffortPulse.{name} must be a finite time in s, "
                                 f"got {getattr(self, name)!r}")
        if not self.end_s > self.start_s:
            raise ValueError(f"EffortPulse.end_s must be > start_s = {self.start_s!r}, "
                             f"got {self.end_s!r}")
        per_dof = np.ndim(self.amplitude) > 0
        values = tuple(self.amplitude) if per_dof else (self.amplitude,)
        if not values or not all(_finite(a) for a in values):
            raise ValueError(f"EffortPulse.amplitude must be a finite number or a non-empty list "
                             f"of finite numbers, got {self.amplitude!r}")
        # Normalised so that equal pulses compare equal and hashing works on the frozen object.
        object.__setattr__(self, "amplitude",
                           tuple(float(a) for a in values) if per_dof else float(values[0]))

    def active(self, t: float) -> bool:
        """Whether t lies in the window [start_s, end_s)."""
        return self.start_s <= t < self.end_s


def disturbance_at(pulses: Iterable[EffortPulse], agent: int, t: float, n_dof: int) -> np.ndarray:
    """d_agent(t): the sum of the agent's pulses active at t, zeros elsewhere (shape (n_dof,))."""
    d = np.zeros(n_dof)
    for p in pulses:
        if p.agent != agent:
            continue
        # Checked on every call, not only inside the window, so a bad scenario fails at t = 0.
        if isinstance(p.amplitude, tuple) and len(p.amplitude) != n_dof:
            raise ValueError(f"EffortPulse on agent {agent} has {len(p.amplitude)} amplitudes "
                             f"for {n_dof} DOF")
        if p.active(t):
            d += p.amplitude
    return d


def _finite(x) -> bool:
    try:
        return not isinstance(x, bool) and math.isfinite(x)
    except TypeError:
        return False
