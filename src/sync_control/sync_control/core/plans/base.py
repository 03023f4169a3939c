"""What every plan shares: the registry, the common fields, the profile mappings, `build_plan`.

A plan maps (agent index, t) to a `Desired`: the desired motion x_i^d(t) and coupling c_i(t) of
every agent. `PLANS` maps a scenario's `plan.kind` to its class, which declares the fields it
reads (`fields`, added to `PLAN_FIELDS`) and any nested mapping's (`parts`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..fields import Fields, check_fields, is_number, one_of
from ..registry import registrar
from .repeat import repeat_plan

PLANS: dict[str, type] = {}

LIMIT = 1e9
"""The largest magnitude of a plan's numbers, and 1 / LIMIT the smallest of those that may not be 0:
beyond, the trajectories' squares and inverses overflow a double."""
MIN_SEGMENT_S = 1e-6
MAX_TIME_S = 1e6

PLAN_FIELDS: Fields = {
    "kind": "which plan (a registered kind, below; each adds its own fields)",
    "repeat": "false (default), or a period P (s, (0, 3600]): the motion forward over P/2, then backwards",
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
    plan = one_of(PLANS, config.get("kind"), "plan.kind")
    return repeat_plan(plan.from_config(config, start), config)


def plan_fields(plan) -> Fields:
    """Every field of a plan of class `plan`: the common ones and its own."""
    return {**PLAN_FIELDS, **plan.fields}


def profile_parts(profiles: dict[str, Fields]) -> dict[str, Fields]:
    """A plan's `parts` (the format's sections of its nested mappings): each profile kind's fields."""
    return {f"profile with kind {kind}": fields for kind, fields in profiles.items()}


def read_profile(config: Mapping, profiles: dict[str, Fields]) -> tuple[str, dict[str, float]]:
    """The kind of `plan.profile` and its other fields, each a number in [1 / LIMIT, LIMIT]."""
    profile = config.get("profile")
    if not isinstance(profile, Mapping):
        raise ValueError(
            f"plan.profile: need a mapping with kind ({', '.join(profiles)}) and its fields, got {profile!r}"
        )
    kind = profile.get("kind")
    fields = one_of(profiles, kind, "plan.profile.kind")
    check_fields(profile, fields, "plan.profile", f"profile {kind}")
    values = {}
    for name in fields:
        if name == "kind":
            continue
        value = profile.get(name)
        if not is_number(value) or not 1 / LIMIT <= value <= LIMIT:
            raise ValueError(
                f"plan.profile.{name}: {'missing' if value is None else repr(value)}; "
                f"profile {kind} needs a number in [{1 / LIMIT:g}, {LIMIT:g}]"
            )
        values[name] = float(value)
    return kind, values
