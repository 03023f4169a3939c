"""Desired trajectories x^d(t) of the book's experiments: profiles of one move or of knots.

Each trajectory has `sample(t) -> (x, x_dot, x_ddot)` in state units, per s and per s^2, and a
`duration` in s. Scalar start and target give floats; 1-D arrays, one entry per DOF, give arrays,
which may be shared and read-only: copy before modifying. Time is measured from the start of the
move; before it the trajectory rests at start, after it at target.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from .fields import check_number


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
        raise ValueError(
            f"start and target must be scalars or 1-D arrays of equal length, "
            f"got shapes {start.shape} and {target.shape}"
        )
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
        """x^d, x^d', x^d'' at t.

        Parameters
        ----------
        t : float
            Time from the start of the move (s).

        Returns
        -------
        tuple
            (x, x', x''): floats, or arrays per DOF (state units, per s, per s^2).
        """
        return (self.target if t >= 0.0 else self.start), self._zero, self._zero


class RestToRest:
    """Jerk-limited rest-to-rest move: the 7-segment S-curve, piecewise-cubic in position.

    The book's "cubic polynomial profile" of Exp 2, Figs 3.6-3.12, its limits read as a generator's:
    jerk +j, 0, -j, cruise, -j, 0, +j. Depending on the distance the move reaches v_max and a_max,
    v_max only, a_max only, or neither, in pure jerk phases with peak acceleration j T_j < a_max; it
    is time-optimal under the three limits.

    With start and target arrays, every DOF moves on the straight line between them, starting and
    stopping together: the profile runs on the largest displacement and the others are scaled
    down, so every DOF stays within the limits.
    """

    def __init__(self, start, target, v_max: float, a_max: float, j_max: float):
        self.start, self.target = _endpoints(start, target)
        self.v_max = _positive("RestToRest", "v_max", v_max)
        self.a_max = _positive("RestToRest", "a_max", a_max)
        self.j_max = _positive("RestToRest", "j_max", j_max)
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
        """x^d, x^d', x^d'' at t.

        Parameters
        ----------
        t : float
            Time from the start of the move (s).

        Returns
        -------
        tuple
            (x, x', x''): floats, or arrays per DOF (state units, per s, per s^2).
        """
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


def _positive(owner: str, name: str, value) -> float:
    """The argument `name` of `owner`, a finite number > 0, as a float."""
    return check_number(value, f"{owner}.{name}", 0.0, open_low=True)


class _TimedMove:
    """A rest-to-rest move over [0, duration]: at start before it, at target after it.

    Subclasses give the motion inside, `_moving(t)` for 0 < t < duration.
    """

    def __init__(self, start, target, duration: float):
        self.start, self.target = _endpoints(start, target)
        self._duration = _positive(type(self).__name__, "duration", duration)
        self._zero = _zero_like(self.start)

    @property
    def duration(self) -> float:
        return self._duration

    def sample(self, t: float):
        """x^d, x^d', x^d'' at t (s): at start before the move, at target after it."""
        if t >= self._duration:
            return self.target, self._zero, self._zero
        if t <= 0.0:
            return self.start, self._zero, self._zero
        return self._moving(t)


class TrapezoidalMove(_TimedMove):
    """Rest-to-rest move of given duration T with a trapezoidal velocity (book Ch.4, Fig 4.3).

    The book's CNC command is "a trapezoidal signal defined by the acceleration and the distance":
    each DOF accelerates at +a to its cruise speed v, cruises, and decelerates at -a, covering
    D = v (T - v / a), so v = (a T - sqrt(a^2 T^2 - 4 a |D|)) / 2, which needs a T^2 >= 4 |D|;
    a smaller a raises ValueError.
    """

    def __init__(self, start, target, duration: float, accel: float):
        super().__init__(start, target, duration)
        a = _positive("TrapezoidalMove", "accel", accel)
        delta = np.asarray(self.target - self.start, dtype=float)
        distance = np.abs(delta)
        discriminant = a * a * self._duration**2 - 4.0 * a * distance
        if np.any(discriminant < 0.0):
            needed = 4.0 * float(np.max(distance)) / self._duration**2
            raise ValueError(
                f"TrapezoidalMove: accel {a} cannot cover {float(np.max(distance))} in "
                f"{self._duration} s; need accel >= {needed:.6g}"
            )
        cruise = 0.5 * (a * self._duration - np.sqrt(discriminant))
        self._accel = np.sign(delta) * a
        self._t_ramp = np.where(distance > 0.0, cruise / a, 0.0)
        self._scalar = isinstance(self.start, float)

    def _moving(self, t: float):
        a, t_r, T = self._accel, self._t_ramp, self._duration
        rising, falling = t < t_r, t > T - t_r
        t_fall = T - t
        acc = np.where(rising, a, np.where(falling, -a, 0.0))
        vel = np.where(rising, a * t, np.where(falling, a * t_fall, a * t_r))
        # Position from the start, or back from the target in the deceleration phase.
        from_start = np.where(rising, 0.5 * a * t * t, a * t_r * (t - 0.5 * t_r))
        pos = np.where(falling, self.target - 0.5 * a * t_fall * t_fall - self.start, from_start)
        x = self.start + pos
        if self._scalar:
            return float(x), float(vel), float(acc)
        return x, vel, acc


class CubicMove(_TimedMove):
    """Cubic-polynomial rest-to-rest joint move (book Ch.5 experiment, Table 5.1).

        x^d(t) = x_0 + (x_f - x_0)(3 s^2 - 2 s^3),  s = t / T

    Zero velocity at both ends; the acceleration steps at t = 0 and t = T.
    """

    def _moving(self, t: float):
        T = self._duration
        s = t / T
        d = self.target - self.start
        return (
            self.start + d * (s * s * (3.0 - 2.0 * s)),
            d * (6.0 * s * (1.0 - s) / T),
            d * ((6.0 - 12.0 * s) / (T * T)),
        )


class ExponentialApproach:
    """First-order approach to the target (book (5.33)): x^d = x_0 + (x_f - x_0)(1 - exp(-t / tau)).

    The book uses tau = 1 s. It never arrives, so `duration` is infinite.
    """

    def __init__(self, start, target, time_constant: float = 1.0):
        self.start, self.target = _endpoints(start, target)
        self.time_constant = _positive("ExponentialApproach", "time_constant", time_constant)
        self._delta = self.target - self.start
        self._zero = _zero_like(self.start)

    @property
    def duration(self) -> float:
        return math.inf

    def sample(self, t: float):
        """x^d, x^d', x^d'' at t; it moves from t = 0 on, with x^d'(0) = (x_f - x_0) / tau.

        Parameters
        ----------
        t : float
            Time from the start of the move (s).

        Returns
        -------
        tuple
            (x, x', x''): floats, or arrays per DOF (state units, per s, per s^2).
        """
        if t < 0.0:  # at t = 0 it already moves: x^d'(0) = (x_f - x_0) / tau
            return self.start, self._zero, self._zero
        tau = self.time_constant
        decay = math.exp(-t / tau)
        d = self._delta
        return self.start + d * (1.0 - decay), d * (decay / tau), d * (-decay / (tau * tau))


class Waypoints:
    """Moves through knots x_0, x_1, ... at times t_0 = 0 < t_1 < ...: one move per segment, then rest.

    `move(start, target, duration)` builds each segment (e.g. a TrapezoidalMove or CubicMove), so
    velocity is continuous (zero) at every knot.
    """

    def __init__(self, points, times, move):
        if len(points) != len(times) or len(points) < 2:
            raise ValueError(f"Waypoints: need >= 2 points and as many times, got {len(points)} and {len(times)}")
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"Waypoints: times must start at 0 and increase, got {list(times)}")
        self._times = [float(t) for t in times]
        self._moves = [move(a, b, t1 - t0) for a, b, t0, t1 in zip(points, points[1:], self._times, self._times[1:])]

    @property
    def duration(self) -> float:
        return self._times[-1]

    def sample(self, t: float):
        """x^d, x^d', x^d'' at t, by the segment that holds t.

        Parameters
        ----------
        t : float
            Time from the start of the move (s).

        Returns
        -------
        tuple
            (x, x', x''): floats, or arrays per DOF (state units, per s, per s^2).
        """
        k = min(max(bisect_right(self._times, t) - 1, 0), len(self._moves) - 1)
        return self._moves[k].sample(t - self._times[k])
