"""Encoders: what a controller measures of its plant, as the book's hardware measures it.

The book's test beds read every axis through an incremental encoder (Ch.3: a 10,000 counts/rev
encoder on each motor, 6.28e-4 rad per count, sampled by the 4 kHz position loop;
seeds/book-ch1-3.md §3) and have no tachometer: the velocity is the difference of the counts
over the control period. Without a sensor our controllers see the plant's exact state, which is
why our errors came out far below the book's (README "Reproduction of book Ch. 3").

`Encoder` models one agent's encoders, one per DOF, read once per control period:

    n_k = floor((q_k - q_0) N)              the counter: edges passed since the start
    q^_k = q_0 + n_k / N                    the measured position
    v^_k = (n_k - n_{k-1}) / (N dt)         the measured velocity, by differenced counts
    v^_k <- v^_{k-1} + a (v^_k - v^_{k-1})  optionally low-passed, a = 1 - exp(-2 pi f_c dt)

with N the counts per state unit (per motor rad, per carriage m or per joint rad, from the
scenario's counts per revolution or per metre and the plant's geometry, `resolve_encoder`).

- **floor, not round.** A quadrature counter steps at every edge it passes, either way, so its
  reading is the last edge at or below the true position: 0 to 1 count below it (half a count on
  average). Rounding would centre that error (+-1/2 count), as an interpolating encoder's reading
  does; the book's plain incremental encoders truncate.
- **Step 0.** The counter is zeroed where the agent starts (the machine homed there), so the first
  measurement is exact: q^_0 = q_0, and v^_0 = v_0 (the controller starts from the initial state it
  is given, as without a sensor; the filter starts there too). Edges then lie at q_0 + j / N.
- **Velocity.** The backward difference is the mean velocity over the last period: half a period
  late, quantized to 1 / (N dt) (Ch.3: 2.5 rad/s per count at 4 kHz). The low-pass (`cutoff_hz`,
  default none: the plain difference) is the exact discretization of a first-order lag 1/(1 + s/w_c)
  for an input held over each period; its cutoff must lie below the Nyquist frequency 1/(2 dt).

Only what the controllers see is measured: the plant integrates its true state, which the sim
publishes as well (/agent_<i>/true_state) and the reports score by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sync_control.core.fields import Field, Fields, read_fields

MAX_COUNTS = 1e12
"""Counts per revolution or per metre above this are refused: a sanity bound far above real
encoders (a 32-bit absolute encoder has 4.3e9 counts/rev, a 1 nm linear scale 1e9 counts/m) that
keeps every count an exact integer in a double over any travel the plants make."""

NYQUIST = "1/(2 dt)"
"""The cutoff's bound, the control period's Nyquist frequency: named, known when a scenario is read."""

SENSOR_FIELDS: Fields = {
    "counts_per_rev": Field(
        "a rotary encoder: counts per revolution (after quadrature, 4 x the lines) of the motor (axis) or of the "
        "joint (arm)",
        "numbers",
        "counts/rev",
        0.0,
        MAX_COUNTS,
        open_low=True,
        size="DOF",
        one_for_all=True,
    ),
    "counts_per_m": Field(
        "a linear scale: counts per metre of carriage travel (axis) or of a prismatic joint (arm)",
        "numbers",
        "counts/m",
        0.0,
        MAX_COUNTS,
        open_low=True,
        size="DOF",
        one_for_all=True,
    ),
    "cutoff_hz": Field(
        "the measured velocity's first-order low-pass cutoff, below the control period's Nyquist frequency; "
        "none: the plain difference of counts",
        "number",
        "Hz",
        0.0,
        NYQUIST,
        open_low=True,
        open_high=True,
    ),
}
"""An agent's `sensor` mapping: exactly one of counts_per_rev and counts_per_m, and cutoff_hz."""

RESOLUTIONS = ("counts_per_rev", "counts_per_m")


@dataclass(frozen=True)
class EncoderSpec:
    """One agent's encoders, resolved: counts per state unit per DOF (N of the module docstring: per
    motor rad, carriage m or joint rad) and the velocity low-pass cutoff (Hz; None: no filter).
    """

    counts_per_unit: tuple[float, ...]
    cutoff_hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "counts_per_unit", tuple(float(n) for n in self.counts_per_unit))

    def velocity_estimate(self, dt: float) -> tuple[float, float]:
        """(g, r) of the measured velocity as a linear map of the positions, quantization aside:
        v^_k = g (q_k - q_{k-1}) + r v^_{k-1}, g = a / dt (1/s), r = 1 - a (the sampled-loop check's view).
        """
        a = filter_gain(self.cutoff_hz, dt)
        return a / dt, 1.0 - a

    def describe(self, unit: str) -> str:
        """One line: the quantum per DOF in state units, and how the velocity is formed."""
        quanta = ", ".join(f"{1.0 / n:.3g}" for n in self.counts_per_unit)
        velocity = "velocity from counts differenced over the control period" + (
            f", low-passed at {self.cutoff_hz:g} Hz" if self.cutoff_hz is not None else ""
        )
        return f"encoder quantum {quanta} {unit} per count (position floored to counts), {velocity}"


class Encoder:
    """One agent's encoders, one per DOF (module docstring): `read` the true position once per
    control period of `dt` s; `q`, `v` are then the measured state (state units, and per s).

    `q` and `v` are this encoder's own arrays, rewritten in place by every `read` (the sim's hot
    path allocates nothing here): copy them to keep a step's measurement.
    """

    def __init__(self, spec: EncoderSpec, q0, v0, dt: float):
        self.counts_per_unit = np.array(spec.counts_per_unit, dtype=float)
        self.q0 = np.array(q0, dtype=float).reshape(self.counts_per_unit.shape)
        # One count difference over a period, in state units/s.
        self.count_rate = 1.0 / (self.counts_per_unit * dt)
        self.gain = None if spec.cutoff_hz is None else filter_gain(spec.cutoff_hz, dt)
        self.counts = np.zeros_like(self.q0)
        self.q = self.q0.copy()
        self.v = np.array(v0, dtype=float).reshape(self.q0.shape)
        self._next = np.zeros_like(self.q0)
        self._difference = np.zeros_like(self.q0)

    def read(self, q) -> None:
        """Measure the true position `q` (state units) at the end of a control period."""
        counts, difference = self._next, self._difference
        np.subtract(q, self.q0, out=counts)
        counts *= self.counts_per_unit
        np.floor(counts, out=counts)
        np.subtract(counts, self.counts, out=difference)  # exact: whole counts
        self._next, self.counts = self.counts, counts
        np.divide(counts, self.counts_per_unit, out=self.q)
        self.q += self.q0
        if self.gain is None:
            np.multiply(difference, self.count_rate, out=self.v)
            return
        difference *= self.count_rate
        difference -= self.v
        difference *= self.gain
        self.v += difference


def filter_gain(cutoff_hz: float | None, dt: float) -> float:
    """a = 1 - exp(-2 pi f_c dt) of the velocity low-pass over a period of dt s; 1 (the plain
    difference) without a cutoff.
    """
    return 1.0 if cutoff_hz is None else 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def resolve_encoder(raw, model, dt: float, path: str) -> EncoderSpec | None:
    """The EncoderSpec of an agent's `sensor` mapping (None: no sensor, the exact state), for the
    plant `model` and the control period `dt` (s); ValueError naming `path` + the field, what it
    is and what is allowed.

    The model says what one count is in its state units: `encoder_scale()` gives, per resolution
    field, the revolutions (counts_per_rev) or metres (counts_per_m) per state unit of each DOF,
    None where that encoder cannot measure the DOF (a rotary encoder on a prismatic joint). A model
    without it (a mobile robot, whose state is a pose, not a shaft angle) takes no sensor.
    """
    if raw is None:
        return None
    sensor = read_fields(raw, SENSOR_FIELDS, path, {"DOF": model.n_dof, NYQUIST: 0.5 / dt}, "sensor")
    scale = getattr(model, "encoder_scale", None)
    if scale is None:
        raise ValueError(
            f"{path}: this plant has no encoder model (its state is not shaft angles or "
            "carriage positions); sensors fit axes and arms"
        )
    given = [name for name in RESOLUTIONS if sensor[name] is not None]
    if len(given) != 1:
        raise ValueError(
            f"{path}: give exactly one of counts_per_rev (a rotary encoder) and counts_per_m "
            f"(a linear scale), got {' and '.join(given) or 'neither'}"
        )
    name = given[0]
    per_unit = []
    for j, (n, factor) in enumerate(zip(sensor[name].tolist(), scale()[name]), start=1):
        if factor is None:
            other = RESOLUTIONS[1 - RESOLUTIONS.index(name)]
            raise ValueError(f"{path}.{name}: DOF {j} of this plant cannot carry that encoder; give {other}")
        per_unit.append(n * factor)
    return EncoderSpec(tuple(per_unit), sensor["cutoff_hz"])
