"""Overlays of what a perception method found in a colour image, and a strip of several.

`draw_overlay` tints the person mask, colours the body-part map by region, draws the boxes and the
keypoints of a `Prediction2D`, marks the 3D points the safety logic received (projected back into
the image) with their region's name, and writes a caption (status, separation, speed cap) on a
banner. `image_strip` tiles overlays into one image.

Plain numpy and OpenCV (headless): no Drake.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception.method_specs.base import Prediction2D

# One colour per region index (0: background), RGB.
_PALETTE = np.array([[0, 0, 0]] + [
    [int(c) for c in cv2.cvtColor(np.uint8([[[int(180 * i / 13), 220, 255]]]),
                                  cv2.COLOR_HSV2RGB)[0, 0]] for i in range(13)], dtype=np.uint8)
_BANNER = 16  # px


def _project(points_W: np.ndarray, intrinsics: CameraIntrinsics, X_WC: np.ndarray) -> np.ndarray:
    X_CW = np.linalg.inv(np.asarray(X_WC, dtype=float))
    p = np.asarray(points_W, dtype=float).reshape(-1, 3)
    p_C = p @ X_CW[:3, :3].T + X_CW[:3, 3]
    uv = np.full((len(p), 2), np.nan)
    front = p_C[:, 2] > 1e-6
    if front.any():
        uv[front] = intrinsics.project(p_C[front])
    return uv


def draw_overlay(color: np.ndarray | None, intrinsics: CameraIntrinsics, *,
                 prediction: Prediction2D | None = None,
                 points: Sequence[tuple[str, np.ndarray]] = (), X_WC: np.ndarray | None = None,
                 caption: str = "", failed: bool = False,
                 keypoint_threshold: float = 0.3) -> np.ndarray:
    """An RGB uint8 image (H + banner) x W: `color` (grey where None) with the prediction (its
    keypoints from `keypoint_threshold` up) and the named 3D `points` (name, p_W) drawn, and
    `caption` on a banner, red when `failed`."""
    k = intrinsics
    if color is None:
        image = np.full((k.height, k.width, 3), 96, dtype=np.uint8)
    else:
        image = np.ascontiguousarray(np.asarray(color)[:, :, :3], dtype=np.uint8).copy()
    if prediction is not None:
        if prediction.parts is not None:
            parts = np.asarray(prediction.parts, dtype=np.intp)
            tinted = _PALETTE[np.clip(parts, 0, len(_PALETTE) - 1)]
            on = parts > 0
            image[on] = (0.45 * image[on] + 0.55 * tinted[on]).astype(np.uint8)
        elif prediction.mask is not None:
            on = np.asarray(prediction.mask, dtype=bool)
            image[on] = (0.5 * image[on] + 0.5 * np.array([40, 220, 60])).astype(np.uint8)
        if prediction.boxes is not None:
            for x0, y0, x1, y1 in np.asarray(prediction.boxes, dtype=float).reshape(-1, 4):
                cv2.rectangle(image, (int(x0), int(y0)), (int(x1), int(y1)), (255, 220, 0), 2)
        if prediction.keypoints is not None:
            scores = prediction.keypoint_scores
            for j, (u, v) in enumerate(np.asarray(prediction.keypoints, dtype=float)):
                if np.isfinite(u) and np.isfinite(v) and (scores is None or
                                                          scores[j] >= keypoint_threshold):
                    cv2.circle(image, (int(round(u)), int(round(v))), 3, (0, 200, 255), -1)
    if points and X_WC is not None:
        uv = _project(np.array([p for _, p in points]), k, X_WC)
        for (name, _), (u, v) in zip(points, uv):
            if not (np.isfinite(u) and np.isfinite(v)):
                continue
            center = (int(round(u)), int(round(v)))
            cv2.drawMarker(image, center, (255, 0, 255), cv2.MARKER_CROSS, 10, 2)
            cv2.putText(image, name, (center[0] + 4, center[1] - 4), cv2.FONT_HERSHEY_SIMPLEX,
                        0.3, (255, 255, 255), 1, cv2.LINE_AA)
    banner = np.full((_BANNER, k.width, 3), (170, 30, 30) if failed else (30, 30, 30),
                     dtype=np.uint8)
    cv2.putText(banner, caption, (3, _BANNER - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35,
                (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([banner, image])


def image_strip(images: Sequence[np.ndarray], columns: int = 4) -> np.ndarray:
    """The images (equal sizes, RGB) tiled row by row, `columns` per row, black where none."""
    if not images:
        raise ValueError("no images to tile")
    h, w = images[0].shape[:2]
    rows = -(-len(images) // columns)
    strip = np.zeros((rows * h, min(columns, len(images)) * w, 3), dtype=np.uint8)
    for i, image in enumerate(images):
        r, c = divmod(i, columns)
        strip[r * h:(r + 1) * h, c * w:(c + 1) * w] = image[:, :, :3]
    return strip
