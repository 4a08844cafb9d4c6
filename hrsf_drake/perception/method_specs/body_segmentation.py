"""Human body segmentation (the paper: Mask R-CNN): a person mask, one whole-body point.

- Head: one person logit per pixel at stride 2, upsampled to the image (`decode_mask`).
- Training: on windows; binary cross-entropy plus soft Dice at stride 2 (targets: the 2 x 2
  blocks' majority label).
- 3D: the point closest to the hull in the mask's main blobs (`extraction.main_blobs`).
- Scores: mask IoU, overall and per frame. Truth: the whole body's visible surface point closest to
  the hull.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from hrsf_drake.perception import extraction, networks, scores
from hrsf_drake.perception.method_specs.base import (
    Extracted, MethodSpec, Prediction2D, Scorer, TruthPoints)
from hrsf_drake.perception.training_targets import dice_loss, downsample_parts


def decode_mask(out: torch.Tensor, size: tuple[int, int], threshold: float = 0.5
                ) -> tuple[np.ndarray, np.ndarray]:
    """(mask bool H x W, person probability H x W) of one image's segmentation output."""
    prob = torch.sigmoid(networks.upsample_logits(out[:1], size))[0, 0].numpy()
    return prob >= threshold, prob


class _MaskScorer(Scorer):
    def __init__(self):
        self.confusion = scores.ConfusionMatrix(2)
        self.per_frame = []

    def add(self, prediction, *, parts, box, kp_uv, kp_visible):
        truth_mask = parts > 0
        self.confusion.add(truth_mask, prediction.mask)
        if truth_mask.any():
            self.per_frame.append(scores.frame_mask_iou(truth_mask, prediction.mask))

    def scores(self):
        return scores.mask_scores(self.confusion, self.per_frame)


class BodySegmentation(MethodSpec):
    name = "body_segmentation"
    title = "Human Body Segmentation"
    per_region = False
    truth_points = TruthPoints.SURFACE
    output_channels = 1
    stride = networks.DENSE_STRIDE
    trains_on_windows = True

    def targets(self, parts, boxes, kp_uv, kp_visible):
        return {"parts2": torch.from_numpy(downsample_parts(parts))}

    def loss(self, out, batch, class_weights):
        target = (batch["parts2"] > 0).float()[:, None]
        return F.binary_cross_entropy_with_logits(out, target) + \
            dice_loss(torch.sigmoid(out), target)

    def decode(self, out, image_size, input_size, thresholds):
        mask, prob = decode_mask(out, image_size, thresholds.mask)
        return Prediction2D(mask=mask, mask_prob=prob)

    def extract(self, prediction, depth, intrinsics, X_WC, hull, *, d_thres, d_max,
                keypoint_threshold, window):
        if not prediction.mask.any():
            return Extracted([], False)
        mask = extraction.main_blobs(prediction.mask)
        confidence = float(prediction.mask_prob[mask].mean())
        point = extraction.closest_point_in_mask(depth, mask, intrinsics, X_WC, hull,
                                                 confidence=confidence, d_thres=d_thres,
                                                 d_max=d_max)
        return Extracted([point] if point is not None else [], True)

    def scorer(self, thresholds):
        return _MaskScorer()

    def score_summary(self, validation):
        return f"mask IoU {validation['mask_iou']:.3f}"


SPEC = BodySegmentation()
