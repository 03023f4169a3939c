"""URDF models, parsed once per process.

Several consumers read the same robot description: the law's task map and regressor, the
scenario's checks, the sim's plant. `robot_model` parses each distinct URDF once and hands out
the same `pinocchio.Model`, which consumers must not change. One that needs its own, like the
plant that sets gravity and adds a payload, copies it with `pinocchio.Model(model)`.
"""

from __future__ import annotations

from functools import cache

import pinocchio as pin


@cache
def robot_model(urdf_xml: str) -> pin.Model:
    """The shared model of a URDF, parsed once per distinct string.

    Parameters
    ----------
    urdf_xml : str
        The URDF's XML.

    Returns
    -------
    pinocchio.Model
        The model; shared, not to be changed.

    Raises
    ------
    ValueError
        If it is not a valid URDF; the parser's own message is printed before.
    """
    try:
        return pin.buildModelFromXML(urdf_xml)
    except (ValueError, RuntimeError, TypeError):
        raise ValueError("not a valid URDF model (the parser's message is above)") from None


def joint_names(urdf_xml: str) -> tuple[str, ...]:
    """The URDF's joint names in Pinocchio's order, the order of q.

    Parameters
    ----------
    urdf_xml : str
        The URDF's XML.

    Returns
    -------
    tuple of str
        The joint names, without Pinocchio's universe joint.

    Raises
    ------
    ValueError
        If it is not a valid URDF.
    """
    return tuple(robot_model(urdf_xml).names[1:])
