"""Tests of the RGB-D camera: its D435i-like intrinsics, the depth-noise model, the Drake sensor."""

from __future__ import annotations

import os

import numpy as np
import pytest
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import ImageDepth32F

from hrsf_drake.camera_config import (
    CameraConfig, DepthNoiseConfig, apply_depth_noise, d435i_depth_rms,
    frame_rng, load_camera_config)
from hrsf_drake.cell_model import add_robot_and_cell
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.camera import add_camera, ensure_renderer
from hrsf_drake.perception import extraction
from hrsf_drake.systems.depth_noise import DepthNoise


def test_d435i_colour_intrinsics_at_its_resolutions():
    k = CameraConfig().intrinsics()
    assert (k.width, k.height) == (424, 240)
    assert k.fx == k.fy == pytest.approx(308.58, abs=0.01)
    assert (k.cx, k.cy) == (211.5, 119.5)
    fov_x, fov_y = k.fov_degrees()
    assert fov_y == pytest.approx(42.5) and fov_x == pytest.approx(69.0, abs=0.5)  # 69 x 42.5
    # The factory values of reference_numbers.md section 5: fx 607-615 at 640 x 480,
    # 905-927 at 1280 x 720.
    assert 600 < CameraConfig(width=640, height=480).intrinsics().fx < 620
    assert 905 < CameraConfig(width=1280, height=720).intrinsics().fx < 930
    assert CameraConfig(focal=500.0, center_x=100.0).intrinsics().fx == 500.0


def test_projection_round_trip():
    k = CameraConfig().intrinsics()
    p = np.array([[0.3, -0.2, 2.5], [-1.0, 0.5, 6.0]])
    uv = k.project(p)
    np.testing.assert_allclose(k.backproject(uv[:, 0], uv[:, 1], p[:, 2]), p, atol=1e-12)
    np.testing.assert_allclose(k.project([[0, 0, 3.0]]), [[k.cx, k.cy]])
    half = k.scaled(0.5)
    assert (half.width, half.height, half.cx) == (212, 120, 105.5)


def test_config_errors_name_the_field():
    with pytest.raises(ConfigError, match="renderer"):
        load_camera_config(text="{renderer: opengl}")
    with pytest.raises(ConfigError, match="depth_noise.subpixel"):
        load_camera_config(text="{depth_noise: {subpixel: -1}}")
    with pytest.raises(ConfigError, match="fpss"):
        load_camera_config(text="{fpss: 30}")
    config = load_camera_config(text="{fps: 15, depth_noise: {enabled: true, seed: 3}}")
    assert config.fps == 15 and config.depth_noise.enabled and config.depth_noise.seed == 3


def test_rms_formula_matches_the_reference_numbers():
    # reference_numbers.md section 5: at 848 x 480 (f = 424 px), subpixel 0.08, B = 50 mm:
    # 3.8 mm at 1 m, 15 mm at 2 m, 34 mm at 3 m.
    np.testing.assert_allclose(d435i_depth_rms([1.0, 2.0, 3.0]), [0.0038, 0.0151, 0.034], atol=3e-4)
    assert DepthNoiseConfig().rms(2.0) == pytest.approx(4 * 0.08 / (424 * 0.05))


def test_depth_noise_statistics_holes_and_seed():
    noise = DepthNoiseConfig(enabled=True, hole_fraction=0.02, depth_unit=0.0)
    depth = np.full((200, 300), 2.0, dtype=np.float32)
    depth[:, 150:] = 4.0  # a depth step
    out = apply_depth_noise(depth, noise, frame_rng(0, 7))
    left = out[:, :140][out[:, :140] > 0]
    right = out[:, 160:][out[:, 160:] > 0]
    assert np.std(left - 2.0) == pytest.approx(noise.rms(2.0), rel=0.05)
    assert np.std(right - 4.0) == pytest.approx(noise.rms(4.0), rel=0.05)
    assert abs(np.mean(left - 2.0)) < 1e-3
    holes = np.mean(out[:, :140] == 0)
    assert 0.015 < holes < 0.025
    # Holes at the step: about half of the pixels on either side of it.
    assert 0.3 < np.mean(out[:, 149:151] == 0) < 0.7
    np.testing.assert_array_equal(out, apply_depth_noise(depth, noise, frame_rng(0, 7)))
    assert not np.array_equal(out, apply_depth_noise(depth, noise, frame_rng(0, 8)))
    # Invalid pixels stay invalid; the depth unit rounds to mm.
    depth[0, 0], depth[0, 1] = np.inf, 0.0
    out = apply_depth_noise(depth, DepthNoiseConfig(enabled=True), frame_rng(1, 0))
    assert np.isinf(out[0, 0]) and out[0, 1] == 0
    valid = out[out > 0][:1000]
    np.testing.assert_allclose(valid * 1000, np.round(valid * 1000), atol=2e-3)
    assert np.array_equal(apply_depth_noise(depth, DepthNoiseConfig(), frame_rng(1, 0)), depth)


def test_depth_noise_system_is_a_pure_function_of_seed_and_frame():
    system = DepthNoise(DepthNoiseConfig(enabled=True, seed=5), width=8, height=6, fps=30)
    context = system.CreateDefaultContext()
    image = ImageDepth32F(8, 6)
    image.mutable_data[:] = 3.0
    system.get_input_port().FixValue(context, image)
    a = system.get_output_port().Eval(context).data.copy()
    b = system.get_output_port().Eval(context).data.copy()
    np.testing.assert_array_equal(a, b)
    assert not np.all(a == 3.0)
    context.SetTime(1 / 30)
    assert not np.array_equal(a, system.get_output_port().Eval(context).data)


def _camera_scene(config: CameraConfig, sphere_at=None):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    add_robot_and_cell(plant)
    if sphere_at is not None:
        plant.RegisterVisualGeometry(plant.world_body(), RigidTransform(sphere_at), Sphere(0.05),
                                     "probe", np.array([1.0, 0.0, 1.0, 1.0]))
    plant.Finalize()
    camera = add_camera(builder, plant, scene_graph, config)
    diagram = builder.Build()
    return plant, camera, diagram, diagram.CreateDefaultContext()


def test_rendered_sphere_lands_where_the_intrinsics_project_it():
    config = CameraConfig(width=160, height=120, depth_noise=DepthNoiseConfig(enabled=False))
    probe = CameraConfig().intrinsics()  # only for the direction: the optical axis
    plant0, camera0, _, context0 = _camera_scene(config)
    X_WC = plant0.GetFrameByName("camera_mount").CalcPoseInWorld(
        plant0.GetMyContextFromRoot(context0))
    # A sphere 2 m along the camera's ray through pixel (100.0, 30.0).
    k = config.intrinsics()
    p_C = k.backproject([100.0], [30.0], [2.0])[0]
    p_W = X_WC.multiply(p_C)
    _, camera, _, context = _camera_scene(config, sphere_at=p_W)
    sensor_context = camera.sensor.GetMyContextFromRoot(context)
    depth = camera.depth_image.Eval(sensor_context).data[:, :, 0]
    without = camera0.depth_image.Eval(camera0.sensor.GetMyContextFromRoot(context0)).data[:, :, 0]
    near = depth != without  # the sphere's pixels
    rows, cols = np.nonzero(near)
    assert len(rows) > 10
    # The sphere's silhouette is symmetric about its centre's projection.
    assert np.mean(cols) == pytest.approx(100.0, abs=0.3)
    assert np.mean(rows) == pytest.approx(30.0, abs=0.3)
    # The nearest pixel's back-projection is on the sphere, 5 cm towards the camera.
    i = np.argmin(np.where(near, depth, np.inf))
    r, c = np.unravel_index(i, depth.shape)
    q_W = extraction.to_world(k.backproject([c], [r], [depth[r, c]]), X_WC.GetAsMatrix4())[0]
    assert np.linalg.norm(q_W - p_W) == pytest.approx(0.05, abs=0.004)
    assert probe.width == 424  # the default camera is not changed by the test's config
    assert camera.renderer_name == "vtk" and camera.depth_noise is None


def test_add_camera_with_noise():
    plant, camera, diagram, context = _camera_scene(
        CameraConfig(width=64, height=48, depth_noise=DepthNoiseConfig(enabled=True)))
    assert camera.depth_noise is not None
    noisy = camera.depth_image.Eval(camera.depth_noise.GetMyContextFromRoot(context))
    assert noisy.width() == 64 and noisy.height() == 48



def test_the_gl_renderer_without_a_display_or_xvfb_is_a_clear_error(monkeypatch):
    from pydrake.geometry import SceneGraph

    from hrsf_drake import display
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(display, "XVFB", "no-such-xvfb-binary")
    assert display.ensure_x_display() is None and "DISPLAY" not in os.environ
    with pytest.raises(RuntimeError, match="no X display .* Xvfb"):
        ensure_renderer(SceneGraph(), "gl")
    # "auto" without a display is VTK, and never starts an X server.
    monkeypatch.setattr(display, "XVFB", "Xvfb")
    assert ensure_renderer(SceneGraph(), "auto") == "vtk" and "DISPLAY" not in os.environ
