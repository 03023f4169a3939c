"""Contour errors of a recorded Ch.6 run (`core.contour`): the exact one and the book's estimate.

For a run whose plan is a `ContourPlan`, the tool point is the three axes' true positions
x = x^d - e, the plants' true state with sensors too (`runs.score_true_state`), and

- `exact`: delta = c - x with c the nearest point of the machine path (`ContourPlan.contour_error`);
- `estimate`: the book's delta = T e (6.4)-(6.6) at the desired point;
- `state_dependence`: how far the book's e_t-dependent c_i (6.6), (6.12) would move from the plan's.

All are (steps, 3) arrays in the state unit (m), x, y, z per column.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sync_control.core.contour import estimated_contour_error, state_dependence
from sync_control.core.plans.contour import ContourPlan


@dataclass(frozen=True)
class ContourErrors:
    exact: np.ndarray
    estimate: np.ndarray
    state_dependence: np.ndarray


def contour_errors(plan, run) -> ContourErrors | None:
    """The contour errors of `run`, a `runs.Run`, under `plan`; None if the plan is not a contour.

    A recorded run's are `BagRun.contour_errors`, computed once.
    """
    if not isinstance(plan, ContourPlan):
        return None
    e = run.e_true
    x = run.x_d - e
    sigma = np.array([plan.sigma(float(t))[0] for t in run.t])
    point = plan.contour.at(sigma)
    return ContourErrors(
        exact=plan.contour_error(x, sigma),
        estimate=estimated_contour_error(point, e),
        state_dependence=state_dependence(point, e),
    )
