"""The paper's four perception methods and the presets that describe them to the safety logic.

A preset gives what S_p needs from a method: its worst-case latency t_Lat-Max (for S_h) and its
per-axis position error bound (for Z_d), and what the ground-truth oracle needs to stand in for it
(whole body or per region; an error model). The `paper` presets are the paper's measurements on its
hardware (Titan RTX, RealSense D435i): Table "sep_distance" and Table
"overall_prediction_error_estimation".

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import enum


class Method(enum.Enum):
    BODY_RECOGNITION = "body_recognition"  # person boxes (the paper: SSD)
    BODY_SEGMENTATION = "body_segmentation"  # person mask (Mask R-CNN)
    POSE_ESTIMATION = "pose_estimation"  # keypoints (DeepPose)
    BODY_PART_SEGMENTATION = "body_part_segmentation"  # per-pixel body regions (body part parsing)

    @property
    def per_region(self) -> bool:
        """Part methods give one point per body region; box and mask methods one whole-body point."""
        return self in (Method.POSE_ESTIMATION, Method.BODY_PART_SEGMENTATION)

    @property
    def title(self) -> str:
        return {
            Method.BODY_RECOGNITION: "Human Body Recognition",
            Method.BODY_SEGMENTATION: "Human Body Segmentation",
            Method.POSE_ESTIMATION: "Human Pose Estimation",
            Method.BODY_PART_SEGMENTATION: "Human Body Part Segmentation",
        }[self]

    @classmethod
    def parse(cls, text: str) -> "Method":
        for method in cls:
            if text == method.value:
                return method
        raise ValueError(f"unknown perception method {text!r}; expected one of "
                         f"{[m.value for m in cls]}")


@dataclasses.dataclass(frozen=True)
class MethodPreset:
    method: Method
    # t_Lat-Max (s): the worst case from an event to the robot's speed adjustment, t_Adj included.
    max_latency: float
    # Upper error bounds (mean + std) of the predicted points (m), per axis x, y, z.
    error_bound: tuple[float, float, float]
    source: str


# The paper's Table "sep_distance" (t_Lat-Max) and Table "overall_prediction_error_estimation".
PAPER_PRESETS: dict[Method, MethodPreset] = {
    Method.BODY_RECOGNITION: MethodPreset(
        Method.BODY_RECOGNITION, 0.370, (0.346, 0.767, 0.399), "paper"),
    Method.BODY_SEGMENTATION: MethodPreset(
        Method.BODY_SEGMENTATION, 0.559, (0.346, 0.416, 0.334), "paper"),
    Method.POSE_ESTIMATION: MethodPreset(
        Method.POSE_ESTIMATION, 0.305, (0.131, 0.057, 0.206), "paper"),
    Method.BODY_PART_SEGMENTATION: MethodPreset(
        Method.BODY_PART_SEGMENTATION, 0.812, (0.087, 0.071, 0.151), "paper"),
}
