"""Human body recognition (the paper: SSD): person boxes, one whole-body point.

- Head: a CenterNet-style detector at stride 4: a person-centre heatmap, the box size (log w,
  log h in pixels / 4) and the centre's sub-pixel offset; boxes with scores from the heatmap's
  peaks (`decode_boxes`).
- Training: on whole frames (the boxes need the whole person in view); CenterNet's penalty-reduced
  focal loss on the centre heatmap (Gaussians of sigma 0.15 x the box's shorter side), L1 on log
  size and on the centre offset.
- 3D: the point closest to the hull over the detected boxes.
- Scores: AP50. Truth: the whole body's visible surface point closest to the hull.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

from hrsf_drake.perception import extraction, networks, scores
from hrsf_drake.perception.method_specs.base import (
    Extracted, MethodSpec, Prediction2D, Scorer, Thresholds, TruthPoints)
from hrsf_drake.perception.training_targets import focal_loss, gaussian

STRIDE = networks.BOX_STRIDE


def box_targets(boxes: list[np.ndarray | None], shape: tuple[int, int]) -> dict[str, torch.Tensor]:
    h, w = shape
    hs, ws = -(-h // STRIDE), -(-w // STRIDE)
    n = len(boxes)
    heat = np.zeros((n, 1, hs, ws), np.float32)
    size = np.zeros((n, 2, hs, ws), np.float32)
    offset = np.zeros((n, 2, hs, ws), np.float32)
    where = np.zeros((n, 1, hs, ws), np.float32)
    for i, box in enumerate(boxes):
        if box is None:
            continue
        cx, cy = networks.image_to_stride(np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2]),
                                          STRIDE)
        bw, bh = max(box[2] - box[0], 1.0), max(box[3] - box[1], 1.0)
        sigma = max(0.8, 0.15 * min(bw, bh) / STRIDE)
        c, r = int(np.clip(round(cx), 0, ws - 1)), int(np.clip(round(cy), 0, hs - 1))
        g = gaussian((hs, ws), c, r, sigma)
        g[r, c] = 1.0
        heat[i, 0] = g
        size[i, :, r, c] = np.log([bw / STRIDE, bh / STRIDE])
        offset[i, :, r, c] = [cx - c, cy - r]
        where[i, 0, r, c] = 1.0
    return {k: torch.from_numpy(v) for k, v in
            dict(heat=heat, size=size, offset=offset, where=where).items()}


def decode_boxes(out: torch.Tensor, *, threshold: float = 0.3, max_boxes: int = 10,
                 image_size: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(boxes N x 4 as x0, y0, x1, y1 in image pixels, scores N), best first, of one image's
    CenterNet output: local maxima of the centre heatmap (3 x 3) above `threshold`."""
    heat = torch.sigmoid(out[:1, :1])
    peaks = (heat == F.max_pool2d(heat, 3, 1, 1)) & (heat >= threshold)
    heat = heat[0, 0].numpy()
    rows, cols = np.nonzero(peaks[0, 0].numpy())
    order = np.argsort(-heat[rows, cols])[:max_boxes]
    size = out[0, 1:3].numpy()
    offset = out[0, 3:5].numpy()
    boxes, box_scores = [], []
    for i in order:
        r, c = rows[i], cols[i]
        cx = networks.stride_to_image(c + offset[0, r, c], STRIDE)
        cy = networks.stride_to_image(r + offset[1, r, c], STRIDE)
        bw, bh = np.exp(np.clip(size[:, r, c], -3, 6)) * STRIDE
        box = np.array([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2])
        if image_size is not None:
            h, w = image_size
            box = np.clip(box, [0, 0, 0, 0], [w - 1, h - 1, w - 1, h - 1])
        boxes.append(box)
        box_scores.append(float(heat[r, c]))
    return np.array(boxes).reshape(-1, 4), np.array(box_scores)


class _ApScorer(Scorer):
    def __init__(self):
        self.detections, self.truths = [], []

    def add(self, prediction, *, parts, box, kp_uv, kp_visible):
        self.detections.append((prediction.boxes, prediction.box_scores))
        self.truths.append(box)

    def scores(self):
        return {"ap50": scores.average_precision(self.detections, self.truths, 0.5)}


class BodyRecognition(MethodSpec):
    name = "body_recognition"
    title = "Human Body Recognition"
    per_region = False
    truth_points = TruthPoints.SURFACE
    output_channels = 5  # centre heatmap, log size (2), offset (2)
    stride = STRIDE
    trains_on_windows = False

    def init_head(self, bias):
        # The heatmap starts at a low probability (CenterNet's prior of 0.01).
        with torch.no_grad():
            bias.zero_()
            bias[:1] = -math.log((1 - 0.01) / 0.01)

    def targets(self, parts, boxes, kp_uv, kp_visible):
        return {"boxes": box_targets(boxes, parts.shape[1:])}

    def loss(self, out, batch, class_weights):
        t = batch["boxes"]
        heat = focal_loss(out[:, :1], t["heat"])
        n = t["where"].sum().clamp(min=1.0)
        size_l = (torch.abs(out[:, 1:3] - t["size"]) * t["where"]).sum() / n
        offset_l = (torch.abs(out[:, 3:5] - t["offset"]) * t["where"]).sum() / n
        return heat + size_l + offset_l

    def decode(self, out, image_size, input_size, thresholds: Thresholds):
        (h, w), (in_w, in_h) = image_size, input_size
        sx, sy = w / in_w, h / in_h
        boxes, box_scores = decode_boxes(out, threshold=thresholds.box, image_size=(in_h, in_w))
        boxes = (boxes + 0.5) * np.array([sx, sy, sx, sy]) - 0.5
        return Prediction2D(boxes=boxes, box_scores=box_scores)

    def extract(self, prediction, depth, intrinsics, X_WC, hull, *, d_thres, d_max,
                keypoint_threshold, window):
        if prediction.boxes is None or len(prediction.boxes) == 0:
            return Extracted([], False)
        # One whole-body point: the closest over the detected boxes.
        found = [extraction.closest_point_in_box(depth, box, intrinsics, X_WC, hull,
                                                 confidence=score, d_thres=d_thres, d_max=d_max)
                 for box, score in zip(prediction.boxes, prediction.box_scores)]
        found = [p for p in found if p is not None]
        return Extracted([min(found, key=lambda p: p.hull_distance)] if found else [], True)

    def scorer(self, thresholds):
        return _ApScorer()

    def score_summary(self, validation):
        return f"AP50 {validation['ap50']:.3f}"


SPEC = BodyRecognition()
