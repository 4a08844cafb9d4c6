"""The presence tracker: "nobody in view" means nobody there only when the person was seen leaving
or never seen entering; regions not seen are assumed at the closest seen point."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import NUM_SLOTS, slot_of
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.presence import (
    Track, camera_view_area, default_exit_margin, rectangle_area, track_presence)
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.speed_presets import paper_preset
from hrsf_drake.systems.presence_tracker import TRACK_NAMES, PresenceTracker
from hrsf_drake.systems.separation_monitor import SeparationMonitor, SsmParameters
from hrsf_drake.systems.velocity_limiter import FailSafe, VelocityLimiter

ROOT = Path(__file__).resolve().parents[1]
PARAMETERS = SsmParameters(latency=0.812, stopping_time=0.0, robot_latency=0.003,
                           robot_speed=1.6, intrusion=0.0,
                           human_uncertainty=(0.087, 0.071, 0.151),
                           robot_uncertainty=(0.008, 0.007, 0.011))
HULL = np.array([0.0, 0.5, -0.5, 0.5, 0.8, 1.5])
# A 10 m x 6 m monitored floor, x in [-2, 8], y in [-3, 3]; the hull HULL sits at x in [0, 0.5].
AREA = rectangle_area(-2.0, 8.0, -3.0, 3.0)
MARGIN = 0.5
INSIDE = [4.0, 0.0, 1.0]  # 3 m from the nearest edge
AT_EDGE = [7.7, 0.0, 1.0]  # 0.3 m from the edge at x = 8
OUTSIDE = [8.5, 0.0, 1.0]


def _point(region, p, t):
    return BodyPoint(region, np.asarray(p, dtype=float), 2.5, 1.0, t)


def _frame(t, points=(), status=None):
    points = tuple(_point(region, p, t) for region, p in points)
    if status is None:
        status = PerceptionStatus.OK if points else PerceptionStatus.NO_PERSON
    return PerceptionOutput("test", t, t + 0.1, status, points)


def _run(frames, track=Track()):
    """Each frame through the tracker in turn; the last step."""
    step = None
    for frame in frames:
        step = track_presence(track, frame, AREA, exit_margin=MARGIN)
        track = step.track
    return step


def test_never_seen_nobody_passes():
    step = _run([_frame(0.0), _frame(0.1)])
    assert step.output.status is PerceptionStatus.NO_PERSON and step.output.problem() is None
    assert not step.track.tracked


def test_no_person_while_tracked_inside_is_person_lost_until_seen_again():
    step = _run([_frame(0.0, [(None, INSIDE)]), _frame(0.1)])
    assert step.output.status is PerceptionStatus.PERSON_LOST
    assert step.output.problem() is not None  # untrusted: every consumer fails safe
    assert "3.00 m inside" in step.output.message
    assert step.track.tracked and step.track.lost and step.track.last_seen_time == 0.0
    assert step.output.capture_time == 0.1  # the frame's own times: staleness still applies
    # Still lost however many empty frames follow ...
    step = _run([_frame(0.2), _frame(0.3)], step.track)
    assert step.output.status is PerceptionStatus.PERSON_LOST
    # ... until the person is seen again.
    step = _run([_frame(0.4, [(None, AT_EDGE)])], step.track)
    assert step.output.status is PerceptionStatus.OK and not step.track.lost
    assert step.track.last_edge_distance == pytest.approx(0.3)


@pytest.mark.parametrize("last_seen", [AT_EDGE, OUTSIDE])
def test_seen_leaving_at_the_edge_drops_the_track(last_seen):
    step = _run([_frame(0.0, [(None, INSIDE)]), _frame(0.1, [(None, last_seen)]), _frame(0.2)])
    assert step.output.status is PerceptionStatus.NO_PERSON
    assert step.track == Track()
    step = _run([_frame(0.3)], step.track)
    assert step.output.status is PerceptionStatus.NO_PERSON


def test_leaving_needs_every_seen_point_near_the_edge():
    """A hand at the edge while the body is still inside is not leaving."""
    step = _run([_frame(0.0, [(BodyRegion.HANDS, AT_EDGE), (BodyRegion.CHEST, INSIDE)]),
                 _frame(0.1)])
    assert step.output.status is PerceptionStatus.PERSON_LOST


def test_margin_is_the_boundary():
    at = [8.0 - MARGIN + 1e-6, 0.0, 1.0]
    beyond = [8.0 - MARGIN - 1e-3, 0.0, 1.0]
    assert _run([_frame(0, [(None, at)]), _frame(0.1)]).output.status is PerceptionStatus.NO_PERSON
    assert _run([_frame(0, [(None, beyond)]),
                 _frame(0.1)]).output.status is PerceptionStatus.PERSON_LOST


def test_an_area_that_cannot_tell_counts_as_inside():
    class Broken:
        def distance_to_edge(self, xy):
            return math.nan

    step = track_presence(Track(), _frame(0.0, [(None, AT_EDGE)]), Broken(), exit_margin=MARGIN)
    step = track_presence(step.track, _frame(0.1), Broken(), exit_margin=MARGIN)
    assert step.output.status is PerceptionStatus.PERSON_LOST


def test_failed_and_missing_frames_pass_and_keep_the_track():
    tracked = _run([_frame(0.0, [(None, INSIDE)])]).track
    failed = _frame(0.1, status=PerceptionStatus.FAILED)
    step = _run([failed], tracked)
    assert step.output is failed and step.track == tracked
    step = _run([None], tracked)
    assert step.output is None and step.track == tracked
    assert _run([failed, _frame(0.2)], tracked).output.status is PerceptionStatus.PERSON_LOST


def _separations(frame):
    monitor = SeparationMonitor(PARAMETERS)
    context = monitor.CreateDefaultContext()
    monitor.GetInputPort("body_points").FixValue(context, frame)
    monitor.GetInputPort("hull").FixValue(context, HULL)
    return monitor.GetOutputPort("separation").Eval(context)


def test_a_region_not_seen_is_at_the_closest_seen_point():
    # Hands 0.3 m from the hull, the chest 1.5 m: every other region is assumed at the hands.
    step = _run([_frame(0.0, [(BodyRegion.CHEST, [2.0, 0.0, 1.0]),
                              (BodyRegion.HANDS, [0.8, 0.0, 1.0])])])
    assert set(step.filled) == set(BodyRegion) - {BodyRegion.CHEST, BodyRegion.HANDS}
    assert step.output.problem() is None
    d = _separations(step.output)
    assert d[slot_of(BodyRegion.CHEST)] == pytest.approx(1.5)
    for region in step.filled:
        assert d[slot_of(region)] == pytest.approx(0.3), region
    assert d[slot_of(None)] == math.inf
    # Without the tracker an unseen region would be ignored (+inf).
    raw = _separations(_frame(0.0, [(BodyRegion.HANDS, [0.8, 0.0, 1.0])]))
    assert raw[slot_of(BodyRegion.SKULL_FOREHEAD)] == math.inf


def test_two_people_closest_point_per_region_over_both():
    near, far = [0.9, 0.0, 1.0], [3.0, 0.0, 1.0]  # 0.4 m and 2.5 m from the hull
    step = _run([_frame(0.0, [(BodyRegion.HANDS, far), (BodyRegion.CHEST, far),
                              (BodyRegion.HANDS, [1.5, 0.0, 1.0]), (BodyRegion.CHEST, near)])])
    d = _separations(step.output)
    assert d[slot_of(BodyRegion.HANDS)] == pytest.approx(1.0)
    assert d[slot_of(BodyRegion.CHEST)] == pytest.approx(0.4)
    assert d[slot_of(BodyRegion.THIGHS)] == pytest.approx(0.4)  # assumed at the closest of all


def test_whole_body_points_are_not_filled():
    step = _run([_frame(0.0, [(None, INSIDE)])])
    assert step.filled == () and len(step.output.points) == 1


def test_exit_margin_and_its_default():
    with pytest.raises(ValueError, match="exit_margin"):
        track_presence(Track(), _frame(0.0), AREA, exit_margin=math.nan)
    # v_h dt - Z_d: the sighting's whole error ball must be able to walk out before the next frame.
    assert default_exit_margin(0.5, 0.5) == pytest.approx(1.6 * 0.5 - 0.5)
    assert default_exit_margin(0.2, 1.466) == pytest.approx(0.32 - 1.466)  # negative
    with pytest.raises(ValueError, match="error_tail"):
        default_exit_margin(0.2, -0.1)
    # A negative margin takes an exit only from a sighting beyond the edge.
    for last_seen, gone in ((AT_EDGE, False), (OUTSIDE, True)):
        track = Track()
        for frame in (_frame(0.0, [(None, last_seen)]), _frame(0.1)):
            step = track_presence(track, frame, AREA, exit_margin=-0.4)
            track = step.track
        assert (step.output.status is PerceptionStatus.NO_PERSON) is gone
    with pytest.raises(ValueError, match="capture_interval"):
        default_exit_margin(math.nan, 0.0)


def test_camera_view_area_of_a_camera_looking_down():
    # 3 m above the origin, looking straight down (x_C = x_W, y_C = -y_W), 90 deg x 90 deg.
    X_WC = RigidTransform(RotationMatrix(np.diag([1.0, -1.0, -1.0])), [0.0, 0.0, 3.0])
    floor = camera_view_area(X_WC.GetAsMatrix4(), math.pi / 2, math.pi / 2)
    assert floor.distance_to_edge([0.0, 0.0]) == pytest.approx(3.0)
    assert floor.distance_to_edge([2.5, 0.5]) == pytest.approx(0.5)
    assert floor.distance_to_edge([4.0, 0.0]) < 0 and not floor.is_monitored([4.0, 0.0])
    column = camera_view_area(X_WC.GetAsMatrix4(), math.pi / 2, math.pi / 2, height=2.0)
    assert column.distance_to_edge([0.0, 0.0]) == pytest.approx(1.0)  # depth 1 m at z = 2 m
    beyond = camera_view_area(X_WC.GetAsMatrix4(), math.pi / 2, math.pi / 2, max_depth=2.5)
    assert beyond.distance_to_edge([0.0, 0.0]) == -math.inf  # the floor is out of range


def _tracker():
    tracker = PresenceTracker(AREA, exit_margin=MARGIN, period=0.004)
    simulator = Simulator(tracker)
    return tracker, simulator


def _fix(tracker, simulator, frame):
    tracker.get_input_port().FixValue(simulator.get_mutable_context(), frame)


def _outputs(tracker, simulator):
    context = simulator.get_context()
    return (tracker.GetOutputPort("body_points").Eval(context),
            dict(zip(TRACK_NAMES, tracker.GetOutputPort("track").Eval(context))))


def test_tracker_system_keeps_the_track_in_its_state():
    tracker, simulator = _tracker()
    _fix(tracker, simulator, None)
    simulator.AdvanceTo(0.01)
    assert _outputs(tracker, simulator)[0] is None
    _fix(tracker, simulator, _frame(0.01, [(BodyRegion.HANDS, INSIDE)]))
    points, track = _outputs(tracker, simulator)  # at once, before any update: no latency
    assert len(points.points) == 12 and track["tracked"] == 1 and track["filled_regions"] == 11
    assert track["last_edge_distance"] == pytest.approx(3.0)
    simulator.AdvanceTo(0.05)  # folded into the state
    _fix(tracker, simulator, _frame(0.05))
    points, track = _outputs(tracker, simulator)
    assert points.status is PerceptionStatus.PERSON_LOST and track["lost"] == 1
    assert track["last_seen_time"] == pytest.approx(0.01)
    simulator.AdvanceTo(0.1)
    _fix(tracker, simulator, _frame(0.1))  # a second empty frame: still lost
    assert _outputs(tracker, simulator)[0].status is PerceptionStatus.PERSON_LOST
    simulator.AdvanceTo(0.15)
    _fix(tracker, simulator, _frame(0.15, [(None, AT_EDGE)]))
    simulator.AdvanceTo(0.2)
    _fix(tracker, simulator, _frame(0.2))
    points, track = _outputs(tracker, simulator)
    assert points.status is PerceptionStatus.NO_PERSON and track["tracked"] == 0
    assert math.isnan(track["last_edge_distance"])


def test_tracker_system_rejects_bad_arguments():
    with pytest.raises(ValueError, match="exit_margin"):
        PresenceTracker(AREA, exit_margin=math.inf, period=0.004)
    with pytest.raises(ValueError, match="period"):
        PresenceTracker(AREA, exit_margin=0.5, period=0.0)
    with pytest.raises(TypeError, match="distance_to_edge"):
        PresenceTracker(object(), exit_margin=0.5, period=0.004)


def test_person_lost_reaches_the_limiter_as_its_own_fail_safe():
    preset = paper_preset()
    limiter = VelocityLimiter(preset, full_speed=1.6, max_age=0.5)
    context = limiter.CreateDefaultContext()
    context.SetTime(0.2)
    lost = _run([_frame(0.0, [(None, INSIDE)]), _frame(0.1)]).output
    limiter.GetInputPort("body_points").FixValue(context, lost)
    limiter.GetInputPort("violation").FixValue(context, np.zeros(NUM_SLOTS))
    assert limiter.decide(context)[0] == preset.most_restrictive
    assert limiter.decide(context)[2] is FailSafe.PERSON_LOST


@pytest.fixture(scope="module")
def blind_spot_setup():
    # The scenario: the worker works behind the robot, where the camera does not see. The
    # coverage check refuses it (tests/test_coverage.py); here it runs anyway, to test the tracker.
    scenario = load_scenario(
        filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
        scenario_text="{human: {work_spot: [-0.75, -0.55], cooperation_spot: [-0.75, -0.55]}, "
                      "cell: {enforce_coverage: false}}")
    return prepare_study(scenario)


@pytest.mark.parametrize("method", ["oracle_body_part_segmentation", "oracle_body_recognition"])
def test_worker_out_of_view_inside_the_monitored_area_gets_the_restrictive_speed(
        blind_spot_setup, method):
    """End to end: with the floor behind the robot declared monitored (a rectangle over the whole
    cell), the worker walks out of the camera's view inside it; the tracker holds the restrictive
    speed while they are out of sight, and the ground-truth monitor sees no violation. The default
    zone (the coverage's presence zone: the blind pocket inside the fences counts as inside) does
    the same. With the camera's own floor footprint they leave it at its edge and the run is
    unsafe: that is the coverage check's case (a scenario to refuse), and it shows the test can
    fail."""
    setup, safety_method = blind_spot_setup, parse_method(method)
    footprint = camera_view_area(setup.X_WC.GetAsMatrix4(),
                                 *setup.scenario.perception.fov_radians())
    runs = {}
    for name, area in (("cell", rectangle_area(-3.0, 8.0, -4.0, 4.0)), ("zone", None),
                       ("camera", footprint)):
        with pytest.warns(UserWarning, match="enforce_coverage is false"):
            parts = build_hrsf_screwing_diagram(setup, safety_method, 0, monitored_area=area)
        runs[name] = simulate_screwing(setup, safety_method, 0, parts=parts)
    cell, camera = runs["cell"], runs["camera"]
    zone_fail_safe = runs["zone"].logs["fail_safe"][1][0]
    assert (zone_fail_safe == FailSafe.PERSON_LOST).sum() > 50
    assert runs["zone"].monitor.totals()["violations"] == 0
    fail_safe = cell.logs["fail_safe"][1][0]
    lost = cell.logs["presence_track"][1][TRACK_NAMES.index("lost")]
    assert (fail_safe == FailSafe.PERSON_LOST).sum() > 50
    assert np.array_equal(fail_safe == FailSafe.PERSON_LOST, lost > 0.5)
    assert cell.finished and cell.monitor.totals()["violations"] == 0
    assert camera.monitor.totals()["violations"] > 0
    assert not (camera.logs["fail_safe"][1][0] == FailSafe.PERSON_LOST).any()


def test_the_scenario_sets_the_exit_margin_and_names_a_bad_one(blind_spot_setup):
    setup = blind_spot_setup
    method = parse_method("oracle_pose_estimation")
    parts = build_hrsf_screwing_diagram(setup, method)
    derived = parts.systems["presence_tracker"]
    perception_period = 1 / setup.scenario.perception.fps
    z_d = max(parts.ssm_parameters.human_uncertainty)
    # v_h dt - Z_d, dt at least one frame: negative here (Z_d 0.89 m against 1.6 m/s x 33 ms).
    assert derived.exit_margin + z_d >= 1.6 * perception_period - 1e-12
    assert derived.exit_margin < 0
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                             scenario_text="{safety: {presence_exit_margin: 0.3}}")
    configured = build_hrsf_screwing_diagram(dataclasses.replace(setup, scenario=scenario), method)
    assert configured.systems["presence_tracker"].exit_margin == 0.3
    with pytest.raises(Exception, match="presence_exit_margin"):
        load_scenario(scenario_text="{safety: {presence_exit_margin: -6}}")
