"""The ground-truth blocks replayed after the run give what they give in the loop."""

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake.adversary import load_worker, with_worker
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.diagrams.truth_monitors import JUDGE_LOG, TRUTH_ROBOT_STATE
from hrsf_drake.scenario import load_scenario
from hrsf_drake.systems.log_playback import LogPlayback

SCENARIOS = ROOT / "sims" / "scenarios.yaml"


@pytest.mark.parametrize("name, worker, stature", [("oracle_pose_estimation", "quick", 1.55),
                                                  ("laser_scanner", "two_workers_in_line", 1.75)])
def test_replayed_truth_equals_the_truth_in_the_loop(name, worker, stature):
    # The quick scenario's scripted worker (short), and two closed-loop workers (two mannequins).
    text = f"{{simulation: {{max_time: 4.0}}, human: {{stature: {stature}}}}}"
    scenario = load_scenario(filename=SCENARIOS, scenario_name="quick", scenario_text=text)
    if worker != "quick":
        scenario = with_worker(scenario, load_worker(worker))
    setup = prepare_study(scenario)
    method = parse_method(name)
    replayed = simulate_screwing(setup, method, seed=3)
    inside = simulate_screwing(setup, method, seed=3, parts=build_hrsf_screwing_diagram(
        setup, method, 3, truth_in_loop=True))
    assert replayed.replay_wall_time > 0 and inside.replay_wall_time == 0
    assert TRUTH_ROBOT_STATE not in replayed.logs  # the replay's input, not a result
    assert set(replayed.logs) == set(inside.logs)
    for key in (JUDGE_LOG, "true_distance", "robot_speed"):
        np.testing.assert_array_equal(replayed.logs[key][0], inside.logs[key][0])
        np.testing.assert_array_equal(replayed.logs[key][1], inside.logs[key][1])
    assert np.min(replayed.logs["true_distance"][1]) < 3.0  # the worker came near: a real test
    assert replayed.monitor.totals() == inside.monitor.totals()
    assert replayed.judge.as_dict() == inside.judge.as_dict()


def test_the_worker_is_posed_in_the_loops_scene_graph_only_where_it_is_looked_at():
    setup = prepare_study(load_scenario(filename=SCENARIOS, scenario_name="quick"))
    counts = {}
    for name, truth_in_loop, posed in (("oracle_pose_estimation", False, False),
                                       ("laser_scanner", False, False),
                                       ("oracle_pose_estimation", True, True),
                                       ("pose_estimation", False, True)):  # a camera renders it
        parts = build_hrsf_screwing_diagram(setup, parse_method(name), 0,
                                            truth_in_loop=truth_in_loop)
        names = {system.get_name() for system in parts.diagram.GetSystems()}
        assert parts.human_plant.geometry_source_is_registered() == posed, name
        assert ("human_geometry_pose" in names) == posed, name
        counts[posed] = parts.robot.scene_graph.model_inspector().num_geometries()
    assert counts[True] > counts[False] + 10  # the mannequin's geometries


def test_log_playback_holds_each_sample_until_the_next():
    playback = LogPlayback(2)
    context = playback.CreateDefaultContext()
    with pytest.raises(ValueError, match="2 x 3 values"):
        playback.set_log(context, [0.0, 0.1, 0.2], np.zeros((2, 2)))
    playback.set_log(context, [0.0, 0.1, 0.2], [[1, 2, 3], [4, 5, 6]])
    port = playback.get_output_port()
    for t, expected in ((0.0, [1, 4]), (0.05, [1, 4]), (0.1, [2, 5]), (0.25, [3, 6])):
        context.SetTime(t)
        np.testing.assert_array_equal(port.Eval(context), expected)
    context.SetTime(-0.01)
    with pytest.raises(ValueError, match="no logged sample"):
        port.Eval(context)
