"""sims/screwing.py --replay: a run's self-contained Meshcat page, opened in headless Chromium.

The browser test does not skip: Debian's `chromium` and Playwright are test dependencies (`.ci/run`
installs both); without them it fails naming what is missing.
"""

import csv
import io
import json
import math
import re
from contextlib import redirect_stdout

import cv2
import numpy as np
import pytest

from conftest import load_sim
from hrsf_drake.diagrams.replay import field_mesh, hull_parts
from hrsf_drake.laser_scanner import ScannerGeometry
from hrsf_drake.mannequin import worker_model_name
from hrsf_drake.replay_frames import (
    DEFAULT_FPS, CapState, FrameText, add_overlay, cap_state, frame_times, held, overlay_html)
from replay_browser import ReplayPage

METHOD = "oracle_body_part_segmentation"
SCANNER = "laser_scanner"
ROBOT_MODEL = "iiwa7"  # the quick scenario's robot (hrsf_drake/robots.py)


# The plain helpers.

def test_frame_times_end_at_the_run_s_end():
    times, rate = frame_times(10.0, 30.0)
    assert len(times) == 301 and times[0] == 0.0 and times[-1] == pytest.approx(10.0, abs=1e-12)
    assert rate == pytest.approx(30.0)
    times, rate = frame_times(1.01, 30.0)  # 30 frames fit: 29.7 fps, the last exactly at the end
    assert len(times) == 31 and (len(times) - 1) / rate == pytest.approx(1.01, abs=1e-12)
    assert frame_times(0.01, 30.0)[0].tolist() == [0.0, 0.01]  # at least one frame
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="positive duration"):
            frame_times(bad)


def test_held_takes_the_last_sample_at_or_before():
    t = np.array([0.0, 1.0, 2.0])
    values = np.array([[10.0, 11.0, 12.0]])
    assert held(np.array([-1.0, 0.0, 0.99, 1.0, 5.0]), t, values).tolist() == [
        [10.0, 10.0, 10.0, 11.0, 12.0]]
    with pytest.raises(ValueError, match="3 samples"):
        held(np.array([0.0]), t, np.zeros((1, 2)))


def test_cap_state():
    assert cap_state(1.6, 1.6) is CapState.CLEAR
    assert cap_state(0.25, 1.6) is CapState.REDUCED
    assert cap_state(0.0, 1.6) is CapState.STOP
    assert cap_state(math.nan, 1.6) is CapState.STOP


def test_frame_text_and_overlay():
    frame = FrameText(time=2.0, speed_cap=0.25, state=CapState.REDUCED, region="hand_left",
                      separation=0.4, s_p=0.9)
    assert frame.line() == ("t =   2.00 s   speed cap 0.250 m/s (reduced)   hand_left: "
                            "d = 0.40 m < S_p = 0.90 m")
    nobody = FrameText(2.0, 1.6, CapState.CLEAR, "", math.nan, math.nan)
    assert nobody.line() == "t =   2.00 s   speed cap 1.600 m/s (clear)"
    assert FrameText(0.0, 0.05, CapState.REDUCED, "fail-safe", math.nan, math.nan).line() == (
        "t =   0.00 s   speed cap 0.050 m/s (reduced)   fail-safe")
    assert add_overlay("<html><body>x</body></html>", "<i>o</i>") == (
        "<html><body>x<i>o</i></body></html>")
    frames = [frame, nobody]
    assert "S_p envelope:" in overlay_html("T", frames, 30.0)
    assert "S_p envelope:" not in overlay_html("T", frames, 30.0, key=None)
    assert "protective field:" in overlay_html("T", frames, 30.0, key="protective field")
    assert "<b>a &lt;b&gt;</b>" in overlay_html("a <b>", frames, 30.0)
    with pytest.raises(ValueError, match="no </body>"):
        add_overlay("<html>", "o")


def test_hull_parts_draw_the_grown_cuboid_and_capsules():
    (box,) = hull_parts("cuboid", [0.0, 1.0, -1.0, 1.0, 0.0, 2.0], grow=0.5)
    assert box.kind == "box" and box.scale == pytest.approx((2.0, 3.0, 3.0))
    np.testing.assert_allclose(box.X_WP.translation(), [0.5, 0.0, 1.0])
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 1.0, 0.0]])
    cylinder, end_a, end_b = hull_parts("capsules", (a, b, np.array([0.1])), grow=0.2)
    assert [p.kind for p in (cylinder, end_a, end_b)] == ["cylinder", "sphere", "sphere"]
    assert cylinder.scale == pytest.approx((0.3, 0.3, math.sqrt(2.0)))
    np.testing.assert_allclose(cylinder.X_WP.translation(), [0.5, 0.5, 0.0])
    # The cylinder's axis (Drake's z) runs from p_A to p_B; the spheres sit at both ends.
    np.testing.assert_allclose(cylinder.X_WP.rotation().matrix()[:, 2],
                               np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0), atol=1e-12)
    np.testing.assert_allclose(end_a.X_WP.translation(), a[0])
    np.testing.assert_allclose(end_b.X_WP.translation(), b[0])
    assert end_a.scale == end_b.scale == pytest.approx((0.3, 0.3, 0.3))
    (point, _, _) = hull_parts("capsules", (a, a, np.array([0.1])))  # a sphere: no axis
    assert point.scale == pytest.approx((0.1, 0.1, 1e-6))


def test_field_mesh_is_a_fan_out_to_the_field_s_edge():
    angles = np.radians([0.0, 90.0, 180.0])
    directions = np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    geometry = ScannerGeometry(origin_W=np.array([1.0, 2.0, 0.2]), directions_W=directions,
                               field=np.array([1.0, 2.0, 0.5]), field_distance=1.0,
                               static_range=np.full(3, np.inf))
    vertices, faces = field_mesh(geometry)
    np.testing.assert_allclose(vertices.T, [[1.0, 2.0, 0.2], [2.0, 2.0, 0.2], [1.0, 4.0, 0.2],
                                            [0.5, 2.0, 0.2]], atol=1e-12)
    assert faces.dtype == np.int32 and faces.T.tolist() == [[0, 1, 2], [0, 2, 3]]
    # A full turn (four beams 90 degrees apart) closes the fan.
    angles = np.radians([0.0, 90.0, 180.0, 270.0])
    full = ScannerGeometry(origin_W=np.zeros(3), directions_W=np.stack(
        [np.cos(angles), np.sin(angles), np.zeros(4)], axis=1), field=np.ones(4),
        field_distance=1.0, static_range=np.full(4, np.inf))
    assert field_mesh(full)[1].T.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]


# One short run with --replay, in a browser.

@pytest.fixture(scope="module")
def replay_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    stdout = io.StringIO()
    with redirect_stdout(stdout):
        code = load_sim("screwing").main(["--quick", "--methods", METHOD, SCANNER, "--out",
                                          str(out), "--no-progress", "--replay"])
    assert code == 0, stdout.getvalue()
    summary = json.loads((out / "summary.json").read_text())
    rows = {}
    for method in (METHOD, SCANNER):
        with (out / "runs" / f"{method}_seed0.csv").open() as f:
            rows[method] = list(csv.DictReader(f))
    return out, summary, rows


def _run_summary(summary, method):
    (entry,) = [m for m in summary["methods"] if m["method"] == method]
    (run,) = entry["runs"]
    return run


@pytest.fixture(scope="module", params=[METHOD, SCANNER])
def any_page(request, replay_run):
    out, _, _ = replay_run
    replay = ReplayPage(out / "replay" / f"{request.param}_seed0.html")
    yield request.param, replay
    replay.close()


def test_the_replay_file_is_written_per_run_and_needs_no_network(replay_run):
    out, _, _ = replay_run
    assert sorted(p.name for p in (out / "replay").iterdir()) == [f"{SCANNER}_seed0.html",
                                                                   f"{METHOD}_seed0.html"]
    text = (out / "replay" / f"{METHOD}_seed0.html").read_text()
    # No element loads a file (the scripts and the scene are inline; the browser test refuses
    # every request). Only the bundled WebXR button's code names a web address, as a link.
    assert re.findall(r"<(?:script|link|img|iframe|source)\b[^>]*\b(?:src|href)\s*=", text) == []
    assert 'id="hrsf-overlay"' in text


def test_the_browser_draws_the_scene_for_the_run_s_duration(any_page, replay_run, tmp_path):
    method, page = any_page
    _, summary, _ = replay_run
    run = _run_summary(summary, method)
    assert page.evaluate("!!document.querySelector('#meshcat-pane canvas')")
    assert page.evaluate("!!document.querySelector('#meshcat-pane canvas').getContext('webgl2') "
                         "|| !!document.querySelector('#meshcat-pane canvas').getContext('webgl')")
    for name in (ROBOT_MODEL, worker_model_name(0), "iiwa_link_7", "head", "protective_hull",
                 "s_p_envelope" if method == METHOD else "laser_field"):
        assert page.evaluate("(n) => !!viewer.scene.getObjectByName(n)", name), name
    duration = page.evaluate("viewer.animator.duration")
    assert duration == pytest.approx(run["simulated_time_s"], abs=1e-6)
    page.show(duration / 2)
    shot = cv2.imread(str(page.screenshot(tmp_path / "scene.png")))
    # Not blank: many colours, and the scene (robot, cell, worker, hull, envelope) is what most
    # of the picture shows: hiding it changes much of it.
    assert shot is not None and shot.shape[:2] == (720, 1280)
    colours = len(np.unique(shot.reshape(-1, 3), axis=0))
    assert colours > 2000, colours
    assert float(shot.std()) > 20.0
    page.evaluate("for (const n of ['drake', 'hrsf']) viewer.scene.getObjectByName(n).visible = "
                  "false; viewer.set_dirty();")
    page.page.wait_for_timeout(300)
    empty = cv2.imread(str(page.screenshot(tmp_path / "empty.png")))
    page.evaluate("for (const n of ['drake', 'hrsf']) viewer.scene.getObjectByName(n).visible = "
                  "true; viewer.set_dirty();")
    changed = np.mean(np.abs(shot.astype(int) - empty.astype(int)).max(axis=2) > 12)
    assert changed > 0.05, changed
    assert page.problems() == []


def test_the_envelope_or_field_colour_and_the_text_follow_the_speed_cap(any_page, replay_run):
    """On the HRSF page the S_p envelope, on the scanner's the protective field (and no envelope)
    is drawn in the colour of the cap's state at every frame."""
    method, page = any_page
    _, summary, all_rows = replay_run
    rows = all_rows[method]
    full_speed = summary["full_speed_m_per_s"]
    run = _run_summary(summary, method)
    coloured, other = ("s_p_envelope", "laser_field") if method == METHOD else (
        "laser_field", "s_p_envelope")
    assert page.evaluate("(n) => !!viewer.scene.getObjectByName(n)", coloured)
    assert not page.evaluate("(n) => !!viewer.scene.getObjectByName(n)", other)
    for s in CapState:  # each state's copy lies under the coloured object
        assert page.evaluate("([n, c]) => { let o = viewer.scene.getObjectByName(n); "
                             "for (; o; o = o.parent) if (o.name === c) return true; "
                             "return false; }", [s.value, coloured]), s
    times, rate = frame_times(run["simulated_time_s"], DEFAULT_FPS)
    # The cap at each frame: the run's CSV held (the CSV rounds to 6 digits).
    caps = held(times, np.array([float(r["time"]) for r in rows]),
                np.array([[float(r["speed_cap"]) for r in rows]]))[0]
    checked = set()
    for k, t in enumerate(times):
        state = cap_state(caps[k], full_speed)
        if state in checked and k % 50:
            continue  # every state where it first shows, and every 50th frame
        page.show(t + 0.25 / rate)  # within frame k
        shown = {s: page.visible(s.value) for s in CapState}
        assert shown == {s: s is state for s in CapState}, (t, shown)
        text = page.evaluate("document.getElementById('hrsf-line').textContent")
        assert text.startswith(f"t = {t:6.2f} s   speed cap {caps[k]:.3f} m/s ({state.value})"), (
            t, text)
        checked.add(state)
    # The quick run starts at full speed and reduces it for the worker (the scanner: to the most
    # restrictive speed while its field is intruded).
    assert {CapState.CLEAR, CapState.REDUCED} <= checked
    assert page.problems() == []
