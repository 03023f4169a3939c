"""The plans, by kind (`PLANS`): each module registers the plan it defines.

A new plan is a new module here whose class is decorated with `register_plan`, plus its import
below. Formation shapes have their own registry (`shapes.SHAPES`).
"""

from . import contour, formation, harmonic, line, platform, waypoints  # noqa: F401  (registration)
from .base import LIMIT, PLAN_FIELDS, PLANS, build_plan, plan_fields, register_plan
from .repeat import BackAndForth, repeat_plan

__all__ = ["LIMIT", "PLANS", "PLAN_FIELDS", "BackAndForth", "build_plan", "plan_fields", "register_plan", "repeat_plan"]
