"""The run-time watch of one agent's loop: divergence named when it happens, delays beyond the check.

`LoopMonitor.observe` looks at each completed step (its command and error, and the age of the
neighbour data it used) and says when the loop has left what the checks cover:
- diverged (the agent reports FAILED "diverged at step k: <reason>"): a command or error that is
  not finite; an error beyond the scenario's `monitor.error_bound`; more than
  `max_limit_reversals` reversals between the two drive limits within the last `window_steps`
  steps (a command at +limit after one at -limit, or back): the limit cycle of a sampled loop that
  saturation keeps bounded. Saturation on one side, or the few reversals of a bang-bang setpoint
  move (6-7 in 200 steps for the Ch.3 setpoint step), are not counted as divergence;
- outside the checked delay (DEGRADED, realtime): neighbour data older than the largest delay the
  sampled-loop check found stable, on more than `delay_fraction` of the window.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MonitorSpec:
    """Thresholds of the watch; effort_limit per DOF (the drive's, inf for none); delay_limit the
    largest stable delay in steps (None: the check found none, or there is no realtime check)."""

    window_steps: int = 200
    max_limit_reversals: int = 20
    error_bound: float = math.inf
    delay_fraction: float = 0.05
    effort_limit: tuple[float, ...] = (math.inf,)
    delay_limit: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "effort_limit", tuple(float(x) for x in self.effort_limit))


class LoopMonitor:
    """Watches one agent's completed steps; see the module docstring."""

    def __init__(self, spec: MonitorSpec):
        self.spec = spec
        self.limit = np.array(spec.effort_limit, dtype=float)
        self.bounded = bool(np.any(np.isfinite(self.limit)))
        self._side = np.zeros(self.limit.size)  # sign of each DOF's last saturated command, 0 if none yet
        self._reversals: deque[int] = deque()
        self._ages = np.zeros(spec.window_steps, dtype=int)
        self._seen = 0
        self.late_detail: str | None = None

    def observe(self, k: int, tau: np.ndarray, e: np.ndarray, age: int = 0) -> str | None:
        """The reason the loop diverged at step k, or None; updates `late_detail` (delay)."""
        s = self.spec
        if not np.all(np.isfinite(tau)):
            return f"diverged at step {k}: the command {np.asarray(tau).tolist()} is not finite"
        if not np.all(np.isfinite(e)):
            return f"diverged at step {k}: the error {np.asarray(e).tolist()} is not finite"
        peak = float(np.max(np.abs(e)))
        if peak > s.error_bound:
            return f"diverged at step {k}: |e| = {peak:.4g} beyond monitor.error_bound = {s.error_bound:g}"
        slot = self._seen % s.window_steps
        self._seen += 1
        if self.bounded:
            saturated = np.abs(tau) >= self.limit
            if np.any(saturated):
                side = np.where(saturated, np.sign(tau), self._side)
                if np.any(saturated & (self._side != 0) & (side != self._side)):
                    self._reversals.append(k)
                self._side = side
            while self._reversals and self._reversals[0] <= k - s.window_steps:
                self._reversals.popleft()
            if len(self._reversals) > s.max_limit_reversals:
                limit = ", ".join(f"{x:g}" for x in self.limit)
                return (f"diverged at step {k}: the command went from one drive limit (+-{limit}) to the other "
                        f"{len(self._reversals)} times in the last {s.window_steps} steps (a sampled-loop limit "
                        f"cycle; monitor.max_limit_reversals = {s.max_limit_reversals})")
        if s.delay_limit is not None:
            self._ages[slot] = age
            ages = self._ages[:min(self._seen, s.window_steps)]
            fraction = float(np.mean(ages > s.delay_limit))
            self.late_detail = (f"neighbour data older than the {s.delay_limit} step(s) the loop is checked stable "
                                f"for, on more than {s.delay_fraction:.0%} of the last {s.window_steps} steps "
                                "(outside its guarantees)") if fraction > s.delay_fraction else None
        return None
