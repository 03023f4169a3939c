"""Task-space maps of a manipulator agent: joint space (identity) or Cartesian (a frame's position).

A law sees its own state in joint space (q, q') and its desired motion in task space (x^d, ...).
A task map gives x(q), x' = J q', and turns the task-space reference velocity and acceleration
into joint ones (book Sec 5.5, the 4-arm simulation):

    q'_r = J^-1 x'_r,   q''_r = J^-1 (x''_r - J' q'_r)

which is exactly d/dt (J^-1 x'_r) (since d/dt J^-1 = -J^-1 J' J^-1), and a task-space force f
into joint torques J^T f. The Jacobian is square: the task has as many components as the arm
has joints, as the book's J^-1 assumes.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin


class SingularConfiguration(ValueError):
    """The arm is at (or too near) a singular configuration: J^-1 does not exist."""


class JointSpace:
    """x = q: the task is the joint vector (the two-arm CRS A460 experiment, Sec 5.4)."""

    def __init__(self, n_dof: int):
        self.n_dof = n_dof

    def update(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x and x' at (q, q')."""
        return q, v

    def joint_reference(self, x_r_dot: np.ndarray, x_r_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x_r_dot, x_r_ddot

    def to_joint(self, f: np.ndarray) -> np.ndarray:
        return f


class CartesianSpace:
    """x = (base + p_frame(q))[axes], the world position of `frame` with the robot's base at `base`.

    `axes` picks world components (0, 1, 2 = x, y, z), as many as the model has joints, e.g.
    (0, 1) for a planar arm moving in the horizontal plane. J and J' are the linear rows of
    Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian and its time variation, so J' q' is the
    frame origin's classical acceleration at q'' = 0. `update` raises SingularConfiguration when
    |det J| / prod(|J columns|) (1 for orthogonal columns, 0 at a singularity; scale-free) is
    below `singular_tolerance`.
    """

    def __init__(self, model: pin.Model, frame: str, axes, base=(0.0, 0.0, 0.0),
                 singular_tolerance: float = 1e-3):
        if not model.existFrame(frame):
            names = ", ".join(f.name for f in model.frames)
            raise ValueError(f"frame: {frame!r} is not a frame of the model; frames: {names}")
        axes = [int(a) for a in axes]
        if len(axes) != model.nv or len(set(axes)) != len(axes) or not all(0 <= a <= 2 for a in axes):
            raise ValueError(f"axes: need {model.nv} distinct world axes out of 0, 1, 2 (the model has "
                             f"{model.nv} joints), got {axes}")
        base = np.asarray(base, dtype=float)
        if base.shape != (3,) or not np.all(np.isfinite(base)):
            raise ValueError(f"base: need 3 finite numbers (world x, y, z of the robot's base), got {base.tolist()}")
        if not 0.0 <= singular_tolerance < 1.0:
            raise ValueError(f"singular_tolerance: {singular_tolerance} outside [0, 1)")
        self.model, self.data = model, model.createData()
        self.n_dof = model.nv
        self.frame_id = model.getFrameId(frame)
        self.frame = frame
        self.axes = np.array(axes)
        self.base = base[self.axes]
        self.singular_tolerance = singular_tolerance
        self.jacobian = np.zeros((self.n_dof, self.n_dof))
        self.jacobian_dot = np.zeros((self.n_dof, self.n_dof))
        self._inverse = np.eye(self.n_dof)

    def update(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x and x' = J q' at (q, q'); keeps J, J' and J^-1 for the calls below."""
        m, d, f = self.model, self.data, self.frame_id
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        pin.updateFramePlacement(m, d, f)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self.jacobian = pin.getFrameJacobian(m, d, f, frame)[self.axes]
        self.jacobian_dot = pin.getFrameJacobianTimeVariation(m, d, f, frame)[self.axes]
        det = np.linalg.det(self.jacobian)
        scale = np.prod(np.linalg.norm(self.jacobian, axis=0))
        if not abs(det) > self.singular_tolerance * scale:
            raise SingularConfiguration(
                f"frame {self.frame!r}: singular configuration at q = {np.round(q, 6).tolist()} "
                f"(|det J| = {abs(det):.3g}, below {self.singular_tolerance} x the column norms' product {scale:.3g})")
        self._inverse = np.linalg.inv(self.jacobian)
        return self.base + d.oMf[f].translation[self.axes], self.jacobian @ v

    def joint_reference(self, x_r_dot: np.ndarray, x_r_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q'_r = J^-1 x'_r, q''_r = J^-1 (x''_r - J' q'_r) at the last `update`."""
        q_r_dot = self._inverse @ x_r_dot
        return q_r_dot, self._inverse @ (x_r_ddot - self.jacobian_dot @ q_r_dot)

    def to_joint(self, f: np.ndarray) -> np.ndarray:
        """J^T f at the last `update`."""
        return self.jacobian.T @ f
