"""Tests of the paper's 3D extraction rules (hrsf_drake.perception.extraction) on synthetic images."""

from __future__ import annotations

import numpy as np
import pytest

from hrsf_drake.body_regions import KEYPOINTS, BodyRegion
from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception import extraction
from hrsf_drake.perception.extraction import REGIONS

K = CameraIntrinsics(width=40, height=30, fx=50.0, fy=50.0, cx=19.5, cy=14.5)
# Camera at the world origin looking along world +x: C's z = W's x, C's x = -W's y, C's y = -W's z.
X_WC = np.array([[0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)
# A hull cuboid at world x in [-1, -0.5] (behind the camera), so that "closest" = smallest x.
HULL = np.array([-1.0, -0.5, -5.0, 5.0, -5.0, 5.0])


def plane(z=2.0):
    return np.full((K.height, K.width), z, dtype=np.float32)


def test_backprojection_and_world_transform():
    depth = plane(2.0)
    mask = np.zeros_like(depth, dtype=bool)
    mask[14, 30] = True  # u = 30 is 10.5 px right of the centre
    point = extraction.closest_point_in_mask(depth, mask, K, X_WC, HULL)
    np.testing.assert_allclose(point.p_W, [2.0, -10.5 * 2 / 50, 0.5 * 2 / 50], atol=1e-12)
    assert point.depth == 2.0 and point.pixel == (30.0, 14.0)
    assert point.hull_distance == pytest.approx(2.5)


def test_closest_valid_point_in_mask_rejects_depth_below_d_thres():
    depth = plane(3.0)
    depth[10, 10] = 1.5  # the true closest point
    depth[11, 11] = 0.2  # a stereo mismatch: below d_thres = 0.5 m
    depth[12, 12] = 0.0  # a hole
    depth[13, 13] = np.inf  # no return
    mask = np.zeros_like(depth, dtype=bool)
    mask[5:20, 5:20] = True
    point = extraction.closest_point_in_mask(depth, mask, K, X_WC, HULL)
    assert point.pixel == (10.0, 10.0) and point.depth == pytest.approx(1.5)
    # Without the threshold the mismatch would win.
    raw = extraction.closest_point_in_mask(depth, mask, K, X_WC, HULL, d_thres=0.01)
    assert raw.depth == pytest.approx(0.2)
    # Nothing valid: None.
    assert extraction.closest_point_in_mask(np.zeros_like(depth), mask, K, X_WC, HULL) is None


def test_box_includes_its_edges_and_is_clipped():
    mask = extraction.box_mask((30, 40), (2, 3, 5, 4))
    assert mask.sum() == 4 * 2 and mask[3, 2] and mask[4, 5] and not mask[5, 5]
    assert extraction.box_mask((30, 40), (-10, -10, 100, 100)).all()
    depth = plane(3.0)
    depth[4, 5] = 2.0
    depth[4, 6] = 1.0  # just outside the box
    point = extraction.closest_point_in_box(depth, (2, 3, 5, 4), K, X_WC, HULL, confidence=0.7)
    assert point.pixel == (5.0, 4.0) and point.confidence == 0.7 and point.region is None


def test_ties_inside_the_hull_go_to_the_point_nearest_its_centre():
    depth = plane(3.0)
    hull = np.array([-10.0, 10.0, -10.0, 10.0, -10.0, 10.0])  # everything is inside: distance 0
    mask = np.ones_like(depth, dtype=bool)
    point = extraction.closest_point_in_mask(depth, mask, K, X_WC, hull)
    # The hull's centre is the world origin (the camera): the point on the optical axis is nearest.
    assert point.hull_distance == 0.0
    assert abs(point.pixel[0] - K.cx) <= 0.5 and abs(point.pixel[1] - K.cy) <= 0.5


def test_closest_point_per_part():
    depth = plane(4.0)
    parts = np.zeros(depth.shape, dtype=np.uint8)
    hands = REGIONS.index(BodyRegion.HANDS) + 1
    chest = REGIONS.index(BodyRegion.CHEST) + 1
    parts[2:6, 2:6] = hands
    parts[10:20, 10:20] = chest
    depth[4, 3] = 3.0  # the hand's closest
    depth[15, 15] = 3.5  # the chest's closest
    depth[16, 16] = 0.3  # rejected
    points = extraction.closest_point_per_part(depth, parts, K, X_WC, HULL)
    assert set(points) == {BodyRegion.HANDS, BodyRegion.CHEST}
    assert points[BodyRegion.HANDS].pixel == (3.0, 4.0)
    assert points[BodyRegion.CHEST].pixel == (15.0, 15.0)
    assert points[BodyRegion.CHEST].depth == pytest.approx(3.5)
    confidence = np.full(depth.shape, 0.25)
    points = extraction.closest_point_per_part(depth, parts, K, X_WC, HULL, confidence=confidence)
    assert points[BodyRegion.HANDS].confidence == pytest.approx(0.25)


def test_keypoint_window_mean_and_region_reduction():
    depth = plane(2.0)
    depth[0:10, 0:10] = 3.0
    depth[0:5, 0:10] = 0.0  # holes in the window: ignored
    n = len(extraction.KEYPOINT_NAMES)
    uv = np.full((n, 2), np.nan)
    scores = np.zeros(n)
    names = list(extraction.KEYPOINT_NAMES)
    # hand_left's window (rows 0..9 after clipping at the border, cols 0..9): mean of valid = 3.0.
    uv[names.index("hand_left")] = (4.6, 4.6)  # rounds to pixel (5, 5): window cols/rows 0..9
    scores[names.index("hand_left")] = 0.9
    # hand_right on the 2 m plane: the same region, closer to the hull -> it is kept.
    uv[names.index("hand_right")] = (30.0, 20.0)
    scores[names.index("hand_right")] = 0.8
    # A low-score keypoint is ignored.
    uv[names.index("head")] = (20.0, 10.0)
    scores[names.index("head")] = 0.1
    points = extraction.keypoint_points(depth, uv, scores, K, X_WC, HULL, min_score=0.3)
    assert set(points) == {KEYPOINTS["hand_right"]}
    assert points[BodyRegion.HANDS].pixel == (30.0, 20.0)
    assert extraction.window_mean_depth(depth, 4.6, 4.6) == pytest.approx(3.0)
    # The window is 10 x 10 pixels: a single far pixel changes the mean by 1/100 of its offset.
    depth2 = plane(2.0)
    depth2[20, 20] = 3.0
    assert extraction.window_mean_depth(depth2, 20.0, 20.0) == pytest.approx(2.01)
    only_left = scores.copy()
    only_left[names.index("hand_right")] = 0.0
    points = extraction.keypoint_points(depth, uv, only_left, K, X_WC, HULL)
    assert points[BodyRegion.HANDS].depth == pytest.approx(3.0)
    np.testing.assert_allclose(points[BodyRegion.HANDS].p_W,
                               [3.0, -(4.6 - K.cx) * 3 / 50, -(4.6 - K.cy) * 3 / 50])


def test_keypoints_outside_the_image_or_without_depth_give_nothing():
    n = len(extraction.KEYPOINT_NAMES)
    uv = np.tile([[-5.0, 3.0]], (n, 1))
    points = extraction.keypoint_points(plane(), uv, np.ones(n), K, X_WC, HULL)
    assert points == {}
    uv = np.tile([[10.0, 10.0]], (n, 1))
    assert extraction.keypoint_points(np.zeros((30, 40)), uv, np.ones(n), K, X_WC, HULL) == {}
    with pytest.raises(ValueError, match="keypoints"):
        extraction.keypoint_points(plane(), uv[:3], np.ones(3), K, X_WC, HULL)


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="shape"):
        extraction.closest_point_in_mask(plane(), np.ones((3, 3), bool), K, X_WC, HULL)
    with pytest.raises(ValueError, match="4 x 4"):
        extraction.as_pose_matrix(np.eye(3))
