"""mediapipe's BlazePose (pose detector + full landmark model) run with LiteRT, no mediapipe.

The two `.tflite` files ship in `models/blazepose/` (taken from the mediapipe 0.10.14 wheel,
Apache-2.0; see the README there). This module re-implements the CPU graph of mediapipe's legacy
pose solution, detecting on every frame (no tracking between frames, so every frame stands alone):

1. Pose detector (`pose_detection_cpu.pbtxt`): the image letterboxed into 224 x 224 (zero border,
   values in [-1, 1]); 2254 SSD anchors (`ssd_anchors_calculator.cc`: 5 layers, strides
   8, 16, 32, 32, 32, fixed anchor size, two anchors per layer and cell); boxes and 4 keypoints
   decoded against them (`tensors_to_detections_calculator.cc`, scale 224, sigmoid score clipped at
   100, threshold 0.5); weighted non-maximum suppression at IoU 0.3; the letterbox removed.
   Beyond mediapipe: where the whole image shows nobody, the detector runs again on overlapping
   squares of the image's shorter side (`detection_tiles`), in which a far person is larger (on
   40 rendered frames of the cell with a person of at least 800 pixels, seed 7: found in 25
   without the tiles, 33 with them).
2. Region of interest (`pose_detection_to_roi.pbtxt`): centred on keypoint 0 (the hips' centre),
   side 2 x its distance to keypoint 1, rotated so that keypoint 1 lies straight above keypoint 0
   (target angle 90 degrees), scaled by 1.25 and squared on its long side.
3. Landmark model (`pose_landmark_by_roi_cpu.pbtxt`): the rotated ROI cropped to 256 x 256 (values
   in [0, 1]); 39 landmarks (x, y, z, visibility, presence; the first 33 are the body's) in crop
   pixels, visibility and presence through a sigmoid, the pose flag a probability (a person is
   there at >= 0.5); each landmark refined to the sigmoid-weighted mean of its heat map's 7 x 7
   cells around it where their peak is at least 0.5 (`refine_from_heatmap`, as
   `refine_landmarks_from_heatmap_calculator.cc`); projected back into the image through the ROI's
   rotation.

mediapipe's tracking from frame to frame and its temporal filters are left out.

Plain numpy and OpenCV, plus `ai_edge_litert` (imported when a model is loaded).
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from hrsf_drake.perception import litert_models

DETECTOR_FILE = "pose_detection.tflite"
LANDMARK_FILE = "pose_landmark_full.tflite"

DETECTOR_SIZE = 224
LANDMARK_SIZE = 256
NUM_ANCHORS = 2254
NUM_LANDMARKS = 33  # of the 39 outputs, the body's; the rest are auxiliary
# pose_detection_cpu.pbtxt
ANCHOR_STRIDES = (8, 16, 32, 32, 32)
SCORE_CLIP = 100.0
MIN_DETECTION_SCORE = 0.5
NMS_IOU = 0.3
# pose_detection_to_roi.pbtxt
ROI_SCALE = 1.25
# tensors_to_pose_landmarks_and_segmentation.pbtxt
POSE_FLAG_THRESHOLD = 0.5
HEATMAP_KERNEL = 7
HEATMAP_MIN_CONFIDENCE = 0.5

# BlazePose's 33 landmarks (mediapipe's PoseLandmark), left and right of the person.
LANDMARK_NAMES = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
    "right_heel", "left_foot_index", "right_foot_index")
# The limbs of the skeleton, as pairs of landmark names.
SKELETON = (
    ("left_shoulder", "right_shoulder"), ("left_hip", "right_hip"),
    ("left_shoulder", "left_hip"), ("right_shoulder", "right_hip"),
    ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("left_wrist", "left_index"), ("right_wrist", "right_index"),
    ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
    ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
    ("left_ankle", "left_foot_index"), ("right_ankle", "right_foot_index"))


def ssd_anchors() -> np.ndarray:
    """The detector's anchor centres (2254 x 2, normalised x, y), in its output's order."""
    centres = []
    layer = 0
    while layer < len(ANCHOR_STRIDES):
        stride = ANCHOR_STRIDES[layer]
        same = sum(1 for s in ANCHOR_STRIDES[layer:] if s == stride)  # consecutive layers
        cells = math.ceil(DETECTOR_SIZE / stride)
        ys, xs = np.mgrid[0:cells, 0:cells]
        grid = np.stack([(xs.ravel() + 0.5) / cells, (ys.ravel() + 0.5) / cells], axis=1)
        # Two anchors (aspect ratio 1 and the interpolated scale) per layer of the group.
        centres.append(np.repeat(grid, 2 * same, axis=0))
        layer += same
    anchors = np.concatenate(centres)
    assert len(anchors) == NUM_ANCHORS, len(anchors)
    return anchors


_ANCHORS = ssd_anchors()


@dataclasses.dataclass(frozen=True)
class PoseDetection:
    """One detected person: a box (x0, y0, x1, y1) and the detector's 4 keypoints, image px."""

    box: np.ndarray
    keypoints: np.ndarray  # 4 x 2: hips' centre, body size and rotation, shoulders', head size
    score: float


@dataclasses.dataclass(frozen=True)
class Roi:
    """A square region of interest in image pixels, rotated by `rotation` (rad)."""

    center: np.ndarray  # (2,) px
    size: float  # px
    rotation: float

    def crop_to_image(self, crop_size: int) -> np.ndarray:
        """The 2 x 3 affine map from crop pixels (of a crop_size square) to image pixels."""
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        rotation = np.array([[c, -s], [s, c]]) * (self.size / crop_size)
        offset = self.center - rotation @ np.full(2, crop_size / 2.0)
        return np.hstack([rotation, offset[:, None]])


@dataclasses.dataclass(frozen=True)
class Pose:
    """BlazePose's result on one image: its 33 landmarks in image pixels."""

    landmarks: np.ndarray  # 33 x 2 (u, v) px
    visibility: np.ndarray  # 33, in [0, 1]
    presence: np.ndarray  # 33, in [0, 1]
    pose_score: float  # the landmark model's pose flag
    detection: PoseDetection
    roi: Roi
    segmentation: np.ndarray  # 256 x 256 person probability in the ROI's crop

    def landmark(self, name: str) -> tuple[np.ndarray, float]:
        i = LANDMARK_NAMES.index(name)
        return self.landmarks[i], float(self.visibility[i])

    def mask_prob(self, shape: tuple[int, int]) -> np.ndarray:
        """The landmark model's person probability in an image of `shape` (H, W), 0 outside
        the ROI (mediapipe's pose segmentation)."""
        h, w = shape
        M = self.roi.crop_to_image(self.segmentation.shape[0])
        return cv2.warpAffine(self.segmentation, M, (w, h), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def _letterbox(color: np.ndarray, size: int, origin=None, side=None
               ) -> tuple[np.ndarray, float, np.ndarray]:
    """The square of `side` px at `origin` (x, y; default: the whole image centred in a square)
    zero-bordered and resized to size x size; the scale (square px per input px) and the origin."""
    h, w = color.shape[:2]
    side = max(h, w) if side is None else side
    origin = (np.array([(w - side) / 2.0, (h - side) / 2.0]) if origin is None
              else np.asarray(origin, float))
    scale = size / side
    M = np.array([[scale, 0.0, -origin[0] * scale], [0.0, scale, -origin[1] * scale]])
    return cv2.warpAffine(color, M, (size, size), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0), scale, origin


def _iou(box: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    x0 = np.maximum(box[0], boxes[:, 0])
    y0 = np.maximum(box[1], boxes[:, 1])
    x1 = np.minimum(box[2], boxes[:, 2])
    y1 = np.minimum(box[3], boxes[:, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = lambda b: (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])  # noqa: E731
    union = area(box) + area(boxes) - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def weighted_nms(boxes: np.ndarray, keypoints: np.ndarray, scores: np.ndarray,
                 iou_threshold: float = NMS_IOU) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """mediapipe's weighted non-maximum suppression: each cluster (IoU above the threshold with its
    best box) becomes the score-weighted mean of its boxes and keypoints, with the best score."""
    order = np.argsort(-scores, kind="stable")
    remaining = order
    result = []
    while len(remaining):
        best = remaining[0]
        overlap = _iou(boxes[best], boxes[remaining])
        cluster = remaining[overlap > iou_threshold]
        cluster = cluster if len(cluster) else remaining[:1]
        weights = scores[cluster] / scores[cluster].sum()
        result.append((weights @ boxes[cluster],
                       np.tensordot(weights, keypoints[cluster], axes=1), float(scores[best])))
        remaining = remaining[(overlap <= iou_threshold) & (remaining != best)]
    return result


def decode_detections(raw_boxes: np.ndarray, raw_scores: np.ndarray, scale: float,
                      origin: np.ndarray, min_score: float = MIN_DETECTION_SCORE
                      ) -> list[PoseDetection]:
    """The detector's outputs (2254 x 12, 2254) as detections in image pixels, best first."""
    logits = np.clip(raw_scores.reshape(-1).astype(np.float64), -SCORE_CLIP, SCORE_CLIP)
    scores = _sigmoid(logits)
    keep = np.flatnonzero(scores >= min_score)
    if not len(keep):
        return []
    raw = raw_boxes.reshape(NUM_ANCHORS, -1)[keep] / DETECTOR_SIZE  # normalised, fixed anchors
    anchors = _ANCHORS[keep]
    centre = raw[:, 0:2] + anchors
    half = raw[:, 2:4] / 2.0
    boxes = np.hstack([centre - half, centre + half])
    keypoints = raw[:, 4:12].reshape(-1, 4, 2) + anchors[:, None, :]
    to_px = lambda p: p * (DETECTOR_SIZE / scale) + origin  # noqa: E731 (square -> image)
    result = []
    for box, kps, score in weighted_nms(boxes, keypoints, scores[keep]):
        box_px = np.concatenate([to_px(box[:2]), to_px(box[2:])])
        result.append(PoseDetection(box_px, to_px(kps), score))
    return result


def detection_roi(detection: PoseDetection) -> Roi:
    """The landmark model's ROI of a detection (pose_detection_to_roi.pbtxt)."""
    start, end = detection.keypoints[0], detection.keypoints[1]
    angle = math.pi / 2 - math.atan2(-(end[1] - start[1]), end[0] - start[0])
    angle = angle - 2 * math.pi * math.floor((angle + math.pi) / (2 * math.pi))
    size = 2.0 * float(np.linalg.norm(end - start)) * ROI_SCALE
    return Roi(np.asarray(start, float), size, angle)


def detection_tiles(shape: tuple[int, int]) -> list[tuple[float, float]]:
    """Origins (x, y) of the squares of the shorter side that cover an image of `shape` (H, W),
    overlapping evenly, for people too small for the detector in the whole image (a 424 x 240
    frame: three 240 px squares, each seen 1.8 x larger than in the whole frame)."""
    h, w = shape
    side = min(h, w)
    count = math.ceil(max(h, w) / side) + 1
    steps = np.linspace(0, max(h, w) - side, count)
    return [(float(s), 0.0) if w >= h else (0.0, float(s)) for s in steps]


def refine_from_heatmap(xy: np.ndarray, heatmap: np.ndarray, kernel: int = HEATMAP_KERNEL,
                        min_confidence: float = HEATMAP_MIN_CONFIDENCE) -> np.ndarray:
    """Landmarks xy (N x 2, normalised to the crop) refined by their heat maps (h x w x >= N
    logits): the sigmoid-weighted mean cell of the kernel x kernel cells around each, where the
    largest weight there is at least `min_confidence` (a landmark off the map stays)."""
    h, w = heatmap.shape[:2]
    out = np.array(xy, dtype=float)
    half = (kernel - 1) // 2
    for i, (x, y) in enumerate(xy):
        col, row = int(x * w), int(y * h)  # truncation, as the C++ int conversion
        if not (0 <= col < w and 0 <= row < h) or not (np.isfinite(x) and np.isfinite(y)):
            continue
        r0, r1 = max(0, row - half), min(h, row + half + 1)
        c0, c1 = max(0, col - half), min(w, col + half + 1)
        weight = _sigmoid(heatmap[r0:r1, c0:c1, i])
        total = weight.sum()
        if weight.max() >= min_confidence and total > 0:
            rows, cols = np.mgrid[r0:r1, c0:c1]
            out[i] = [(weight * cols).sum() / w / total, (weight * rows).sum() / h / total]
    return out


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-np.clip(z.astype(np.float64), -60.0, 60.0)))


class BlazePose:
    """The pose detector and the landmark model, loaded from `models/blazepose/` (or `folder`)."""

    def __init__(self, folder=None, threads: int | None = 2):
        self.detector = litert_models.load_interpreter(DETECTOR_FILE, folder, threads)
        self.landmarker = litert_models.load_interpreter(LANDMARK_FILE, folder, threads)

    def detect(self, color: np.ndarray, tiles: bool = True) -> list[PoseDetection]:
        """The people the detector finds in an RGB uint8 image, best first: in the whole image,
        else (`tiles`) in overlapping squares of the image's shorter side (`detection_tiles`)."""
        found = self._detect_square(color, None, None)
        if found or not tiles:
            return found
        side = min(color.shape[:2])
        for origin in detection_tiles(color.shape[:2]):
            found += self._detect_square(color, origin, side)
        return sorted(found, key=lambda d: -d.score)

    def _detect_square(self, color, origin, side) -> list[PoseDetection]:
        square, scale, origin = _letterbox(color, DETECTOR_SIZE, origin, side)
        x = square.astype(np.float32)[None] / np.float32(127.5) - np.float32(1.0)
        boxes, scores = self.detector.run(x, ("Identity", "Identity_1"))
        return decode_detections(boxes[0], scores[0], scale, origin)

    def landmarks(self, color: np.ndarray, detection: PoseDetection) -> Pose:
        """The landmark model on the ROI of `detection`."""
        roi = detection_roi(detection)
        M = roi.crop_to_image(LANDMARK_SIZE)
        crop = cv2.warpAffine(color, M, (LANDMARK_SIZE, LANDMARK_SIZE),
                              flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        x = crop.astype(np.float32)[None] / np.float32(255.0)
        raw, flag, seg, heat = self.landmarker.run(
            x, ("Identity", "Identity_1", "Identity_2", "Identity_3"))
        raw = raw.reshape(-1, 5)[:NUM_LANDMARKS]
        xy = refine_from_heatmap(raw[:, :2] / LANDMARK_SIZE, heat[0]) * LANDMARK_SIZE
        uv = xy @ M[:, :2].T + M[:, 2]
        return Pose(uv, _sigmoid(raw[:, 3]), _sigmoid(raw[:, 4]), float(np.ravel(flag)[0]),
                    detection, roi, _sigmoid(seg[0, :, :, 0]).astype(np.float32))

    def __call__(self, color: np.ndarray) -> Pose | None:
        """The best-scored person's pose in an RGB uint8 image, or None when the detector finds
        nobody or the landmark model's pose flag says there is no person in its ROI."""
        detections = self.detect(color)
        if not detections:
            return None
        pose = self.landmarks(color, detections[0])
        return pose if pose.pose_score >= POSE_FLAG_THRESHOLD else None
