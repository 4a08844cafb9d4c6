"""The trained networks in the screwing loop: camera -> Perception -> separation monitor -> limiter,
with the measured presets (sims/screwing.py --methods body_part_segmentation)."""

from __future__ import annotations

import csv
import io
import json
import os
from contextlib import redirect_stdout

import numpy as np
import pytest

from conftest import ROOT, load_sim
from hrsf_drake.diagrams.hrsf_screwing import (
    build_hrsf_screwing_diagram, method_preset, prepare_study)
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import slot_of
from hrsf_drake.perception.error_model import recorded_errors
from hrsf_drake.perception.methods import PAPER_PRESETS, Method, load_measured_presets
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.safety_methods import SafetyKind
from hrsf_drake.scenario import load_scenario
from hrsf_drake.systems.perception import Perception
from hrsf_drake.systems.velocity_limiter import FailSafe

SCENARIOS = ROOT / "sims" / "scenarios.yaml"


def test_plain_method_names_are_the_networks_and_take_the_measured_presets():
    method = parse_method("body_part_segmentation")
    assert method.kind is SafetyKind.MODEL and method.perception is Method.BODY_PART_SEGMENTATION
    assert "network" in method.title
    scenario = load_scenario()
    measured = load_measured_presets()[Method.BODY_PART_SEGMENTATION]
    assert method_preset(method, scenario) == measured
    # The oracles keep the paper's presets unless the scenario asks for the measured ones.
    oracle = parse_method("oracle_body_part_segmentation")
    assert method_preset(oracle, scenario) == PAPER_PRESETS[Method.BODY_PART_SEGMENTATION]
    measured_scenario = load_scenario(scenario_text="{perception: {presets: measured}}")
    assert method_preset(oracle, measured_scenario) == measured


def test_one_camera_configuration_serves_the_renderer_and_the_oracle():
    """`perception.camera` is the one camera: the networks' rendered images and the oracle's view
    take their resolution, field of view, depth range and pose from it (the default's field of
    view, 68.98 x 42.5 deg at 424 x 240, as well as a changed one)."""
    for text, size in (("{}", (424, 240)),
                       ("{perception: {camera: {width: 320, height: 240, fov_y: 55,"
                        " depth_max: 8.0, depth_noise: {enabled: false}}}}", (320, 240))):
        scenario = load_scenario(scenario_text=text)
        setup = prepare_study(scenario)
        rendered = build_hrsf_screwing_diagram(setup, parse_method("pose_estimation"))
        oracle = build_hrsf_screwing_diagram(setup, parse_method("oracle_pose_estimation"))
        runner = rendered.systems["perception"].runner
        view = oracle.systems["perception"].camera
        k = runner.intrinsics
        assert (k.width, k.height) == size
        assert k == scenario.perception.camera.intrinsics()
        fov_x, fov_y = k.fov_degrees()
        assert np.degrees([view.fov_x, view.fov_y]) == pytest.approx([fov_x, fov_y], abs=1e-9)
        assert view.max_depth == scenario.perception.camera.depth_max
        assert np.allclose(view.X_WC.GetAsMatrix4(), runner.X_WC, atol=1e-12)
        if size == (320, 240):
            assert fov_y == pytest.approx(55) and fov_x == pytest.approx(
                2 * np.degrees(np.arctan(160 / (120 / np.tan(np.radians(27.5))))))
        else:
            assert (fov_x, fov_y) == pytest.approx((68.98, 42.5), abs=0.01)


def test_the_network_diagram_has_the_camera_and_the_measured_timing():
    scenario = load_scenario(scenario_text="{perception: {camera: {depth_noise: {enabled: false}}}}")
    setup = prepare_study(scenario)
    parts = build_hrsf_screwing_diagram(setup, parse_method("pose_estimation"))
    perception = parts.systems["perception"]
    assert isinstance(perception, Perception)
    assert perception.HasInputPort("label_image")  # the known-scene filter is connected
    preset = load_measured_presets()[Method.POSE_ESTIMATION]
    # S_h is computed from the measured t_Lat-Max, and the limiter accepts nothing older.
    sensing = max(1 / scenario.perception.fps, preset.max_latency - scenario.safety.plc_delay)
    assert parts.timing.sensing_latency == pytest.approx(sensing)
    # Z_d is the p99 of the recorded errors' norm, plus the keypoints' body radius per region.
    hands = slot_of(BodyRegion.HANDS)
    p99 = recorded_errors(Method.POSE_ESTIMATION).quantile("hands")
    assert parts.ssm_parameters.human_uncertainty[hands] > p99 + 0.05
    assert parts.timing.staleness_budget == pytest.approx(sensing + scenario.safety.control_period)


@pytest.fixture(scope="module")
def network_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("network_screwing")
    screwing = load_sim("screwing")
    stdout = io.StringIO()
    with redirect_stdout(stdout):
        code = screwing.main(["--quick", "--methods", "body_part_segmentation", "--out", str(out),
                              "--no-progress"])
    return code, stdout.getvalue(), out


def test_quick_screwing_run_with_the_part_network_in_the_loop(network_run):
    code, text, out = network_run
    assert code == 0, text
    assert "Human Body Part Segmentation (network)" in text
    (summary,) = json.loads((out / "summary.json").read_text())["methods"]
    assert summary["method"] == "body_part_segmentation"
    assert summary["complete"]
    assert summary["safety_monitor"]["violations"] == 0
    assert summary["safety_monitor"]["unsafe_contacts"] == 0
    # ONNX Runtime (installed with the project); GL only where an X display is set.
    renderer = "gl" if os.environ.get("DISPLAY") else "vtk"
    assert summary["runs"][0]["network_inference"] == f"onnxruntime inference, {renderer} renderer"
    # S_h comes from the measured latency, not the paper's: sensing (t_Lat-Max without t_Adj), one
    # control period of staleness, t_Adj and one more period of sampling.
    safety = load_scenario(filename=SCENARIOS, scenario_name="quick").safety
    preset = load_measured_presets()[Method.BODY_PART_SEGMENTATION]
    sensing = max(1 / 30, preset.max_latency - safety.plc_delay)
    assert summary["timing_s"]["reaction_latency"] == pytest.approx(
        sensing + 2 * safety.control_period + safety.plc_delay)
    assert preset.max_latency != PAPER_PRESETS[Method.BODY_PART_SEGMENTATION].max_latency


def test_the_network_sees_the_worker_in_the_loop(network_run):
    """The run's log: the network's outputs were used (not only fail-safe), and the speed cap came
    from a body region while the worker was near."""
    _, _, out = network_run
    with (out / "runs" / "body_part_segmentation_seed0.csv").open() as f:
        rows = list(csv.DictReader(f))
    fail_safe = np.array([float(r["fail_safe"]) for r in rows])
    regions = {r["limiting_region"] for r in rows}
    assert (fail_safe == FailSafe.NONE.value).mean() > 0.5, "the limiter rejected most outputs"
    assert regions - {"", "none", "fail_safe"}, f"no body region ever limited the speed: {regions}"
