"""Encoders: what a controller measures of its plant, as the book's hardware measures it.

The book's test beds read every axis through an incremental encoder, in Ch.3 one of 10,000
counts/rev on each motor sampled by the 4 kHz position loop, and have no tachometer: the velocity
is the difference of the counts over the control period. Without a sensor a controller sees the
plant's exact state.

`Encoder` models one agent's encoders, one per DOF, read once per control period:

    n_k = floor((q_k - q_0) N)              the counter: edges passed since the start
    q^_k = q_0 + n_k / N                    the measured position
    v^_k = (n_k - n_{k-1}) / (N dt)         the measured velocity, by differenced counts
    v^_k <- v^_{k-1} + a (v^_k - v^_{k-1})  optionally low-passed, a = 1 - exp(-2 pi f_c dt)

with N the counts per state unit, per motor rad, carriage m or joint rad, from the scenario's
counts per revolution or per metre and the plant's geometry (`resolve_encoder`).

- **floor, not round.** A quadrature counter reads the last edge at or below the true position:
  0 to 1 count below it, half a count on average, as the book's plain incremental encoders do.
- **Step 0.** The counter is zeroed where the agent starts, so the first measurement is exact:
  q^_0 = q_0 and v^_0 = v_0, where the filter starts too. Edges then lie at q_0 + j / N.
- **Velocity.** The backward difference is the mean velocity over the last period: half a period
  late, quantized to 1 / (N dt), 2.5 rad/s per count at 4 kHz in Ch.3. The low-pass `cutoff_hz`,
  by default none, is the exact discretization of a first-order lag 1/(1 + s/w_c) for an input
  held over each period; its cutoff must lie below the Nyquist frequency 1/(2 dt).

Only what the controllers see is measured: the plant integrates its true state, which the sim
publishes as well, on /agent_<i>/true_state, and the reports score by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sync_control.core.fields import Field, Fields, read_fields

MAX_COUNTS = 1e12
"""Counts per revolution or per metre above this are refused: far above real encoders, it keeps
every count an exact integer in a double over any travel the plants make."""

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
    """One agent's encoders, resolved: N per DOF and the velocity low-pass cutoff.

    counts_per_unit is N of the module docstring, in counts per motor rad, carriage m or joint rad;
    cutoff_hz is in Hz, None for no filter.
    """

    counts_per_unit: tuple[float, ...]
    cutoff_hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "counts_per_unit", tuple(float(n) for n in self.counts_per_unit))

    def velocity_estimate(self, dt: float) -> tuple[float, float]:
        """(g, r) of the measured velocity as a linear map of the positions, quantization aside.

        v^_k = g (q_k - q_{k-1}) + r v^_{k-1} with g = a / dt (1/s) and r = 1 - a, over a control
        period of dt s: the sampled-loop check's view of the encoder.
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
    """One agent's encoders, one per DOF (module docstring), read once per control period of `dt` s.

    After a `read`, `q` and `v` are the measured state, in state units and per s. They are the
    encoder's own arrays, rewritten in place by every `read` so that the sim's hot path allocates
    nothing: copy them to keep a step's measurement.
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
    """a = 1 - exp(-2 pi f_c dt) of the velocity low-pass over a period of dt s; 1, no filter, without a cutoff."""
    return 1.0 if cutoff_hz is None else 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def resolve_encoder(raw, model, dt: float, path: str) -> EncoderSpec | None:
    """The EncoderSpec of an agent's `sensor` mapping, for its plant and control period.

    The model says what one count is in its state units: `encoder_scale()` gives, per resolution
    field, the revolutions (counts_per_rev) or metres (counts_per_m) per state unit of each DOF,
    None where that encoder cannot measure the DOF, as a rotary encoder on a prismatic joint. A
    model without it, such as a mobile robot whose state is a pose, takes no sensor.

    Parameters
    ----------
    raw : dict or None
        The `sensor` mapping (`SENSOR_FIELDS`): exactly one of counts_per_rev and counts_per_m,
        and optionally cutoff_hz. None: no sensor.
    model : object
        The agent's plant model: `n_dof`, and `encoder_scale()` to take a sensor.
    dt : float
        The control period (s); cutoff_hz must lie below 1/(2 dt).
    path : str
        The mapping's dotted path (``"agents.0.sensor"``), which errors put before the field.

    Returns
    -------
    EncoderSpec or None
        The counts per state unit of each DOF and the cutoff; None without a sensor, the
        controller then seeing the exact state.

    Raises
    ------
    ValueError
        Naming `path` + the field, what it is and what is allowed.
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
