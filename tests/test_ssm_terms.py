"""A study's S_p terms (diagrams/ssm_terms.py), the --explain CLI and the run CSV's term columns."""

import math

import numpy as np
import pytest

from conftest import ROOT
from hrsf_drake import iso13855
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.ssm_explain import main
from hrsf_drake.diagrams.ssm_terms import limiting_slot_terms
from hrsf_drake.keypoint_radius import keypoint_radii
from hrsf_drake.mannequin import make_mannequin_model
from hrsf_drake.perception.error_model import paper_errors
from hrsf_drake.perception.methods import PAPER_PRESETS, Method
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import NO_LIMIT, NUM_SLOTS, WHOLE_BODY, slot_of


@pytest.fixture(scope="module")
def setup():
    return prepare_study(load_scenario(filename=ROOT / "sims" / "scenarios.yaml",
                                       scenario_name="quick"))


def test_pose_terms_are_bounds(setup):
    parts = build_hrsf_screwing_diagram(setup, parse_method("oracle_pose_estimation"))
    p = parts.ssm_parameters
    safety = setup.scenario.safety
    # S_r: the robot's whole reaction (3 + 4 + 50 + 2 ms), not the 3 ms state latency.
    assert p.robot_latency == pytest.approx(0.059)
    assert p.robot_speed == pytest.approx(min(safety.full_speed, setup.speed_table.g.max()))
    # T_s: down to 0.05 m/s (skull) takes longer than down to 0.2 m/s (thighs); both < 1/a.
    skull, thighs = slot_of(BodyRegion.SKULL_FOREHEAD), slot_of(BodyRegion.THIGHS)
    assert 0 < p.stopping_time[thighs] < p.stopping_time[skull] <= 0.2 + 1e-9
    assert p.stopping_distance[skull] > p.stopping_distance[thighs] > 0
    # Z_d: the paper preset's p99 norm plus the region's radius around its keypoints.
    radii = keypoint_radii(make_mannequin_model())
    q = paper_errors(PAPER_PRESETS[Method.POSE_ESTIMATION]).quantile("hands")
    assert p.human_uncertainty[slot_of(BodyRegion.HANDS)] == pytest.approx(
        q + radii[BodyRegion.HANDS])
    assert p.human_uncertainty[WHOLE_BODY] == max(p.human_uncertainty[:WHOLE_BODY])
    # C: ISO 13855 with two pixels at a range of a few metres: the 8 (d - 14) case.
    assert 0 < p.intrusion < iso13855.INTRUSION_FACTOR * (0.040 - 0.014)
    assert len(p.human_uncertainty) == NUM_SLOTS


def test_configured_terms_override(setup):
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                             scenario_text="{safety: {stopping_time: 0.0, intrusion_distance: 0}}")
    parts = build_hrsf_screwing_diagram(prepare_study(scenario),
                                        parse_method("oracle_body_recognition"))
    p = parts.ssm_parameters
    assert p.stopping_time == (0.0,) * NUM_SLOTS and p.stopping_distance == (0.0,) * NUM_SLOTS
    assert p.intrusion == 0.0


def test_explain_prints_every_term(capsys):
    assert main(["--explain", "--method", "oracle_body_part_segmentation", "--quick"]) == 0
    out = capsys.readouterr().out
    for text in ("S_r = v_r", "T_s, S_s", "Z_d = p99", "C = ISO 13855", "d = 2 px", "Z_r =",
                 "S_h = v_h", "whole_body"):
        assert text in out


def test_limiting_slot_terms_pick_the_limiting_or_closest_slot():
    t = np.array([0.0, 1.0, 2.0])
    separation = np.full((NUM_SLOTS, 3), np.inf)
    separation[2, 1] = 0.5
    separation[4, 2] = 0.7
    logs = {"separation": (t, separation),
            "limiting_slot": (t, np.array([[NO_LIMIT, NO_LIMIT, 6.0]]))}
    for k, name in enumerate(("s_h", "s_r", "s_s", "c", "z_d", "z_r")):
        logs[name] = (t, np.arange(NUM_SLOTS, dtype=float)[:, None] * np.ones((1, 3)) + k)
    columns = limiting_slot_terms(logs, t)
    assert math.isnan(columns["term_s_h"][0])  # nobody seen
    assert columns["term_s_h"][1] == 2.0  # none limits: the closest slot
    assert columns["term_z_d"][2] == 6.0 + 4  # the limiting slot
    assert columns["term_s_p"][2] == pytest.approx(6 * 6 + sum(range(6)))
    # Why: the slot's distance against that S_p, and its largest term (here the last, z_r).
    assert math.isnan(columns["term_separation"][0]) and math.isnan(columns["term_dominant"][0])
    assert columns["term_separation"][1] == 0.5
    assert columns["term_separation"][2] == np.inf  # slot 6 limits: no point of its own here
    assert columns["term_dominant"][1] == columns["term_dominant"][2] == 5
    logs["s_h"][1][2, 1] = 100.0  # now S_h dominates the closest slot's S_p
    assert limiting_slot_terms(logs, t)["term_dominant"][1] == 0
