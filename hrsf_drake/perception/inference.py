"""One perception method end to end on one frame: the network on the colour image, the paper's 3D
extraction on the aligned depth image, the result as a `PerceptionOutput`.

`Detector` runs a loaded network and decodes its 2D result (`Prediction2D`) at the image's
resolution; `PerceptionMethod.run(color, depth, hull)` adds the 3D extraction (`extraction`) and
the world transform and times both stages with the wall clock; the LeafSystem turns any exception
into a FAILED output with the reason.

One step beyond the paper's rules, before the extraction of the mask and part methods: blobs of
person pixels smaller than `MIN_BLOB_FRACTION` of the largest blob are dropped (`main_blobs`). A
stray false positive on the robot is close to the hull by construction, so the "closest point"
rule would otherwise pick it.

And one more, the known-scene filter of real RGB-D safety systems: depth pixels where the robot
is seen (a self-filter such as ROS's realtime_urdf_filter renders the robot's model at its measured
joint positions) or the static cell is (a background depth image of the empty cell) are invalid for
the person's points (`known_mask`). A point on the robot is inside its own hull and the table is
next to it, so without the filter every false positive there would stop the robot. Pixels where the
worker is in front of the robot or the cell are not filtered.

No Drake: the LeafSystem `hrsf_drake.systems.perception.Perception` wraps this.
"""

from __future__ import annotations

import dataclasses
import time

import cv2
import numpy as np
import torch

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception import extraction, networks
from hrsf_drake.perception.extraction import ExtractedPoint
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.perception.weights import LoadedModel, load_model

# Default decision thresholds (stored in each model's metadata, which wins).
BOX_THRESHOLD = 0.3
MASK_THRESHOLD = 0.5
KEYPOINT_THRESHOLD = 0.3
# Parts: a region needs this many pixels in the image to count as detected.
MIN_PART_PIXELS = 3
# Masks and parts: connected blobs of person pixels smaller than this fraction of the largest blob
# are dropped (stray false positives, e.g. on the robot, would otherwise be "closest").
MIN_BLOB_FRACTION = 0.2


@dataclasses.dataclass
class Prediction2D:
    boxes: np.ndarray | None = None  # N x 4 (x0, y0, x1, y1), best first
    box_scores: np.ndarray | None = None  # N
    mask: np.ndarray | None = None  # H x W bool
    mask_prob: np.ndarray | None = None  # H x W
    keypoints: np.ndarray | None = None  # K x 2 (u, v)
    keypoint_scores: np.ndarray | None = None  # K
    parts: np.ndarray | None = None  # H x W uint8 region index
    part_confidence: np.ndarray | None = None  # H x W


class Detector:
    """A loaded network and its decoding, for images of the camera's resolution."""

    def __init__(self, model: LoadedModel, threads: int | None = None):
        self.model = model
        self.method = model.method
        self.threads = threads
        thresholds = model.metadata.get("thresholds", {})
        self.box_threshold = float(thresholds.get("box", BOX_THRESHOLD))
        self.mask_threshold = float(thresholds.get("mask", MASK_THRESHOLD))
        self.keypoint_threshold = float(thresholds.get("keypoint", KEYPOINT_THRESHOLD))

    def forward(self, color: np.ndarray) -> torch.Tensor:
        """The raw network output of one RGB uint8 image at the network's input size."""
        w, h = self.model.input_size
        if color.shape[:2] != (h, w):
            color = cv2.resize(color, (w, h), interpolation=cv2.INTER_AREA)
        if self.threads is not None and torch.get_num_threads() != self.threads:
            torch.set_num_threads(self.threads)
        with torch.inference_mode(), networks.denormals_flushed():
            return self.model.net(networks.to_input(color))

    def decode(self, out: torch.Tensor, image_size: tuple[int, int]) -> Prediction2D:
        """The 2D result at `image_size` (H, W) from a raw output at the network's input size."""
        h, w = image_size
        in_w, in_h = self.model.input_size
        sx, sy = w / in_w, h / in_h
        m = self.method
        if m is Method.BODY_RECOGNITION:
            boxes, scores = networks.decode_boxes(out, threshold=self.box_threshold,
                                                  image_size=(in_h, in_w))
            boxes = (boxes + 0.5) * np.array([sx, sy, sx, sy]) - 0.5
            return Prediction2D(boxes=boxes, box_scores=scores)
        if m is Method.BODY_SEGMENTATION:
            mask, prob = networks.decode_mask(out, (h, w), self.mask_threshold)
            return Prediction2D(mask=mask, mask_prob=prob)
        if m is Method.POSE_ESTIMATION:
            uv, scores = networks.decode_keypoints(out)
            uv = (uv + 0.5) * np.array([sx, sy]) - 0.5
            return Prediction2D(keypoints=uv, keypoint_scores=scores)
        parts, confidence = networks.decode_parts(out, (h, w))
        return Prediction2D(parts=parts, part_confidence=confidence)

    def predict(self, color: np.ndarray) -> Prediction2D:
        return self.decode(self.forward(color), color.shape[:2])


def main_blobs(mask: np.ndarray, min_fraction: float = MIN_BLOB_FRACTION) -> np.ndarray:
    """`mask` without its 8-connected blobs smaller than `min_fraction` of the largest one."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return mask
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(areas >= min_fraction * areas.max()) + 1
    return np.isin(labels, keep)


@dataclasses.dataclass(frozen=True)
class Extracted:
    points: list[ExtractedPoint]
    detected: bool  # the network saw a person (a box, mask pixels, a keypoint, a part)


def extract_points(method: Method, prediction: Prediction2D, depth: np.ndarray,
                   intrinsics: CameraIntrinsics, X_WC, hull: np.ndarray, *,
                   d_thres: float = extraction.D_THRES, d_max: float = extraction.D_MAX,
                   keypoint_threshold: float = KEYPOINT_THRESHOLD,
                   window: int = extraction.KEYPOINT_WINDOW) -> Extracted:
    """The paper's 3D extraction of `method` (see `extraction`)."""
    kwargs = dict(d_thres=d_thres, d_max=d_max)
    if method is Method.BODY_RECOGNITION:
        if prediction.boxes is None or len(prediction.boxes) == 0:
            return Extracted([], False)
        # One whole-body point: the closest over the detected boxes.
        found = [extraction.closest_point_in_box(depth, box, intrinsics, X_WC, hull,
                                                 confidence=score, **kwargs)
                 for box, score in zip(prediction.boxes, prediction.box_scores)]
        found = [p for p in found if p is not None]
        return Extracted([min(found, key=lambda p: p.hull_distance)] if found else [], True)
    if method is Method.BODY_SEGMENTATION:
        if not prediction.mask.any():
            return Extracted([], False)
        mask = main_blobs(prediction.mask)
        confidence = float(prediction.mask_prob[mask].mean())
        point = extraction.closest_point_in_mask(depth, mask, intrinsics, X_WC, hull,
                                                 confidence=confidence, **kwargs)
        return Extracted([point] if point is not None else [], True)
    if method is Method.POSE_ESTIMATION:
        seen = prediction.keypoint_scores >= keypoint_threshold
        points = extraction.keypoint_points(depth, prediction.keypoints,
                                            prediction.keypoint_scores, intrinsics, X_WC, hull,
                                            min_score=keypoint_threshold, window=window, **kwargs)
        return Extracted(list(points.values()), bool(seen.any()))
    parts = np.where(main_blobs(prediction.parts > 0), prediction.parts, 0).astype(np.uint8)
    counts = np.bincount(parts.ravel(), minlength=extraction.NUM_PART_CLASSES)
    small = np.flatnonzero(counts < MIN_PART_PIXELS)
    if len(small):
        parts = np.where(np.isin(parts, small), 0, parts).astype(np.uint8)
    points = extraction.closest_point_per_part(depth, parts, intrinsics, X_WC, hull,
                                               confidence=prediction.part_confidence, **kwargs)
    return Extracted(list(points.values()), bool((parts > 0).any()))


def output_status(extracted: Extracted) -> tuple[PerceptionStatus, str]:
    """OK with points; FAILED when a person was seen but no valid depth was found for them (never
    "nobody there"); NO_PERSON when nothing was detected."""
    if extracted.points:
        return PerceptionStatus.OK, ""
    if extracted.detected:
        return PerceptionStatus.FAILED, "person detected but no valid depth in the detection"
    return PerceptionStatus.NO_PERSON, ""


@dataclasses.dataclass(frozen=True)
class StageTimes:
    t_alg: float  # s, the network's inference and decoding
    t_3d: float  # s, the 3D extraction and world transform


class PerceptionMethod:
    """A method's network and 3D extraction: color + depth + hull -> points in the world."""

    def __init__(self, method: Method | str, intrinsics: CameraIntrinsics, X_WC, *,
                 model: LoadedModel | None = None, weights=None, threads: int | None = 2,
                 d_thres: float = extraction.D_THRES, d_max: float = extraction.D_MAX):
        self.method = Method.parse(method) if isinstance(method, str) else method
        self.model = model if model is not None else load_model(weights, self.method)
        if self.model.method is not self.method:
            raise ValueError(f"model is for {self.model.method.value}, not {self.method.value}")
        self.detector = Detector(self.model, threads=threads)
        self.intrinsics = intrinsics
        self.X_WC = extraction.as_pose_matrix(X_WC)
        self.d_thres, self.d_max = d_thres, d_max

    def run(self, color: np.ndarray, depth: np.ndarray, hull: np.ndarray,
            known_mask: np.ndarray | None = None) -> tuple[Prediction2D, Extracted, StageTimes]:
        """The 2D prediction, the extracted points and the stage times; may raise. `known_mask`
        (H x W bool, the pixels where the robot or the cell is seen) invalidates those depth
        pixels."""
        color = np.asarray(color)
        if color.ndim != 3 or color.shape[2] < 3:
            raise ValueError(f"colour image must be H x W x 3 (or 4), got {color.shape}")
        color = np.ascontiguousarray(color[:, :, :3], dtype=np.uint8)
        depth = extraction.depth_2d(depth)
        k = self.intrinsics
        if color.shape[:2] != (k.height, k.width) or depth.shape != (k.height, k.width):
            raise ValueError(f"images {color.shape[:2]} / {depth.shape} do not match the camera "
                             f"({k.height}, {k.width})")
        if known_mask is not None:
            known_mask = np.asarray(known_mask, dtype=bool)
            if known_mask.shape != depth.shape:
                raise ValueError(f"known-scene mask {known_mask.shape} does not match the depth "
                                 f"image {depth.shape}")
        t0 = time.perf_counter()
        prediction = self.detector.predict(color)
        t1 = time.perf_counter()
        if known_mask is not None:
            depth = np.where(known_mask, np.float32(0.0), depth)  # below d_thres: invalid
        extracted = extract_points(self.method, prediction, depth, k, self.X_WC, hull,
                                   d_thres=self.d_thres, d_max=self.d_max,
                                   keypoint_threshold=self.detector.keypoint_threshold)
        t2 = time.perf_counter()
        return prediction, extracted, StageTimes(t1 - t0, t2 - t1)
