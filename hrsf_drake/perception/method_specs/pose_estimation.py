"""Human pose estimation (the paper: DeepPose): keypoints, one point per body region.

- Head: one heatmap per keypoint of `body_regions.KEYPOINTS` at stride 2; a keypoint is its
  heatmap's peak, refined to sub-pixel by a quadratic fit, with the peak's probability as its score
  (`decode_keypoints`).
- Training: on windows; focal loss on the heatmaps (sigma 1.25 cells) of the visible keypoints.
- 3D: per region, of its keypoints scored above the threshold, the one closest to the hull
  (`extraction.keypoint_points`).
- Scores: PCK. Truth: per region, its visible keypoint closest to the hull; the oracle reports the
  keypoints (a joint centre), so Z_d adds the region's radius around them.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from hrsf_drake.perception import extraction, networks, scores
from hrsf_drake.perception.extraction import KEYPOINT_NAMES
from hrsf_drake.perception.method_specs.base import (
    Extracted, MethodSpec, Prediction2D, Scorer, TruthPoints)
from hrsf_drake.perception.training_targets import focal_loss, gaussian

STRIDE = networks.DENSE_STRIDE
KEYPOINT_SIGMA = 1.25  # cells of the stride-2 heatmap


def keypoint_targets(uv: np.ndarray, visible: np.ndarray, shape: tuple[int, int]) -> torch.Tensor:
    h, w = shape
    hs, ws = -(-h // STRIDE), -(-w // STRIDE)
    n, k = visible.shape
    heat = np.zeros((n, k, hs, ws), np.float32)
    for i in range(n):
        for j in np.flatnonzero(visible[i]):
            cx, cy = networks.image_to_stride(uv[i, j], STRIDE)
            heat[i, j] = gaussian((hs, ws), cx, cy, KEYPOINT_SIGMA)
            r, c = int(np.clip(round(cy), 0, hs - 1)), int(np.clip(round(cx), 0, ws - 1))
            heat[i, j, r, c] = 1.0
    return torch.from_numpy(heat)


def _peak_refine(heat: np.ndarray, r: int, c: int) -> tuple[float, float]:
    """Sub-pixel (dx, dy) of a heatmap peak from a quadratic fit through its neighbours."""
    h, w = heat.shape

    def offset(a, b, m):
        denom = a - 2 * m + b
        return 0.0 if denom >= -1e-12 else float(np.clip(0.5 * (a - b) / denom, -0.5, 0.5))

    dx = offset(heat[r, c - 1], heat[r, c + 1], heat[r, c]) if 0 < c < w - 1 else 0.0
    dy = offset(heat[r - 1, c], heat[r + 1, c], heat[r, c]) if 0 < r < h - 1 else 0.0
    return dx, dy


def decode_keypoints(out: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """(uv K x 2 in image pixels, score K) of one image's pose heatmaps."""
    logits = out[0].numpy()
    prob = 1.0 / (1.0 + np.exp(-logits))
    k, h, w = prob.shape
    flat = prob.reshape(k, -1).argmax(axis=1)
    uv = np.zeros((k, 2))
    keypoint_scores = np.zeros(k)
    for i, index in enumerate(flat):
        r, c = divmod(int(index), w)
        dx, dy = _peak_refine(logits[i], r, c)
        uv[i] = networks.stride_to_image(np.array([c + dx, r + dy]), STRIDE)
        keypoint_scores[i] = prob[i, r, c]
    return uv, keypoint_scores


class _PckScorer(Scorer):
    def __init__(self, threshold: float):
        self.pck = scores.PckCounter()
        self.threshold = threshold

    def add(self, prediction, *, parts, box, kp_uv, kp_visible):
        self.pck.add(prediction.keypoints, prediction.keypoint_scores, kp_uv, kp_visible, box,
                     self.threshold)

    def scores(self):
        return self.pck.scores()


class PoseEstimation(MethodSpec):
    name = "pose_estimation"
    title = "Human Pose Estimation"
    per_region = True
    truth_points = TruthPoints.KEYPOINTS
    output_channels = len(KEYPOINT_NAMES)
    stride = STRIDE
    trains_on_windows = True

    def init_head(self, bias):
        # Heatmaps start at a low probability (CenterNet's prior of 0.01).
        with torch.no_grad():
            bias.zero_()
            bias[:] = -math.log((1 - 0.01) / 0.01)

    def targets(self, parts, boxes, kp_uv, kp_visible):
        return {"heatmaps": keypoint_targets(np.stack(kp_uv), np.stack(kp_visible),
                                             parts.shape[1:])}

    def loss(self, out, batch, class_weights):
        return focal_loss(out, batch["heatmaps"])

    def decode(self, out, image_size, input_size, thresholds):
        (h, w), (in_w, in_h) = image_size, input_size
        uv, keypoint_scores = decode_keypoints(out)
        uv = (uv + 0.5) * np.array([w / in_w, h / in_h]) - 0.5
        return Prediction2D(keypoints=uv, keypoint_scores=keypoint_scores)

    def extract(self, prediction, depth, intrinsics, X_WC, hull, *, d_thres, d_max,
                keypoint_threshold, window):
        seen = prediction.keypoint_scores >= keypoint_threshold
        points = extraction.keypoint_points(depth, prediction.keypoints,
                                            prediction.keypoint_scores, intrinsics, X_WC, hull,
                                            min_score=keypoint_threshold, window=window,
                                            d_thres=d_thres, d_max=d_max)
        return Extracted(list(points.values()), bool(seen.any()))

    def scorer(self, thresholds):
        return _PckScorer(thresholds.keypoint)

    def score_summary(self, validation):
        return f"PCK@0.1 {validation['pck@0.1']:.3f}, PCK@5px {validation['pck@5px']:.3f}"


SPEC = PoseEstimation()
