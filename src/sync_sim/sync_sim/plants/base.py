"""Plant kinds: a scenario's agent entry resolved into a `PlantSpec`, and the model built from it.

`PLANT_KINDS` maps a scenario's `agents[].kind` to its kind; a module defining a kind registers it
with `register_plant_kind`. A kind has
- `fields`: the fields of its `plant` mapping (`sync_control.core.fields.Fields`); optionally
  `presets`, names `plant` may be instead, and `parts()`, the fields of nested or model-dependent
  mappings, for the format;
- `resolve(plant, path)`: the model of the entry's `plant` field, validated; a ValueError names
  the field by `path`;
- `build(config)`: the model from the canonical config that `model.config()` gives back, which is
  what travels in the spec: presets expanded, URDFs inlined, defaults explicit.

Every model offers `n_dof`, `unit` of q, `robot_description` (URDF XML or None), `n_effort` (its
actuators, the length of tau and of d: n_dof for axes and arms, 2 wheels for a differential-drive
robot), `effort_limit` per actuator, `config()`, `joint_names(index)` one per DOF,
`effort_names(index)` one per actuator, `applied_effort(tau, d)`, `acceleration(t, q, v, tau, d[,
forces])`, and for the start check `acceleration_jacobian`, `inertia(q)`, `bounds(q_path)` and
`true_parameters(regressor)`. `axis.MotionAxis`, the first kind, documents this interface. A model
whose states are constrained may offer `check_initial(q0, v0, path)`, raising ValueError naming
`path` + the field when the start breaks the constraint: a wheeled robot must not start sliding
sideways. A model whose DOF an encoder can measure (axes, arms, sliders) offers `encoder_scale()`:
per resolution field of an agent's `sensor` (`sensors.SENSOR_FIELDS`), what one state unit of each
DOF is to that encoder, in revolutions or metres, None where it cannot measure the DOF.

A model whose dynamics vectorize may offer `batch(models)`, models being several of its class,
which `PlantSet` uses to integrate them in one call; `axis.AxisBatch` documents the batch
interface. Row j must be model j's own `applied_effort` and `acceleration`, elementwise, in their
order of operations. A `coupled` batch (`parallel.PRRBatch`) is one mechanism: its models have no
dynamics alone, and `PlantSet` asks the batch what the start check needs of them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sync_control.core.fields import REQUIRED, Field, Fields, read_fields
from sync_control.core.registry import registrar
from sync_control.core.specs import freeze, thaw


@dataclass(frozen=True)
class PlantSpec:
    """One agent's plant: its kind, canonical config, and initial state (per DOF)."""

    kind: str
    config: Mapping
    q0: tuple[float, ...]
    v0: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", freeze(self.config))
        object.__setattr__(self, "q0", tuple(float(x) for x in self.q0))
        object.__setattr__(self, "v0", tuple(float(x) for x in self.v0))


PLANT_KINDS: dict[str, type] = {}


# Class decorator: make a plant kind resolvable by its `name` (scenario `agents[].kind`).
register_plant_kind = registrar(PLANT_KINDS)

ENTRY_FIELDS: Fields = {
    "kind": Field("the plant kind (a registered kind, below)", "choice", choices=PLANT_KINDS, default=REQUIRED),
    "plant": Field("the plant: a preset name or a mapping of the kind's fields"),
    "initial": Field("the initial state, a mapping {q, v}", "mapping"),
}
"""The fields of a scenario's agent entry that `resolve_plant` reads."""

INITIAL_FIELDS: Fields = {
    "q": Field("initial position", "numbers", "state units", size="DOF", default=0),
    "v": Field("initial velocity", "numbers", "state units/s", size="DOF", default=0),
}


@dataclass
class Plant:
    """One agent's plant model with its initial state, and the spec it came from."""

    spec: PlantSpec
    model: object

    @property
    def n_dof(self) -> int:
        return self.model.n_dof

    @property
    def n_effort(self) -> int:
        return self.model.n_effort

    @property
    def q0(self) -> np.ndarray:
        return np.array(self.spec.q0)

    @property
    def v0(self) -> np.ndarray:
        return np.array(self.spec.v0)

    @property
    def robot_description(self) -> str | None:
        return self.model.robot_description

    def joint_names(self, index: int) -> list[str]:
        """JointState names of agent `index` (1-based): the URDF's joints, or agent_<i>_joint_<j>."""
        return list(self.model.joint_names(index))

    def effort_names(self, index: int) -> list[str]:
        """Names of agent `index`'s actuators (1-based), in the order of its effort vector."""
        return list(self.model.effort_names(index))


def resolve_plant(raw: dict, path: str = "") -> Plant:
    """The plant of one scenario agent entry, its kind's model and initial state checked.

    Parameters
    ----------
    raw : dict
        The agent entry; this function reads `ENTRY_FIELDS` (kind, plant, initial), and the entry's
        other fields are the caller's to check.
    path : str
        The entry's dotted path with a trailing dot (``"agents.0."``), which errors put before the field.

    Returns
    -------
    Plant
        The model and its spec: the kind, the canonical config and q0, v0 (state units, per DOF).

    Raises
    ------
    ValueError
        Naming the bad field by `path`.
    """
    if not isinstance(raw, dict):
        raise ValueError(f"{path.rstrip('.')}: expected a mapping with kind, plant, initial")
    kind = PLANT_KINDS[ENTRY_FIELDS["kind"].read(raw, "kind", path.rstrip("."))]
    model = kind.resolve(raw.get("plant"), path)
    initial = read_fields(raw.get("initial"), INITIAL_FIELDS, f"{path}initial", {"DOF": model.n_dof})
    q0, v0 = tuple(initial["q"].tolist()), tuple(initial["v"].tolist())
    check_initial = getattr(model, "check_initial", None)
    if check_initial is not None:
        check_initial(q0, v0, f"{path}initial.")
    return Plant(PlantSpec(kind.name, model.config(), q0, v0), model)


def build_plant(spec: PlantSpec) -> Plant:
    """The plant of a resolved spec, as the sim node and the reference rebuild it.

    Parameters
    ----------
    spec : PlantSpec
        A spec from `resolve_plant`, whose config is the model's canonical one.

    Returns
    -------
    Plant
        The model built from the config, with `spec`.
    """
    return Plant(spec, PLANT_KINDS[spec.kind].build(thaw(spec.config)))
