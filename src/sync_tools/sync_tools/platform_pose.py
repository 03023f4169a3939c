"""The platform pose of a recorded Ch.7 run (`core.plans.platform`) and its error.

For a run whose plan is a `PlatformPlan`, the sliders' true positions q = q^d - e give the platform
pose by forward kinematics: Newton from the desired pose, in the plan's assembly mode. With sensors,
q is the true state (`runs.score_true_state`).

- `desired`: the plan's pose X_p^d(t), x and y in m, phi in rad;
- `pose`: the pose of the true slider positions;
- `error`: X_p^d - X_p, as Table 7.2's platform rows;
- `singularity`: the serial and the parallel singularity distance along the run's path.

All are (steps, 3) arrays, `singularity` (steps, 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sync_control.core.plans.platform import PlatformPlan


@dataclass(frozen=True)
class PlatformErrors:
    desired: np.ndarray
    pose: np.ndarray
    error: np.ndarray
    singularity: np.ndarray


def platform_errors(plan, run) -> PlatformErrors | None:
    """The platform pose and error of `run`, a `runs.Run`, under `plan`; None for another plan.

    A recorded run's are `BagRun.platform_errors`, computed once.
    """
    if not isinstance(plan, PlatformPlan):
        return None
    q = (run.x_d - run.e_true).reshape(run.t.size, 3)
    desired = np.array([plan.pose(float(t))[0] for t in run.t])
    geometry = plan.geometry
    pose = np.array([geometry.forward(rho, guess) for rho, guess in zip(q, desired)])
    singularity = np.array([geometry.singularity_distance(p, rho) for p, rho in zip(pose, q)])
    return PlatformErrors(desired=desired, pose=pose, error=desired - pose, singularity=singularity)
