"""The adversarial workers (sims/workers.yaml): every member loads, scripts and runs a short oracle
episode; the walker and the thrust reach the speeds of ISO 13855; the stand-outside worker stands
at S_p + margin before it steps in; two workers are both seen by the oracle, the scanner and the
ground-truth monitor."""

import dataclasses
import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from hrsf_drake import hull as hull_math
from hrsf_drake.adversary import (
    AdversaryConfig, DEFAULT_WORKERS_FILE, load_worker, with_worker, worker_names)
from hrsf_drake.adversary_scripts import adversary_script, thrust_time
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.cell_model import TCP_FRAME
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.human_motion import JOINTS
from hrsf_drake.mannequin import body_surface_points, make_mannequin_model, pose_vector
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.systems.closed_loop_worker import ClosedLoopWorker
from hrsf_drake.systems.human_motion import mannequin_position_order
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing

from conftest import SIMS, load_sim

NAMES = worker_names()
ORACLE = parse_method("oracle_body_part_segmentation")


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=SIMS / "scenarios.yaml",
                                       scenario_name="quick"))


def worker_setup(setup, name: str, max_time: float | None = None):
    """The quick study's setup with the named worker (its episode capped at `max_time`)."""
    scenario = with_worker(setup.scenario, load_worker(name))
    if max_time is not None:
        scenario = dataclasses.replace(scenario, simulation=dataclasses.replace(
            scenario.simulation, max_time=max_time))
    count = scenario.human.adversary.worker_count
    mannequin = setup.mannequin if count == 1 else make_mannequin_model(count)
    return dataclasses.replace(setup, scenario=scenario, mannequin=mannequin)


def test_the_library_has_the_issues_members():
    kinds = {name: load_worker(name).kind for name in NAMES}
    assert kinds["walk_at_tool"] == "follow_tool"
    assert kinds["stand_outside_step_in"] == "stand_outside"
    assert kinds["lunge_from_outside"] == kinds["lunge_hand_first"] == "lunge"
    assert kinds["leave_and_return"] == "leave_return"
    assert load_worker("two_workers_in_line").worker_count == 2
    assert load_worker("hand_thrust").action == "thrust"
    assert {"entry_front", "entry_left", "entry_right", "occluded_by_robot",
            "occluded_by_clutter", "sitting_at_block", "crouching_at_block",
            "bending_over_block"} <= set(NAMES)
    assert all(load_worker(name).duration <= 15.0 for name in NAMES)


def test_a_bad_worker_names_the_field(tmp_path):
    bad = tmp_path / "workers.yaml"
    bad.write_text("fast: {kind: follow_tool, speed: 2.5}\nodd: {kind: approach, actoin: sit}\n")
    with pytest.raises(ConfigError, match="speed"):
        load_worker("fast", bad)
    with pytest.raises(ConfigError, match="actoin"):
        load_worker("odd", bad)
    with pytest.raises(ConfigError, match="no worker named 'nobody'"):
        load_worker("nobody", DEFAULT_WORKERS_FILE)
    with pytest.raises(ConfigError, match="companion_gap"):
        AdversaryConfig(kind="follow_tool", companion_gap=1.0).validate()


@pytest.mark.parametrize("name", [n for n in NAMES if not load_worker(n).closed_loop])
def test_every_open_loop_script_is_seeded_within_limits_and_speeds(name):
    config = load_worker(name)
    model = make_mannequin_model()
    plant = model.plant
    for worker in range(config.worker_count):
        a = adversary_script(config, 3, duration=config.duration, worker=worker)
        b = adversary_script(config, 3, duration=config.duration, worker=worker)
        np.testing.assert_array_equal(a.positions, b.positions)
        assert a.end_time >= config.duration - 1e-9
        for q in a.positions[::10]:
            pose_vector(plant, model.instance, **dict(zip(JOINTS, q)))  # raises outside limits
        speed = np.hypot(np.diff(a.joint("base_x")), np.diff(a.joint("base_y"))) / np.diff(a.times)
        assert speed.max() <= 1.6 + 1e-6
        assert speed.max() >= config.speed - 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_every_member_runs_a_short_oracle_episode(setup, name):
    """Two simulated seconds each (the member's worker, the oracle, the monitors): it builds, runs,
    and the worker moves."""
    study = worker_setup(setup, name, max_time=2.0)
    run = simulate_screwing(study, ORACLE, seed=1)
    assert run.simulated_time == pytest.approx(2.0)
    assert run.monitor.samples > 50
    distances = run.logs["true_distance"][1][:, 1:]  # (the first sample precedes the monitor's)
    assert np.all(np.isfinite(distances))
    assert distances[:, -1].min() < distances[:, 0].min() - 0.3  # the worker comes closer


def _fingertip_speeds(times, positions, model, side="right"):
    """The fingertip's positions (T x 3) and speeds (T - 1) for joint positions (T x n, JOINTS)."""
    plant, instance = model.plant, model.instance
    order = mannequin_position_order(plant, instance)
    context = plant.CreateDefaultContext()
    hand = plant.GetBodyByName(f"hand_{side}", instance)
    tips = []
    for q in positions:
        plant.SetPositions(context, instance, q[order])
        # The fingertip: 0.19 m below the wrist along the hand (make_mannequin.py: Z_FINGERTIP).
        tips.append(hand.EvalPoseInWorld(context).multiply([0.0, 0.0, -0.19]))
    tips = np.array(tips)
    return tips, np.linalg.norm(np.diff(tips, axis=0), axis=1) / np.diff(times)


def test_the_thrust_reaches_2_m_per_s_within_half_a_metre_of_the_robot(setup):
    config = load_worker("hand_thrust")
    script = adversary_script(config, 0, duration=config.duration)
    tips, speed = _fingertip_speeds(script.times, script.positions, setup.mannequin)
    # At the table (walking in, the arm's swing adds to the walking speed far from the robot).
    speed[script.times[1:] <= script.collaboration_start] = 0.0
    assert 1.95 <= speed.max() <= 2.0 + 1e-3
    assert thrust_time(2.0) == pytest.approx(1.5 * 1.3 * 0.75 / 2.0)
    # Where the thrust begins, the hand is within 0.5 m of the robot at home (its true geometry,
    # from the episode's ground-truth monitor) and ends inside the robot's path over the block.
    run = simulate_screwing(worker_setup(setup, "hand_thrust", max_time=3.0), ORACLE, seed=0)
    times, distances = run.logs["true_distance"]
    hands = distances[list(BodyRegion).index(BodyRegion.HANDS)]
    fast = script.times[1:][speed > 1.9]
    first = fast[0]
    assert first < 3.0
    assert np.interp(first, times, hands) < 0.5
    assert hands.min() < 0.1


def _closed_loop(setup, config, *, sp: float, robot_q=None, t_end=6.0, robot_v=None):
    """The closed-loop worker alone, against the robot standing at `robot_q` (home), its state's
    velocities `robot_v` (0; the robot does not move, but a lunge worker sees its tool move)."""
    builder = DiagramBuilder()
    model = setup.mannequin
    order = mannequin_position_order(model.plant, model.instance)
    worker = builder.AddSystem(ClosedLoopWorker(
        config, robot=setup.robot_model, spheres=setup.spheres, mannequin=model,
        position_order=order, period=0.02, seed=2))
    q = setup.path.home if robot_q is None else robot_q
    v = np.zeros(7) if robot_v is None else robot_v
    robot = builder.AddSystem(ConstantVectorSource(np.concatenate([q, v])))
    builder.Connect(robot.get_output_port(), worker.GetInputPort("robot_state"))
    distance = builder.AddSystem(ConstantVectorSource([sp]))
    builder.Connect(distance.get_output_port(), worker.GetInputPort("protective_distance"))
    q_log = LogVectorOutput(worker.GetOutputPort("human_position"), builder, 0.02)
    phase_log = LogVectorOutput(worker.GetOutputPort("phase"), builder, 0.02)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(t_end)
    context = simulator.get_context()
    q_log, phase_log = q_log.FindLog(context), phase_log.FindLog(context)
    # Back to JOINTS order.
    q_joints = np.empty_like(q_log.data())
    q_joints[order] = q_log.data()
    plant = setup.robot_model.plant
    robot_context = plant.CreateDefaultContext()
    plant.SetPositions(robot_context, setup.robot_model.model.robot, q)
    p_WT = plant.GetFrameByName(TCP_FRAME).CalcPoseInWorld(robot_context).translation()
    kinematics = RobotKinematics(plant, setup.spheres)
    hull = hull_math.cuboid_from_spheres(setup.spheres.centers_W(*kinematics.poses(robot_context)),
                                         setup.spheres.radii)
    return q_log.sample_times(), q_joints, phase_log.data()[0], p_WT, hull


def _body_distance(model, q_joints, hull, spacing=0.03):
    plant, instance = model.plant, model.instance
    order = mannequin_position_order(plant, instance)
    parts = body_surface_points(plant, model.scene_graph.model_inspector(), instance, spacing)
    context = plant.CreateDefaultContext()
    result = []
    for q in q_joints.T:
        plant.SetPositions(context, instance, q[order])
        points = np.vstack([plant.get_body(b).EvalPoseInWorld(context).multiply(p.T).T
                            for b, p, _ in _as_indices(parts)])
        result.append(hull_math.distance_to_cuboid(points, hull).min())
    return np.array(result)


def _as_indices(parts):
    from pydrake.multibody.tree import BodyIndex
    return [(BodyIndex(b), p, r) for b, p, r in parts]


def test_the_walker_goes_straight_at_the_tool_at_1_6_m_per_s_and_reaches_for_it(setup):
    times, q, phase, p_WT, hull = _closed_loop(setup, load_worker("walk_at_tool"), sp=1.0)
    base = q[[JOINTS.index("base_x"), JOINTS.index("base_y")]]
    velocity = np.diff(base, axis=1) / np.diff(times)
    speed = np.linalg.norm(velocity, axis=0)
    assert speed.max() <= 1.6 + 1e-6
    assert speed.max() >= 1.6 - 1e-3
    fast = speed > 1.5
    to_tool = p_WT[:2, None] - base[:, :-1]
    cosine = np.sum(velocity * to_tool, axis=0) / (speed * np.linalg.norm(to_tool, axis=0) + 1e-12)
    assert np.all(cosine[fast] > 0.99)
    assert phase.max() == 1.0
    # It ends at the table's edge with both arms raised towards the tool (fingertips <= 2 m/s).
    assert q[JOINTS.index("shoulder_right_flexion"), -1] > 1.0
    assert _body_distance(setup.mannequin, q[:, -1:], hull)[0] < 0.3
    # Within 0.5 m of the robot's cuboid the hands are no faster than 2.0 m/s (gait and turns too).
    for side in ("left", "right"):
        tips, speed = _fingertip_speeds(times, q.T, setup.mannequin, side)
        near = hull_math.distance_to_cuboid(tips[1:], hull) < 0.5
        assert near.any()
        assert speed[near].max() <= 2.0 + 0.02


def test_the_stand_outside_worker_stands_at_sp_plus_margin_before_stepping_in(setup):
    config = dataclasses.replace(load_worker("stand_outside_step_in"), hold_time=[2.0, 2.0])
    sp = 1.0
    times, q, phase, _, hull = _closed_loop(setup, config, sp=sp, t_end=9.0)
    d = _body_distance(setup.mannequin, q[:, ::5], hull)
    t, outside = times[::5], phase[::5] == 0
    goal = sp + config.margin
    arrived = t[np.argmax(np.abs(d - goal) < 0.03)]
    waiting = outside & (t >= arrived)
    assert t[waiting].max() - arrived >= 1.5  # it stands there (hold time 2 s from its settling)
    assert np.all(d[waiting] >= goal - 0.03)
    assert np.all(d[waiting] <= goal + 0.05)
    assert np.all(d[outside] >= sp)  # never inside S_p before it steps in
    assert d[-1] < sp - 0.5  # then it steps in


def test_two_workers_are_seen_by_the_oracle_the_scanner_and_the_monitor(setup):
    from hrsf_drake.systems.laser_scanner import LaserScanner
    study = worker_setup(setup, "two_workers_in_line", max_time=1.0)
    parts = build_hrsf_screwing_diagram(study, ORACLE, truth_in_loop=True)
    assert len(parts.workers.systems) == 2
    perception = parts.systems["perception"]
    context = parts.new_context(0, study.path.home)
    perception_context = perception.GetMyContextFromRoot(context)
    model = study.mannequin
    n = model.plant.num_positions(model.instance)
    assert perception.GetInputPort("human_position").size() == 2 * n
    # Worker 1 near the robot, worker 2 far: the closest points are worker 1's, and the other way.
    order = mannequin_position_order(model.plant, model.instance)
    near, far = np.zeros(len(JOINTS)), np.zeros(len(JOINTS))
    near[JOINTS.index("base_x")], near[JOINTS.index("base_yaw")] = 1.3, math.pi
    far[JOINTS.index("base_x")], far[JOINTS.index("base_yaw")] = 3.5, math.pi
    hull = np.array([-0.2, 0.8, -0.3, 0.3, 0.8, 1.6])
    inspector = model.scene_graph.model_inspector()
    one = body_surface_points(model.plant, inspector, model.instance,
                              study.scenario.perception.surface_spacing)
    single = sum(len(p_B) for _, p_B, _ in one)
    for first, second, expected_x in ((near, far, 1.3), (far, near, 1.3)):
        perception.GetInputPort("human_position").FixValue(
            perception_context, np.concatenate([first[order], second[order]]))
        perception.GetInputPort("hull").FixValue(perception_context, hull)
        points, _ = perception.true_points(perception_context)
        assert len(points) == 2 * single  # both workers' surface points are candidates
        result = perception._process(perception_context, 0.0)
        assert result.status is PerceptionStatus.OK
        xs = np.array([p[0] for _, p, _, _ in result.points])
        assert np.all(xs < expected_x + 0.5)  # every region's point is on the near worker
    # The ground-truth monitor (and so the judge, fed the same geometries) sees either worker.
    def standing(x):
        spot = AdversaryConfig(start=[x, 0.0], target=[x, 0.0], start_jitter=0.0,
                               target_jitter=0.0, start_delay=[0.0, 0.0], duration=1.0)
        return adversary_script(spot, 0, duration=1.0)

    nearest = []
    for first, second in ((1.3, 4.0), (4.0, 1.3), (4.0, 4.0)):
        context = parts.new_context(0, study.path.home)
        for system, x in zip(parts.workers.systems, (first, second)):
            system.set_script(system.GetMyMutableContextFromRoot(context), standing(x))
        simulator = Simulator(parts.diagram, context)
        simulator.AdvanceTo(0.1)
        monitor_context = parts.safety_monitor.GetMyContextFromRoot(simulator.get_context())
        nearest.append(parts.safety_monitor.GetOutputPort("true_distance").Eval(
            monitor_context).min())
    assert nearest[0] == pytest.approx(nearest[1], abs=1e-9)
    assert nearest[0] < nearest[2] - 2.0
    # The scanner sees the near worker whichever instance it is.
    scanner_parts = build_hrsf_screwing_diagram(study, parse_method("laser_scanner"))
    scanner = scanner_parts.systems["scanner"]
    assert isinstance(scanner, LaserScanner)
    scanner_context = scanner.CreateDefaultContext()
    in_field = np.zeros(len(JOINTS))
    in_field[JOINTS.index("base_x")], in_field[JOINTS.index("base_yaw")] = 1.1, math.pi
    for q1, q2 in ((in_field, far), (far, in_field)):
        scanner.get_input_port().FixValue(scanner_context, np.concatenate([q1[order], q2[order]]))
        assert scanner.scan(scanner_context).any()
    scanner.get_input_port().FixValue(scanner_context, np.concatenate([far[order], far[order]]))
    assert not scanner.scan(scanner_context).any()


def test_the_study_runs_a_named_worker_and_names_a_missing_one(tmp_path):
    screwing = load_sim("screwing")
    out = tmp_path / "out"
    with redirect_stdout(io.StringIO()) as stdout:
        code = screwing.main(["--scenario_name", "quick", "--worker", "two_workers_in_line",
                              "--methods", "no_safety", "--scenario_text",
                              "{simulation: {max_time: 1.0}}", "--out", str(out),
                              "--no-progress"])
    assert code == 0, stdout.getvalue()
    assert json.loads((out / "summary.json").read_text())["scenario"] == (
        "quick+two_workers_in_line")
    with redirect_stderr(io.StringIO()) as stderr:
        code = screwing.main(["--worker", "nobody", "--out", str(out), "--no_progress"])
    assert code == 2
    assert "no worker named 'nobody'" in stderr.getvalue()


def _base_speed(times, q):
    base = q[[JOINTS.index("base_x"), JOINTS.index("base_y")]]
    return np.linalg.norm(np.diff(base, axis=1), axis=0) / np.diff(times)


def _check_iso_speeds(setup, times, q, hull):
    """The base at most 1.6 m/s, the fingertips at most 2.0 m/s within 0.5 m of the cuboid."""
    assert _base_speed(times, q).max() <= 1.6 + 1e-6
    for side in ("left", "right"):
        tips, speed = _fingertip_speeds(times, q.T, setup.mannequin, side)
        near = hull_math.distance_to_cuboid(tips[1:], hull) < 0.5
        assert speed[near].max() <= 2.0 + 0.02


def test_the_lunge_worker_stands_outside_then_lunges_at_1_6_m_per_s_hand_first(setup):
    """lunge_hand_first: timed to the dwell (the tool stands still from the start here), its arms
    at the tool while it stands outside S_p + margin, then straight in without stopping."""
    config = load_worker("lunge_hand_first")
    assert config.kind == "lunge" and config.lead_hand and config.still_time[0] > 0
    sp = 1.0
    times, q, phase, _, hull = _closed_loop(setup, config, sp=sp, t_end=6.5)
    step = 5
    d = _body_distance(setup.mannequin, q[:, ::step], hull)
    t, outside = times[::step], phase[::step] == 0
    goal = sp + config.margin
    assert np.all(d[outside] >= sp)  # never inside S_p before it lunges
    standing = outside & (np.abs(d - goal) < 0.03)
    assert t[standing].max() - t[standing].min() >= 0.3  # it stands there
    assert q[JOINTS.index("shoulder_right_flexion"), ::step][standing].min() > 1.0  # hand first
    lunge = times[np.argmax(phase > 0)]
    assert phase.max() == 1.0 and lunge >= config.still_time[0]  # not before its still time
    # In: at full speed after its run-up (0.6 s), and no stop before the hand is at the robot.
    speed = _base_speed(times, q)
    after = times[1:] > lunge
    reached = t[np.argmax((t > lunge) & (d < 0.05))]
    assert reached > lunge and reached - lunge <= (goal - 0.05) / 1.6 + 0.7
    # Full speed until the hand is within 0.5 m (there the hand's 2.0 m/s limits the step).
    near = t[np.argmax((t > lunge) & (d < 0.5))]
    running = after & (times[1:] > lunge + 0.6) & (times[1:] < near - step * 0.02)
    assert running.sum() >= 10 and speed[running].min() >= 1.6 - 1e-3
    _check_iso_speeds(setup, times, q, hull)


def test_the_lunge_worker_steps_in_only_while_the_tool_moves(setup):
    config = dataclasses.replace(load_worker("lunge_from_outside"), hold_time=[0.0, 0.0],
                                 still_time=[0.0, 0.0])
    assert config.kind == "lunge" and not config.lead_hand
    sp = 1.0
    _, q_still, still_phase, _, hull = _closed_loop(setup, config, sp=sp, t_end=4.0)
    assert still_phase.max() == 0.0  # the tool stands still: it stays outside, standing there
    assert abs(_body_distance(setup.mannequin, q_still[:, -1:], hull)[0] - sp - config.margin) < 0.03
    v = np.array([0.0, 0.6, 0.0, -0.6, 0.0, 0.0, 0.0])  # the tool moves (J v), the robot stays
    times, q, phase, _, hull = _closed_loop(setup, config, sp=sp, t_end=5.0, robot_v=v)
    assert phase.max() == 1.0
    d = _body_distance(setup.mannequin, q[:, ::5], hull)
    assert np.all(d[phase[::5] == 0] >= sp)
    assert q[JOINTS.index("shoulder_right_flexion"), :np.argmax(phase > 0)].max() < 0.3
    assert d[-1] < 0.05  # the hand is at the robot
    _check_iso_speeds(setup, times, q, hull)


def test_the_lunge_worker_reads_the_tool_speed_from_the_true_state(setup):
    model = setup.mannequin
    worker = ClosedLoopWorker(
        load_worker("lunge_from_outside"), robot=setup.robot_model, spheres=setup.spheres,
        mannequin=model, position_order=mannequin_position_order(model.plant, model.instance),
        period=0.02)
    context = worker.CreateDefaultContext()
    q, v, h = setup.path.home, np.array([0.3, -0.5, 0.2, 0.6, -0.4, 0.3, 0.1]), 1e-6
    plant = setup.robot_model.plant
    plant_context = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName(TCP_FRAME)
    points = []
    for qi in (q, q + h * v):
        plant.SetPositions(plant_context, setup.robot_model.model.robot, qi)
        points.append(tcp.CalcPoseInWorld(plant_context).translation())
    worker.GetInputPort("robot_state").FixValue(context, np.concatenate([q, v]))
    assert worker.tool_speed(context) == pytest.approx(
        np.linalg.norm(points[1] - points[0]) / h, rel=1e-4)


def test_a_bad_lunge_field_is_named():
    with pytest.raises(ConfigError, match="tool_speed"):
        AdversaryConfig(kind="lunge", tool_speed=0.0).validate()
    with pytest.raises(ConfigError, match="still_time"):
        AdversaryConfig(kind="lunge", still_time=[3.0, 2.0]).validate()
