"""Plant models and their integration, in numpy and Pinocchio without ROS.

A scenario's agent entry is resolved into a `PlantSpec` by its kind (`PLANT_KINDS`): `axis` in
axis.py, `arm` in arm.py, `mobile` in mobile.py, `prr` in parallel.py. A new kind is a new module
that registers itself, imported below. `plant_set.SimSpec` holds every plant of a run with the
disturbances (disturbances.py), the integrator (integrators.py) and the agents' sensors
(sensors.py); `plant_set.PlantSet` integrates them over one control period.
"""

from . import arm, axis, mobile, parallel  # noqa: F401  (plant kind registration)
from .arm import Manipulator, Payload, planar_arm_urdf, read_urdf
from .axis import AXIS_PRESETS, AxisParameters, MotionAxis, ch3_pcb_drill_axes, ch4_cnc_table_axes, ch6_five_axis_axes
from .base import PLANT_KINDS, Plant, PlantSpec, build_plant, resolve_plant
from .disturbances import (
    DISTURBANCE_FIELDS,
    DISTURBANCE_NAMES,
    ActuatorFault,
    EffortPulse,
    ForcePulse,
    build_disturbances,
    resolve_disturbances,
)
from .integrators import INTEGRATORS, TANGENTS
from .mobile import MOBILE_PRESETS, DiffDriveRobot, MobileRobot, PointMassRobot, point_mass_config
from .plant_set import PlantSet, SimSpec
from .sensors import SENSOR_FIELDS, Encoder, EncoderSpec, resolve_encoder

__all__ = [
    "AXIS_PRESETS",
    "ActuatorFault",
    "AxisParameters",
    "DISTURBANCE_FIELDS",
    "DISTURBANCE_NAMES",
    "DiffDriveRobot",
    "EffortPulse",
    "Encoder",
    "EncoderSpec",
    "ForcePulse",
    "INTEGRATORS",
    "MOBILE_PRESETS",
    "Manipulator",
    "MobileRobot",
    "MotionAxis",
    "PLANT_KINDS",
    "Payload",
    "Plant",
    "PlantSet",
    "PlantSpec",
    "PointMassRobot",
    "SENSOR_FIELDS",
    "SimSpec",
    "TANGENTS",
    "build_disturbances",
    "build_plant",
    "ch3_pcb_drill_axes",
    "ch4_cnc_table_axes",
    "ch6_five_axis_axes",
    "planar_arm_urdf",
    "point_mass_config",
    "read_urdf",
    "resolve_disturbances",
    "resolve_encoder",
    "resolve_plant",
]
