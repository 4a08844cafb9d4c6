"""The default study's cycle times did not move with the loop's speed-ups: two of its runs, again,
within 1 % of the recorded ones (sims/results/default_cycle_times.json: each run of the default
study on the commit before them, with the command that produced it)."""

import json

import pytest

from conftest import ROOT
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.hrsf_screwing import prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.scenario import load_scenario

REFERENCE = ROOT / "sims" / "results" / "default_cycle_times.json"


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=ROOT / "sims" / "scenarios.yaml",
                                       scenario_name="default"))


@pytest.mark.parametrize("method, seed", [("oracle_pose_estimation", 2), ("laser_scanner", 1)])
def test_default_cycle_time_within_one_percent_of_the_reference(setup, method, seed):
    reference = json.loads(REFERENCE.read_text())
    before = reference["cycle_time_s"][method][str(seed)]
    run = simulate_screwing(setup, parse_method(method), seed)
    assert run.cycle is not None and run.cycle.returned_home
    assert run.cycle.duration == pytest.approx(before, rel=0.01), reference["command"]
