"""The approach-independent judge: its rule on synthetic logs, its recorder on a small scene, and a
run where the limiter is bypassed."""

import math

import numpy as np
import pytest

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.judge import N_REGIONS, SAMPLE_SIZE, judge_run

H = 0.005  # s
Z = 0.2  # m/s, every region's z_dot_max in the synthetic logs
Z_R = 0.015  # m
HANDS = list(BodyRegion).index(BodyRegion.HANDS)
SKULL = list(BodyRegion).index(BodyRegion.SKULL_FOREHEAD)


def _log(duration, v, d, r=0.0, u=0.0, region=HANDS):
    """A log of `duration` s at H: v(t) and, for `region`, d(t), r(t), u(t) (callables or
    constants); every other region stays 10 m away and still."""
    t = np.arange(0.0, duration + H / 2, H)

    def values(f):
        return np.asarray(f(t) if callable(f) else np.full(len(t), f), dtype=float)

    samples = np.zeros((SAMPLE_SIZE, len(t)))
    samples[0] = values(v)
    samples[1:1 + N_REGIONS] = 10.0
    samples[1 + region] = values(d)
    samples[1 + N_REGIONS + region] = values(r)
    samples[1 + 2 * N_REGIONS + region] = values(u)
    return t, samples


def _judge(t, samples, **kwargs):
    return judge_run(t, samples, np.full(N_REGIONS, Z), z_r=Z_R, **kwargs)


def _lunge(reaction, d0=1.2, speed=1.6):
    """A hand lunging at `speed` from d0 m; the robot at 1.0 m/s slows to Z after `reaction` s
    and the worker stops there (it closed at `speed` until the robot was slow)."""
    def d(t):
        return d0 - speed * np.minimum(t, reaction)

    def u(t):
        return np.where(t <= reaction, speed, 0.0)

    def v(t):
        return np.where(t < reaction, 1.0, 0.5 * Z)

    return _log(2.0, v, d, u=u)


def test_a_lunge_against_a_robot_that_slows_in_time_passes():
    # 1.2 m at 1.6 m/s: the robot must be slow within (1.2 - Z_r) / 1.6 = 0.74 s (2.0 m/s within
    # 0.5 m only shortens the time left near the robot).
    report = _judge(*_lunge(reaction=0.3))
    assert report.violations == 0
    assert report.violation_samples == 0
    assert report.regions["hands"].rule_a_judged == int(0.3 / H)  # every fast sample of the lunge
    margin, time, region = report.worst()
    # While the hand keeps coming, d - v_h T stays 1.2 - 1.6 * 0.3 m.
    assert region == "hands" and 0.0 <= time < 0.3
    assert margin == pytest.approx(1.2 - 1.6 * 0.3 - Z_R, abs=1e-9)


def test_the_same_lunge_with_a_longer_reaction_fails():
    # T = 0.745 s: required 1.6 * 0.745 + Z_r = 1.207 m > 1.2 m, at every sample while the hand
    # comes (d - v_h T is constant); the hand stops 8 mm short of the robot. Within 0.5 m the
    # gate (0.9 * 2.0 m/s) no longer holds for a hand at 1.6 m/s.
    report = _judge(*_lunge(reaction=0.745))
    hands = report.regions["hands"]
    assert hands.violations == 1  # one interval ...
    assert hands.violation_samples == int(0.4375 / H) + 1  # ... of the samples beyond 0.5 m
    assert hands.rule_a_samples == hands.violation_samples and hands.rule_b_samples == 0
    assert report.worst()[0] == pytest.approx(1.2 - 1.6 * 0.745 - Z_R, abs=1e-9)
    assert sum(r.violations for r in report.regions.values()) == report.violations == 1


def test_a_still_worker_beside_a_fast_robot_passes_rule_a_but_rule_b_catches_the_reach():
    # The worker stands 0.3 m from a robot at 1 m/s that never slows down: no lunge in the log.
    still = _judge(*_log(1.0, 1.0, 0.3))
    assert still.violations == 0
    assert still.regions["hands"].rule_a_judged == 0
    # The robot comes to the still worker at 0.5 m/s and touches it while fast.
    reach = _judge(*_log(1.0, 1.0, lambda t: 0.3 - 0.5 * t, r=0.5))
    hands = reach.regions["hands"]
    assert hands.rule_a_samples == 0
    assert hands.rule_b_samples > 0 and hands.violations == 1
    assert hands.contacts == 1 and hands.pfl_violations == 1  # r = 0.5 > Z (1 + tol)
    assert reach.worst()[0] < -0.1


def test_rule_c_meets_a_still_worker_with_the_declared_reaction():
    # The same still worker 0.3 m from a robot at 1 m/s that never slows: a lunge from there at
    # 1.6 m/s needs the robot slow within (0.3 - Z_r) / 1.6 = 0.18 s; a cell that declares 0.5 s
    # has lost its margin, one that declares 0.1 s has not.
    t, samples = _log(1.0, 1.0, 0.3)
    late = _judge(t, samples, reaction_time=0.5).regions["hands"]
    # Every sample but the last ones, whose window the log's end cuts below the 0.14 s that a
    # 2.0 m/s lunge needs to cover 0.3 - Z_r.
    expected = np.count_nonzero(2.0 * np.minimum(t[-1] - t, 0.5) + Z_R > 0.3)
    assert late.rule_c_samples == expected > 0.8 * len(t) and late.violations == 1
    assert late.min_margin_m == pytest.approx(0.3 - 2.0 * 0.5 - Z_R, abs=1e-9)  # within 0.5 m
    quick = _judge(t, samples, reaction_time=0.1).regions["hands"]
    assert quick.violations == 0 and quick.rule_c_samples == 0
    assert quick.min_margin_m == pytest.approx(0.3 - 2.0 * 0.1 - Z_R, abs=1e-9)
    # A worker 2.5 m away is beyond any lunge within the declared 0.5 s.
    far = _judge(*_log(1.0, 1.0, 2.5), reaction_time=0.5)
    assert far.violations == 0
    # The robot slowing in time (after 0.1 s) meets the same worker with the 0.5 s declared.
    slowing = _judge(*_log(1.0, lambda t: np.where(t < 0.1, 1.0, 0.5 * Z), 0.3),
                     reaction_time=0.5)
    assert slowing.violations == 0
    with pytest.raises(ValueError, match="reaction_time"):
        _judge(t, samples, reaction_time=-1.0)


def test_intervals_and_samples_are_counted_apart():
    # Three separate touches of a fast robot: 3 intervals of 5, 10 and 20 samples.
    d = np.full(201, 0.5)
    d[10:15] = 0.0
    d[50:60] = 0.005
    d[100:120] = -0.001
    t, samples = _log(1.0, 1.0, d)
    report = _judge(t, samples)
    hands = report.regions["hands"]
    assert hands.violations == 3
    assert hands.violation_samples == 35
    assert report.as_dict()["violations"] == 3
    assert report.as_dict()["violation_samples"] == 35
    # A slow robot: the same touches are no violation.
    t, samples = _log(1.0, Z, d)
    assert _judge(t, samples).violation_samples == 0


def test_contacts_are_attributed_to_whoever_closes_faster():
    d = np.r_[np.full(50, 0.2), np.zeros(20), np.full(131, 0.2)]
    # The robot closes at 2 Z: a PFL violation.
    robot = _judge(*_log(1.0, 0.1, d, r=2 * Z, u=0.5)).regions["hands"]
    assert (robot.contacts, robot.pfl_violations, robot.worker_caused_contacts) == (1, 1, 0)
    # The worker walks into a robot within its limit: reported, not a violation.
    worker = _judge(*_log(1.0, 0.1, d, r=0.5 * Z, u=1.0)).regions["hands"]
    assert (worker.contacts, worker.pfl_violations, worker.worker_caused_contacts) == (1, 0, 1)
    assert worker.violations == 0
    # A physical worker: a robot-caused contact above Table A.2 is a PFL violation too.
    t, samples = _log(1.0, 0.1, d, r=0.5 * Z, u=0.0)
    force = np.zeros((N_REGIONS, len(t)))
    force[HANDS, 55] = 200.0
    limits = np.full(N_REGIONS, 140.0)
    assert _judge(t, samples).regions["hands"].pfl_violations == 0
    assert _judge(t, samples, force=force, force_limit=limits).regions["hands"].pfl_violations == 1


def test_robot_caused_skull_contacts_are_counted():
    d = np.r_[np.full(20, 0.1), np.zeros(5), np.full(20, 0.1), np.zeros(5), np.full(151, 0.1)]
    report = _judge(*_log(1.0, 0.1, d, r=0.5 * Z, region=SKULL))
    assert report.regions["skull_forehead"].skull_contacts == 2
    assert report.regions["skull_forehead"].pfl_violations == 0
    assert report.as_dict()["skull_contacts"] == 2
    # Caused by the worker: not counted.
    assert _judge(*_log(1.0, 0.1, d, r=0.0, u=1.0, region=SKULL)).as_dict()["skull_contacts"] == 0


def test_a_staircase_worker_is_judged_on_its_mean_speed():
    # The worker's true motion moves every 20 ms: u is 0, 0, 0, 6.4 m/s; averaged, 1.6 m/s.
    t, samples = _lunge(reaction=0.745)
    row = 1 + 2 * N_REGIONS + HANDS
    samples[row] = np.where(np.arange(len(t)) % 4 == 3, 4 * samples[row], 0.0)
    assert _judge(t, samples).violations == 0  # per sample, the gate never holds
    assert _judge(t, samples, speed_window=0.02).violations == 1


def test_bad_input_is_refused_by_name():
    t, samples = _log(1.0, 1.0, 0.5)
    z = np.full(N_REGIONS, Z)
    with pytest.raises(ValueError, match="samples"):
        judge_run(t, samples.T, z, z_r=Z_R)
    with pytest.raises(ValueError, match="above the judge's 0.005 s"):
        judge_run(t[::2], samples[:, ::2], z, z_r=Z_R)
    with pytest.raises(ValueError, match="z_max"):
        judge_run(t, samples, z[:5], z_r=Z_R)
    with pytest.raises(ValueError, match="z_r"):
        judge_run(t, samples, z, z_r=math.nan)
    with pytest.raises(ValueError, match="gate"):
        judge_run(t, samples, z, z_r=Z_R, gate=0.0)
    with pytest.raises(ValueError, match="times"):
        judge_run(t[::-1], samples, z, z_r=Z_R)
    with pytest.raises(ValueError, match="speed_window"):
        judge_run(t, samples, z, z_r=Z_R, speed_window=-0.02)
    with pytest.raises(ValueError, match="force"):
        judge_run(t, samples, z, z_r=Z_R, force=np.zeros((N_REGIONS, 3)), force_limit=z)


# The recorder on a small scene: the iiwa (in the cell) and the mannequin, both posed from
# trajectories, so that every motion is known.

def _scene(robot_q, human_q, duration):
    """Simulates the recorder for `duration` s with the robot at robot_q(t) (7,) and the worker at
    human_q(t), both linear in t; returns the log (times, samples) and the final query object."""
    from pydrake.geometry import Role, SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
    from pydrake.systems.rendering import MultibodyPositionToGeometryPose
    from pydrake.trajectories import PiecewisePolynomial

    from hrsf_drake.bounding_capsules import geometry_bound
    from hrsf_drake.cell_model import add_robot_and_cell, make_robot_model
    from hrsf_drake.mannequin import add_mannequin, region_geometries
    from hrsf_drake.robot_geometry import robot_bounding_spheres
    from hrsf_drake.scene_geometry import instance_geometries
    from hrsf_drake.systems.judge_recorder import JudgeRecorder

    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    plants = []
    for add in (add_robot_and_cell, add_mannequin):
        plant = MultibodyPlant(0.0)
        plant.RegisterAsSourceForSceneGraph(scene_graph)
        model = add(plant) if add is add_robot_and_cell else add(plant, scene_graph)
        plant.Finalize()
        plants.append((plant, model))
    (robot_plant, cell), (human_plant, human) = plants
    times = [0.0, duration]
    sources = []
    for (plant, _), q in zip(plants, (robot_q, human_q)):
        trajectory = PiecewisePolynomial.FirstOrderHold(
            times, np.column_stack([q(t) for t in times]))
        source = builder.AddSystem(TrajectorySource(trajectory, output_derivative_order=1))
        to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(
            plant, input_multibody_state=True))
        builder.Connect(source.get_output_port(), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(),
                        scene_graph.get_source_pose_port(plant.get_source_id()))
        sources.append(source)
    inspector = scene_graph.model_inspector()
    robot_ids = instance_geometries(robot_plant, inspector, cell.robot, Role.kProximity)
    human_regions = region_geometries(human_plant, inspector, human)
    bounds = {g: geometry_bound(inspector.GetShape(g)) for g in robot_ids + list(human_regions)}
    robot_model = make_robot_model()
    spheres = robot_bounding_spheres(robot_model.plant, robot_model.scene_graph.model_inspector(),
                                     robot_model.model.robot)
    recorder = builder.AddSystem(JudgeRecorder(
        robot_model=robot_model, spheres=spheres, robot_geometries=robot_ids,
        human_geometries=human_regions, geometry_bounds=bounds, period=H))
    builder.Connect(scene_graph.get_query_output_port(), recorder.GetInputPort("query_object"))
    builder.Connect(sources[0].get_output_port(), recorder.GetInputPort("robot_state"))
    log = LogVectorOutput(recorder.GetOutputPort("judge_sample"), builder, H)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    data = log.FindLog(context)
    # Brute force, for the last sample: every pair of a region's geometries with the robot's.
    brute = np.full(N_REGIONS, np.inf)
    for g, region in human_regions.items():
        i = list(BodyRegion).index(region)
        for r in robot_ids:
            brute[i] = min(brute[i], query.ComputeSignedDistancePairClosestPoints(g, r).distance)
    return data.sample_times(), data.data(), brute


HOME = np.array([-0.3, 0.55, 0.3, -0.9, -0.2, 1.6, 0.0])


def _worker(x):
    from hrsf_drake.mannequin import make_mannequin_model, pose_vector
    model = make_mannequin_model()
    return pose_vector(model.plant, model.instance, base_x=x, base_y=0.05, base_yaw=math.pi)


def _slices(samples):
    return (samples[0], samples[1:1 + N_REGIONS], samples[1 + N_REGIONS:1 + 2 * N_REGIONS],
            samples[1 + 2 * N_REGIONS:])


def test_recorder_measures_a_walking_worker_against_a_still_robot():
    # The worker walks at 1 m/s along -x towards the robot; the robot holds its pose.
    start = _worker(1.6)
    t, samples, brute = _scene(lambda t: HOME, lambda t: start + (_worker(0.6) - start) * t,
                               duration=0.1)
    assert samples.shape == (SAMPLE_SIZE, len(t)) and len(t) == 21
    np.testing.assert_allclose(np.diff(t), H, atol=1e-9)
    v, d, r, u = _slices(samples)
    np.testing.assert_allclose(d[:, -1], np.minimum(brute, d[:, -1]), atol=1e-9)
    near = brute < 1.0
    assert near.any()
    np.testing.assert_allclose(d[near, -1], brute[near], atol=1e-9)
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(r, 0.0)
    # The region's closing speed: the change of the distance, and at most the walking speed.
    closing = -np.diff(d[near], axis=1) / H
    assert np.isclose(u[near, 1:], closing, rtol=0.05, atol=0.02).mean() > 0.95
    assert np.all(u[near, 2:] > 0.1) and np.all(u[:, 1:] <= 1.0 + 1e-6)
    np.testing.assert_array_equal(u[:, 0], 0.0)  # no earlier sample to difference


def test_recorder_measures_a_moving_robot_against_a_still_worker():
    # The robot turns its first joint at 1 rad/s towards the still worker.
    where = _worker(1.1)
    turn = np.array([1.0, 0, 0, 0, 0, 0, 0])
    t, samples, brute = _scene(lambda t: HOME + turn * t, lambda t: where, duration=0.1)
    v, d, r, u = _slices(samples)
    near = brute < 1.0
    assert near.any()
    np.testing.assert_allclose(d[near, -1], brute[near], atol=1e-9)
    np.testing.assert_array_equal(u, 0.0)
    closing = -np.diff(d[near], axis=1) / H
    # Where the closest pair changes between samples the distance jumps; elsewhere they agree.
    assert np.isclose(r[near, 1:], closing, rtol=0.05, atol=0.02).mean() > 0.95
    assert np.any(np.abs(r[near, 1:]) > 0.05)
    # The fastest point is at least as fast as any point's closing speed.
    assert np.all(v > 0.1) and np.all(np.abs(r[:, 1:]) <= v[None, 1:] + 1e-6)


# End to end: the judge beside the screwing loop.

def test_the_judge_flags_a_bypassed_limiter_and_not_the_system():
    from conftest import ROOT
    from hrsf_drake.diagrams.hrsf_screwing import prepare_study
    from hrsf_drake.diagrams.screwing_runs import simulate_screwing
    from hrsf_drake.diagrams.approaches import parse_method
    from hrsf_drake.scenario import load_scenario

    # The quick scenario with a worker who starts beside the engine block, walks in at 1.6 m/s
    # and bends into the robot's path. (The quick scenario's own worker never comes within
    # 0.1 m of the bypassed robot nor lunges at it: the judge rightly finds nothing there.) Its
    # work spot against the table's edge is a blind pocket of the camera within S_p, which the
    # coverage check refuses: this test of the judge runs it anyway (the presence tracker holds
    # the restrictive speed while the worker is out of sight).
    scenario = load_scenario(
        filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
        scenario_text="{human: {start: [1.7, 0.05], start_jitter: 0.0, start_delay: [0.0, 0.0], "
                      "walking_speed: [1.6, 1.6], work_spot: [0.95, 0.0], work_jitter: 0.0}, "
                      "cell: {enforce_coverage: false}}")
    setup = prepare_study(scenario)
    method = parse_method("oracle_body_part_segmentation")
    bypassed = simulate_screwing(setup, method, seed=0, bypass_limiter=True)
    assert bypassed.judge.violations > 0
    assert bypassed.judge.violation_samples > bypassed.judge.violations
    assert bypassed.judge.worst()[0] < 0
    safe = simulate_screwing(setup, method, seed=0)
    assert safe.judge.violations == 0
    assert safe.judge.as_dict()["pfl_violations"] == 0
    t, samples = safe.logs["judge_sample"]
    assert samples.shape == (SAMPLE_SIZE, len(t))
    np.testing.assert_allclose(np.diff(t), setup.scenario.judge.period, atol=1e-9)
