"""The run-time watch of one agent's loop: divergence named when it happens, delays beyond the check.

`LoopMonitor.observe` looks at each completed step, its command, its error and the age of the
neighbour data it used, and says when the loop has left what the checks cover:

- diverged, and the agent reports FAILED "diverged at step k: <reason>": a command or error that
  is not finite; an error beyond the scenario's `monitor.error_bound`; or more than
  `max_limit_reversals` reversals between the two drive limits within the last `window_steps`
  steps, a command at +limit after one at -limit or back. That is the limit cycle of a sampled
  loop that saturation keeps bounded; saturation on one side, or the few reversals of a
  bang-bang setpoint move, do not count;
- outside the checked delay, and the agent reports DEGRADED (realtime): neighbour data older
  than the largest delay the sampled-loop check found stable, on more than `delay_fraction` of
  the window.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MonitorSpec:
    """Thresholds of the watch.

    Parameters
    ----------
    window_steps : int
        The window of the reversal and delay counts (steps).
    max_limit_reversals : int
        The most reversals between the drive limits the window may hold.
    error_bound : float
        The largest |e| of any DOF (state units).
    delay_fraction : float
        The largest share of the window's steps with data older than `delay_limit`.
    effort_limit : tuple of float
        The drive's limit per DOF; inf for none.
    delay_limit : int or None
        The largest stable delay (steps); None if the check found none or there is no realtime
        check.
    """

    window_steps: int = 200
    max_limit_reversals: int = 20
    error_bound: float = math.inf
    delay_fraction: float = 0.05
    effort_limit: tuple[float, ...] = (math.inf,)
    delay_limit: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "effort_limit", tuple(float(x) for x in self.effort_limit))


class LoopMonitor:
    """The watch of one agent's completed steps (module docstring).

    Parameters
    ----------
    spec : MonitorSpec
        The thresholds.
    """

    def __init__(self, spec: MonitorSpec):
        self.spec = spec
        self.limit = np.array(spec.effort_limit, dtype=float)
        self._limits = self.limit.tolist()
        self.bounded = bool(np.any(np.isfinite(self.limit)))
        self._side = [0.0] * self.limit.size  # sign of each DOF's last saturated command, 0 if none yet
        self._reversals: deque[int] = deque()
        self._late = [False] * spec.window_steps
        self._late_count = 0  # of the window's steps, those with data older than delay_limit
        self._seen = 0
        self.late_detail: str | None = None

    def observe(self, k: int, tau: np.ndarray, e: np.ndarray, age: int = 0) -> str | None:
        """Watch one completed step: the reason the loop diverged there, or None.

        With a `delay_limit`, it also sets `late_detail`: the DEGRADED reason while data is too
        often older than the checked delay, else None.

        Parameters
        ----------
        k : int
            The step.
        tau : numpy.ndarray
            Its command.
        e : numpy.ndarray
            Its error e = x^d - x.
        age : int
            The age of the oldest neighbour data it used (steps).

        Returns
        -------
        str or None
            "diverged at step k: ..." or None.
        """
        # Plain Python on lists: on a few numbers, several times cheaper than numpy calls.
        s = self.spec
        taus, errors = tau.tolist(), e.tolist()
        if not all(map(math.isfinite, taus)):
            return f"diverged at step {k}: the command {taus} is not finite"
        if not all(map(math.isfinite, errors)):
            return f"diverged at step {k}: the error {errors} is not finite"
        peak = max(map(abs, errors), default=0.0)
        if peak > s.error_bound:
            return f"diverged at step {k}: |e| = {peak:.4g} beyond monitor.error_bound = {s.error_bound:g}"
        slot = self._seen % s.window_steps
        self._seen += 1
        if self.bounded:
            for d, (value, limit) in enumerate(zip(taus, self._limits)):
                if abs(value) >= limit:
                    side = math.copysign(1.0, value)
                    if self._side[d] not in (0.0, side):
                        self._reversals.append(k)
                    self._side[d] = side
            while self._reversals and self._reversals[0] <= k - s.window_steps:
                self._reversals.popleft()
            if len(self._reversals) > s.max_limit_reversals:
                limit = ", ".join(f"{x:g}" for x in self.limit)
                return (
                    f"diverged at step {k}: the command went from one drive limit (+-{limit}) to the other "
                    f"{len(self._reversals)} times in the last {s.window_steps} steps (a sampled-loop limit "
                    f"cycle; monitor.max_limit_reversals = {s.max_limit_reversals})"
                )
        if s.delay_limit is not None:
            late = age > s.delay_limit
            self._late_count += int(late) - int(self._late[slot])
            self._late[slot] = late
            fraction = self._late_count / min(self._seen, s.window_steps)
            self.late_detail = (
                (
                    f"neighbour data older than the {s.delay_limit} step(s) the loop is checked stable "
                    f"for, on more than {s.delay_fraction:.0%} of the last {s.window_steps} steps "
                    "(outside its guarantees)"
                )
                if fraction > s.delay_fraction
                else None
            )
        return None
