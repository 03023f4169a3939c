"""An analysis case: its fields, their ranges, and per-point values for a sweep.

A case is a mapping, one entry of `cases` in `scenarios/analysis/paper_assumed.yaml`:

    system: opcl | neuron | mrac_pd
    arm: {urdf, gravity}                               a planar arm: a shipped URDF's name or a path
    friction: {viscous, coulomb, static, stribeck_velocity, smoothing}
    controller: {...}                                  the system's own fields, `FIELDS[system]`
    initial: {q, v}
    integration: {steps_per_period, transient_periods, sampled_periods, samples_per_period}
    section: {kind: stroboscopic} | {kind: event, joint, direction}

Every field is declared with its meaning, unit and range in `ARM_FIELDS`, `FIELDS`, `INTEGRATION`
and `SECTION`. A value outside its range, an unknown field or a missing one is one ValueError
naming its dotted path, a joint's entry of a list by its number (`friction.viscous.2`). A sweep
parameter is a dotted path to a number field: `friction.viscous` for every joint,
`friction.viscous.2` for joint 2 only.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from sync_control.core.fields import REQUIRED, Field, check_fields, read_fields
from sync_control.core.planar import PlanarArmBatch
from sync_control.core.urdf import robot_model
from sync_sim.plants.arm import read_urdf


def _joints(meaning: str, unit: str, low: float, high: float, open_low: bool = False) -> Field:
    """A number per joint; one number given is that of every joint."""
    return Field(meaning, "numbers", unit, low, high, open_low=open_low, default=REQUIRED)


def _number(meaning: str, unit: str, low: float, high: float, open_low: bool = False) -> Field:
    """One number."""
    return Field(meaning, "number", unit, low, high, open_low=open_low, default=REQUIRED)


ARM_FIELDS = {
    "urdf": Field("a shipped URDF's name, a .urdf path or the URDF's XML", "text", default=REQUIRED),
    "gravity": Field(
        "[gx, gy, gz] in the world frame (the paper URDFs hang at q = 0 for [0, 0, -g])",
        "numbers",
        "m/s^2",
        -100.0,
        100.0,
        default=REQUIRED,
    ),
}
FIELDS: dict[str, dict[str, Field]] = {
    "friction": {
        "viscous": _joints("F_v", "N m s/rad", 0.0, 100.0),
        "coulomb": _joints("F_c", "N m", 0.0, 1000.0),
        "static": _joints("F_s", "N m", 0.0, 1000.0),
        "stribeck_velocity": _joints("v_s", "rad/s", 0.0, 100.0, open_low=True),
        "smoothing": _joints("eps of tanh(q'/eps) for sgn(q')", "rad/s", 0.0, 10.0, open_low=True),
    },
    "opcl": {
        "omega": _number("goal frequency", "rad/s", 0.0, 1000.0, open_low=True),
        "A": _joints("sin coefficient of the goal (feed-forward coefficient A)", "rad", -100.0, 100.0),
        "B": _joints("cos coefficient of the goal (feed-forward coefficient B)", "rad", -100.0, 100.0),
        "offset": _joints("goal offset", "rad", -100.0, 100.0),
        "rate": _joints("goal rotation rate (giant rotation)", "rad/s", -1000.0, 1000.0),
        "kp": _joints("closed-loop stiffness", "N m/rad", 0.0, 1e6),
        "kd": _joints("closed-loop damping", "N m s/rad", 0.0, 1e6),
        "gain": _number("amplifier kappa", "", 0.0, 100.0, open_low=True),
        "limit": _joints("limiter L", "N m", 0.0, 1e6, open_low=True),
    },
    "neuron": {
        "tau_r": _number("rise time constant", "s", 0.0, 100.0, open_low=True),
        "tau_a": _number("adaptation time constant", "s", 0.0, 100.0, open_low=True),
        "beta": _number("self-inhibition (adaptation) weight", "", 0.0, 100.0),
        "w": _number("mutual inhibition weight", "", 0.0, 100.0),
        "s": _number("tonic input", "", 0.0, 100.0, open_low=True),
        "feedback": _number("sensory feedback gain of joint 2's angle", "1/rad", -1000.0, 1000.0),
        "torque": _number("output gain: tau_2 = torque (y_1 - y_2)", "N m", 0.0, 1e6),
    },
    "mrac_pd": {
        "omega": _number("frequency of the reference input r = A sin(omega t)", "rad/s", 0.0, 1000.0, open_low=True),
        "A": _joints("amplitude of r per joint", "rad", -100.0, 100.0),
        "zeta": _number("reference-model damping ratio", "", 0.0, 10.0, open_low=True),
        "omega_n": _number("reference-model natural frequency", "rad/s", 0.0, 1000.0, open_low=True),
        "rate_0": _number("lambda_0 of k_0' = lambda_0 e^ r", "", 0.0, 1e6),
        "rate_1": _number("lambda_1 of k_1' = lambda_1 e^ q_s", "", 0.0, 1e6),
        "rate_2": _number("lambda_2 of k_2' = lambda_2 e^ q_s'", "", 0.0, 1e6),
    },
    "initial": {
        "q": _joints("initial joint angles", "rad", -100.0, 100.0),
        "v": _joints("initial joint rates", "rad/s", -1000.0, 1000.0),
    },
}
"""The sections of numbers by name, a controller's by its system; `numbers` fields are per joint."""
SYSTEMS = ("opcl", "neuron", "mrac_pd")
INTEGRATION = {
    "steps_per_period": Field("RK4 steps per goal period (h = T / steps)", "integer", "", 8, 100000, default=REQUIRED),
    "transient_periods": Field(
        "periods integrated before the section is sampled", "integer", "", 0, 100000, default=REQUIRED
    ),
    "sampled_periods": Field("periods sampled", "integer", "", 1, 100000, default=REQUIRED),
    "samples_per_period": Field(
        "samples of the series per period (0: none; it divides steps_per_period)", "integer", "", 0, 100000, default=0
    ),
}
SECTION_KINDS = ("stroboscopic", "event")
SECTION = {
    "kind": Field(
        "stroboscopic: at every goal period; event: at the crossings of q'_j = 0",
        "choice",
        choices=SECTION_KINDS,
        default=REQUIRED,
    ),
    "joint": Field(
        "event: the joint j whose rate's crossings are the section", "integer", "", 1, "n", default=REQUIRED
    ),
    "direction": Field("event: the crossings' direction", "choice", choices=("up", "down"), default="up"),
}
TOP = ("system", "arm", "friction", "controller", "initial", "integration", "section", "description")


def _where(path: str, message: str) -> ValueError:
    """The ValueError of a field at `path`."""
    return ValueError(f"{path}: {message}")


def _mapping(raw, fields: Mapping[str, Field], path: str, owner: str = "") -> Mapping:
    """`raw` checked as a mapping of `fields` only, with every required one given."""
    section = check_fields(raw, fields, path, owner)
    for name, field in fields.items():
        if field.required and section.get(name) is None:
            field.read(section, name, path)  # raises: missing, with its meaning
    return section


def _values(field: Field, value, path: str, count: int = 1, each: bool = False) -> np.ndarray:
    """The `count` numbers of `field` at `path`, every one checked against the field.

    With `each`, one number given is that of each of them. A message names an entry of a list by its
    1-based index.
    """
    entries = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
    if not all(np.ndim(x) == 0 for x in entries):
        raise _where(path, f"need {'numbers' if count > 1 else 'a number'} ({field.meaning}), got {value!r}")
    given = len(entries)
    if each and given == 1:
        entries *= count
    if len(entries) != count:
        raise _where(path, f"need {count} number{'s' if count > 1 else ''} ({field.meaning}), got {value!r}")
    one = replace(field, kind="number")  # each entry is one number of the field's range
    return np.array([one.check(x, path if given == 1 else f"{path}.{j}") for j, x in enumerate(entries, 1)])


def _field_values(field: Field, value, n: int, path: str) -> np.ndarray:
    """A section field's numbers: one per joint for a per-joint field, else one."""
    per_joint = field.kind == "numbers"
    return _values(field, value, path, n if per_joint else 1, each=per_joint)


def check_case(case, name: str = "case") -> dict:
    """The case with every field checked and per-joint numbers expanded.

    Parameters
    ----------
    case : mapping
        The case as read from YAML (module docstring).
    name : str
        Its name, the first part of every dotted path an error names.

    Returns
    -------
    dict
        The checked case: per-joint fields as arrays of n numbers, the arm with its URDF's XML, every
        integration and section field given.

    Raises
    ------
    ValueError
        Naming the first bad field by its dotted path.
    """
    if not isinstance(case, Mapping):
        raise _where(name, f"need a mapping with {', '.join(TOP)}, got {case!r}")
    unknown = sorted(str(k) for k in case if k not in TOP)
    if unknown:
        raise _where(f"{name}.{unknown[0]}", f"unknown field; allowed: {', '.join(TOP)}")
    system = case.get("system")
    if system not in SYSTEMS:
        raise _where(f"{name}.system", f"{system!r} is not one of {', '.join(SYSTEMS)}")
    out = {"system": system, "description": str(case.get("description", ""))}
    arm = _mapping(case.get("arm"), ARM_FIELDS, f"{name}.arm")
    text = ARM_FIELDS["urdf"].check(arm["urdf"], f"{name}.arm.urdf")
    try:
        xml = text if text.lstrip().startswith("<") else read_urdf(text)
        n = PlanarArmBatch(robot_model(xml)).n_dof
    except ValueError as err:
        raise _where(f"{name}.arm.urdf", str(err)) from None
    out["arm"] = {
        "urdf": arm["urdf"],
        "xml": xml,
        "gravity": _values(ARM_FIELDS["gravity"], arm["gravity"], f"{name}.arm.gravity", 3),
    }
    out["friction"] = _section(case, "friction", "friction", n, name)
    out["controller"] = _section(case, "controller", system, n, name)
    out["initial"] = _section(case, "initial", "initial", n, name)
    out["integration"] = _integration(case.get("integration"), f"{name}.integration")
    out["section"] = _section_kind(case.get("section", {"kind": "stroboscopic"}), n, f"{name}.section", system)
    return out


def _section(case, key: str, table: str, n: int, name: str) -> dict:
    """The section `key` of a case checked against `FIELDS[table]`, numbers as arrays."""
    path = f"{name}.{key}"
    fields = FIELDS[table]
    raw = _mapping(case.get(key), fields, path, table)
    return {k: _field_values(field, raw[k], n, f"{path}.{k}") for k, field in fields.items()}


def _integration(raw, path: str) -> dict:
    """The `integration` section; samples_per_period must divide steps_per_period."""
    out = read_fields(raw, INTEGRATION, path)
    if out["samples_per_period"] and out["steps_per_period"] % out["samples_per_period"]:
        raise _where(
            f"{path}.samples_per_period",
            f"{out['samples_per_period']} must divide steps_per_period {out['steps_per_period']}",
        )
    return out


def _section_kind(raw, n: int, path: str, system: str) -> dict:
    """The `section` section; the autonomous neuron system needs an event section."""
    section = check_fields(raw, SECTION, path)
    if SECTION["kind"].read(section, "kind", path) == "event":
        return read_fields(section, SECTION, path, {"n": n})
    if system == "neuron":
        raise _where(f"{path}.kind", "the neuron system is autonomous (no goal period): use kind event")
    if set(section) - {"kind"}:
        raise _where(path, "a stroboscopic section has no other fields")
    return {"kind": "stroboscopic"}


def parameter_names(case: dict) -> list[str]:
    """Every sweepable dotted path of a checked case.

    Parameters
    ----------
    case : dict
        A checked case (`check_case`).

    Returns
    -------
    list of str
        `section.key` for every number field, and `section.key.j` for joint j of a per-joint one.
    """
    names = []
    for section in ("friction", "controller", "initial"):
        for key, value in case[section].items():
            names.append(f"{section}.{key}")
            if len(value) > 1:
                names += [f"{section}.{key}.{j}" for j in range(1, len(value) + 1)]
    return names


def with_value(case: dict, parameter: str, value: float, option: str = "--param") -> dict:
    """A copy of the checked case with `parameter` set to `value`.

    Parameters
    ----------
    case : dict
        A checked case (`check_case`).
    parameter : str
        One of `parameter_names(case)`; a per-joint field without a joint sets every joint.
    value : float
        The value, checked against the field's range.
    option : str
        Where the user gave the parameter; an error names it.

    Returns
    -------
    dict
        The new case.

    Raises
    ------
    ValueError
        An unknown parameter, or a value outside its range.
    """
    names = parameter_names(case)
    if parameter not in names:
        raise ValueError(f"{option}: {parameter!r} is not a parameter of this case; one of {', '.join(names)}")
    parts = parameter.split(".")
    section, key = parts[0], parts[1]
    table = case["system"] if section == "controller" else section
    number = _values(FIELDS[table][key], value, f"{option} {parameter}")[0]
    out = copy.deepcopy(case)
    out[section][key][int(parts[2]) - 1 if len(parts) == 3 else slice(None)] = number
    return out


def stack(cases: list[dict], section: str, key: str) -> np.ndarray:
    """The field `section.key` of every point.

    Parameters
    ----------
    cases : list of dict
        Checked cases, one per point.
    section, key : str
        The field, such as "friction", "viscous".

    Returns
    -------
    numpy.ndarray
        Shape (B, n), or (B, 1) for a scalar field.
    """
    return np.stack([c[section][key] for c in cases])


def as_plain(case: dict) -> dict:
    """The checked case as `check_case` reads it, with lists in place of arrays, for JSON.

    Parameters
    ----------
    case : dict
        A checked case (`check_case`).

    Returns
    -------
    dict
        The case; its arm's `urdf` is the URDF's XML, so a plan needs no file on a cluster's workers.
    """
    out = {
        k: (
            {kk: vv.tolist() if isinstance(vv, np.ndarray) else vv for kk, vv in v.items()}
            if isinstance(v, dict)
            else v
        )
        for k, v in case.items()
    }
    out["arm"] = {"urdf": case["arm"]["xml"], "gravity": case["arm"]["gravity"].tolist()}
    return out
