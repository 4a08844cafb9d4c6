"""mediapipe's selfie segmentation (general model, 256 x 256) run with LiteRT: a person mask.

As `selfie_segmentation_cpu.pbtxt`: the whole image resized to 256 x 256 without keeping its aspect
ratio, values in [0, 1]; the output is the person probability (no activation), resized back to the
image with bilinear interpolation.

Plain numpy and OpenCV, plus `ai_edge_litert` (`litert_models`).
"""

from __future__ import annotations

import cv2
import numpy as np

from hrsf_drake.perception import litert_models

MODEL_FILE = "selfie_segmentation.tflite"
INPUT_SIZE = 256
OUTPUT_NAME = "activation_10"


class SelfieSegmentation:
    def __init__(self, folder=None, threads: int | None = 2):
        self.model = litert_models.load_interpreter(MODEL_FILE, folder, threads)

    def __call__(self, color: np.ndarray) -> np.ndarray:
        """The person probability (H x W float32 in [0, 1]) of an RGB uint8 image."""
        h, w = color.shape[:2]
        x = cv2.resize(color, (INPUT_SIZE, INPUT_SIZE), interpolation=cv2.INTER_AREA)
        (prob,) = self.model.run(x.astype(np.float32)[None] / np.float32(255.0), (OUTPUT_NAME,))
        prob = cv2.resize(prob[0, :, :, 0], (w, h), interpolation=cv2.INTER_LINEAR)
        return np.clip(prob, 0.0, 1.0)
