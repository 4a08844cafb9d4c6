"""Tests of the trained perception networks (models/perception/*.pt), their loading, and the
Perception system in a Diagram."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import io
import math

import numpy as np
import pytest
import torch
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake import mannequin
from hrsf_drake.camera_config import CameraConfig, DepthNoiseConfig
from hrsf_drake.cell_model import add_robot_and_cell
from hrsf_drake.diagrams.camera import add_camera
from hrsf_drake.diagrams.perception import add_perception
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.perception import evaluation, weights
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.methods import PAPER_METHODS, Method
from hrsf_drake.perception.networks import PerceptionNet
from hrsf_drake.perception.scene_sampling import IIWA_HOME, SceneSample, WorkerSample
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.systems.image_playback import ImagePlayback
from hrsf_drake.systems.perception import Perception

# The errors the trained methods must stay within on the test frames (m): for the whole-body
# methods the distance of their point to the true closest visible point; for the part methods the
# median over the regions found of the distance to the region's true point, and how many regions
# (of those visible) they must find. An untrained network fails these.
WHOLE_BODY_TOLERANCE = 0.35
PART_TOLERANCE = 0.15
# The pose network sees 17 keypoints, which stand for fewer regions than the part network labels,
# and its weak keypoints (score < 0.3) are dropped: it must find fewer of the visible regions.
MIN_REGION_FRACTION = {Method.POSE_ESTIMATION: 0.4, Method.BODY_PART_SEGMENTATION: 0.6}


def _scene_samples(scene: RenderScene):
    """Two frames: standing at 3.3 m facing the camera, reaching at 4.3 m, robot at home (in front of
    the table: the camera stands 1.6 m behind the robot)."""
    p_WC = scene.X_WC.translation()
    samples = []
    for distance, pose, yaw_offset in ((3.3, {}, 0.0),
                                       (4.3, {"shoulder_right_flexion": 1.3,
                                              "elbow_right": 0.3}, 0.4)):
        x = p_WC[0] + distance * math.cos(scene.view_yaw + 0.12)
        y = p_WC[1] + distance * math.sin(scene.view_yaw + 0.12)
        joints = dict(pose, base_x=x, base_y=y, base_yaw=scene.view_yaw + math.pi + yaw_offset)
        samples.append(SceneSample(WorkerSample("standing", joints, distance, None), IIWA_HOME,
                                   (0.55, 0.56, 0.58, 1.0)))
    return samples


@pytest.fixture(scope="module")
def frames():
    scene = RenderScene(CameraConfig())
    result = []
    for sample in _scene_samples(scene):
        frame = scene.render(sample)
        truth = evaluation.Truth(frame.closest_W, frame.keypoints.p_W, frame.keypoints.visible,
                                 frame.hull, frame.X_WC, "standing", "standing",
                                 sample.worker.distance)
        result.append((frame, truth))
    return scene, result


def _within_tolerance(method: Method, runner: PerceptionMethod, frames) -> tuple[bool, str]:
    """Whole body: each frame's point within WHOLE_BODY_TOLERANCE. Parts: each frame finds
    MIN_REGION_FRACTION of its visible regions, and the median error over all the regions found in
    the frames is within PART_TOLERANCE (one frame's 9 to 12 regions, under depth noise, give a
    median that moves by a few cm between two equally good networks)."""
    pooled = []
    for frame, truth in frames:
        _, extracted, _ = runner.run(frame.color, frame.depth, frame.hull, frame.known_mask)
        comparisons = evaluation.compare_frame(method, extracted.points, False, truth)
        errors = [np.linalg.norm(c.error_C) for c in comparisons if not c.failed]
        if not method.per_region:
            if len(errors) != 1 or errors[0] > WHOLE_BODY_TOLERANCE:
                return False, f"whole-body errors {errors}"
            continue
        found = len(errors) / max(len(comparisons), 1)
        if found < MIN_REGION_FRACTION[method]:
            return False, f"found {found:.2f} of the regions"
        pooled += errors
    if method.per_region and np.median(pooled) > PART_TOLERANCE:
        return False, f"median error {np.median(pooled):.3f} m over {len(pooled)} regions"
    return True, ""


@pytest.mark.parametrize("method", PAPER_METHODS, ids=lambda m: m.value)
def test_trained_method_finds_the_worker_and_an_untrained_one_does_not(method, frames):
    scene, rendered = frames
    model = weights.load_model(method=method)
    assert model.metadata["validation"]  # scores are stored with the weights
    runner = PerceptionMethod(method, scene.intrinsics, scene.X_WC, model=model)
    ok, why = _within_tolerance(method, runner, rendered)
    assert ok, f"trained {method.value}: {why}"
    torch.manual_seed(0)
    untrained = weights.LoadedModel(method, PerceptionNet(method).eval(), model.metadata,
                                    model.path)
    ok, _ = _within_tolerance(method, PerceptionMethod(method, scene.intrinsics, scene.X_WC,
                                                       model=untrained), rendered)
    assert not ok, f"an untrained {method.value} network passed the accuracy check"


def test_committed_weights_are_small_and_documented():
    total = 0.0
    for method in PAPER_METHODS:
        path = weights.default_weights_path(method)
        model = weights.load_model(path, method)
        size = weights.file_size_mb(path)
        total += size
        assert size < 2.0
        meta = model.metadata
        assert meta["command"].startswith("python sims/train_perception.py")
        assert isinstance(meta["seed"], int) and meta["input_size"] == [424, 240]
        key = {"body_recognition": "ap50", "body_segmentation": "mask_iou",
               "pose_estimation": "pck@0.1", "body_part_segmentation": "part_miou"}[method.value]
        assert 0 < meta["validation"][key] <= 1
    assert total < 8.0


def test_bad_weights_files_give_clear_errors(tmp_path):
    good = weights.default_weights_path(Method.POSE_ESTIMATION)
    with pytest.raises(weights.WeightsError, match="no perception weights"):
        weights.load_model(tmp_path / "missing.pt", Method.POSE_ESTIMATION)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a torch file at all")
    with pytest.raises(weights.WeightsError, match="corrupt or not a torch"):
        weights.load_model(garbage)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[:5000])
    with pytest.raises(weights.WeightsError, match="corrupt"):
        weights.load_model(truncated)
    with pytest.raises(weights.WeightsError, match="holds weights for pose_estimation"):
        weights.load_model(good, Method.BODY_SEGMENTATION)
    payload = torch.load(good, weights_only=True)

    def write(name, data):
        path = tmp_path / name
        buffer = io.BytesIO()
        torch.save(data, buffer)
        path.write_bytes(buffer.getvalue())
        return path

    tampered = dict(payload, state_dict=dict(payload["state_dict"]))
    key = next(k for k in tampered["state_dict"] if k.endswith("weight"))
    tampered["state_dict"][key] = tampered["state_dict"][key] + 1.0
    with pytest.raises(weights.WeightsError, match="checksum"):
        weights.load_model(write("tampered.pt", tampered))
    wider = dict(payload, arch=dict(payload["arch"], decoder=64))
    with pytest.raises(weights.WeightsError, match="do not fit the network"):
        weights.load_model(write("wider.pt", wider))
    with pytest.raises(weights.WeightsError, match="architecture version"):
        weights.load_model(write("old.pt", dict(payload, arch_version=0)))
    with pytest.raises(weights.WeightsError, match="not an HRSF-Drake perception weights"):
        weights.load_model(write("plain.pt", {"state_dict": payload["state_dict"]}))


def _perception_diagram(runner, frame, *, latency, connect_hull=True):
    builder = DiagramBuilder()
    playback = builder.AddSystem(ImagePlayback([frame.color], [frame.depth], 30.0))
    perception = builder.AddSystem(Perception(runner, frame_period=1 / 30, latency=latency,
                                              t_cap=0.0))
    builder.Connect(playback.GetOutputPort("color_image"), perception.GetInputPort("color_image"))
    builder.Connect(playback.GetOutputPort("depth_image"), perception.GetInputPort("depth_image"))
    if connect_hull:
        hull = builder.AddSystem(ConstantVectorSource(frame.hull))
        builder.Connect(hull.get_output_port(), perception.GetInputPort("hull"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    return simulator, perception, perception.GetMyContextFromRoot(simulator.get_context())


def test_perception_system_timing_and_output(frames):
    scene, rendered = frames
    frame, _ = rendered[0]
    runner = PerceptionMethod(Method.BODY_PART_SEGMENTATION, scene.intrinsics, scene.X_WC)
    simulator, perception, context = _perception_diagram(runner, frame, latency=0.1)
    port = perception.GetOutputPort("body_points")
    simulator.AdvanceTo(0.05)
    assert port.Eval(context) is None  # captured at 0, not released before 0.1
    simulator.AdvanceTo(0.12)
    out = port.Eval(context)
    assert out.capture_time == 0.0 and out.release_time == pytest.approx(0.1)
    assert out.status is PerceptionStatus.OK and out.problem() is None
    assert {p.region for p in out.points} and all(p.region is not None for p in out.points)
    assert dict(out.timings)["t_alg"] > 0
    # The busy pipeline skipped the frames at 1/30 and 2/30: the next one is captured at 0.1.
    simulator.AdvanceTo(0.21)
    assert port.Eval(context).capture_time == pytest.approx(0.1)
    assert perception.frames_processed(context) == 3  # captured at 0, 0.1 and 0.2


def test_perception_system_fails_safe(frames):
    scene, rendered = frames
    frame, _ = rendered[0]
    runner = PerceptionMethod(Method.POSE_ESTIMATION, scene.intrinsics, scene.X_WC)

    def broken(color):
        raise RuntimeError("inference exploded")

    runner.detector.forward = broken
    simulator, perception, context = _perception_diagram(runner, frame, latency=0.05)
    simulator.AdvanceTo(0.06)
    out = perception.GetOutputPort("body_points").Eval(context)
    assert out.status is PerceptionStatus.FAILED and "inference exploded" in out.message
    assert out.problem() is not None and out.release_time == pytest.approx(0.05)
    # An unconnected hull input fails safe as well.
    runner = PerceptionMethod(Method.POSE_ESTIMATION, scene.intrinsics, scene.X_WC)
    simulator, perception, context = _perception_diagram(runner, frame, latency=0.05,
                                                         connect_hull=False)
    simulator.AdvanceTo(0.06)
    assert perception.GetOutputPort("body_points").Eval(context).status is \
        PerceptionStatus.FAILED


def test_measured_latency_is_the_real_processing_time(frames):
    scene, rendered = frames
    frame, _ = rendered[0]
    runner = PerceptionMethod(Method.BODY_SEGMENTATION, scene.intrinsics, scene.X_WC)
    simulator, perception, context = _perception_diagram(runner, frame, latency=None)
    simulator.AdvanceTo(1.0)
    out = perception.GetOutputPort("body_points").Eval(context)
    timings = dict(out.timings)
    assert out.release_time - out.capture_time == pytest.approx(
        timings["t_cap"] + timings["t_alg"] + timings["t_3d"])
    assert 0 < timings["t_alg"] < 1.0


def test_perception_with_the_rendering_camera_in_a_diagram(frames):
    """The builder path of the loop: plant -> SceneGraph -> RgbdSensor (with depth noise) ->
    Perception with the known-scene filter on the label image, the worker standing at 2.5 m; its
    point is near the truth."""
    scene, rendered = frames
    _, truth = rendered[0]
    builder = DiagramBuilder()
    # A discrete plant without gravity: the unactuated worker and robot hold their pose (a
    # continuous plant would integrate the falling mannequin's contacts for minutes).
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.01)
    cell = add_robot_and_cell(plant)
    worker = mannequin.add_mannequin(plant, scene_graph)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    camera = add_camera(builder, plant, scene_graph,
                        CameraConfig(depth_noise=DepthNoiseConfig(enabled=True)))
    hull = builder.AddSystem(ConstantVectorSource(truth.hull))
    perception = add_perception(builder, plant, camera, Method.BODY_SEGMENTATION,
                                hull=hull.get_output_port(), latency=0.05,
                                known=(cell.robot, cell.cell))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    sample = _scene_samples(scene)[0]
    plant.SetPositions(plant_context, cell.robot, sample.q_robot)
    plant.SetPositions(plant_context, worker,
                       mannequin.pose_vector(plant, worker, **sample.worker.joints))
    simulator.AdvanceTo(0.06)
    out = perception.GetOutputPort("body_points").Eval(perception.GetMyContextFromRoot(
        simulator.get_context()))
    assert out.status is PerceptionStatus.OK and out.problem() is None
    (point,) = out.points
    assert point.region is None
    assert np.linalg.norm(point.p_W - truth.closest_W[0]) < WHOLE_BODY_TOLERANCE


def test_inference_leaves_the_floating_point_state_as_it_found_it(frames):
    """The networks flush denormals for speed; Drake and everything else in the process must keep
    IEEE-754 subnormals afterwards."""
    scene, rendered = frames
    frame, _ = rendered[0]
    runner = PerceptionMethod(Method.BODY_SEGMENTATION, scene.intrinsics, scene.X_WC)
    runner.run(frame.color, frame.depth, frame.hull)
    tiny = np.array([2.2250738585072014e-308])  # the smallest normal double
    assert (tiny / 4)[0] > 0, "denormals are flushed to zero after inference"


# ONNX Runtime against torch (perception/onnx_backend.py): the raw outputs of each network on the
# rendered frames agree to this, relative to the largest output (at least 10; float32 rounding
# grows with the logits' size: up to 3.7e-5 at 32 for the retrained part network, 1.2e-5 at 11 for
# the pose network), and so do the detections.
ONNX_RELATIVE_TOLERANCE = 2e-6


def _denormals_flushed_here() -> bool:
    return float(np.float32(1e-39) * np.float32(1.0)) == 0.0


@pytest.mark.parametrize("method", PAPER_METHODS, ids=lambda m: m.value)
def test_onnxruntime_matches_torch_on_rendered_frames(method, frames):
    from hrsf_drake.perception import networks, onnx_backend

    scene, rendered = frames
    model = weights.load_model(method=method)
    runners = {backend: PerceptionMethod(method, scene.intrinsics, scene.X_WC, model=model,
                                         backend=backend) for backend in ("torch", "onnxruntime")}
    assert isinstance(runners["onnxruntime"].detector._onnx, onnx_backend.OnnxNetwork)
    assert runners["torch"].detector._onnx is None
    assert not _denormals_flushed_here()  # the session's option did not leak into this thread
    for frame, _ in rendered:
        x = networks.to_input(frame.color)
        with torch.inference_mode(), networks.denormals_flushed():
            reference = model.net(x).numpy()
        out = runners["onnxruntime"].detector._onnx(x).numpy()
        assert not _denormals_flushed_here()
        assert out.shape == reference.shape
        difference = float(np.abs(out - reference).max())
        print(f"{method.value}: max |onnxruntime - torch| = {difference:.2e} "
              f"(max |torch| = {np.abs(reference).max():.1f})")
        assert difference <= ONNX_RELATIVE_TOLERANCE * max(10.0, float(np.abs(reference).max()))
        # The same detections: regions, 3D points (to 0.1 mm) and depths.
        results = {b: r.run(frame.color, frame.depth, frame.hull, frame.known_mask)
                   for b, r in runners.items()}
        (_, torch_points, _), (_, onnx_points, _) = results["torch"], results["onnxruntime"]
        assert torch_points.detected == onnx_points.detected
        assert [p.region for p in torch_points.points] == [p.region for p in onnx_points.points]
        assert torch_points.points, "the frame must show detections to compare"
        for a, b in zip(torch_points.points, onnx_points.points):
            np.testing.assert_allclose(b.p_W, a.p_W, atol=1e-4)
            assert b.depth == pytest.approx(a.depth, abs=1e-4)


def test_inference_backend_choice_and_errors():
    from hrsf_drake.config_loading import ConfigError
    from hrsf_drake.perception import onnx_backend
    from hrsf_drake.sensor_config import PerceptionConfig

    assert onnx_backend.resolve_backend("auto") == "onnxruntime"  # installed with the project
    assert onnx_backend.resolve_backend("torch") == "torch"
    with pytest.raises(ValueError, match="unknown inference backend 'tensorrt'"):
        onnx_backend.resolve_backend("tensorrt")
    assert PerceptionConfig().backend == "auto"
    with pytest.raises(ConfigError, match="backend"):
        from hrsf_drake.scenario import load_scenario
        load_scenario(scenario_text="{perception: {backend: tensorflow}}")
    model = weights.load_model(method=Method.BODY_SEGMENTATION)
    network = onnx_backend.OnnxNetwork(model, threads=64)
    assert network.threads == onnx_backend.available_threads()  # capped at the CPUs
    with pytest.raises(ValueError, match="takes"):
        network(torch.zeros(1, 3, 32, 32))
