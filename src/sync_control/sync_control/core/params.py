"""Declared gains of a law: name, default, range, unit and description (`ParameterSpec`).

A law's gains are data, not code: each law class lists its `ParameterSpec`s, the agent node
declares them as ROS 2 parameters with these ranges, and every change, live or from a scenario,
goes through `ParameterSpec.check` so that a refused value leaves the running law untouched. The
other fields of a scenario are declared as `core.fields.Field`s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .fields import check_number, range_text


@dataclass(frozen=True)
class ParameterSpec:
    """One gain. Per-DOF gains accept a scalar (all DOFs) or one value per DOF."""

    name: str
    default: float
    low: float
    high: float
    unit: str
    description: str
    per_dof: bool = True
    # The stability proof needs the same value on every agent (e.g. beta, Lambda, K_eps, Ch.4-8).
    ring_uniform: bool = False

    def doc(self) -> str:
        """One line for the format: what it is, its unit, range and default."""
        shape = "one value or one per DOF" if self.per_dof else "one value"
        allowed = range_text(self.low, self.high)
        return f"{self.description} ({self.unit}, {allowed}, {shape}, default {self.default:g})"

    def check(self, value, n_dof: int) -> np.ndarray:
        """Return the value as an array of n_dof floats, or raise ValueError saying why not."""
        # A string is a Sequence: refused here, before it could become a list of characters.
        if isinstance(value, (bool, str, bytes)) or value is None:
            raise ValueError(f"{self.name}: expected a number, got {value!r}")
        if isinstance(value, (int, float)):
            values = [float(value)] * (n_dof if self.per_dof else 1)
        elif isinstance(value, Sequence) or isinstance(value, np.ndarray):
            values = list(value)
            if not self.per_dof or len(values) != n_dof:
                expected = f"{n_dof} values (one per DOF) or one" if self.per_dof else "one value"
                raise ValueError(f"{self.name}: expected {expected}, got {len(values)}")
            if any(isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) for v in values):
                raise ValueError(f"{self.name}: expected numbers, got {values!r}")
        else:
            raise ValueError(f"{self.name}: expected a number, got {type(value).__name__} {value!r}")
        return np.array([check_number(v, self.name, self.low, self.high, unit=self.unit) for v in values])


class Gains:
    """The current gain values of one law instance, validated against its specs.

    Attribute access (`gains.k_p`) gives an ndarray of n_dof values (length 1 for scalar gains).
    """

    def __init__(self, specs: Sequence[ParameterSpec], n_dof: int, values: dict | None = None):
        object.__setattr__(self, "_specs", {s.name: s for s in specs})
        object.__setattr__(self, "_n_dof", n_dof)
        for s in specs:
            object.__setattr__(self, s.name, s.check(s.default, n_dof))
        for name, value in (values or {}).items():
            self.set(name, value)

    @property
    def n_dof(self) -> int:
        return self._n_dof

    @property
    def specs(self) -> dict[str, ParameterSpec]:
        return self._specs

    def set(self, name: str, value) -> None:
        """Validate and apply one gain; raises ValueError (and changes nothing) if refused."""
        spec = self._specs.get(name)
        if spec is None:
            raise ValueError(f"unknown gain {name!r}; known: {', '.join(sorted(self._specs))}")
        object.__setattr__(self, name, spec.check(value, self._n_dof))

    def __setattr__(self, name, value):
        raise AttributeError("gains change only through Gains.set, which validates them")

    def as_dict(self) -> dict[str, list[float]]:
        return {name: getattr(self, name).tolist() for name in self._specs}


def ring_uniform_mismatch(values: dict[int, dict[str, np.ndarray]]) -> tuple[str, int] | None:
    """The first (gain name, agent index) whose ring-uniform gain differs from the lowest agent's.

    `values` maps agent index -> {gain name: value (one, or one per DOF)}; a scalar equals a
    per-DOF value whose entries are all that scalar. None if every agent agrees.
    """
    agents = sorted(values)
    for name in sorted(values[agents[0]]) if agents else ():
        first = np.atleast_1d(values[agents[0]][name])
        for i in agents[1:]:
            other = np.atleast_1d(values[i][name])
            if first.shape != other.shape and 1 not in (first.size, other.size) or not np.all(first == other):
                return name, i
    return None
