"""The S_p terms as bounds (hrsf_drake.ssm_bounds, perception.error_model): hand calculations."""

import math

import numpy as np
import pytest

from hrsf_drake import iso13855, ssm_bounds
from hrsf_drake.body_regions import BodyRegion, keypoints_of
from hrsf_drake.perception.error_model import (
    FOLDED_MEAN_PLUS_STD, RecordedErrors, paper_errors, recorded_errors)
from hrsf_drake.perception.methods import PAPER_PRESETS, Method


def test_braking_on_a_constant_speed_table_is_the_constant_deceleration_by_hand():
    # g = 1 m/s everywhere, s_dot0 = 1, a = 5/s^2, h = 0.01 s: s_dot_k = 1 - 0.05 k, the speed is
    # <= z = 0.2 after k = 16 steps; distance = sum of h (s_dot_k + s_dot_k+1) / 2 over 16 steps.
    s = np.linspace(0, 10, 1001)
    b = ssm_bounds.braking_bound(s, np.ones_like(s), max_path_acceleration=5.0, period=0.01,
                                 z=0.2, full_speed=1.6)
    sdot = 1 - 0.05 * np.arange(17)
    assert b.stopping_time == pytest.approx(0.16)
    assert b.stopping_distance == pytest.approx(np.sum(0.01 * (sdot[:-1] + sdot[1:]) / 2))
    assert b.stopping_distance == pytest.approx((1 - 0.2 ** 2) / (2 * 5), rel=0.01)
    assert b.start_speed == pytest.approx(1.0)


def test_braking_is_worst_where_the_path_speeds_up_and_nothing_below_z():
    # g rises from 0.5 to 2 m/s at s = 5: braking from just before it covers the fast part.
    s = np.linspace(0, 10, 5001)
    g = np.where(s < 5, 0.5, 2.0)
    b = ssm_bounds.braking_bound(s, g, max_path_acceleration=5.0, period=0.002, z=0.1,
                                 full_speed=1.6)
    # From s_dot0 = 0.8 (2.0 m/s capped at 1.6): more than 1.6 * 0.14 / 2 m, and above the 0.5 m/s
    # part's own braking (0.5 * 0.2 / 2).
    assert b.worst_s >= 4.9
    assert b.stopping_distance > 0.11
    assert ssm_bounds.braking_bound(s, g, max_path_acceleration=5.0, period=0.002, z=2.0,
                                    full_speed=1.6).stopping_distance == 0.0


def test_p99_of_the_norm_of_normals_by_hand():
    # One axis N(0, 1): |e| p99 = 2.5758; three axes N(0, 1): sqrt(chi2_3 p99 = 11.345) = 3.368.
    assert ssm_bounds.normal_norm_quantile((0, 0, 0), (1, 0, 0)) == pytest.approx(2.5758, rel=0.01)
    assert ssm_bounds.normal_norm_quantile((0, 0, 0), (1, 1, 1)) == pytest.approx(3.368, rel=0.01)
    errors = np.zeros((100, 3))
    errors[:, 0] = np.arange(1, 101)
    assert ssm_bounds.norm_quantile(errors) == pytest.approx(99.01)


def test_paper_errors_are_normals_whose_abs_mean_plus_std_is_the_bound():
    preset = PAPER_PRESETS[Method.BODY_PART_SEGMENTATION]
    errors = paper_errors(preset)
    draws = np.array([errors.draw(np.random.default_rng(i), "hands") for i in range(20000)])
    bound = np.abs(draws).mean(axis=0) + np.abs(draws).std(axis=0)
    assert bound == pytest.approx(preset.error_bound, rel=0.03)
    assert FOLDED_MEAN_PLUS_STD == pytest.approx(0.79788 + 0.60281, abs=1e-4)
    # Unclipped: the tails beyond the bound occur.
    assert (np.abs(draws[:, 2]) > preset.error_bound[2]).mean() > 0.1


def test_recorded_errors_resample_and_fall_back_to_neighbours():
    errors = RecordedErrors({"skull_forehead": np.array([[0.1, 0, 0]]),
                             "neck": np.array([[0, 0.2, 0]])})
    assert keypoints_of(BodyRegion.FACE) == ("head", "neck")
    pool, names = errors.pool("face")
    assert names == "neck+skull_forehead" and len(pool) == 2
    assert errors.quantile("skull_forehead") == pytest.approx(0.1)
    committed = recorded_errors(Method.POSE_ESTIMATION)
    assert len(committed.samples["hands"]) > 100
    # Z_d of the measured presets is above the old mean + std norm (the 0.508 m p95).
    assert committed.quantile("whole_body") > 0.5


def test_detection_capability_and_c_for_the_d435i_footprint():
    # 424 x 240 px, fov_y 42.5 deg: f = 120 / tan(21.25 deg) = 308.6 px; at 4 m one pixel is
    # 13.0 mm, two are 25.9 mm: C = 8 (25.9 - 14) = 95 mm. Beyond 6.17 m d > 40 mm: C = 850 mm.
    f = 120 / math.tan(math.radians(21.25))
    d = ssm_bounds.detection_capability(4.0, f)
    assert d == pytest.approx(0.02593, abs=1e-4)
    assert iso13855.intrusion_distance_orthogonal(d) == pytest.approx(0.0954, abs=1e-3)
    assert iso13855.intrusion_distance_orthogonal(
        ssm_bounds.detection_capability(6.3, f)) == 0.85


def test_farthest_range_is_the_farthest_corner_plus_s_p():
    boxes = np.array([[0, 1, 0, 1, 0, 1], [2, 3, 0, 1, 0, 1]])
    assert ssm_bounds.farthest_range((0, 0, 0), boxes, 0.5) == pytest.approx(
        math.sqrt(9 + 1 + 1) + 0.5)
