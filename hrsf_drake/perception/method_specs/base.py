"""What a perception method is to each stage: the `MethodSpec` that every method module defines.

A spec holds the method's particulars, the stages hold the shared machinery:

- `networks.PerceptionNet`: the head's `output_channels` at `stride`, its bias at `init_head`;
- `training`: `targets` and `loss` of a batch, `class_weights`, `trains_on_windows`; `scorer` for
  the validation scores;
- `inference`: `decode` of the raw output to a `Prediction2D`, `extract` of its 3D points;
- `evaluation` and the oracle: `per_region` (one point per body region, or one whole-body point)
  and `truth_points` (the true points the method is compared with, and which the oracle reports).
"""

from __future__ import annotations

import abc
import dataclasses
import enum

import numpy as np

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception.extraction import ExtractedPoint

# Default decision thresholds (stored in each model's metadata, which wins).
BOX_THRESHOLD = 0.3
MASK_THRESHOLD = 0.5
KEYPOINT_THRESHOLD = 0.3


class TruthPoints(enum.Enum):
    """The true points of a method: of the body's surface, or its keypoints (joint centres)."""

    SURFACE = "surface"
    KEYPOINTS = "keypoints"


@dataclasses.dataclass(frozen=True)
class Thresholds:
    box: float = BOX_THRESHOLD
    mask: float = MASK_THRESHOLD
    keypoint: float = KEYPOINT_THRESHOLD

    @classmethod
    def from_metadata(cls, metadata: dict) -> "Thresholds":
        t = metadata.get("thresholds", {})
        return cls(float(t.get("box", BOX_THRESHOLD)), float(t.get("mask", MASK_THRESHOLD)),
                   float(t.get("keypoint", KEYPOINT_THRESHOLD)))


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


@dataclasses.dataclass(frozen=True)
class Extracted:
    points: list[ExtractedPoint]
    detected: bool  # the network saw a person (a box, mask pixels, a keypoint, a part)


class Scorer(abc.ABC):
    """Accumulates one method's validation scores (`scores`) frame by frame."""

    @abc.abstractmethod
    def add(self, prediction: Prediction2D, *, parts: np.ndarray, box: np.ndarray | None,
            kp_uv: np.ndarray, kp_visible: np.ndarray) -> None:
        """One frame: the prediction and the frame's truth (region image, person box or None,
        keypoints and their visibility)."""

    @abc.abstractmethod
    def scores(self) -> dict:
        ...


class MethodSpec(abc.ABC):
    """One perception method (see the module docstring); a module of `method_specs` defines one."""

    name: str  # the registry's name, `Method`'s value, the weights file's stem
    title: str
    per_region: bool  # one point per body region; else one whole-body point
    truth_points: TruthPoints
    output_channels: int
    stride: int  # of the head's output (networks.BOX_STRIDE or DENSE_STRIDE)
    trains_on_windows: bool  # dense methods train on windows (training.crop), boxes on frames
    # A pretrained model run as it ships (the real-world backend, `realworld_base`): no network
    # head, no training; `load` gives its `weights.LoadedModel`.
    pretrained: bool = False

    def load(self, path):
        """The `weights.LoadedModel` of a pretrained method from `path` (None: as packaged)."""
        raise TypeError(f"{self.name} is trained by this project: load it with weights.load_model")

    def init_head(self, bias) -> None:
        """Initialises the head's last bias (a torch tensor, in place); default: as constructed."""

    @abc.abstractmethod
    def targets(self, parts: np.ndarray, boxes: list, kp_uv: list, kp_visible: list) -> dict:
        """The batch entries of the training targets, from the batch's region images (N x H x W),
        person boxes (None: no person), keypoints and their visibility."""

    @abc.abstractmethod
    def loss(self, out, batch: dict, class_weights):
        """The training loss (a torch scalar) of the raw output `out` on `batch`."""

    def class_weights(self, parts: np.ndarray):
        """Loss weights from the training set's region images; default: None."""
        return None

    @abc.abstractmethod
    def decode(self, out, image_size: tuple[int, int], input_size: tuple[int, int],
               thresholds: Thresholds) -> Prediction2D:
        """The 2D result at `image_size` (H, W) of one raw output at the network's `input_size`
        (W, H)."""

    @abc.abstractmethod
    def extract(self, prediction: Prediction2D, depth: np.ndarray, intrinsics: CameraIntrinsics,
                X_WC, hull: np.ndarray, *, d_thres: float, d_max: float,
                keypoint_threshold: float, window: int) -> Extracted:
        """The paper's 3D extraction of the method (see `extraction`)."""

    @abc.abstractmethod
    def scorer(self, thresholds: Thresholds) -> Scorer:
        ...

    @abc.abstractmethod
    def score_summary(self, validation: dict) -> str:
        """The headline validation score, for the training summary's table."""
