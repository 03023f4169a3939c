"""Declared parameters of a law (name, default, range, unit, description) and declared fields
of the config mappings a scenario is made of.

A law's gains are data, not code: each law class lists its `ParameterSpec`s, the agent node
declares them as ROS 2 parameters with these ranges, and every change, live or from a scenario,
goes through `ParameterSpec.check` so that a refused value leaves the running law untouched.

Every other mapping of a scenario (a plan, a plant, a shape, a task map, a disturbance) declares
its `Fields` next to the code that reads it, and is checked by `check_fields`: one rule, one
message, at every level. `sync_tools.schema.describe` prints the declarations as the format.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Real

import numpy as np

Fields = Mapping[str, str]
"""A mapping's declared fields: name -> one line on its meaning, type, unit, range and default."""


def field_path(path: str, name) -> str:
    """The dotted path of field `name` under `path` ("" for the top level). A name that is not
    printable text (a newline in it) shows as its repr, so that a message stays one line.
    """
    shown = name if isinstance(name, str) and name.isprintable() else repr(name)
    return f"{path}.{shown}" if path else shown


def check_fields(value, fields: Fields, path: str, owner: str = "") -> Mapping:
    """`value` if it is a mapping of declared `fields` only, else a ValueError naming the first
    unknown field by its dotted path (under `path`) and listing the allowed ones. `owner` says whose
    fields they are when that depends on a choice ("model diff_drive").
    """
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{path or 'the scenario'}: expected a mapping of {', '.join(fields)}, got {type(value).__name__} {value!r}"
        )
    # By their text: YAML keys may be numbers, None or booleans, which do not sort with strings.
    unknown = sorted((k for k in value if k not in fields), key=str)
    if unknown:
        whose = f" for {owner}" if owner else ""
        raise ValueError(f"{field_path(path, unknown[0])}: unknown field{whose}; allowed: {', '.join(fields)}")
    return value


def one_of(table: Mapping, value, path: str):
    """table[value] for a name of `table`, else a ValueError naming `path` and the names."""
    names = ", ".join(map(repr, table))
    if value is None:
        raise ValueError(f"{path}: missing; one of {names}")
    # isinstance first: a list or a mapping cannot even be looked up (unhashable).
    if not isinstance(value, str) or value not in table:
        raise ValueError(f"{path}: {value!r} is not one of {names}")
    return table[value]


def is_number(value) -> bool:
    """A finite real number; a boolean is not one (YAML's true would otherwise read as 1)."""
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


def number_array(value, path: str, inf_ok: bool = False) -> np.ndarray:
    """A number or (nested) lists of numbers as a float array; ValueError naming `path` unless
    every entry is a finite number (or inf, if `inf_ok`) and the lists are of equal length. A
    string is not a list of characters and a boolean is not 1. Callers check the shape.
    """

    def entries(v):
        if isinstance(v, (list, tuple)):
            for x in v:
                yield from entries(x)
        else:
            yield v

    def ok(x) -> bool:
        return is_number(x) or (inf_ok and isinstance(x, Real) and not isinstance(x, bool) and math.isinf(x))

    if not all(ok(x) for x in entries(value)):
        raise ValueError(f"{path}: expected {'numbers' if inf_ok else 'finite numbers'}, got {value!r}")
    try:
        return np.array(value, dtype=float)
    except ValueError:
        raise ValueError(f"{path}: expected lists of equal length, got {value!r}") from None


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
        return f"{self.description} ({self.unit}, [{self.low:g}, {self.high:g}], {shape}, default {self.default:g})"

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
        for v in values:
            if not math.isfinite(v):
                raise ValueError(f"{self.name}: {v} is not finite")
            if not self.low <= v <= self.high:
                raise ValueError(f"{self.name}: {v} outside the allowed range [{self.low}, {self.high}] {self.unit}")
        return np.array(values, dtype=float)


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
