"""The SafetyMonitor counts what the safety logic must prevent, so it can fail."""

import math

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake.diagrams.hrsf_screwing import prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.systems.safety_monitor import DangerModel

SCENARIOS = ROOT / "sims" / "scenarios.yaml"


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=SCENARIOS, scenario_name="quick"))


def test_bypassing_the_limiter_is_counted_as_violations(setup):
    method = parse_method("oracle_body_part_segmentation")
    run = simulate_screwing(setup, method, seed=0, bypass_limiter=True)
    totals = run.monitor.totals()
    assert totals["violations"] > 0
    assert totals["violation_time"] > 0.1
    worst = max(run.monitor.counts.values(), key=lambda c: c.max_speed_ratio_endangered)
    assert worst.max_speed_ratio_endangered > 2.0
    # The same worker with the limiter in the loop: no violation.
    safe = simulate_screwing(setup, method, seed=0)
    assert safe.monitor.totals()["violations"] == 0
    assert safe.cycle.duration > run.cycle.duration


def test_true_distance_and_speed_are_logged(setup):
    run = simulate_screwing(setup, parse_method("no_safety"), seed=1)
    t, distances = run.logs["true_distance"]
    assert distances.shape[0] == 12
    # The worker starts about 3 m away and comes to the engine block.
    assert np.min(distances[:, 0]) > 1.5
    assert np.min(distances) < 0.5
    speeds = run.logs["robot_speed"][1][0]
    # Without a safety system the robot never exceeds the most restrictive speed (+ tolerance).
    assert speeds.max() <= setup.preset.most_restrictive * 1.05
    assert speeds.max() > 0.5 * setup.preset.most_restrictive


def test_danger_distance_uses_the_hand_speed_within_half_a_metre():
    danger = DangerModel(distance_near=0.9, distance_far=0.8, reaction_time=0.5)
    np.testing.assert_allclose(danger.distance(np.array([0.1, 0.49, 0.5, math.inf])),
                               [0.9, 0.9, 0.8, 0.8])


def test_the_monitor_reads_the_same_distances_and_speed_from_the_recorder(setup):
    from pydrake.systems.analysis import Simulator

    from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram

    method = parse_method("no_safety")
    parts = build_hrsf_screwing_diagram(setup, method, 1, truth_in_loop=True)
    simulator = Simulator(parts.diagram, parts.new_context(1, setup.path.home))
    simulator.AdvanceTo(4.0)
    monitor = parts.safety_monitor
    context = monitor.GetMyContextFromRoot(simulator.get_context())
    assert monitor.GetInputPort("judge_sample").HasValue(context)
    # Its own search of the same scene (what it does where no recorder is connected).
    own = monitor._search.search(monitor.GetInputPort("query_object").Eval(context)).distances
    np.testing.assert_array_equal(monitor.true_distances(context), own)
    assert np.min(own) < 3.0
    own_speed = monitor._kinematics.max_point_speed(monitor._robot_context.Eval(context).context)
    assert monitor.robot_speed(context) == own_speed > 0.0
