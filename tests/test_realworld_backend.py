"""The real-world pretrained backend (mediapipe's BlazePose and selfie segmentation on LiteRT):
its decoding, its methods in the Perception pipeline, and its model files."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import json
import math
import shutil
import socket

import cv2
import numpy as np
import pytest

from hrsf_drake import model_paths
from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.perception import blazepose, evaluation, litert_models, realworld, weights
from hrsf_drake.perception.extraction import KEYPOINT_NAMES, REGIONS
from hrsf_drake.perception.inference import PerceptionMethod, output_status
from hrsf_drake.perception.methods import REAL_WORLD_METHODS, Method, load_measured_presets
from hrsf_drake.perception.scene_sampling import IIWA_HOME, SceneSample, WorkerSample
from hrsf_drake.perception.types import PerceptionStatus


@pytest.fixture(scope="module")
def rendered():
    """Two rendered frames of the mannequin: standing at 3.3 m facing the camera, reaching out
    with the right arm at 4.3 m."""
    scene = RenderScene(CameraConfig())
    p_WC = scene.X_WC.translation()
    frames = []
    for distance, pose, yaw in ((3.3, {}, 0.0),
                                (4.3, {"shoulder_right_flexion": 1.3, "elbow_right": 0.3}, 0.4)):
        x = p_WC[0] + distance * math.cos(scene.view_yaw + 0.12)
        y = p_WC[1] + distance * math.sin(scene.view_yaw + 0.12)
        joints = dict(pose, base_x=x, base_y=y, base_yaw=scene.view_yaw + math.pi + yaw)
        sample = SceneSample(WorkerSample("standing", joints, distance, None), IIWA_HOME,
                             (0.55, 0.56, 0.58, 1.0))
        frame = scene.render(sample)
        truth = evaluation.Truth(frame.closest_W, frame.keypoints.p_W, frame.keypoints.visible,
                                 frame.hull, frame.X_WC, "standing", "standing", distance)
        frames.append((frame, truth))
    return scene, frames


@pytest.fixture(scope="module")
def pose_model():
    return blazepose.BlazePose()


def test_the_anchors_are_mediapipes_2254_and_nms_merges_overlaps():
    anchors = blazepose.ssd_anchors()
    assert anchors.shape == (2254, 2)
    assert np.allclose(anchors[0], [0.5 / 28, 0.5 / 28]) and np.allclose(anchors[-1], [6.5 / 7] * 2)
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60]], float)
    keypoints = np.zeros((3, 4, 2))
    keypoints[1] += 3.0
    merged = blazepose.weighted_nms(boxes, keypoints, np.array([0.9, 0.3, 0.6]))
    assert len(merged) == 2
    (box, kps, score), (far, _, far_score) = merged
    assert score == 0.9 and far_score == 0.6 and np.allclose(far, boxes[2])
    assert np.allclose(box, [0.25, 0, 10.25, 10]) and np.allclose(kps, 0.75)


def test_the_roi_is_rotated_so_that_the_body_stands_upright():
    upright = blazepose.PoseDetection(np.zeros(4), np.array([[100, 200], [100, 100], [0, 0],
                                                             [0, 0]], float), 1.0)
    roi = blazepose.detection_roi(upright)
    assert roi.rotation == pytest.approx(0.0) and roi.size == pytest.approx(250.0)
    lying = blazepose.PoseDetection(np.zeros(4), np.array([[100, 200], [200, 200], [0, 0],
                                                           [0, 0]], float), 1.0)
    roi = blazepose.detection_roi(lying)
    assert roi.rotation == pytest.approx(math.pi / 2)
    M = roi.crop_to_image(256)
    # The crop's centre is the ROI's centre; the crop's top (the head) lies towards keypoint 1.
    assert np.allclose(M[:, :2] @ [128, 128] + M[:, 2], [100, 200])
    top = M[:, :2] @ [128, 0] + M[:, 2]
    assert top[0] > 200 and top[1] == pytest.approx(200)


def test_blazepose_finds_the_rendered_person_with_its_keypoints_in_the_persons_box(
        rendered, pose_model):
    _, frames = rendered
    for frame, _ in frames:
        pose = pose_model(frame.color[:, :, :3].copy())
        assert pose is not None and pose.pose_score > 0.5
        x0, y0, x1, y1 = frame.box
        uv, scores = realworld.project_keypoints(pose)
        seen = scores >= realworld.THRESHOLDS["keypoint"]
        assert seen.sum() >= 12
        margin = 0.1 * max(x1 - x0, y1 - y0)
        inside = ((uv[:, 0] >= x0 - margin) & (uv[:, 0] <= x1 + margin)
                  & (uv[:, 1] >= y0 - margin) & (uv[:, 1] <= y1 + margin))
        assert inside[seen].all()
        # Left is the person's left in both: each keypoint nearer its own truth than its mirror's.
        truth = frame.keypoints.uv
        error = np.linalg.norm(uv - truth, axis=1)
        visible = frame.keypoints.visible & seen
        assert np.median(error[visible]) < 0.06 * (y1 - y0)
        i, j = KEYPOINT_NAMES.index("wrist_left"), KEYPOINT_NAMES.index("wrist_right")
        assert error[i] < np.linalg.norm(uv[i] - truth[j])


def test_the_mask_overlaps_the_true_person_mask(rendered):
    _, frames = rendered
    net = realworld.RealWorldNet()
    for frame, _ in frames:
        result = net(frame.color[:, :, :3].copy())
        mask, truth = result.mask_prob >= 0.5, frame.parts > 0
        assert (mask & truth).sum() / (mask | truth).sum() > 0.7


def test_the_selfie_model_alone_sees_the_near_person(rendered):
    _, frames = rendered
    frame = frames[0][0]
    prob = realworld.RealWorldNet().selfie_model(2)(frame.color[:, :, :3].copy())
    mask, truth = prob >= 0.5, frame.parts > 0
    assert (mask & truth).sum() / (mask | truth).sum() > 0.5


@pytest.mark.parametrize("method", REAL_WORLD_METHODS, ids=lambda m: m.value)
def test_each_real_world_method_runs_in_the_pipeline_offline(method, rendered, monkeypatch):
    def no_network(*args, **kwargs):
        raise AssertionError("the real-world backend opened a socket")

    monkeypatch.setattr(socket, "socket", no_network)
    monkeypatch.setattr(socket, "create_connection", no_network)
    scene, frames = rendered
    model = weights.load_model(method=method)
    assert model.path == litert_models.models_folder()
    runner = PerceptionMethod(method, scene.intrinsics, scene.X_WC, model=model, backend="torch")
    assert runner.detector.backend == "litert"
    for frame, truth in frames:
        prediction, extracted, _ = runner.run(frame.color, frame.depth, frame.hull,
                                              frame.known_mask)
        assert output_status(extracted)[0] is PerceptionStatus.OK
        comparisons = evaluation.compare_frame(method, extracted.points, False, truth)
        errors = [np.linalg.norm(c.error_C) for c in comparisons if not c.failed]
        if method.per_region:
            assert len(errors) >= 0.6 * len(comparisons) and np.median(errors) < 0.15
        else:
            assert len(errors) == 1 and errors[0] < 0.2
            x0, y0, x1, y1 = prediction.boxes[0]
            tx0, ty0, tx1, ty1 = frame.box
            assert x0 <= tx0 + 10 and y0 <= ty0 + 10 and x1 >= tx1 - 10 and y1 >= ty1 - 10


def test_the_part_map_labels_most_person_pixels_with_their_true_region(rendered, pose_model):
    _, frames = rendered
    for frame, _ in frames:
        pose = pose_model(frame.color[:, :, :3].copy())
        truth = frame.parts
        parts = realworld.part_map(pose, truth > 0)
        person = truth > 0
        assert (parts[person] > 0).all() and not parts[~person].any()
        assert np.mean(parts[person] == truth[person]) > 0.7
        found = {REGIONS[i - 1] for i in np.unique(parts[person])}
        assert len(found) >= 10


def test_nobody_in_an_empty_image_and_a_mask_without_a_pose_fails():
    empty = np.full((240, 424, 3), 128, np.uint8)
    for net in (realworld.RealWorldNet(), realworld.RealWorldNet(selfie_fallback=True)):
        result = net(empty)
        assert result.pose is None and not (result.mask_prob >= 0.5).any()
    spec = Method.REALWORLD_BODY_PART_SEGMENTATION.spec
    prob = np.zeros((240, 424), np.float32)
    prob[50:150, 200:240] = 0.9
    prediction = spec.decode(realworld.RealWorldResult(None, prob), (240, 424), (0, 0),
                             spec_thresholds())
    assert not prediction.parts.any()
    depth = np.full((240, 424), 3.0, np.float32)
    scene = RenderScene(CameraConfig())
    extracted = spec.extract(prediction, depth, scene.intrinsics, scene.X_WC.GetAsMatrix4(),
                             np.array([0, 1, 0, 1, 0, 1.0]), d_thres=0.5, d_max=8.0,
                             keypoint_threshold=0.5, window=10)
    assert output_status(extracted)[0] is PerceptionStatus.FAILED


def spec_thresholds():
    from hrsf_drake.perception.method_specs.base import Thresholds

    return Thresholds.from_metadata({"thresholds": realworld.THRESHOLDS})


def test_a_real_photograph_of_a_person(pose_model):
    """matplotlib's sample photograph of Grace Hopper (a U.S. Navy portrait, public domain): the
    face's landmarks in the face, the shoulders below and either side of it."""
    import matplotlib.cbook

    path = matplotlib.cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)
    image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    pose = pose_model(image)
    assert pose is not None
    nose, (left_eye, right_eye) = pose.landmark("nose")[0], (pose.landmark("left_eye")[0],
                                                            pose.landmark("right_eye")[0])
    # Her face in the 512 x 600 photograph spans about x 180-340, y 150-320.
    for point in (nose, left_eye, right_eye):
        assert 180 < point[0] < 340 and 150 < point[1] < 320
    assert left_eye[0] > nose[0] > right_eye[0]  # her left is the image's right
    left, right = pose.landmark("left_shoulder")[0], pose.landmark("right_shoulder")[0]
    assert left[0] > 340 and right[0] < 180 and min(left[1], right[1]) > 320
    mask = pose.mask_prob(image.shape[:2]) >= 0.5
    assert mask[int(nose[1]), int(nose[0])] and not mask[40, 20]  # the face; the flag's corner


def test_a_missing_or_broken_model_file_is_named(tmp_path, monkeypatch):
    with pytest.raises(litert_models.RealWorldModelError, match="pose_detection.tflite"):
        blazepose.BlazePose(tmp_path)
    (tmp_path / "pose_detection.tflite").write_bytes(b"not a flatbuffer" * 64)
    with pytest.raises(litert_models.RealWorldModelError,
                       match=r"pose_detection.tflite is not a valid TFLite model"):
        blazepose.BlazePose(tmp_path)
    # A model in place of another: the selfie model where the landmark model should be.
    shutil.copy(litert_models.models_folder() / "pose_detection.tflite", tmp_path)
    shutil.copy(litert_models.models_folder() / "selfie_segmentation.tflite",
                tmp_path / "pose_landmark_full.tflite")
    with pytest.raises(litert_models.RealWorldModelError,
                       match="pose_landmark_full.tflite: output 'Identity' is None"):
        blazepose.BlazePose(tmp_path)
    # A packaged file that is not what was shipped.
    packaged = tmp_path / "packaged"
    shutil.copytree(litert_models.models_folder(), packaged)
    data = (packaged / "selfie_segmentation.tflite").read_bytes()
    (packaged / "selfie_segmentation.tflite").write_bytes(data[:-10])
    monkeypatch.setattr(litert_models, "models_folder", lambda: packaged)
    with pytest.raises(litert_models.RealWorldModelError,
                       match="selfie_segmentation.tflite is corrupt.*SHA-256"):
        weights.load_model(method=Method.REALWORLD_BODY_SEGMENTATION)


def test_the_real_world_methods_have_measured_presets():
    presets = load_measured_presets()
    for method in REAL_WORLD_METHODS:
        preset = presets[method]
        assert preset.max_latency > 0.05 and all(b > 0 for b in preset.error_bound)


def test_merging_new_methods_keeps_the_other_rows_and_refuses_other_settings(tmp_path):
    from conftest import load_sim

    merge = load_sim("perception_merge")
    committed = model_paths.models_dir() / "perception"
    into, new = tmp_path / "into", tmp_path / "new"
    into.mkdir()
    new.mkdir()
    old = json.loads((committed / "latency.json").read_text())
    shutil.copy(committed / "latency.json", into)
    row = dict(old["methods"]["realworld_pose_estimation"], latency_max=9.5)
    fresh = dict(old, methods={"realworld_pose_estimation": row},
                 inference_benchmark={"realworld_pose_estimation": {}})
    (new / "latency.json").write_text(json.dumps(fresh))
    merge.run(new, into)
    merged = json.loads((into / "latency.json").read_text())
    assert list(merged["methods"]) == [m.value for m in Method]
    assert merged["methods"]["realworld_pose_estimation"]["latency_max"] == 9.5
    for name, value in old["methods"].items():
        if name != "realworld_pose_estimation":
            assert merged["methods"][name] == value
    assert "| 9500 |" in (into / "latency.md").read_text()
    (new / "latency.json").write_text(json.dumps(dict(fresh, sim_time=1.0)))
    with pytest.raises(ValueError, match="latency.json: sim_time differs"):
        merge.run(new, into)
