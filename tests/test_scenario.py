import dataclasses
from pathlib import Path

import pytest

from hrsf_drake.config_loading import ConfigError
from hrsf_drake.scenario import Scenario, load_scenario

SCENARIO_FILE = Path(__file__).resolve().parents[1] / "sims" / "scenarios.yaml"


def test_every_named_scenario_loads():
    import yaml
    names = list(yaml.safe_load(SCENARIO_FILE.read_text()))
    assert "default" in names
    for name in names:
        assert isinstance(load_scenario(filename=SCENARIO_FILE, scenario_name=name), Scenario)


def test_layers_file_then_name_then_text():
    scenario = load_scenario(filename=SCENARIO_FILE, scenario_name="quick",
                             scenario_text="{path: {dwell: 1.25}, robot: {kp: 300}}")
    assert scenario.path.screws == ["screw_2"]  # from the named scenario
    assert scenario.path.dwell == 1.25  # the text wins
    assert scenario.robot.kp == 300
    assert scenario.robot.kd == Scenario().robot.kd  # untouched defaults stay
    assert load_scenario() == Scenario()


@pytest.mark.parametrize("text, field", [
    ("{robot: {kpp: 3}}", "robot.kpp"),
    ("{robot: {model: ur10}}", "robot.model"),
    ("{pathh: {}}", "pathh"),
    ("{path: {dwell: fast}}", "path.dwell"),
    ("{path: {home: [0, 0, a, 0, 0, 0, 0]}}", r"path.home\[2\]"),
    ("{path: {dwell: -1}}", "path.dwell"),
    ("{path: {home: [0, 0, 0]}}", "path.home"),
    ("{robot: {time_step: 0.5}}", "robot.time_step"),
    ("{robot: {joint_speed_fraction: 1.5}}", "robot.joint_speed_fraction"),
    ("{simulation: {settle_time: .nan}}", "simulation.settle_time"),
    ("{judge: {period: 0.01}}", "judge.period"),
    ("{judge: {gate: 0}}", "judge.gate"),
    ("{perception: {stall: [2, 1]}}", "perception.stall"),
    ("{perception: {stall: [1]}}", "perception.stall"),
])
def test_bad_keys_and_values_name_the_field(text, field):
    with pytest.raises(ConfigError, match=field):
        load_scenario(scenario_text=text)


def test_file_errors_name_the_file_and_scenario(tmp_path):
    with pytest.raises(ConfigError, match="no scenario named 'nope'"):
        load_scenario(filename=SCENARIO_FILE, scenario_name="nope")
    with pytest.raises(ConfigError, match="cannot read the scenario file"):
        load_scenario(filename=tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("default: {path: {screws: screw_1}}\n")
    with pytest.raises(ConfigError, match=r"bad.yaml \[default\]: path.screws: expected a list"):
        load_scenario(filename=bad, scenario_name="default")
    with pytest.raises(ConfigError, match="needs a scenario file"):
        load_scenario(scenario_name="default")


def test_loading_does_not_mutate_the_defaults():
    before = dataclasses.asdict(Scenario())
    load_scenario(scenario_text="{path: {home: [1, 1, 1, 1, 1, 1, 1]}}")
    assert dataclasses.asdict(Scenario()) == before


def test_every_named_scenario_simulates():
    """Each scenario of the file builds its study and runs a second of the loop."""
    import yaml
    from hrsf_drake.diagrams.hrsf_screwing import prepare_study
    from hrsf_drake.diagrams.screwing_runs import simulate_screwing
    from hrsf_drake.diagrams.approaches import parse_method
    for name in yaml.safe_load(SCENARIO_FILE.read_text()):
        scenario = load_scenario(filename=SCENARIO_FILE, scenario_name=name,
                                 scenario_text="{simulation: {max_time: 1.0}}")
        run = simulate_screwing(prepare_study(scenario),
                                parse_method("oracle_body_part_segmentation"), seed=0)
        assert run.simulated_time == pytest.approx(1.0), name
        assert not run.finished
