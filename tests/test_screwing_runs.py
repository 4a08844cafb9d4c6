"""One Diagram serves many runs: a new Context per seed gives the same run as a new Diagram."""

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario


@pytest.mark.parametrize("name", ["oracle_body_recognition", "laser_scanner"])
def test_reused_diagram_repeats_a_fresh_one(name):
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                             scenario_text="{simulation: {max_time: 3.0}}")
    setup = prepare_study(scenario)
    method = parse_method(name)
    fresh = simulate_screwing(setup, method, seed=4)
    parts = build_hrsf_screwing_diagram(setup, method, seed=0)
    simulate_screwing(setup, method, seed=1, parts=parts)  # another run first
    reused = simulate_screwing(setup, method, seed=4, parts=parts)
    for key in ("iiwa_state", "speed_cap", "true_distance", "judge_sample"):
        np.testing.assert_array_equal(fresh.logs[key][1], reused.logs[key][1])
    other = simulate_screwing(setup, method, seed=5, parts=parts)
    assert not np.array_equal(other.logs["true_distance"][1], reused.logs["true_distance"][1])
    with pytest.raises(ValueError, match="not no_safety"):
        simulate_screwing(setup, parse_method("no_safety"), seed=0, parts=parts)
