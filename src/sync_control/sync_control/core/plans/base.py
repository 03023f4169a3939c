"""What every plan shares: the registry, the common fields, the profile mappings, `build_plan`.

A plan maps (agent index, t) to a `Desired`: the desired motion x_i^d(t) and coupling c_i(t) of
every agent. `PLANS` maps a scenario's `plan.kind` to its class, which declares the fields it
reads (`fields`, added to `PLAN_FIELDS`) and any nested mapping's (`parts`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..fields import REQUIRED, Field, Fields, check_fields, one_of, read_fields
from ..registry import registrar
from .repeat import REPEAT, repeat_plan

PLANS: dict[str, type] = {}

LIMIT = 1e9
"""The largest magnitude of a plan's numbers, and 1 / LIMIT the smallest of those that may not be 0:
beyond, the trajectories' squares and inverses overflow a double."""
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
    """The plan of a scenario's `plan` section (with its `repeat`); `start` are the agents' initial
    positions. Raises ValueError naming the offending field.
    """
    if not isinstance(config, Mapping):
        raise ValueError(f"plan: need a mapping with kind ({', '.join(PLANS)}), got {config!r}")
    plan = PLANS[PLAN_FIELDS["kind"].read(config, "kind", "plan")]
    return repeat_plan(plan.from_config(config, start), config)


def plan_fields(plan) -> Fields:
    """Every field of a plan of class `plan`: the common ones and its own."""
    return {**PLAN_FIELDS, **plan.fields}


def read_plan(config: Mapping, fields: Fields, owner: str, bounds: Mapping[str, float] | None = None) -> dict:
    """A plan's own `fields` of its mapping `config`, each read (`Field.read`) in declaration order.

    `config` may have only these and the fields every plan has (`PLAN_FIELDS`, which `build_plan`
    reads); `owner` names whose fields they are in the message on an unknown one.
    """
    check_fields(config, {**PLAN_FIELDS, **fields}, "plan", owner)
    return {name: field.read(config, name, "plan", bounds) for name, field in fields.items()}


def limit(meaning: str, unit: str) -> Field:
    """A required number in [1 / LIMIT, LIMIT]: a profile's limit or time constant."""
    return Field(meaning, "number", unit, 1 / LIMIT, LIMIT, default=REQUIRED)


def profile_kind(meaning: str) -> Field:
    """The `kind` of a plan's profile, the field that names it (`read_profile` looks it up)."""
    return Field(meaning, default=REQUIRED)


def profile_parts(profiles: dict[str, Fields]) -> dict[str, Fields]:
    """A plan's `parts` (the format's sections of its nested mappings): each profile kind's fields."""
    return {f"profile with kind {kind}": fields for kind, fields in profiles.items()}


def read_profile(profile: Mapping, profiles: dict[str, Fields]) -> tuple[str, dict[str, float]]:
    """The kind of the mapping `plan.profile` (a key of `profiles`) and its other fields' values."""
    kind = profile.get("kind")
    values = read_fields(profile, one_of(profiles, kind, "plan.profile.kind"), "plan.profile", owner=f"profile {kind}")
    del values["kind"]
    return kind, values
