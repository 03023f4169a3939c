"""A run as per-step arrays, from the in-process reference or read back from a recorded bag.

Both sources fill the same `Run`, so a lockstep graph run and its reference compare field by field.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .bag.reader import decode, read_messages


@dataclass
class Run:
    """Per-step records, arrays of shape (steps, n) (one-DOF agents; (steps, n, m) for m DOF).

    q: measured positions, x_d: desired, e = x_d - q, w = c e, w_dot, z (law signal), tau: command.
    """

    t: np.ndarray
    q: np.ndarray
    x_d: np.ndarray
    e: np.ndarray
    w: np.ndarray
    w_dot: np.ndarray
    z: np.ndarray
    tau: np.ndarray

    @property
    def n(self) -> int:
        return self.e.shape[1]

    def eps(self, closed: bool = True) -> np.ndarray:
        """eps_i = w_i - w_{i+1} (2.9) from every agent's published w; eps_n := 0 on an open chain."""
        eps = self.w - np.roll(self.w, -1, axis=1)
        if not closed:
            eps[:, -1] = 0.0
        return eps


def run_from_bag(bag: str | Path) -> Run:
    """Rebuild the per-step arrays of a recorded graph run from its agents' topics."""
    by_topic: dict[str, list] = {}
    for topic, type_name, _t, raw in read_messages(bag):
        if topic.startswith("/agent_") and topic.rsplit("/", 1)[1] in ("sync_error", "command", "state", "desired"):
            by_topic.setdefault(topic, []).append(decode(type_name, raw))
    n = sum(1 for t in by_topic if t.endswith("/sync_error"))
    if n == 0:
        raise ValueError(f"{bag}: no /agent_<i>/sync_error messages; is this a graph run?")
    errors = [by_topic[f"/agent_{i}/sync_error"] for i in range(1, n + 1)]
    steps = min(len(e) for e in errors)
    sample = next(m for m in errors[0] if m.step > 0)
    dt_ns = (sample.header.stamp.sec * 1_000_000_000 + sample.header.stamp.nanosec) // sample.step

    def per_step(topic: str, field: str, index=None) -> np.ndarray:
        out = np.full(steps, np.nan)
        for m in by_topic.get(topic, []):
            k = m.step if index is None else (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec) // dt_ns
            if k < steps:
                values = getattr(m, field)
                out[k] = values[0] if len(values) else 0.0
        return out

    fields = {}
    for name, suffix, field, by_stamp in (("e", "sync_error", "e", False), ("w", "sync_error", "w", False),
                                          ("w_dot", "sync_error", "w_dot", False), ("z", "sync_error", "z", False),
                                          ("tau", "command", "effort", True), ("q", "state", "position", True),
                                          ("x_d", "desired", "x", True)):
        fields[name] = np.stack([per_step(f"/agent_{i}/{suffix}", field, by_stamp or None)
                                 for i in range(1, n + 1)], axis=1)
    return Run(t=np.arange(steps) * dt_ns * 1e-9, **fields)
