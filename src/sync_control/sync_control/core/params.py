"""Declared gains of a law: name, default, range, unit and description (`ParameterSpec`).

A law's gains are data, not code: each law class lists its `ParameterSpec`s, and the agent node
declares them as ROS 2 parameters with these ranges. Every change, live or from a scenario, goes
through `ParameterSpec.check`, so a refused value leaves the running law untouched. The other
fields of a scenario are declared as `core.fields.Field`s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .fields import check_number, range_text


@dataclass(frozen=True)
class ParameterSpec:
    """One gain of a law.

    Parameters
    ----------
    name : str
        The gain's name, as a ROS 2 parameter and in the scenario.
    default : float
        Its default value.
    low, high : float
        The allowed range, bounds included.
    unit : str
        Its unit.
    description : str
        What it is, for the format and the parameter's descriptor.
    per_dof : bool
        Whether it takes one value per DOF; a scalar then sets every DOF.
    ring_uniform : bool
        Whether the stability proof needs the same value on every agent (beta, Lambda, K_eps of
        Ch.4-8).
    """

    name: str
    default: float
    low: float
    high: float
    unit: str
    description: str
    per_dof: bool = True
    ring_uniform: bool = False

    def doc(self) -> str:
        """The gain's line in the format reference.

        Returns
        -------
        str
            What it is, then its unit, range, shape and default in parentheses.
        """
        shape = "one value or one per DOF" if self.per_dof else "one value"
        allowed = range_text(self.low, self.high)
        return f"{self.description} ({self.unit}, {allowed}, {shape}, default {self.default:g})"

    def check(self, value, n_dof: int) -> np.ndarray:
        """Check a value of the gain.

        Parameters
        ----------
        value : object
            A number, or for a per-DOF gain one number per DOF (a sequence or an array).
        n_dof : int
            The law's DOF.

        Returns
        -------
        numpy.ndarray
            n_dof floats for a per-DOF gain, one float otherwise.

        Raises
        ------
        ValueError
            Naming the gain: not a number, the wrong number of values, or outside [low, high].
        """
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

    An attribute (`gains.k_p`) is an ndarray of n_dof values, of one value for a gain that is not
    per DOF. Gains change only through `set`.

    Parameters
    ----------
    specs : sequence of ParameterSpec
        The law's gains.
    n_dof : int
        The law's DOF.
    values : dict, optional
        Gain name -> value, set over the defaults.

    Raises
    ------
    ValueError
        If a value is refused or names no gain.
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
        """The law's DOF."""
        return self._n_dof

    @property
    def specs(self) -> dict[str, ParameterSpec]:
        """The gains' specs by name."""
        return self._specs

    def set(self, name: str, value) -> None:
        """Check and apply one gain.

        Parameters
        ----------
        name : str
            The gain.
        value : object
            Its new value (`ParameterSpec.check`).

        Raises
        ------
        ValueError
            If the name is unknown or the value refused; nothing changes then.
        """
        spec = self._specs.get(name)
        if spec is None:
            raise ValueError(f"unknown gain {name!r}; known: {', '.join(sorted(self._specs))}")
        object.__setattr__(self, name, spec.check(value, self._n_dof))

    def __setattr__(self, name, value):
        raise AttributeError("gains change only through Gains.set, which validates them")

    def as_dict(self) -> dict[str, list[float]]:
        """The gains as plain data.

        Returns
        -------
        dict of str to list of float
            Each gain's values, in spec order.
        """
        return {name: getattr(self, name).tolist() for name in self._specs}


def ring_uniform_mismatch(values: dict[int, dict[str, np.ndarray]]) -> tuple[str, int] | None:
    """The first ring-uniform gain on which an agent differs from the lowest-numbered agent.

    Parameters
    ----------
    values : dict
        Agent index -> {gain name: value}, a value one number or one per DOF; a scalar equals a
        per-DOF value whose entries are all that scalar.

    Returns
    -------
    tuple of (str, int) or None
        (gain name, agent index), names in sorted order; None if every agent agrees.
    """
    agents = sorted(values)
    for name in sorted(values[agents[0]]) if agents else ():
        first = np.atleast_1d(values[agents[0]][name])
        for i in agents[1:]:
            other = np.atleast_1d(values[i][name])
            if first.shape != other.shape and 1 not in (first.size, other.size) or not np.all(first == other):
                return name, i
    return None
