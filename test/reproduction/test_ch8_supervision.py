"""The error rule finds the failing robot (book Ch.8, Remark 8.3), wherever it is on the ring.

`ch8_failure` with its drive failure (efficiency 0) moved to each of the 20 robots, at 0.1 s and at
1.0 s, with pairs failing together, and with partial failures: the planner abandons the failing
robots and no healthy one. Judged on |e| alone, a neighbour that the coupling drags after the
failing robot (the one with the smaller c carries the larger e) was abandoned first in 8 of 20
positions at 0.1 s and 3 of 20 at 1.0 s; judged on c^-1 E (8.8), none. All 190 pairs were swept
once (README, "Faults and limits"); here half the pairs of neighbours, and two more.
In process: the graph equals the reference (test_formation_failure.py runs positions on the graph).
"""

import numpy as np
import pytest

from support import SCENARIOS
from sync_tools.reference import run_reference
from sync_tools.scenario import load

pytestmark = pytest.mark.inprocess  # no ROS graph (conftest)
N = 20


def abandoned_when(failing, start=0.1, efficiency=0.0, duration=3.0):
    drives = ", ".join(f"{{agent: {i}, start: {start}, efficiency: {efficiency}}}" for i in failing)
    run = run_reference(load(SCENARIOS / "ch8_failure.yaml", [f"disturbances=[{drives}]", f"duration={duration}"]))
    return run, dict(run.abandoned)


# Long enough for every abandonment of the sweep (the last at 1.385 s; judged on |e|, the last
# healthy robot went at 1.48 s), not the 3 s of the scenario.
SWEPT_S = 1.6


@pytest.mark.parametrize("start", [0.1, 1.0])
def test_a_total_failure_of_any_one_robot_abandons_that_robot_only(start):
    wrong = {}
    for failing in range(1, N + 1):
        _, abandoned = abandoned_when([failing], start, duration=SWEPT_S)
        if set(abandoned) != {failing}:
            wrong[failing] = abandoned
    assert wrong == {}, wrong


@pytest.mark.parametrize("pair", [(i, i + 1) for i in range(1, N, 2)] + [(20, 1), (7, 15), (1, 11)])
def test_two_robots_failing_together_are_the_two_abandoned(pair):
    _, abandoned = abandoned_when(pair, duration=SWEPT_S)
    assert set(abandoned) == set(pair), abandoned


@pytest.mark.parametrize("efficiency", [0.3, 0.6])
@pytest.mark.parametrize("failing", [1, 5, 10, 18])
def test_a_partial_failure_is_not_abandoned_while_the_formation_holds(failing, efficiency):
    run, abandoned = abandoned_when([failing], efficiency=efficiency)
    assert abandoned == {}
    healthy = np.delete(np.linalg.norm(run.e[:, :, :2], axis=2), failing - 1, axis=1)
    assert np.abs(healthy[-200:]).max() < 0.1  # the shape holds: every other robot within 0.1 m at the end
