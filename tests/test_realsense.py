"""RealSense input without hardware: frames rendered by Drake, recorded with the SDK's software device
and recorder, played back through rs.pipeline into the study's Perception and safety chain; the
fail-safe paths (no depth, a dropped frame, a broken camera, no camera, an unreadable recording);
the extrinsics file."""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import csv
import json
import math

import numpy as np
import pytest

# A dependency (pyproject.toml) that imports only with Debian's libusb-1.0-0 (.ci/run installs it):
# a missing one fails here, never skips.
import pyrealsense2 as rs  # noqa: E402

from hrsf_drake import realsense_io as rio  # noqa: E402
from hrsf_drake.camera_config import CameraIntrinsics  # noqa: E402
from hrsf_drake.camera_extrinsics import CameraExtrinsics, load_extrinsics  # noqa: E402
from hrsf_drake.config_loading import ConfigError  # noqa: E402
from hrsf_drake.perception.methods import Method  # noqa: E402
from hrsf_drake.scenario import load_scenario  # noqa: E402
from hrsf_drake.diagrams.realsense_perception import (  # noqa: E402
    build_realsense_diagram, run_frames)
from hrsf_drake.diagrams.study_setup import prepare_study  # noqa: E402
from hrsf_drake.systems.image_playback import ImagePlayback  # noqa: E402
from hrsf_drake.systems.realsense_source import RealSenseSource  # noqa: E402
from hrsf_drake.systems.velocity_limiter import FailSafe  # noqa: E402

from conftest import SIMS, load_sim  # noqa: E402

sim = load_sim("realsense")
FRAMES = 10


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(filename=SIMS / "scenarios.yaml", scenario_name="quick")


@pytest.fixture(scope="module")
def setup(scenario):
    return prepare_study(scenario)


@pytest.fixture(scope="module")
def walk(scenario):
    """The rendered frames (a worker from 7 m to 2.6 m from the camera) and their recording."""
    return sim.render_walk(scenario, frames=FRAMES)


@pytest.fixture(scope="module")
def recording(tmp_path_factory, scenario):
    path = tmp_path_factory.mktemp("rec") / "walk.db3"
    return sim.write_rendered_recording(path, scenario=scenario, frames=FRAMES)


def _direct_records(setup, walk, method, fps, X_WC):
    """The rendered frames fed directly, as the camera delivers them (depth in its unit, the
    intrinsics in float32), with the camera pose `X_WC`."""
    images, intrinsics, _, home = walk
    source = ImagePlayback([c for c, _ in images], [rio.camera_depth(d) for _, d in images], fps)
    diagram = build_realsense_diagram(setup, method, source,
                                      intrinsics=rio.camera_intrinsics(intrinsics), X_WC=X_WC,
                                      fps=fps, posture=home)
    return run_frames(diagram, diagram.simulator(), len(images))


def _playback_records(setup, path, method, posture, count=None):
    stream = rio.open_recording(path)
    with stream:
        X_WC = load_extrinsics(sim.sibling(path, ".extrinsics.yaml")).X_WC()
        diagram = build_realsense_diagram(setup, method, RealSenseSource(stream),
                                          intrinsics=stream.intrinsics, X_WC=X_WC,
                                          fps=stream.fps, posture=posture)
        return run_frames(diagram, diagram.simulator(), count), stream


@pytest.mark.parametrize("method", list(Method), ids=lambda m: m.value)
def test_playback_gives_the_rendered_frames_regions_and_speed_caps(setup, walk, recording,
                                                                   scenario, method):
    fps = scenario.perception.camera.fps
    X_WC = load_extrinsics(recording["extrinsics"]).X_WC()
    np.testing.assert_allclose(X_WC.GetAsMatrix4(), walk[2].GetAsMatrix4(), atol=1e-12)
    direct = _direct_records(setup, walk, method, fps, X_WC)
    played, stream = _playback_records(setup, recording["recording"], method, walk[3])
    assert stream.skipped == 0
    assert stream.intrinsics == rio.camera_intrinsics(walk[1])
    assert len(played) == len(direct) == FRAMES
    for a, b in zip(direct, played):
        assert a.status == b.status == "OK", (a.index, a.message, b.message)
        assert [p[0] for p in a.points] == [p[0] for p in b.points], a.index
        for pa, pb in zip(a.points, b.points):
            np.testing.assert_array_equal(pa[1], pb[1])
            assert pa[2] == pb[2]
        np.testing.assert_array_equal(a.separation, b.separation)
        np.testing.assert_array_equal(a.terms["s_p"], b.terms["s_p"])
        assert (a.speed_cap, a.limiting_slot, a.fail_safe) == (
            b.speed_cap, b.limiting_slot, b.fail_safe), a.index
        assert b.image_time == pytest.approx(b.capture_time, abs=1e-6)
    caps = {r.speed_cap for r in direct}
    assert len(caps) >= 2, f"the walk should reach the worker's S_p: caps {caps}"


def test_recording_keeps_the_images_intrinsics_and_depth_scale(tmp_path):
    k = CameraIntrinsics(64, 48, 50.5, 51.25, 31.75, 23.5)
    rng = np.random.default_rng(3)
    frames = [(rng.integers(0, 256, (48, 64, 3), dtype=np.uint8),
               rng.uniform(0.2, 9.0, (48, 64)).astype(np.float32)) for _ in range(5)]
    frames[1][1][:4] = np.inf  # no return reads 0
    path = tmp_path / "random.db3"
    assert rio.write_recording(path, frames, k, fps=15) == 5
    read, stream = rio.read_frames(path)
    assert stream.intrinsics == k and stream.fps == 15 and stream.skipped == 0
    assert stream.depth_scale == pytest.approx(rio.DEPTH_SCALE, rel=1e-6)
    assert [f.frame_number for f in read] == list(range(5))
    for f, (color, depth) in zip(read, frames):
        np.testing.assert_array_equal(f.color, color)
        np.testing.assert_array_equal(f.depth, rio.camera_depth(depth))
        assert f.problem() is None
    assert np.all(read[1].depth[:4] == 0)
    np.testing.assert_allclose([f.capture_time for f in read], np.arange(5) / 15, atol=1e-6)


def test_a_frame_without_depth_or_dropped_is_failed_at_the_most_restrictive_speed(
        tmp_path, setup, scenario):
    # Far from the robot: every frame of this walk is at full speed when its depth is there.
    files = sim.write_rendered_recording(tmp_path / "gaps.db3", scenario=scenario, frames=6,
                                         far=7.0, near=6.5, no_depth=(2,), zero_depth=(4,))
    posture = setup.path.home
    clean = sim.write_rendered_recording(tmp_path / "clean.db3", scenario=scenario, frames=6,
                                         far=7.0, near=6.5)
    method = Method.BODY_SEGMENTATION
    reference, _ = _playback_records(setup, clean["recording"], method, posture)
    played, stream = _playback_records(setup, files["recording"], method, posture)
    limiter_full = scenario.safety.full_speed
    assert [r.speed_cap for r in reference] == [limiter_full] * 6
    assert len(played) == 6
    most_restrictive = setup.preset.most_restrictive
    for r in played:
        if r.index in (2, 4):
            assert r.status == "FAILED", r
            assert (r.speed_cap, r.fail_safe) == (most_restrictive, FailSafe.INVALID.value)
            assert str(files["recording"]) in r.message
        else:
            assert r.status == "OK" and r.speed_cap == limiter_full, r
    assert "dropped" in played[2].message
    assert "no valid depth" in played[4].message
    assert math.isnan(played[2].image_time)


class _FakeCamera:
    """A live camera that delivers `good` frames, then fails (a pulled cable)."""

    playback = False
    source = "RealSense camera (fake)"

    def __init__(self, frames, good):
        self.intrinsics = CameraIntrinsics(424, 240, 308.0, 308.0, 211.5, 119.5)
        self.fps = 30.0
        self._frames, self._good, self.reads = frames, good, 0

    def next_frame(self):
        self.reads += 1
        if self.reads > self._good:
            raise rio.RealSenseError(f"{self.source}: no frame within 2000 ms")
        return self._frames[(self.reads - 1) % len(self._frames)]


def test_a_broken_camera_and_a_frameset_without_depth_fail_safe(setup, walk, scenario):
    images, intrinsics, X_WC, home = walk
    frames = [rio.RgbdFrame(images[0][0], rio.camera_depth(images[0][1]), 0.0, 0),
              rio.RgbdFrame(images[0][0], None, 0.0, 1)]
    camera = _FakeCamera(frames, good=3)
    diagram = build_realsense_diagram(setup, Method.BODY_SEGMENTATION, RealSenseSource(camera),
                                      intrinsics=intrinsics, X_WC=X_WC, fps=30.0, posture=home)
    records = run_frames(diagram, diagram.simulator(), 6)
    assert [r.status for r in records] == ["OK", "FAILED", "OK", "FAILED", "FAILED", "FAILED"]
    assert "no depth image" in records[1].message
    assert all("no frame within" in r.message for r in records[3:])
    assert camera.reads == 4  # a broken camera is not read again
    most_restrictive = setup.preset.most_restrictive
    assert all(records[i].speed_cap == most_restrictive for i in (1, 3, 4, 5))


def test_an_unreadable_recording_is_an_error_naming_the_file(tmp_path, capsys, recording):
    broken = tmp_path / "broken.db3"
    broken.write_bytes(b"not a rosbag" * 100)
    for path in (broken, tmp_path / "missing.db3", tmp_path / "frames.mp4"):
        with pytest.raises(rio.RealSenseError, match=str(path)):
            rio.open_recording(path)
    assert sim.main(["--recording", str(broken), "--extrinsics", str(recording["extrinsics"]),
                     "--out", str(tmp_path / "out")]) == 2
    assert str(broken) in capsys.readouterr().err
    with pytest.raises(rio.RealSenseError, match=r"\.db3"):
        rio.write_recording(tmp_path / "x.bag", [], CameraIntrinsics(8, 8, 5, 5, 3.5, 3.5), fps=30)


def test_no_camera_is_an_error():
    if len(rs.context().query_devices()) > 0:
        pytest.skip("a RealSense camera is connected")
    with pytest.raises(rio.RealSenseError, match="no RealSense device connected"):
        rio.open_live()


def test_the_extrinsics_file_gives_X_WC_and_names_a_bad_field(tmp_path):
    good = tmp_path / "camera.yaml"
    good.write_text("translation: [1.0, -2.0, 3.0]\nrpy_deg: [-90.0, 0.0, 90.0]\n")
    X_WC = load_extrinsics(good).X_WC()
    np.testing.assert_allclose(X_WC.translation(), [1.0, -2.0, 3.0])
    # R = Rz(90) Ry(0) Rx(-90): the optical axis z_C = R e_z = Rz(90) (0, 1, 0) = (-1, 0, 0).
    np.testing.assert_allclose(X_WC.rotation().matrix()[:, 2], [-1.0, 0.0, 0.0], atol=1e-12)
    again = CameraExtrinsics.from_pose(X_WC)
    roundtrip = tmp_path / "again.yaml"
    roundtrip.write_text(again.to_yaml())
    np.testing.assert_allclose(load_extrinsics(roundtrip).X_WC().GetAsMatrix4(),
                               X_WC.GetAsMatrix4(), atol=1e-12)
    for text, field in (("translation: [1, 2]\nrpy_deg: [0, 0, 0]\n", "translation"),
                        ("translation: [1, 2, 3]\n", "rpy_deg"),
                        ("translation: [1, 2, 3]\nrpy_deg: [0, 0, 0]\nquaternion_wxyz: [1, 0, 0, 0]"
                         "\n", "rpy_deg"),
                        ("translation: [1, 2, 3]\nquaternion_wxyz: [1, 1, 0, 0]\n",
                         "quaternion_wxyz"),
                        ("translation: [1, 2, 3]\nrpy: [0, 0, 0]\n", "rpy")):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(ConfigError, match=rf"{bad}.*{field}"):
            load_extrinsics(bad)
    with pytest.raises(ConfigError, match="missing.yaml"):
        load_extrinsics(tmp_path / "missing.yaml")


def test_the_script_writes_regions_terms_caps_and_overlays(tmp_path, recording, setup, walk,
                                                           scenario):
    out = tmp_path / "out"
    assert sim.main(["--recording", str(recording["recording"]), "--quick", "--out", str(out),
                     "--method", "body_segmentation"]) == 0
    with (out / "frames.csv").open() as f:
        rows = list(csv.DictReader(f))
    direct = _direct_records(setup, walk, Method.BODY_SEGMENTATION,
                             scenario.perception.camera.fps,
                             load_extrinsics(recording["extrinsics"]).X_WC())
    assert len(rows) == FRAMES
    assert [float(r["speed_cap"]) for r in rows] == [r.speed_cap for r in direct]
    assert [r["regions"] for r in rows] == [";".join(p[0] for p in r.points) for r in direct]
    for name in ("term_s_h", "term_s_r", "term_s_s", "term_c", "term_z_d", "term_z_r",
                 "term_s_p", "min_separation", "limiting_region", "fail_safe"):
        assert name in rows[0]
    s_p = [float(r["term_s_p"]) for r in rows]
    parts = [sum(float(r[f"term_{t}"]) for t in ("s_h", "s_r", "s_s", "c", "z_d", "z_r"))
             for r in rows]
    np.testing.assert_allclose(s_p, parts)
    frames = json.loads((out / "frames.json").read_text())
    assert frames[0]["points"][0]["region"] == "whole_body"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == FRAMES and summary["failed_frames"] == 0
    assert (out / "overlay.png").stat().st_size > 10_000
    assert len(list((out / "overlays").glob("frame_*.png"))) == FRAMES


def test_a_bad_joint_log_is_an_error_naming_the_file_and_column(tmp_path):
    log = tmp_path / "joints.csv"
    log.write_text("time,q1,q2\n0.0,0.1,0.2\n")
    with pytest.raises(ValueError, match=rf"{log}.*'q3'"):
        sim.load_joint_log(log, 7)
    log.write_text("time,q1,q2\n0.0,0.1,x\n")
    with pytest.raises(ValueError, match=rf"{log}.*not a number"):
        sim.load_joint_log(log, 2)
    log.write_text("time,q1,q2\n0.0,0.1,0.2\n0.5,0.3,0.4\n")
    times, q = sim.load_joint_log(log, 2)
    np.testing.assert_array_equal(times, [0.0, 0.5])
    np.testing.assert_array_equal(q, [[0.1, 0.3], [0.2, 0.4]])


def test_the_script_writes_failed_frames_at_the_fail_safe_speed_for_a_broken_camera(
        tmp_path, walk, scenario):
    images, intrinsics, X_WC, _ = walk
    camera = _FakeCamera([rio.RgbdFrame(images[0][0], rio.camera_depth(images[0][1]), 0.0, 0)],
                         good=2)
    result = sim.analyse(camera, scenario=scenario, method="body_recognition",
                         extrinsics=CameraExtrinsics.from_pose(X_WC), joint_log=None, path_s=0.0,
                         out=tmp_path, max_frames=5)
    rows = result["rows"]
    assert [r["status"] for r in rows] == ["OK", "OK", "FAILED", "FAILED", "FAILED"]
    most_restrictive = result["summary"]["most_restrictive"]
    for row in rows[2:]:
        assert (row["speed_cap"], row["fail_safe"]) == (most_restrictive, "INVALID")
        assert "no frame within" in row["message"]
    with (tmp_path / "frames.csv").open() as f:
        written = list(csv.DictReader(f))
    assert [float(r["speed_cap"]) for r in written] == [r["speed_cap"] for r in rows]
    assert result["summary"]["fail_safe_frames"] == 3
