"""One perception method end to end on one frame: the network on the colour image, the paper's 3D
extraction on the aligned depth image, the result as a `PerceptionOutput`.

`Detector` runs a loaded network and decodes its 2D result (`Prediction2D`) at the image's
resolution; `PerceptionMethod.run(color, depth, hull)` adds the 3D extraction (`extraction`) and
the world transform and times both stages with the wall clock; the LeafSystem turns any exception
into a FAILED output with the reason. The decoding and the extraction rule are the method's
(`method_specs`: `MethodSpec.decode`, `MethodSpec.extract`).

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
from hrsf_drake.perception import extraction, networks, onnx_backend
from hrsf_drake.perception.method_specs.base import (
    KEYPOINT_THRESHOLD, Extracted, Prediction2D, Thresholds)
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.perception.weights import LoadedModel, load_model


class Detector:
    """A loaded network and its decoding, for images of the camera's resolution. `backend` runs the
    network: "torch", "onnxruntime" or "auto" (onnxruntime where installed; `onnx_backend`). A
    real-world method's models always run on LiteRT ("litert"), on the full-resolution image."""

    def __init__(self, model: LoadedModel, threads: int | None = None, backend: str = "auto"):
        self.model = model
        self.method = model.method
        self.threads = threads
        self.thresholds = Thresholds.from_metadata(model.metadata)
        self.backend = onnx_backend.resolve_backend(backend)
        if self.method.pretrained:
            self.backend = "litert"
        self._onnx = (onnx_backend.OnnxNetwork(model, threads)
                      if self.backend == "onnxruntime" else None)

    def forward(self, color: np.ndarray) -> torch.Tensor:
        """The raw network output of one RGB uint8 image at the network's input size (a real-world
        method's: its `realworld.RealWorldResult` on the image as it is)."""
        if self.method.pretrained:
            return self.model.net(color, threads=self.threads)
        w, h = self.model.input_size
        if color.shape[:2] != (h, w):
            color = cv2.resize(color, (w, h), interpolation=cv2.INTER_AREA)
        if self.threads is not None and torch.get_num_threads() != self.threads:
            torch.set_num_threads(self.threads)  # the torch network's, and the decoding's
        if self._onnx is not None:
            return self._onnx(networks.to_input(color))
        with torch.inference_mode(), networks.denormals_flushed():
            return self.model.net(networks.to_input(color))

    def decode(self, out: torch.Tensor, image_size: tuple[int, int]) -> Prediction2D:
        """The 2D result at `image_size` (H, W) from a raw output at the network's input size."""
        return self.method.spec.decode(out, image_size, self.model.input_size, self.thresholds)

    def predict(self, color: np.ndarray) -> Prediction2D:
        return self.decode(self.forward(color), color.shape[:2])


def extract_points(method: Method, prediction: Prediction2D, depth: np.ndarray,
                   intrinsics: CameraIntrinsics, X_WC, hull: np.ndarray, *,
                   d_thres: float = extraction.D_THRES, d_max: float = extraction.D_MAX,
                   keypoint_threshold: float = KEYPOINT_THRESHOLD,
                   window: int = extraction.KEYPOINT_WINDOW) -> Extracted:
    """The paper's 3D extraction of `method` (see `extraction`)."""
    return method.spec.extract(prediction, depth, intrinsics, X_WC, hull, d_thres=d_thres,
                               d_max=d_max, keypoint_threshold=keypoint_threshold, window=window)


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
                 backend: str = "auto", d_thres: float = extraction.D_THRES,
                 d_max: float = extraction.D_MAX):
        self.method = Method.parse(method) if isinstance(method, str) else method
        self.model = model if model is not None else load_model(weights, self.method)
        if self.model.method is not self.method:
            raise ValueError(f"model is for {self.model.method.value}, not {self.method.value}")
        self.detector = Detector(self.model, threads=threads, backend=backend)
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
                                   keypoint_threshold=self.detector.thresholds.keypoint)
        t2 = time.perf_counter()
        return prediction, extracted, StageTimes(t1 - t0, t2 - t1)
