"""The registry of safety approaches (diagrams/approaches.py): names, order, and what it refuses."""

import pytest

from hrsf_drake.diagrams import approaches
from hrsf_drake.diagrams.approach_base import Approach
from hrsf_drake.perception.methods import PAPER_METHODS, Method
from hrsf_drake.safety_methods import SafetyKind


def test_every_name_is_unique_and_parses_to_its_own_approach():
    names = approaches.all_method_names()
    assert len(names) == len(set(names))
    for name in names:
        method = approaches.parse_method(name)
        assert method.name == name and method.title
        assert approaches.approach_of(method).kind == method.kind


def test_the_default_study_is_the_oracles_then_the_scanner_no_safety_and_the_physical_limit():
    assert approaches.DEFAULT_METHODS == tuple(
        [f"oracle_{m.value}" for m in PAPER_METHODS] + ["laser_scanner", "no_safety", "human_absent"])
    assert approaches.MODEL_METHODS == tuple(m.value for m in Method)
    assert approaches.all_method_names()[-1] == SafetyKind.OFF.value


def test_an_unknown_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown safety method 'oracle_magic'.*laser_scanner"):
        approaches.parse_method("oracle_magic")


def test_a_registered_entry_must_be_an_approach():
    assert isinstance(approaches._load("hrsf_drake.diagrams.approach_scanner:"
                                       "LaserScannerApproach"), Approach)
    with pytest.raises(TypeError, match="not an approach_base.Approach"):
        approaches._load("builtins:object")


def test_only_sensor_approaches_declare_more_than_t_adj():
    from hrsf_drake.scenario import load_scenario

    scenario = load_scenario()
    t_adj = scenario.safety.plc_delay
    sensing = {name: approaches.approach_of(approaches.parse_method(name)).declared_sensing(
        approaches.parse_method(name), scenario) for name in approaches.all_method_names()}
    assert sensing["no_safety"] == sensing["safety_off"] == sensing["human_absent"] == t_adj
    assert sensing["laser_scanner"] == pytest.approx(scenario.scanner.response_time + t_adj)
    assert all(sensing[f"oracle_{m.value}"] > t_adj for m in PAPER_METHODS)
