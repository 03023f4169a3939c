"""What every plan shares: the registry, the common fields, the profile mappings, `build_plan`.

A plan maps (agent index, t) to a `Desired`: the desired motion x_i^d(t) and coupling c_i(t) of
every agent. `PLANS` maps a scenario's `plan.kind` to its class, which declares the fields it
reads (`fields`, added to `PLAN_FIELDS`) and any nested mapping's (`parts`). A plan has:

- `from_config(config, start)`: the plan of a `plan` mapping, `start` every agent's initial
  position concatenated; ValueError names the bad field;
- `n`: the number of agents it drives; `horizon`: the span (s) that holds every motion;
- `desired(index, t)`: agent `index`'s (1-based) `Desired` at time t (s).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..fields import REQUIRED, Field, Fields, check_fields, one_of, read_fields
from ..registry import registrar
from .repeat import REPEAT, repeat_plan

PLANS: dict[str, type] = {}

LIMIT = 1e9
"""The largest magnitude of a plan's numbers; 1 / LIMIT is the smallest of those that may not be 0.

Beyond, the trajectories' squares and inverses overflow a double.
"""
MIN_SEGMENT_S = 1e-6
MAX_TIME_S = 1e6

PLAN_FIELDS: Fields = {
    "kind": Field(
        "which plan (a registered kind, below; each adds its own fields)", "choice", choices=PLANS, default=REQUIRED
    ),
    "repeat": REPEAT,
}
"""The fields every plan has; `build_plan` reads them."""


# Class decorator: make a plan buildable by its `kind` (scenario `plan.kind`).
register_plan = registrar(PLANS, "kind")


def build_plan(config: dict, start: Sequence[float]):
    """The plan of a scenario's `plan` section, repeated if its `repeat` says so.

    Parameters
    ----------
    config : dict
        The `plan` mapping: `kind`, that kind's fields and `repeat`.
    start : sequence of float
        Every agent's initial position, concatenated in agent order (state units).

    Returns
    -------
    object
        The plan, with `n`, `horizon` and `desired(index, t)` (module docstring).

    Raises
    ------
    ValueError
        Naming the offending field.
    """
    if not isinstance(config, Mapping):
        raise ValueError(f"plan: need a mapping with kind ({', '.join(PLANS)}), got {config!r}")
    plan = PLANS[PLAN_FIELDS["kind"].read(config, "kind", "plan")]
    return repeat_plan(plan.from_config(config, start), config)


def plan_fields(plan) -> Fields:
    """Every field of a plan of class `plan`: the common ones and its own.

    Parameters
    ----------
    plan : type
        A plan class, one of `PLANS`.

    Returns
    -------
    Fields
        `PLAN_FIELDS` and the class's `fields`.
    """
    return {**PLAN_FIELDS, **plan.fields}


def read_plan(config: Mapping, fields: Fields, owner: str, bounds: Mapping[str, float] | None = None) -> dict:
    """A plan's own `fields` of its mapping `config`, each read by `Field.read` in declaration order.

    Parameters
    ----------
    config : Mapping
        The `plan` mapping. It may have only these fields and `PLAN_FIELDS`, which `build_plan` reads.
    fields : Fields
        The plan's own fields.
    owner : str
        Whose fields they are, for the message on an unknown one, such as "kind line".
    bounds : Mapping or None
        Values of the named bounds and sizes in `fields`, such as {"n": 3}.

    Returns
    -------
    dict
        Each field's value by name.

    Raises
    ------
    ValueError
        Naming the unknown or bad field.
    """
    check_fields(config, {**PLAN_FIELDS, **fields}, "plan", owner)
    return {name: field.read(config, name, "plan", bounds) for name, field in fields.items()}


def limit(meaning: str, unit: str) -> Field:
    """A required number in [1 / LIMIT, LIMIT]: a profile's limit or time constant.

    Parameters
    ----------
    meaning : str
        What the number is, for the format.
    unit : str
        Its unit.

    Returns
    -------
    Field
        The field.
    """
    return Field(meaning, "number", unit, 1 / LIMIT, LIMIT, default=REQUIRED)


def profile_kind(meaning: str) -> Field:
    """The `kind` field of a plan's profile, which names the profile for `read_profile`.

    Parameters
    ----------
    meaning : str
        What the kind is, for the format.

    Returns
    -------
    Field
        A required field.
    """
    return Field(meaning, default=REQUIRED)


def profile_parts(profiles: dict[str, Fields]) -> dict[str, Fields]:
    """A plan's `parts`, the format's sections of its nested mappings: each profile kind's fields.

    Parameters
    ----------
    profiles : dict
        The fields of each profile kind, by kind.

    Returns
    -------
    dict
        The same fields, by section title.
    """
    return {f"profile with kind {kind}": fields for kind, fields in profiles.items()}


def read_profile(profile: Mapping, profiles: dict[str, Fields]) -> tuple[str, dict[str, float]]:
    """The kind of the mapping `plan.profile` and its other fields' values.

    Parameters
    ----------
    profile : Mapping
        The `plan.profile` mapping.
    profiles : dict
        The fields of each profile kind, by kind.

    Returns
    -------
    kind : str
        The profile's kind, a key of `profiles`.
    values : dict
        Its other fields' values by name.

    Raises
    ------
    ValueError
        Naming the unknown kind or bad field.
    """
    kind = profile.get("kind")
    values = read_fields(profile, one_of(profiles, kind, "plan.profile.kind"), "plan.profile", owner=f"profile {kind}")
    del values["kind"]
    return kind, values
