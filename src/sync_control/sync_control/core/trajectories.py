"""Desired trajectories x^d(t) for the book's Ch.3 experiments (seeds/book-ch1-3.md §4).

Each trajectory has `sample(t) -> (x, x_dot, x_ddot)` (state units, per s, per s^2) and a
`duration` in s. Scalar start/target give floats; 1-D arrays (one entry per DOF) give arrays,
which may be shared and read-only: copy before modifying. Time is measured from the start of the
move; before it the trajectory rests at start, after it at target.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from numbers import Real

import numpy as np


def _endpoints(start, target):
    """Validated (start, target) as floats, or as equal-shape read-only 1-D float arrays."""
    if np.ndim(start) == 0 and np.ndim(target) == 0:
        start, target = float(start), float(target)
        if not (math.isfinite(start) and math.isfinite(target)):
            raise ValueError(f"start and target must be finite, got {start!r}, {target!r}")
        return start, target
    start = np.array(start, dtype=float)
    target = np.array(target, dtype=float)
    if start.ndim != 1 or start.shape != target.shape or start.size == 0:
        raise ValueError(f"start and target must be scalars or 1-D arrays of equal length, "
                         f"got shapes {start.shape} and {target.shape}")
    if not (np.isfinite(start).all() and np.isfinite(target).all()):
        raise ValueError(f"start and target must be finite, got {start} and {target}")
    start.flags.writeable = False
    target.flags.writeable = False
    return start, target


def _zero_like(x):
    if isinstance(x, float):
        return 0.0
    z = np.zeros_like(x)
    z.flags.writeable = False
    return z


class Setpoint:
    """The book's setpoint experiment (Exp 1, Figs 3.3-3.5): x^d steps from start to target at 0 s.

    x^d = target and x^d' = x^d'' = 0 for t >= 0 (the setpoint case (3.15)); x^d = start before.
    """

    def __init__(self, start, target):
        self.start, self.target = _endpoints(start, target)
        self._zero = _zero_like(self.start)

    @property
    def duration(self) -> float:
        return 0.0

    def sample(self, t: float):
        return (self.target if t >= 0.0 else self.start), self._zero, self._zero


class RestToRest:
    """Jerk-limited rest-to-rest move: the 7-segment S-curve, piecewise-cubic in position.

    This is the book's "cubic polynomial profile" of Exp 2 (Figs 3.6-3.12), with the limits read as
    generator limits (seeds/book-ch1-3.md §4): jerk +j, 0, -j, cruise, -j, 0, +j. Depending on the
    distance the move reaches v_max and a_max, v_max only, a_max only, or neither (pure jerk
    phases, then peak acceleration j T_j < a_max); it is time-optimal under the three limits.

    With start and target arrays, every DOF moves on the straight line between them, starting and
    stopping together: the profile runs on the largest displacement and the others are scaled
    down, so every DOF stays within the limits.

    Book Exp 2 (6.28 rad, 120.14 rad/s, 1201.4 rad/s^2, 12014 rad/s^3): neither limit is reached,
    T_j = (6.28 / (2 j))^(1/3) = 63.9 ms, peaks 49.1 rad/s and 768 rad/s^2, duration 4 T_j =
    0.256 s.
    """

    def __init__(self, start, target, v_max: float, a_max: float, j_max: float):
        self.start, self.target = _endpoints(start, target)
        for name, value in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max)):
            if isinstance(value, bool) or not (isinstance(value, Real) and math.isfinite(value)
                                               and value > 0.0):
                raise ValueError(f"RestToRest.{name} must be a finite number > 0, got {value!r}")
        self.v_max, self.a_max, self.j_max = float(v_max), float(a_max), float(j_max)
        delta = self.target - self.start
        length = float(np.max(np.abs(delta)))
        self._zero = _zero_like(self.start)
        # Unit-infinity-norm direction: the path coordinate s in [0, length] is the largest DOF.
        self._dir = delta / length if length > 0.0 else self._zero
        t_j, t_c, t_v = self._phase_times(length)
        j = self.j_max
        durations = (t_j, t_c, t_j, t_v, t_j, t_c, t_j)
        jerks = (j, 0.0, -j, 0.0, -j, 0.0, j)
        # Segment start times and the exact path state (s, s', s'') there, jerk constant inside.
        self._t_starts = []
        self._segments = []
        t, s, v, a = 0.0, 0.0, 0.0, 0.0
        for d, jk in zip(durations, jerks):
            self._t_starts.append(t)
            self._segments.append((s, v, a, jk))
            s += d * (v + d * (0.5 * a + d * jk / 6.0))
            v += d * (a + 0.5 * jk * d)
            a += jk * d
            t += d
        self._duration = t
        self.peak_velocity = self.j_max * t_j * (t_j + t_c)
        self.peak_acceleration = self.j_max * t_j

    def _phase_times(self, length: float) -> tuple[float, float, float]:
        """(T_j, T_c, T_v): jerk, constant-acceleration and cruise phase durations in s."""
        v, a, j = self.v_max, self.a_max, self.j_max
        if length == 0.0:
            return 0.0, 0.0, 0.0
        # Accelerating to v_max: a_max is reached on the way iff v j >= a^2.
        if v * j >= a * a:
            t_j, t_c = a / j, max(v / a - a / j, 0.0)
        else:
            t_j, t_c = math.sqrt(v / j), 0.0
        t_acc = 2.0 * t_j + t_c
        # The acceleration phase covers v t_acc / 2 (its velocity is point-symmetric), so does
        # the deceleration: together v t_acc.
        if length >= v * t_acc:
            return t_j, t_c, (length - v * t_acc) / v
        # v_max not reached, no cruise. With a_max reached (T_j = a / j), the distance is
        # a (T_j + T_c)(2 T_j + T_c): a quadratic in T_c, with T_c >= 0 iff length >= 2 a^3 / j^2.
        t_j = a / j
        if length >= 2.0 * a * t_j * t_j:
            return t_j, max(0.5 * (math.sqrt(t_j * t_j + 4.0 * length / a) - 3.0 * t_j), 0.0), 0.0
        # Pure jerk phases: length = 2 j T_j^3.
        return (0.5 * length / j) ** (1.0 / 3.0), 0.0, 0.0

    @property
    def duration(self) -> float:
        return self._duration

    @property
    def switch_times(self) -> tuple[float, ...]:
        """The 8 segment boundaries 0 = t_0 <= ... <= t_7 = duration (equal around empty phases)."""
        return (*self._t_starts, self._duration)

    def sample(self, t: float):
        if t >= self._duration:
            return self.target, self._zero, self._zero
        if t <= 0.0:
            return self.start, self._zero, self._zero
        # bisect_right skips empty segments: their start equals the next one's.
        k = bisect_right(self._t_starts, t) - 1
        s, v, a, j = self._segments[k]
        d = t - self._t_starts[k]
        s_now = s + d * (v + d * (0.5 * a + d * j / 6.0))
        v_now = v + d * (a + 0.5 * j * d)
        a_now = a + j * d
        u = self._dir
        return self.start + u * s_now, u * v_now, u * a_now
