"""Validation scores of the perception networks against the dataset's ground truth.

- boxes: AP50, the average precision at IoU >= 0.5 (all-point interpolated, as PASCAL VOC 2010+),
  one ground-truth box per frame with a visible person;
- mask: the intersection over union of the person mask, over all frames pooled (and the mean of
  the per-frame IoUs of the frames with a person);
- keypoints: PCK, the fraction of visible ground-truth keypoints predicted (score >= the method's
  threshold) within alpha times the longer side of the person's box (alpha 0.1), and within 5 px;
- parts: per-class IoU pooled over all frames, and mIoU, their mean over the 12 body regions.

Plain numpy.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrsf_drake.perception.extraction import NUM_PART_CLASSES, REGIONS


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes a (N x 4) against b (M x 4), x0 y0 x1 y1 with edges included (pixels)."""
    a = np.asarray(a, float).reshape(-1, 4)
    b = np.asarray(b, float).reshape(-1, 4)
    x0 = np.maximum(a[:, None, 0], b[None, :, 0])
    y0 = np.maximum(a[:, None, 1], b[None, :, 1])
    x1 = np.minimum(a[:, None, 2], b[None, :, 2])
    y1 = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(x1 - x0 + 1, 0, None) * np.clip(y1 - y0 + 1, 0, None)
    area_a = (a[:, 2] - a[:, 0] + 1) * (a[:, 3] - a[:, 1] + 1)
    area_b = (b[:, 2] - b[:, 0] + 1) * (b[:, 3] - b[:, 1] + 1)
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-9)


def average_precision(detections: list[tuple[np.ndarray, np.ndarray]],
                      truths: list[np.ndarray | None], iou_threshold: float = 0.5) -> float:
    """AP of per-frame detections (boxes, scores) against per-frame truth (one box or None)."""
    records = []  # (score, is_true_positive)
    n_truth = sum(t is not None for t in truths)
    for (boxes, scores), truth in zip(detections, truths):
        order = np.argsort(-np.asarray(scores))
        matched = False
        for i in order:
            tp = False
            if truth is not None and not matched:
                if box_iou(boxes[i], truth)[0, 0] >= iou_threshold:
                    tp = matched = True
            records.append((float(scores[i]), tp))
    if n_truth == 0:
        return float("nan")
    if not records:
        return 0.0
    records.sort(key=lambda r: -r[0])
    tp = np.cumsum([r[1] for r in records])
    fp = np.cumsum([not r[1] for r in records])
    recall = tp / n_truth
    precision = tp / np.maximum(tp + fp, 1e-9)
    # All-point interpolation: the precision envelope integrated over recall.
    mrec = np.concatenate([[0.0], recall, [1.0]])
    mpre = np.concatenate([[0.0], precision, [0.0]])
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    steps = np.flatnonzero(mrec[1:] != mrec[:-1])
    return float(np.sum((mrec[steps + 1] - mrec[steps]) * mpre[steps + 1]))


@dataclasses.dataclass
class ConfusionMatrix:
    """Pixel counts of (truth, prediction) classes, accumulated frame by frame."""

    classes: int
    counts: np.ndarray = None

    def __post_init__(self):
        if self.counts is None:
            self.counts = np.zeros((self.classes, self.classes), dtype=np.int64)

    def add(self, truth: np.ndarray, prediction: np.ndarray) -> None:
        truth = np.asarray(truth, np.int64).ravel()
        prediction = np.asarray(prediction, np.int64).ravel()
        if truth.shape != prediction.shape:
            raise ValueError(f"shapes differ: {truth.shape} vs {prediction.shape}")
        self.counts += np.bincount(truth * self.classes + prediction,
                                   minlength=self.classes ** 2).reshape(self.classes, self.classes)

    def ious(self) -> np.ndarray:
        """IoU per class (NaN for a class absent from both truth and prediction)."""
        tp = np.diag(self.counts).astype(float)
        union = self.counts.sum(0) + self.counts.sum(1) - tp
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(union > 0, tp / union, np.nan)


def mask_scores(confusion: ConfusionMatrix, per_frame: list[float]) -> dict[str, float]:
    return {"mask_iou": float(confusion.ious()[1]),
            "mask_iou_mean_per_frame": float(np.mean(per_frame)) if per_frame else float("nan")}


def frame_mask_iou(truth: np.ndarray, prediction: np.ndarray) -> float:
    union = np.logical_or(truth, prediction).sum()
    return float(np.logical_and(truth, prediction).sum() / union) if union else 1.0


def part_scores(confusion: ConfusionMatrix) -> dict:
    ious = confusion.ious()
    regions = {r.value: float(ious[i + 1]) for i, r in enumerate(REGIONS)}
    return {"part_iou": regions, "background_iou": float(ious[0]),
            "part_miou": float(np.nanmean(ious[1:NUM_PART_CLASSES]))}


@dataclasses.dataclass
class PckCounter:
    alpha: float = 0.1
    pixels: float = 5.0
    total: int = 0
    hits_alpha: int = 0
    hits_pixels: int = 0

    def add(self, pred_uv, pred_scores, truth_uv, truth_visible, box, min_score: float) -> None:
        if box is None or not np.all(np.isfinite(box)):
            return
        size = max(box[2] - box[0], box[3] - box[1]) + 1
        for k in np.flatnonzero(truth_visible):
            self.total += 1
            if pred_scores[k] < min_score:
                continue
            error = float(np.linalg.norm(np.asarray(pred_uv[k]) - np.asarray(truth_uv[k])))
            self.hits_alpha += error <= self.alpha * size
            self.hits_pixels += error <= self.pixels

    def scores(self) -> dict[str, float]:
        n = max(self.total, 1)
        return {f"pck@{self.alpha:g}": self.hits_alpha / n,
                f"pck@{self.pixels:g}px": self.hits_pixels / n, "keypoints": self.total}
