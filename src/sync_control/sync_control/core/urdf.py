"""URDF models, parsed once per process.

Several consumers read the same robot description (the law's task map and regressor, the
scenario's checks, the sim's plant); `robot_model` parses each distinct URDF once and hands out
the same `pinocchio.Model`. Consumers must not change it: one that needs its own (the plant sets
gravity and adds a payload) copies it with `pinocchio.Model(model)`.
"""

from __future__ import annotations

from functools import cache

import pinocchio as pin


@cache
def robot_model(urdf_xml: str) -> pin.Model:
    """The model of a URDF XML string; ValueError if it is not a valid URDF."""
    try:
        return pin.buildModelFromXML(urdf_xml)
    except (ValueError, RuntimeError, TypeError):
        raise ValueError("not a valid URDF model (the parser's message is above)") from None


def joint_names(urdf_xml: str) -> tuple[str, ...]:
    """The URDF's joint names in Pinocchio's order (the order of q)."""
    return tuple(robot_model(urdf_xml).names[1:])
