"""Book Ch.3 Exp.1 (Figs 3.3-3.5), the 6.28 rad setpoint step: the synchronous run through the graph
in lockstep, the PD run in process (the graph equals the reference bit for bit, test_graph.py).

A 6.28 rad step times K_P = 2069 A/rad asks for 13 kA: every axis sits at its drive's 15 A limit
for most of the move, and while all are saturated the coupling has no authority. So the graph
runs show only a small peak-eps gain; the in-process ablation with an unlimited drive shows the
gain the law gives where it is linear (README).
"""

import dataclasses

import pytest

from support import SCENARIOS, record_runs
from sync_control.core.specs import thaw
from sync_sim.plants import AXIS_PRESETS
from sync_tools.reference import run_reference
from sync_tools.report import metrics
from sync_tools.runs import run_from_bag
from sync_tools.scenario import load, validate


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    bags = record_runs(
        tmp_path_factory.mktemp("ch3_setpoint"), {"sync": (SCENARIOS / "ch3_setpoint_sync.yaml", [], 210)}
    )
    return {"sync": run_from_bag(bags["sync"]), "pd": run_reference(load(SCENARIOS / "ch3_setpoint_pd.yaml"))}


def test_setpoint_errors_vanish(runs):
    for name, run in runs.items():
        m = metrics(run)
        assert m.final_e.max() < 1e-3 and m.final_eps.max() < 1e-3, (name, m.final_e, m.final_eps)


def test_saturated_setpoint_sync_still_not_worse(runs):
    sync, pd = metrics(runs["sync"]), metrics(runs["pd"])
    assert sync.peak_eps.max() < pd.peak_eps.max()
    assert sync.rms_eps.mean() < pd.rms_eps.mean() / 1.1


def test_unsaturated_setpoint_ablation_shows_the_coupling_gain():
    """Same scenarios with an ideal (unlimited) drive, in-process: peak eps at least 1.5x smaller."""

    def run(name):
        raw = thaw(load(SCENARIOS / f"ch3_setpoint_{name}.yaml").scenario)
        for agent in raw["agents"]:
            agent["plant"] = dataclasses.asdict(AXIS_PRESETS[agent["plant"]]) | {"current_limit_A": float("inf")}
        return metrics(run_reference(validate(raw)))

    sync, pd = run("sync"), run("pd")
    assert pd.peak_eps.max() / sync.peak_eps.max() > 1.5
