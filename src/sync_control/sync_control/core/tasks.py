"""Task-space maps of a manipulator agent: joint space (identity) or Cartesian (a frame's position).

A law sees its own state in joint space (q, q') and its desired motion in task space (x^d, ...).
A task map evaluates, at (q, q'), a `TaskPoint`: x(q), x' = J q', and what it takes to turn the
task-space reference velocity and acceleration into joint ones (book Sec 5.5, the 4-arm
simulation):

    q'_r = J^-1 x'_r,   q''_r = J^-1 (x''_r - J' q'_r)

which is exactly d/dt (J^-1 x'_r) (since d/dt J^-1 = -J^-1 J' J^-1), and a task-space force f
into joint torques J^T f. The Jacobian is square: the task has as many components as the arm
has joints, as the book's J^-1 assumes.

`TASKS` maps a scenario's `law.model.task` to its map; each map builds itself from the model
config (`from_config`) and declares the fields it adds to `law.model` (`fields`) and the unit of x.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .fields import REQUIRED, Field, Fields
from .registry import registrar


class SingularConfiguration(ValueError):
    """The arm is at (or too near) a singular configuration: J^-1 does not exist."""


@dataclass(frozen=True, slots=True)
class TaskPoint:
    """A task map evaluated at one (q, q'): x, x' and J, J', J^-1 (None in joint space: J = I)."""

    x: np.ndarray
    x_dot: np.ndarray
    jacobian: np.ndarray | None = None
    jacobian_dot: np.ndarray | None = None
    inverse: np.ndarray | None = None

    def joint_reference(self, x_r_dot: np.ndarray, x_r_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q'_r = J^-1 x'_r, q''_r = J^-1 (x''_r - J' q'_r)."""
        if self.inverse is None:
            return x_r_dot, x_r_ddot
        q_r_dot = self.inverse @ x_r_dot
        return q_r_dot, self.inverse @ (x_r_ddot - self.jacobian_dot @ q_r_dot)

    def to_joint(self, f: np.ndarray) -> np.ndarray:
        """J^T f."""
        return f if self.jacobian is None else self.jacobian.T @ f


TASKS: dict[str, type] = {}


# Class decorator: make a task map buildable by its `name` (scenario `law.model.task`).
register_task = registrar(TASKS)


@register_task
class JointSpace:
    """x = q: the task is the joint vector (the two-arm CRS A460 experiment, Sec 5.4)."""

    name: ClassVar[str] = "joint"
    fields: ClassVar[Fields] = {}
    unit: ClassVar[str | None] = None  # the plant's own state unit

    def __init__(self, n_dof: int):
        self.n_dof = n_dof

    @classmethod
    def from_config(cls, config: Mapping, robot: pin.Model | None, n_dof: int) -> JointSpace:
        return cls(n_dof)

    def update(self, q: np.ndarray, v: np.ndarray) -> TaskPoint:
        return TaskPoint(q, v)

    def nominal(self, x: np.ndarray, x_dot: np.ndarray, q_guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, q') with x(q) = x and x' = x_dot."""
        return np.array(x, dtype=float), np.array(x_dot, dtype=float)


@register_task
class CartesianSpace:
    """x = (base + p_frame(q))[axes], the world position of `frame` with the robot's base at `base`.

    `axes` picks world components (0, 1, 2 = x, y, z), as many as the model has joints, e.g.
    (0, 1) for a planar arm moving in the horizontal plane. J and J' are the linear rows of
    Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian and its time variation, so J' q' is the
    frame origin's classical acceleration at q'' = 0. `update` raises SingularConfiguration when
    |det J| / prod(|J columns|) (1 for orthogonal columns, 0 at a singularity; scale-free) is
    below `singular_tolerance`.
    """

    name: ClassVar[str] = "cartesian"
    fields: ClassVar[Fields] = {
        "frame": Field("the URDF frame whose position is the task", "text", default=REQUIRED),
        "axes": Field(
            "which world components are the task, one per joint; 0..n-1 if not given",
            "list",
            entry=Field("a world axis: 0, 1, 2 = x, y, z", "integer", "", 0, 2),
        ),
        "base": Field(
            "[x, y, z] of the robot's base in the world, or auto: the frame starts on the plan",
            "numbers",
            "m",
            size=3,
            default=[0.0, 0.0, 0.0],
        ),
        "singular_tolerance": Field(
            "refuse J with |det J| / prod |columns| below this", "number", "", 0.0, 1.0, open_high=True, default=1e-3
        ),
    }
    unit: ClassVar[str | None] = "m"

    def __init__(self, model: pin.Model, frame: str, axes, base=(0.0, 0.0, 0.0), singular_tolerance: float = 1e-3):
        """Every argument is checked against its field (`fields`), named by it; axes and base may
        be tuples or arrays too.
        """
        fields = self.fields
        frame = fields["frame"].check(frame, "frame")
        if not model.existFrame(frame):
            names = ", ".join(f.name for f in model.frames)
            raise ValueError(f"frame: {frame!r} is not a frame of the model; frames: {names}")
        axes = fields["axes"].check(_as_list(axes), "axes")
        if len(axes) != model.nv or len(set(axes)) != len(axes):
            raise ValueError(
                f"axes: need {model.nv} distinct world axes out of 0, 1, 2 (the model has "
                f"{model.nv} joints), got {axes}"
            )
        base = fields["base"].check(_as_list(base), "base")
        singular_tolerance = fields["singular_tolerance"].check(singular_tolerance, "singular_tolerance")
        self.model, self.data = model, model.createData()
        self.n_dof = model.nv
        self.frame_id = model.getFrameId(frame)
        self.frame = frame
        self.axes = np.array(axes)
        self.base = base[self.axes]
        self.singular_tolerance = singular_tolerance

    @classmethod
    def from_config(cls, config: Mapping, robot: pin.Model | None, n_dof: int) -> CartesianSpace:
        """From law.model (the other fields there are the law's): its fields, read (`fields`)."""
        if robot is None:
            raise ValueError("robot_description: task cartesian needs the robot's URDF, none was given")
        values = {name: field.read(config, name) for name, field in cls.fields.items()}
        axes = list(range(n_dof)) if values["axes"] is None else values["axes"]
        return cls(robot, values["frame"], axes, values["base"], values["singular_tolerance"])

    def update(self, q: np.ndarray, v: np.ndarray) -> TaskPoint:
        """x, x' = J q', J, J' and J^-1 at (q, q')."""
        m, d, f = self.model, self.data, self.frame_id
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        pin.updateFramePlacement(m, d, f)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jacobian = pin.getFrameJacobian(m, d, f, frame)[self.axes]
        jacobian_dot = pin.getFrameJacobianTimeVariation(m, d, f, frame)[self.axes]
        det = np.linalg.det(jacobian)
        scale = np.prod(np.linalg.norm(jacobian, axis=0))
        if not abs(det) > self.singular_tolerance * scale:
            raise SingularConfiguration(
                f"frame {self.frame!r}: singular configuration at q = {np.round(q, 6).tolist()} "
                f"(|det J| = {abs(det):.3g}, below {self.singular_tolerance} x the column norms' product {scale:.3g})"
            )
        return TaskPoint(
            self.base + d.oMf[f].translation[self.axes], jacobian @ v, jacobian, jacobian_dot, np.linalg.inv(jacobian)
        )

    def nominal(self, x: np.ndarray, x_dot: np.ndarray, q_guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, q') with x(q) = x and J q' = x_dot: Newton's method from q_guess (inverse kinematics
        on the branch of q_guess; SingularConfiguration if it meets a singularity).
        """
        q = np.array(q_guess, dtype=float)
        zero = np.zeros(self.n_dof)
        for _ in range(50):
            point = self.update(q, zero)
            step = point.inverse @ (x - point.x)
            q = q + step
            if np.max(np.abs(step)) < 1e-13:
                break
        return q, self.update(q, zero).inverse @ x_dot


def _as_list(value):
    """A tuple or an array as the list a field takes; anything else as it is (the field refuses it)."""
    return list(value) if isinstance(value, (tuple, np.ndarray)) else value
