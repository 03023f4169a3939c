"""The scenario format, printed from the declarations the readers check against.

Every mapping of a scenario is checked against declared fields (`sync_control.core.params.Fields`,
by `check_fields`): the scenario's own sections in `scenario.py`, every registered kind's next to
the code that reads it (plans, shapes, plant kinds, task maps, laws and their gains, disturbances).
`describe` walks the registries, so a newly registered kind documents itself.

    python -c "from sync_tools.schema import describe; print(describe())"
"""

from __future__ import annotations

from sync_control.core.fields import Fields
from sync_control.core.laws import LAWS
from sync_control.core.plans import PLANS, plan_fields
from sync_control.core.regressors import REGRESSORS
from sync_control.core.tasks import TASKS
from sync_sim.plants import DISTURBANCE_FIELDS, DISTURBANCE_NAMES, PLANT_KINDS, SENSOR_FIELDS
from sync_sim.plants.base import INITIAL_FIELDS

from . import scenario

HEADER = """\
A scenario is a YAML mapping. Every mapping in it takes the fields listed for it here and refuses
any other, naming it by its dotted path (agents.0.plant.mass_kg). Numbers are read as YAML 1.2 has
them (1e9 and 1E-3 are numbers); a boolean or a string is never a number. `launch.sh --set
dotted.key=value` sets one field (list indices 0-based), its value read as YAML."""


def _section(title: str, fields: Fields) -> list[str]:
    """A title line, then one line per field (a `Field`, or a gain's `ParameterSpec`): its doc."""
    return _lines(title, {name: field.doc() for name, field in fields.items()})


def _lines(title: str, lines: dict[str, str]) -> list[str]:
    """A title line, then one line per name, padded, and its text (nothing if there are none)."""
    if not lines:
        return []
    width = max(len(name) for name in lines)
    return ["", title] + [f"  {name:<{width}}  {text}" for name, text in lines.items()]


def _with_parts(title: str, fields: Fields, owner, note: str = "") -> list[str]:
    """The section of a registered kind's fields, titled with `note`, then those of its `parts()`.

    Parts are nested mappings and the fields a choice adds.
    """
    parts = getattr(owner, "parts", None)
    lines = _section(title + note, fields)
    for label, part in (parts() if parts else {}).items():
        lines += _section(f"{title}: {label}", part)
    return lines


def _first_line(doc: str | None) -> str:
    """The first line of a docstring, empty if there is none."""
    return doc.strip().splitlines()[0] if doc and doc.strip() else ""


def describe() -> str:
    """The scenario format, per section and per registered kind.

    Each field has a line on its meaning, type, unit, range and default.
    """
    lines = [HEADER]
    lines += _section("top level", scenario.TOP_LEVEL)
    lines += _section("topology", scenario.TOPOLOGY_FIELDS)
    lines += _section("agents[i]", scenario.AGENT_FIELDS)
    lines += _section("agents[i].initial", INITIAL_FIELDS)
    lines += _section("agents[i].sensor (axes and arms)", SENSOR_FIELDS)
    for name, kind in PLANT_KINDS.items():
        presets = getattr(kind, "presets", None)
        note = f" (a mapping, or a preset: {', '.join(presets)})" if presets else ""
        lines += _with_parts(f"agents[i].plant, kind {name}", kind.fields, kind, note)
    lines += _section("law", scenario.LAW_FIELDS)
    for name, law in LAWS.items():
        lines += _section(f"law.gains, law {name}", {spec.name: spec for spec in law.parameters})
        if law.model_fields:
            lines += _section(f"law.model, law {name}", law.model_fields)
    for name, task in TASKS.items():
        lines += _section(f"law.model: with task {name}", task.fields)
    lines += _lines("law.model.regressor: one of", {name: _first_line(cls.__doc__) for name, cls in REGRESSORS.items()})
    for kind, plan in PLANS.items():
        lines += _with_parts(f"plan, kind {kind}", plan_fields(plan), plan)
    for kind, fields in DISTURBANCE_FIELDS.items():
        lines += _section(f"disturbances[j], {DISTURBANCE_NAMES[kind]}", fields)
    for title, fields in (
        ("sim", scenario.SIM_FIELDS),
        ("faults", scenario.FAULTS_FIELDS),
        ("check", scenario.CHECK_FIELDS),
        ("monitor", scenario.MONITOR_FIELDS),
        ("supervision", scenario.SUPERVISION_FIELDS),
        ("layout", scenario.LAYOUT_FIELDS),
    ):
        lines += _section(title, fields)
    return "\n".join(lines) + "\n"
