"""The human-absent reference: `human.enabled: false` parks the Diagram's worker out of the cell, and
the `human_absent` approach runs the robot at full speed with nobody there (the physical limit)."""

import numpy as np
import pytest

from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.approaches import approach_of, parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.human_motion import ABSENT_SPOT, make_human_script
from hrsf_drake.scenario import load_scenario
from conftest import ROOT

SCENARIOS = ROOT / "sims" / "scenarios.yaml"


def test_an_absent_worker_stands_still_at_the_absent_spot_for_the_whole_run():
    human = load_scenario(scenario_text="{human: {enabled: false}}").human
    script = make_human_script(human, seed=3, duration=20.0)
    present = make_human_script(load_scenario().human, seed=3, duration=20.0)
    assert script.times[-1] == pytest.approx(20.0) and len(script.times) == len(present.times)
    assert np.all(script.positions == script.positions[0])  # not one joint moves
    assert script.positions[0, :2] == pytest.approx(ABSENT_SPOT)  # the floor joints x, y
    assert not np.allclose(present.positions[0, :2], ABSENT_SPOT)


def test_only_human_absent_runs_take_the_worker_out():
    scenario = load_scenario()
    absent = approach_of(parse_method("human_absent"))
    assert absent.run_human(scenario.human).enabled is False
    assert scenario.human.enabled  # the scenario itself is unchanged
    for name in ("oracle_body_part_segmentation", "laser_scanner", "no_safety"):
        assert approach_of(parse_method(name)).run_human(scenario.human) is scenario.human


def test_no_worker_cannot_be_an_adversary_and_human_absent_refuses_one():
    with pytest.raises(ConfigError, match="human.enabled"):
        load_scenario(scenario_text="{human: {enabled: false, adversary: {kind: approach}}}")
    scenario = load_scenario(filename=SCENARIOS, scenario_name="quick",
                             scenario_text="{human: {adversary: {kind: approach}}}")
    with pytest.raises(ValueError, match="human_absent runs without a worker"):
        build_hrsf_screwing_diagram(prepare_study(scenario), parse_method("human_absent"))
