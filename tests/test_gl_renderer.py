"""RenderEngineGl (under a private Xvfb where no display is set) against RenderEngineVtk on the same
frames: the images the networks see are close enough that their detections agree.

The frames are rendered in a subprocess: an X server started inside the test process would turn the
loop camera's renderer "auto" into GL for the tests after this one, in a process whose VTK engines
have already rendered on EGL (diagrams/camera.py, `vtk_params`). In the subprocess VTK renders first
on purpose: with a display set it runs on GLX, and RenderEngineGl still works after it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from types import SimpleNamespace

import numpy as np
import pytest

from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.perception import evaluation
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.methods import PAPER_METHODS

RENDER = r"""
import sys
import numpy as np
sys.path.insert(0, sys.argv[2])
from hrsf_drake import display
assert display.ensure_x_display(), "no X display"
from test_perception_models import _scene_samples
from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.diagrams.render_scene import RenderScene
scenes = {r: RenderScene(CameraConfig(), renderer=r) for r in ("vtk", "gl")}
arrays = {}
for r, scene in scenes.items():
    assert scene.camera.renderer_name == r
    for i, sample in enumerate(_scene_samples(scene)):
        frame = scene.render(sample)
        for key in ("color", "depth", "known_mask", "hull", "closest_W"):
            arrays[f"{r}_{i}_{key}"] = getattr(frame, key)
        arrays[f"{r}_{i}_kp_W"] = frame.keypoints.p_W
        arrays[f"{r}_{i}_kp_visible"] = frame.keypoints.visible
        arrays[f"{r}_{i}_distance"] = sample.worker.distance
arrays["X_WC"] = scenes["vtk"].X_WC.GetAsMatrix4()
np.savez(sys.argv[1], **arrays)
"""

# The networks' errors against the truth may differ between the renderers by this much (m, the
# median over the two frames' targets; measured per frame: up to 0.04 m at 4.3 m with the networks
# before the retraining, 0.067 m with the retrained pose network, where a region of a few pixels
# that changes moves its closest point; the methods' error bounds are 0.1-0.4 m).
ERROR_TOLERANCE = 0.05


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    if not os.environ.get("DISPLAY") and shutil.which("Xvfb") is None:
        pytest.skip("RenderEngineGl needs an X display or Xvfb")
    out = tmp_path_factory.mktemp("gl") / "frames.npz"
    subprocess.run([sys.executable, "-c", RENDER, str(out), str(Path(__file__).parent)],
                   check=True, timeout=300)
    return dict(np.load(out))


def _frames(data, renderer: str):
    """(frame, truth) pairs of one renderer, as test_perception_models' accuracy check takes them."""
    result = []
    for i in range(2):
        get = lambda key: data[f"{renderer}_{i}_{key}"]  # noqa: E731
        frame = SimpleNamespace(color=get("color"), depth=get("depth"), hull=get("hull"),
                                known_mask=get("known_mask"))
        truth = evaluation.Truth(get("closest_W"), get("kp_W"), get("kp_visible"), get("hull"),
                                 data["X_WC"], "standing", "standing", float(get("distance")))
        result.append((frame, truth))
    return result


def test_gl_and_vtk_images_of_a_frame_agree(frames):
    data = frames
    for i in range(2):
        vtk, gl = (data[f"{r}_{i}_color"].astype(int) for r in ("vtk", "gl"))
        assert np.abs(vtk - gl).mean() < 2.0  # of 255; a different image would differ by tens
        depth_vtk, depth_gl = data[f"vtk_{i}_depth"], data[f"gl_{i}_depth"]
        assert np.mean(np.isfinite(depth_vtk) == np.isfinite(depth_gl)) > 0.999
        both = np.isfinite(depth_vtk) & np.isfinite(depth_gl)
        assert np.median(np.abs(depth_vtk[both] - depth_gl[both])) < 1e-4
        assert np.mean(data[f"vtk_{i}_known_mask"] == data[f"gl_{i}_known_mask"]) > 0.999


@pytest.mark.parametrize("method", PAPER_METHODS, ids=lambda m: m.value)
def test_the_networks_are_as_accurate_on_gl_images_as_on_vtk_images(method, frames):
    from test_perception_models import _within_tolerance

    data = frames
    runner = PerceptionMethod(method, CameraConfig().intrinsics(), data["X_WC"])
    by_renderer = {r: _frames(data, r) for r in ("vtk", "gl")}
    for renderer, rendered in by_renderer.items():
        ok, why = _within_tolerance(method, runner, rendered)
        assert ok, f"{method.value} on {renderer} images: {why}"
    pooled = {"vtk": [], "gl": []}
    for (vtk, truth), (gl, _) in zip(by_renderer["vtk"], by_renderer["gl"]):
        errors = {}
        for name, frame in (("vtk", vtk), ("gl", gl)):
            _, extracted, _ = runner.run(frame.color, frame.depth, frame.hull, frame.known_mask)
            errors[name] = {c.target: float(np.linalg.norm(c.error_C)) for c in
                            evaluation.compare_frame(method, extracted.points, False, truth)
                            if not c.failed}
            pooled[name] += errors[name].values()
        assert len(errors["vtk"].keys() ^ errors["gl"].keys()) <= 1  # targets found by one only
    # The median over both frames' targets (one frame's 9 to 12 regions give a median that moves
    # by several cm when one region's closest point moves).
    medians = {name: float(np.median(e)) for name, e in pooled.items()}
    print(f"{method.value}: median error vtk {medians['vtk']:.3f} m, gl {medians['gl']:.3f} m")
    assert abs(medians["gl"] - medians["vtk"]) <= ERROR_TOLERANCE
