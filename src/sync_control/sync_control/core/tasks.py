"""Task-space maps of a manipulator agent: joint space (identity) or Cartesian (a frame's position).

A law sees its own state in joint space (q, q') and its desired motion in task space (x^d, ...).
A task map evaluates, at (q, q'), a `TaskPoint`: x(q), x' = J q', and what turns the task-space
reference velocity and acceleration into joint ones (book Sec 5.5, the 4-arm simulation):

    q'_r = J^-1 x'_r,   q''_r = J^-1 (x''_r - J' q'_r) = d/dt (J^-1 x'_r)

and a task-space force f into joint torques J^T f. The Jacobian is square: the task has as many
components as the arm has joints, as the book's J^-1 assumes.

`TASKS` maps a scenario's `law.model.task` to its map. Each map builds itself from the model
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
    """A task map evaluated at one (q, q'): x, x' and J, J', J^-1, all None in joint space (J = I)."""

    x: np.ndarray
    x_dot: np.ndarray
    jacobian: np.ndarray | None = None
    jacobian_dot: np.ndarray | None = None
    inverse: np.ndarray | None = None

    def joint_reference(self, x_r_dot: np.ndarray, x_r_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint reference velocity and acceleration: q'_r = J^-1 x'_r, q''_r = J^-1 (x''_r - J' q'_r).

        Parameters
        ----------
        x_r_dot, x_r_ddot : numpy.ndarray
            The task-space reference velocity and acceleration.

        Returns
        -------
        tuple of numpy.ndarray
            q'_r, q''_r; the arguments themselves in joint space.
        """
        if self.inverse is None:
            return x_r_dot, x_r_ddot
        q_r_dot = self.inverse @ x_r_dot
        return q_r_dot, self.inverse @ (x_r_ddot - self.jacobian_dot @ q_r_dot)

    def to_joint(self, f: np.ndarray) -> np.ndarray:
        """A task-space force as joint torques, J^T f.

        Parameters
        ----------
        f : numpy.ndarray
            The force, in task space.

        Returns
        -------
        numpy.ndarray
            J^T f; f itself in joint space.
        """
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
        """The joint-space map of an agent.

        Parameters
        ----------
        config : mapping
            The scenario's law.model; joint space reads none of it.
        robot : pinocchio.Model or None
            The robot's model; not used.
        n_dof : int
            The number of joints.

        Returns
        -------
        JointSpace
            The map.
        """
        return cls(n_dof)

    def update(self, q: np.ndarray, v: np.ndarray) -> TaskPoint:
        """The map at (q, q').

        Parameters
        ----------
        q, v : numpy.ndarray
            The joint positions and velocities.

        Returns
        -------
        TaskPoint
            x = q, x' = q'.
        """
        return TaskPoint(q, v)

    def nominal(self, x: np.ndarray, x_dot: np.ndarray, q_guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint state at a task-space point: (q, q') with x(q) = x and x' = x_dot.

        Parameters
        ----------
        x, x_dot : numpy.ndarray
            The task-space position and velocity.
        q_guess : numpy.ndarray
            Not used in joint space.

        Returns
        -------
        tuple of numpy.ndarray
            Copies of x and x_dot as float arrays.
        """
        return np.array(x, dtype=float), np.array(x_dot, dtype=float)


@register_task
class CartesianSpace:
    """x = (base + p_frame(q))[axes], the world position of `frame` with the robot's base at `base`.

    `axes` picks world components, 0, 1, 2 = x, y, z, as many as the model has joints: (0, 1)
    for a planar arm moving in the horizontal plane. J and J' are the linear rows of Pinocchio's
    LOCAL_WORLD_ALIGNED frame Jacobian and its time variation, so J' q' is the frame origin's
    classical acceleration at q'' = 0. `update` raises SingularConfiguration when
    |det J| / prod |J columns| is below `singular_tolerance`; the measure is scale-free, 1 for
    orthogonal columns and 0 at a singularity.

    Parameters
    ----------
    model : pinocchio.Model
        The arm's model.
    frame : str
        The URDF frame whose position is the task.
    axes : sequence of int
        The world components of the task, distinct, one per joint.
    base : sequence of float
        [x, y, z] of the robot's base in the world (m).
    singular_tolerance : float
        In [0, 1): the smallest |det J| / prod |J columns| accepted.

    Raises
    ------
    ValueError
        Naming the argument by its field (`fields`), if one is not allowed or the frame is not in
        the model.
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
        """Check every argument against its field; axes and base may be lists, tuples or arrays."""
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
        """The Cartesian map of an agent, from the fields of law.model it declares (`fields`).

        Parameters
        ----------
        config : mapping
            The scenario's law.model; its other fields are the law's, not checked here.
        robot : pinocchio.Model or None
            The robot's model, from its URDF.
        n_dof : int
            The number of joints; axes default to 0..n_dof-1.

        Returns
        -------
        CartesianSpace
            The map.

        Raises
        ------
        ValueError
            If there is no robot model, or a field is missing or not allowed.
        """
        if robot is None:
            raise ValueError("robot_description: task cartesian needs the robot's URDF, none was given")
        values = {name: field.read(config, name) for name, field in cls.fields.items()}
        axes = list(range(n_dof)) if values["axes"] is None else values["axes"]
        return cls(robot, values["frame"], axes, values["base"], values["singular_tolerance"])

    def update(self, q: np.ndarray, v: np.ndarray) -> TaskPoint:
        """The map at (q, q'): x, x' = J q', J, J' and J^-1.

        Parameters
        ----------
        q, v : numpy.ndarray
            The joint positions and velocities.

        Returns
        -------
        TaskPoint
            x, the frame's world position (m); x', J, J' and J^-1.

        Raises
        ------
        SingularConfiguration
            If |det J| / prod |J columns| is below `singular_tolerance`.
        """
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
        """The joint state at a task-space point: (q, q') with x(q) = x and J q' = x_dot.

        Inverse kinematics on the branch of q_guess: Newton's method from it, at most 50 steps,
        until a step is below 1e-13; the result is not checked for convergence.

        Parameters
        ----------
        x, x_dot : numpy.ndarray
            The task-space position (m) and velocity (m/s).
        q_guess : numpy.ndarray
            The joint positions to start from.

        Returns
        -------
        tuple of numpy.ndarray
            q, q'.

        Raises
        ------
        SingularConfiguration
            If Newton's method meets a singular configuration.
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
