"""PerceptionPipeline timing and failure handling; OraclePerception's ground truth and error model."""

import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.cell_model import make_control_plant
from hrsf_drake.mannequin import make_mannequin_model, pose_vector
from hrsf_drake.perception.methods import PAPER_PRESETS, Method
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.perception.error_model import RecordedErrors, paper_errors
from hrsf_drake.systems.oracle_perception import CameraView, OracleErrorModel, OraclePerception
from hrsf_drake.systems.perception_pipeline import FrameResult, PerceptionPipeline

PERIOD = 1 / 30


class _Scripted(PerceptionPipeline):
    """A method that reports one whole-body point at x = capture time, or raises, or sleeps."""

    def __init__(self, processing_time, *, fail=False, sleep=0.0, stall=None):
        super().__init__(method="scripted", frame_period=PERIOD, processing_time=processing_time,
                         stall=stall)
        self._fail, self._sleep = fail, sleep

    def _process(self, context, capture_time):
        if self._fail:
            raise RuntimeError("model exploded")
        time.sleep(self._sleep)
        return FrameResult(PerceptionStatus.OK, ((None, np.array([capture_time, 0, 1.0]), 2.0,
                                                 0.9),))


def _run(system, until):
    """Simulates the system alone; returns (its context, the output at every frame tick)."""
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    outputs = []
    for k in range(int(round(until / PERIOD)) + 1):
        simulator.AdvanceTo(k * PERIOD)
        outputs.append((context.get_time(), system.GetOutputPort("body_points").Eval(context)))
    return context, outputs


def test_output_is_released_after_the_latency_and_busy_frames_are_dropped():
    system = _Scripted(processing_time=0.1)
    assert system.GetOutputPort("body_points").Eval(system.CreateDefaultContext()) is None
    _, outputs = _run(system, 1.0)
    released = [(t, out) for t, out in outputs if out is not None]
    # The first frame (captured at 0) is visible from 0.1 s on (the third tick at 30 fps).
    first_t, first = released[0]
    assert first.capture_time == 0.0 and first.release_time == pytest.approx(0.1)
    assert first_t == pytest.approx(3 * PERIOD)
    # Captures happen only when the pipeline is free: every 3 frames at 30 fps for 100 ms.
    captures = sorted({out.capture_time for _, out in released})
    np.testing.assert_allclose(np.diff(captures), 3 * PERIOD, atol=1e-9)
    for t, out in released:
        assert out.release_time <= t + 1e-9
        assert t - out.capture_time <= system.worst_case_latency() + 1e-9
        assert all(p.capture_time == out.capture_time for p in out.points)
    assert system.worst_case_latency() == pytest.approx(3 * PERIOD + 0.1)


def test_release_between_frame_ticks_is_seen_by_a_faster_consumer():
    system = _Scripted(processing_time=0.05)
    context, _ = _run(system, 0.0)
    context.SetTime(0.049)
    assert system.GetOutputPort("body_points").Eval(context) is None
    context.SetTime(0.0501)
    assert system.GetOutputPort("body_points").Eval(context).capture_time == 0.0


def test_an_exception_in_the_method_becomes_a_failed_frame():
    system = _Scripted(processing_time=0.05, fail=True)
    _, outputs = _run(system, 0.2)
    out = outputs[-1][1]
    assert out.status is PerceptionStatus.FAILED
    assert "model exploded" in out.message and out.problem() is not None


def test_a_stalled_pipeline_takes_no_frame_and_its_output_grows_stale():
    system = _Scripted(processing_time=0.05, stall=(0.3, 0.6))
    assert system.stall == (0.3, 0.6)
    _, outputs = _run(system, 1.0)
    captures = sorted({out.capture_time for _, out in outputs if out is not None})
    assert not any(0.3 - 1e-9 <= c < 0.6 for c in captures), captures
    assert captures[-1] > 0.6  # frames come again after the stall
    # In the stall the latest output is the last frame before it, older and older.
    during = [(t, out) for t, out in outputs if 0.45 < t < 0.6]
    assert during and all(out.capture_time < 0.3 for _, out in during)
    assert max(t - out.capture_time for t, out in during) > 0.25
    for bad in ((0.5, 0.5), (-1.0, 1.0), (1.0,)):
        with pytest.raises(ValueError, match="stall"):
            _Scripted(processing_time=0.05, stall=bad)


def test_measured_latency_is_the_wall_time():
    system = _Scripted(processing_time=None, sleep=0.02)
    context, _ = _run(system, 0.0)
    context.SetTime(1.0)
    out = system.GetOutputPort("body_points").Eval(context)
    assert out.release_time - out.capture_time >= 0.02
    assert dict(out.timings)["t_total"] >= 0.02
    with pytest.raises(ValueError, match="measured"):
        system.worst_case_latency()


def test_perception_output_validation():
    good = BodyPoint(BodyRegion.HANDS, np.array([1.0, 0, 1]), 2.0, 0.9, 0.0)
    assert PerceptionOutput("m", 0, 0, PerceptionStatus.OK, (good,)).problem() is None
    for bad, reason in ((BodyPoint(None, np.array([np.nan, 0, 1]), 2.0, 1.0, 0.0), "non-finite"),
                        (BodyPoint(None, np.ones(3), np.nan, 1.0, 0.0), "non-finite depth"),
                        (BodyPoint(None, np.ones(3), 0.3, 1.0, 0.0), "outside"),
                        (BodyPoint(None, np.ones(3), 9.0, 1.0, 0.0), "outside"),
                        (BodyPoint(None, np.ones(3), 2.0, 1.5, 0.0), "confidence")):
        assert reason in PerceptionOutput("m", 0, 0, PerceptionStatus.OK, (bad,)).problem()
    assert PerceptionOutput("m", 0, 0, PerceptionStatus.OK, ()).problem() is not None
    assert PerceptionOutput("m", 0, 0, PerceptionStatus.NO_PERSON, ()).problem() is None
    assert "capture time" in PerceptionOutput("m", 1.0, 1.0, PerceptionStatus.OK,
                                              (good,)).problem()


@pytest.fixture(scope="module")
def mannequin():
    return make_mannequin_model()


@pytest.fixture(scope="module")
def camera():
    plant, _ = make_control_plant()
    X_WC = plant.GetFrameByName("camera_mount").CalcPoseInWorld(plant.CreateDefaultContext())
    return CameraView(X_WC, np.radians(69.4), np.radians(42.5))


HULL = np.array([-0.15, 0.7, -0.5, 0.3, 0.8, 1.5])


def _oracle(mannequin, camera, method, errors=None, dropout=0.0, seed=3):
    oracle = OraclePerception(method=method, mannequin=mannequin, camera=camera,
                              frame_period=PERIOD, processing_time=0.1,
                              error=OracleErrorModel(errors, dropout_probability=dropout),
                              seed=seed)
    context = oracle.CreateDefaultContext()
    q = pose_vector(mannequin.plant, mannequin.instance, base_x=1.3, base_yaw=np.pi,
                    shoulder_left_flexion=1.2)
    oracle.GetInputPort("human_position").FixValue(context, q)
    oracle.GetInputPort("hull").FixValue(context, HULL)
    return oracle, context


def test_part_methods_give_each_region_its_point_nearest_the_hull(mannequin, camera):
    oracle, context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION)
    result = oracle._process(context, 0.0)
    assert result.status is PerceptionStatus.OK
    regions = [p[0] for p in result.points]
    assert set(regions) == set(BodyRegion)
    truth, truth_regions = oracle.true_points(context)
    for region, p_W, depth, _ in result.points:
        own = truth[[r is region for r in truth_regions]]
        d = hull_math.distance_to_cuboid(own, HULL)
        assert hull_math.distance_to_cuboid([p_W], HULL)[0] == pytest.approx(d.min())
        assert depth == pytest.approx(camera.X_WC.inverse().multiply(p_W)[2])


def test_whole_body_methods_give_one_point_and_pose_keypoints(mannequin, camera):
    oracle, context = _oracle(mannequin, camera, Method.BODY_RECOGNITION)
    result = oracle._process(context, 0.0)
    assert len(result.points) == 1 and result.points[0][0] is None
    truth, _ = oracle.true_points(context)
    assert hull_math.distance_to_cuboid([result.points[0][1]], HULL)[0] == pytest.approx(
        hull_math.distance_to_cuboid(truth, HULL).min())
    pose, pose_context = _oracle(mannequin, camera, Method.POSE_ESTIMATION)
    points = pose._process(pose_context, 0.0).points
    keypoints, _ = pose.true_points(pose_context)
    for _, p_W, _, _ in points:
        assert np.min(np.linalg.norm(keypoints - p_W, axis=1)) < 1e-9


def test_error_model_draws_unclipped_errors_and_repeats(mannequin, camera):
    preset = PAPER_PRESETS[Method.BODY_PART_SEGMENTATION]
    bound = preset.error_bound
    exact, exact_context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION)
    truth = {r: p for r, p, _, _ in exact._process(exact_context, 0.0).points}
    noisy, noisy_context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION,
                                   paper_errors(preset))
    errors = []
    for frame in range(40):
        for region, p_W, _, _ in noisy._process(noisy_context, frame * PERIOD).points:
            errors.append(camera.X_WC.inverse().rotation().multiply(p_W - truth[region]))
    errors = np.array(errors)
    # Per axis mean + std of |e| is the paper's bound, and the tails beyond it are not clipped.
    assert np.abs(errors).mean(axis=0) + np.abs(errors).std(axis=0) == pytest.approx(bound,
                                                                                     rel=0.15)
    assert (np.abs(errors) > np.array(bound)).any(axis=1).mean() > 0.2
    again, again_context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION,
                                   paper_errors(preset))
    a = [p for _, p, _, _ in again._process(again_context, 5 * PERIOD).points]
    b = [p for _, p, _, _ in noisy._process(noisy_context, 5 * PERIOD).points]
    np.testing.assert_array_equal(a, b)


def test_recorded_errors_are_resampled_per_region(mannequin, camera):
    errors = RecordedErrors({"hands": np.array([[0.0, 0.0, 0.5]])})
    exact, exact_context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION)
    truth = {r: p for r, p, _, _ in exact._process(exact_context, 0.0).points}
    noisy, context = _oracle(mannequin, camera, Method.BODY_PART_SEGMENTATION, errors)
    for region, p_W, _, _ in noisy._process(context, 0.0).points:
        e = camera.X_WC.inverse().rotation().multiply(p_W - truth[region])
        np.testing.assert_allclose(e, [0.0, 0.0, 0.5], atol=1e-9)


def test_pose_reports_face_and_abdomen_at_neighbour_keypoints(mannequin, camera):
    pose, context = _oracle(mannequin, camera, Method.POSE_ESTIMATION)
    regions = {p[0] for p in pose._process(context, 0.0).points}
    assert {BodyRegion.FACE, BodyRegion.ABDOMEN} <= regions


def test_dropouts_and_an_empty_view(mannequin, camera):
    dropping, context = _oracle(mannequin, camera, Method.BODY_RECOGNITION, dropout=1.0)
    assert dropping._process(context, 0.0).status is PerceptionStatus.FAILED
    oracle, context = _oracle(mannequin, camera, Method.BODY_RECOGNITION)
    behind = pose_vector(mannequin.plant, mannequin.instance, base_x=-3.0, base_y=-3.0)
    oracle.GetInputPort("human_position").FixValue(context, behind)
    assert oracle._process(context, 0.0).status is PerceptionStatus.NO_PERSON
