"""Human body part segmentation (the paper: body part parsing): one point per body region.

- Head: 13 logits per pixel at stride 2 (not a person, then the 12 ISO/TS 15066 regions),
  upsampled to the image (`decode_parts`).
- Training: on windows; class-weighted cross-entropy (weights from the training set's pixel
  frequencies, `part_class_weights`) plus soft Dice over the classes present, at stride 2.
- 3D: per region, the point closest to the hull, in the main blobs of person pixels
  (`extraction.main_blobs`), of the regions with at least `MIN_PART_PIXELS` pixels.
- Scores: per-region IoU and mIoU. Truth: per region, its visible surface point closest to the
  hull.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from hrsf_drake.perception import extraction, networks, scores
from hrsf_drake.perception.extraction import NUM_PART_CLASSES
from hrsf_drake.perception.method_specs.base import (
    Extracted, MethodSpec, Prediction2D, Scorer, TruthPoints)
from hrsf_drake.perception.training_targets import dice_loss, downsample_parts

# A region needs this many pixels in the image to count as detected.
MIN_PART_PIXELS = 3


def decode_parts(out: torch.Tensor, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(region index uint8 H x W, the chosen class's probability H x W) of one image."""
    prob = torch.softmax(networks.upsample_logits(out[:1], size), dim=1)[0]
    confidence, labels = prob.max(dim=0)
    return labels.numpy().astype(np.uint8), confidence.numpy()


def part_class_weights(parts: np.ndarray) -> torch.Tensor:
    counts = np.bincount(parts[::4, ::2, ::2].ravel(), minlength=NUM_PART_CLASSES).astype(float)
    freq = counts / counts.sum()
    median = np.median(freq[freq > 0])
    weights = np.sqrt(median / np.maximum(freq, 1e-6))
    return torch.tensor(np.clip(weights / weights[freq > 0].min(), 1.0, 20.0), dtype=torch.float32)


class _PartScorer(Scorer):
    def __init__(self):
        self.confusion = scores.ConfusionMatrix(NUM_PART_CLASSES)

    def add(self, prediction, *, parts, box, kp_uv, kp_visible):
        self.confusion.add(parts, prediction.parts)

    def scores(self):
        return scores.part_scores(self.confusion)


class BodyPartSegmentation(MethodSpec):
    name = "body_part_segmentation"
    title = "Human Body Part Segmentation"
    per_region = True
    truth_points = TruthPoints.SURFACE
    output_channels = NUM_PART_CLASSES
    stride = networks.DENSE_STRIDE
    trains_on_windows = True

    def targets(self, parts, boxes, kp_uv, kp_visible):
        return {"parts2": torch.from_numpy(downsample_parts(parts))}

    def loss(self, out, batch, class_weights):
        target = batch["parts2"].long()
        ce = F.cross_entropy(out, target, weight=class_weights)
        onehot = F.one_hot(target, NUM_PART_CLASSES).permute(0, 3, 1, 2).float()
        return ce + dice_loss(torch.softmax(out, dim=1)[:, 1:], onehot[:, 1:])

    def class_weights(self, parts):
        return part_class_weights(parts)

    def decode(self, out, image_size, input_size, thresholds):
        parts, confidence = decode_parts(out, image_size)
        return Prediction2D(parts=parts, part_confidence=confidence)

    def extract(self, prediction, depth, intrinsics, X_WC, hull, *, d_thres, d_max,
                keypoint_threshold, window):
        parts = np.where(extraction.main_blobs(prediction.parts > 0), prediction.parts,
                         0).astype(np.uint8)
        counts = np.bincount(parts.ravel(), minlength=NUM_PART_CLASSES)
        small = np.flatnonzero(counts < MIN_PART_PIXELS)
        if len(small):
            parts = np.where(np.isin(parts, small), 0, parts).astype(np.uint8)
        points = extraction.closest_point_per_part(depth, parts, intrinsics, X_WC, hull,
                                                   confidence=prediction.part_confidence,
                                                   d_thres=d_thres, d_max=d_max)
        return Extracted(list(points.values()), bool((parts > 0).any()))

    def scorer(self, thresholds):
        return _PartScorer()

    def score_summary(self, validation):
        return f"mIoU {validation['part_miou']:.3f}"


SPEC = BodyPartSegmentation()
