"""`python -m hrsf_drake.perception.detect`: any method on colour photographs, its output format
(a stable interface: argparse choices, `--json` with `person_found` and `boxes`), overlays and
errors."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import json
import math
import subprocess
import sys

import cv2
import numpy as np
import pytest

from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.perception import detect
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.scene_sampling import IIWA_HOME, SceneSample, WorkerSample


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    """A rendered worker at 3 m, saved as a photograph larger than the camera's frame (padded
    left and right by 24 pixels, so that the letterbox has to undo a scale and an offset), and the same scene
    without the worker."""
    folder = tmp_path_factory.mktemp("photos")
    scene = RenderScene(CameraConfig())
    p_WC = scene.X_WC.translation()
    x = p_WC[0] + 3.0 * math.cos(scene.view_yaw + 0.1)
    y = p_WC[1] + 3.0 * math.sin(scene.view_yaw + 0.1)
    joints = dict(base_x=x, base_y=y, base_yaw=scene.view_yaw + math.pi)
    floor = (0.55, 0.56, 0.58, 1.0)
    with_worker = scene.render(SceneSample(WorkerSample("standing", joints, 3.0, None),
                                           IIWA_HOME, floor))
    empty = scene.render(SceneSample(None, IIWA_HOME, floor))
    paths = {}
    for name, frame in (("worker", with_worker), ("empty", empty)):
        big = cv2.resize(frame.color, (848, 480), interpolation=cv2.INTER_LINEAR)
        big = cv2.copyMakeBorder(big, 0, 0, 24, 24, cv2.BORDER_REPLICATE)
        paths[name] = folder / f"{name}.png"
        cv2.imwrite(str(paths[name]), big[:, :, ::-1])
    truth = with_worker.box * 2 + [24, 0, 24, 0]
    return paths, truth


def test_letterbox_round_trips_pixels():
    photo = np.zeros((300, 200, 3), np.uint8)
    image, box = detect.letterbox(photo, (424, 240))
    assert image.shape == (240, 424, 3) and box.scale == pytest.approx(0.8)
    np.testing.assert_allclose(box.to_photo([[box.dx, box.dy], [box.dx + 160, box.dy + 240]]),
                               [[0, 0], [200, 300]])
    labels = np.zeros((240, 424), np.uint8)
    labels[box.dy:box.dy + 120, box.dx:box.dx + 80] = 3
    back = box.crop(labels)
    assert back.shape == (300, 200) and (back == 3).mean() == pytest.approx(0.25, abs=0.01)


@pytest.mark.parametrize("method", list(Method), ids=lambda m: m.value)
def test_every_method_finds_the_rendered_worker_in_photo_pixels(method, photos, tmp_path):
    paths, truth = photos
    results = detect.run(method, [str(paths["worker"])], overlay_dir=tmp_path)
    r = results[0]
    assert r["person_found"], r
    cx, cy = 0.5 * (truth[0] + truth[2]), 0.5 * (truth[1] + truth[3])
    if r["boxes"]:
        b = r["boxes"][0]
        # The box is in the photograph's pixels: it contains the person's centre.
        assert b[0] <= cx <= b[2] and b[1] <= cy <= b[3], (b, truth)
    for u, v, _ in r["keypoints"].values():
        assert truth[0] - 30 <= u <= truth[2] + 30 and truth[1] - 30 <= v <= truth[3] + 30
    overlay = cv2.imread(r["overlay"])
    assert overlay.shape[:2] == (480 + 16, 896)  # the photograph under the caption banner


def test_json_output_and_choices_through_the_command_line(photos):
    paths, _ = photos
    help_text = subprocess.run([sys.executable, "-m", "hrsf_drake.perception.detect", "--help"],
                               capture_output=True, text=True, check=True).stdout
    assert "{" + ",".join(m.value for m in Method) + "}" in help_text
    out = subprocess.run([sys.executable, "-m", "hrsf_drake.perception.detect", "--method",
                          "body_segmentation", "--json", str(paths["worker"]),
                          str(paths["empty"])], capture_output=True, text=True, check=True)
    results = json.loads(out.stdout)
    assert [r["image"] for r in results] == [str(paths["worker"]), str(paths["empty"])]
    assert results[0]["person_found"] is True and isinstance(results[0]["boxes"], list)
    assert results[1]["person_found"] is False and results[1]["boxes"] == []


def test_bad_images_give_clear_errors(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    for path, message in ((tmp_path / "missing.png", "no such image file"),
                          (bad, "not an image OpenCV can read")):
        done = subprocess.run([sys.executable, "-m", "hrsf_drake.perception.detect", "--method",
                               "pose_estimation", str(path)], capture_output=True, text=True)
        assert done.returncode == 2 and str(path) in done.stderr and message in done.stderr
