"""Building blocks of the methods' training targets and losses (`method_specs`): Gaussian
heatmaps, region images at stride 2, CenterNet's focal loss and the soft Dice loss.

Plain numpy and torch.
"""

from __future__ import annotations

import numpy as np
import torch

from hrsf_drake.perception.extraction import NUM_PART_CLASSES


def downsample_parts(parts: np.ndarray) -> np.ndarray:
    """Region index images (N x H x W) at stride 2: the most frequent label of each 2 x 2 block
    (ties: the larger label, so thin parts survive against the background)."""
    n, h, w = parts.shape
    hp, wp = -(-h // 2) * 2, -(-w // 2) * 2
    padded = np.zeros((n, hp, wp), parts.dtype)
    padded[:, :h, :w] = parts
    blocks = padded.reshape(n, hp // 2, 2, wp // 2, 2).transpose(0, 1, 3, 2, 4).reshape(
        n, hp // 2, wp // 2, 4).astype(np.int64)
    counts = np.zeros((n, hp // 2, wp // 2, NUM_PART_CLASSES), np.int64)
    for k in range(4):
        np.put_along_axis(counts, blocks[..., k:k + 1],
                          np.take_along_axis(counts, blocks[..., k:k + 1], -1) + 1, -1)
    score = counts * NUM_PART_CLASSES + np.arange(NUM_PART_CLASSES)
    return score.argmax(-1).astype(np.uint8)


def gaussian(shape, cx, cy, sigma) -> np.ndarray:
    h, w = shape
    ys, xs = np.ogrid[:h, :w]
    return np.exp(-((xs - cx) ** 2 + (ys - cy) ** 2) / (2 * sigma ** 2))


def focal_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """CenterNet's penalty-reduced pixel-wise focal loss (alpha 2, beta 4), per positive."""
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = target.ge(0.999).float()
    pos_loss = -torch.log(p) * (1 - p) ** 2 * pos
    neg_loss = -torch.log(1 - p) * p ** 2 * (1 - target) ** 4 * (1 - pos)
    return (pos_loss.sum() + neg_loss.sum()) / pos.sum().clamp(min=1.0)


def dice_loss(prob: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """1 - soft Dice over the batch, per channel, averaged over the channels present."""
    dims = (0, 2, 3)
    inter = (prob * target).sum(dims)
    total = prob.sum(dims) + target.sum(dims)
    present = target.sum(dims) > 0
    dice = (2 * inter + 1.0) / (total + 1.0)
    return (1 - dice[present]).mean() if present.any() else prob.sum() * 0
