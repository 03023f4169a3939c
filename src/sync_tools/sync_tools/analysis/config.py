"""An analysis case: its fields, their ranges, and per-point values for a sweep.

A case is a mapping (one entry of `cases` in `scenarios/analysis/paper_assumed.yaml`):

    system: opcl | neuron | mrac_pd
    arm: {urdf, gravity}                               a planar arm (a shipped URDF's name or a path)
    friction: {viscous, coulomb, static, stribeck_velocity, smoothing}
    controller: {...}                                  the system's own fields (below)
    initial: {q, v}
    integration: {steps_per_period, transient_periods, sampled_periods, samples_per_period}
    section: {kind: stroboscopic} | {kind: event, joint, direction}

Every number has a range (`FIELDS`); a value outside it, an unknown field or a missing one is one
ValueError naming its dotted path. A sweep parameter is a dotted path to a number field
(`friction.viscous`: every joint; `friction.viscous.2`: joint 2 only).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping

import numpy as np

from sync_control.core.fields import is_number
from sync_control.core.planar import PlanarArmBatch
from sync_control.core.urdf import robot_model
from sync_sim.plants.arm import read_urdf

INF = math.inf
# name -> (low, high, unit, per_joint, meaning); low < value <= high where low is exclusive ("(", ...)
FIELDS: dict[str, dict[str, tuple]] = {
    "arm": {
        "gravity": (
            (-100.0, 100.0),
            "m/s^2",
            False,
            "[gx, gy, gz] in the world frame (the paper URDFs hang at q = 0 for [0, 0, -g])",
        ),
    },
    "friction": {
        "viscous": ((0.0, 100.0), "N m s/rad", True, "F_v, [0, 100]"),
        "coulomb": ((0.0, 1000.0), "N m", True, "F_c, [0, 1000]"),
        "static": ((0.0, 1000.0), "N m", True, "F_s, [0, 1000]"),
        "stribeck_velocity": ((0.0, 100.0), "rad/s", True, "v_s, (0, 100]"),
        "smoothing": ((0.0, 10.0), "rad/s", True, "eps of tanh(q'/eps) for sgn(q'), (0, 10]"),
    },
    "opcl": {
        "omega": ((0.0, 1000.0), "rad/s", False, "goal frequency, (0, 1000]"),
        "A": ((-100.0, 100.0), "rad", True, "sin coefficient of the goal (feed-forward coefficient A)"),
        "B": ((-100.0, 100.0), "rad", True, "cos coefficient of the goal (feed-forward coefficient B)"),
        "offset": ((-100.0, 100.0), "rad", True, "goal offset"),
        "rate": ((-1000.0, 1000.0), "rad/s", True, "goal rotation rate (giant rotation)"),
        "kp": ((0.0, 1e6), "N m/rad", True, "closed-loop stiffness, [0, 1e6]"),
        "kd": ((0.0, 1e6), "N m s/rad", True, "closed-loop damping, [0, 1e6]"),
        "gain": ((0.0, 100.0), "1", False, "amplifier kappa, (0, 100]"),
        "limit": ((0.0, 1e6), "N m", True, "limiter L, (0, 1e6]"),
    },
    "neuron": {
        "tau_r": ((0.0, 100.0), "s", False, "rise time constant, (0, 100]"),
        "tau_a": ((0.0, 100.0), "s", False, "adaptation time constant, (0, 100]"),
        "beta": ((0.0, 100.0), "1", False, "self-inhibition (adaptation) weight, [0, 100]"),
        "w": ((0.0, 100.0), "1", False, "mutual inhibition weight, [0, 100]"),
        "s": ((0.0, 100.0), "1", False, "tonic input, (0, 100]"),
        "feedback": ((-1000.0, 1000.0), "1/rad", False, "sensory feedback gain of joint 2's angle"),
        "torque": ((0.0, 1e6), "N m", False, "output gain: tau_2 = torque (y_1 - y_2), [0, 1e6]"),
    },
    "mrac_pd": {
        "omega": ((0.0, 1000.0), "rad/s", False, "frequency of the reference input r = A sin(omega t), (0, 1000]"),
        "A": ((-100.0, 100.0), "rad", True, "amplitude of r per joint"),
        "zeta": ((0.0, 10.0), "1", False, "reference-model damping ratio, (0, 10]"),
        "omega_n": ((0.0, 1000.0), "rad/s", False, "reference-model natural frequency, (0, 1000]"),
        "rate_0": ((0.0, 1e6), "1", False, "lambda_0 of k_0' = lambda_0 e^ r, [0, 1e6]"),
        "rate_1": ((0.0, 1e6), "1", False, "lambda_1 of k_1' = lambda_1 e^ q_s, [0, 1e6]"),
        "rate_2": ((0.0, 1e6), "1", False, "lambda_2 of k_2' = lambda_2 e^ q_s', [0, 1e6]"),
    },
    "initial": {
        "q": ((-100.0, 100.0), "rad", True, "initial joint angles"),
        "v": ((-1000.0, 1000.0), "rad/s", True, "initial joint rates"),
    },
}
POSITIVE = {
    "friction.stribeck_velocity",
    "friction.smoothing",
    "opcl.omega",
    "opcl.gain",
    "opcl.limit",
    "neuron.tau_r",
    "neuron.tau_a",
    "neuron.s",
    "mrac_pd.omega",
    "mrac_pd.zeta",
    "mrac_pd.omega_n",
}
"""Fields whose low end is excluded (the others include it)."""
SYSTEMS = ("opcl", "neuron", "mrac_pd")
INTEGRATION = {
    "steps_per_period": (8, 100000),
    "transient_periods": (0, 100000),
    "sampled_periods": (1, 100000),
    "samples_per_period": (0, 100000),
}
SECTION_KINDS = ("stroboscopic", "event")
TOP = ("system", "arm", "friction", "controller", "initial", "integration", "section", "description")


def _where(path: str, message: str) -> ValueError:
    return ValueError(f"{path}: {message}")


def _values(section: str, name: str, value, n: int | None, path: str) -> np.ndarray:
    (low, high), unit, per_joint, meaning = FIELDS[section][name]
    values = np.atleast_1d(np.asarray(value, dtype=object))
    if values.ndim != 1 or not all(is_number(x) for x in values):
        raise _where(path, f"need {'numbers' if per_joint else 'a number'} ({meaning}, {unit}), got {value!r}")
    a = values.astype(float)
    expected = 3 if name == "gravity" else (n or len(a)) if per_joint else 1
    if per_joint and len(a) == 1 and n:
        a = np.full(n, a[0])
    if len(a) != expected:
        raise _where(path, f"need {expected} number{'s' if expected > 1 else ''} ({meaning}), got {value!r}")
    strict = f"{section}.{name}" in POSITIVE
    bad = (a <= low) if strict else (a < low)
    if np.any(bad | (a > high)):
        raise _where(path, f"{a.tolist()} outside {'(' if strict else '['}{low:g}, {high:g}] {unit} ({meaning})")
    return a


def check_case(case, name: str = "case") -> dict:
    """The case with every field checked and per-joint numbers expanded; ValueError naming the field."""
    if not isinstance(case, Mapping):
        raise _where(name, f"need a mapping with {', '.join(TOP)}, got {case!r}")
    unknown = sorted(str(k) for k in case if k not in TOP)
    if unknown:
        raise _where(f"{name}.{unknown[0]}", f"unknown field; allowed: {', '.join(TOP)}")
    system = case.get("system")
    if system not in SYSTEMS:
        raise _where(f"{name}.system", f"{system!r} is not one of {', '.join(SYSTEMS)}")
    out = {"system": system, "description": str(case.get("description", ""))}
    arm = case.get("arm")
    if not isinstance(arm, Mapping) or set(arm) != {"urdf", "gravity"}:
        raise _where(f"{name}.arm", f"need a mapping of urdf (a shipped name or a .urdf path) and gravity, got {arm!r}")
    try:
        text = arm["urdf"]
        xml = text if isinstance(text, str) and text.lstrip().startswith("<") else read_urdf(text)
        n = PlanarArmBatch(robot_model(xml)).n_dof
    except ValueError as err:
        raise _where(f"{name}.arm.urdf", str(err)) from None
    out["arm"] = {
        "urdf": arm["urdf"],
        "xml": xml,
        "gravity": _values("arm", "gravity", arm["gravity"], 3, f"{name}.arm.gravity"),
    }
    out["friction"] = _section(case, "friction", "friction", n, name)
    out["controller"] = _section(case, "controller", system, n, name)
    out["initial"] = _section(case, "initial", "initial", n, name)
    out["integration"] = _integration(case.get("integration"), f"{name}.integration")
    out["section"] = _section_kind(case.get("section", {"kind": "stroboscopic"}), n, f"{name}.section", system)
    return out


def _section(case, key: str, table: str, n: int | None, name: str) -> dict:
    raw = case.get(key)
    path = f"{name}.{key}"
    fields = FIELDS[table]
    if not isinstance(raw, Mapping):
        raise _where(path, f"need a mapping of {', '.join(fields)}, got {raw!r}")
    unknown = sorted(str(k) for k in raw if k not in fields)
    if unknown:
        raise _where(f"{path}.{unknown[0]}", f"unknown field for {table}; allowed: {', '.join(fields)}")
    missing = [k for k in fields if k not in raw]
    if missing:
        raise _where(f"{path}.{missing[0]}", f"missing ({fields[missing[0]][3]}, {fields[missing[0]][1]})")
    return {k: _values(table, k, raw[k], n, f"{path}.{k}") for k in fields}


def _integration(raw, path: str) -> dict:
    if not isinstance(raw, Mapping):
        raise _where(path, f"need a mapping of {', '.join(INTEGRATION)}, got {raw!r}")
    out = {}
    for key, (low, high) in INTEGRATION.items():
        value = raw.get(key, 0 if key == "samples_per_period" else None)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise _where(f"{path}.{key}", f"need an integer in [{low}, {high}], got {value!r}")
        out[key] = value
    unknown = sorted(str(k) for k in raw if k not in INTEGRATION)
    if unknown:
        raise _where(f"{path}.{unknown[0]}", f"unknown field; allowed: {', '.join(INTEGRATION)}")
    if out["samples_per_period"] and out["steps_per_period"] % out["samples_per_period"]:
        raise _where(
            f"{path}.samples_per_period",
            f"{out['samples_per_period']} must divide steps_per_period {out['steps_per_period']}",
        )
    return out


def _section_kind(raw, n: int, path: str, system: str) -> dict:
    if not isinstance(raw, Mapping) or raw.get("kind") not in SECTION_KINDS:
        raise _where(f"{path}.kind", f"need one of {', '.join(SECTION_KINDS)}, got {raw!r}")
    if raw["kind"] == "stroboscopic":
        if system == "neuron":
            raise _where(f"{path}.kind", "the neuron system is autonomous (no goal period): use kind event")
        if set(raw) - {"kind"}:
            raise _where(path, "a stroboscopic section has no other fields")
        return {"kind": "stroboscopic"}
    joint, direction = raw.get("joint"), raw.get("direction", "up")
    if isinstance(joint, bool) or not isinstance(joint, int) or not 1 <= joint <= n:
        raise _where(
            f"{path}.joint", f"need the joint (1..{n}) whose rate q'_j = 0 crossings are the section, got {joint!r}"
        )
    if direction not in ("up", "down"):
        raise _where(f"{path}.direction", f"need up or down, got {direction!r}")
    unknown = sorted(str(k) for k in raw if k not in ("kind", "joint", "direction"))
    if unknown:
        raise _where(f"{path}.{unknown[0]}", "unknown field; allowed: kind, joint, direction")
    return {"kind": "event", "joint": joint, "direction": direction}


def parameter_names(case: dict) -> list[str]:
    """Every sweepable dotted path of a checked case."""
    names = []
    for section in ("friction", "controller", "initial"):
        for key, value in case[section].items():
            names.append(f"{section}.{key}")
            if len(value) > 1:
                names += [f"{section}.{key}.{j}" for j in range(1, len(value) + 1)]
    return names


def with_value(case: dict, parameter: str, value: float, option: str = "--param") -> dict:
    """A copy of the checked case with `parameter` set to `value` (checked against its range);
    an error names `option`, where the user gave the parameter.
    """
    names = parameter_names(case)
    if parameter not in names:
        raise ValueError(f"{option}: {parameter!r} is not a parameter of this case; one of {', '.join(names)}")
    parts = parameter.split(".")
    section, key = parts[0], parts[1]
    table = case["system"] if section == "controller" else section
    out = copy.deepcopy(case)
    current = out[section][key].copy()
    if len(parts) == 3:
        current[int(parts[2]) - 1] = value
    else:
        current[:] = value
    out[section][key] = _values(table, key, current.tolist(), len(current), f"{option} {parameter}")
    return out


def stack(cases: list[dict], section: str, key: str) -> np.ndarray:
    """The field of every point, shape (B, n) (or (B, 1) for a scalar field)."""
    return np.stack([c[section][key] for c in cases])


def as_plain(case: dict) -> dict:
    """The checked case as `check_case` reads it, lists in place of arrays (for JSON); the arm by its
    URDF's XML, so a plan needs no file on a cluster's workers.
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
