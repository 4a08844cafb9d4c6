"""Real-world human pose estimation: BlazePose's 33 landmarks mapped to the 18 keypoints of
`body_regions.KEYPOINTS` (`realworld.project_keypoints`), their visibility as scores; one point per
region as `pose_estimation`."""

from __future__ import annotations

import numpy as np

from hrsf_drake.perception import realworld
from hrsf_drake.perception.extraction import KEYPOINT_NAMES
from hrsf_drake.perception.method_specs import pose_estimation
from hrsf_drake.perception.method_specs.base import Prediction2D
from hrsf_drake.perception.method_specs.realworld_base import RealWorldSpec


class RealWorldPoseEstimation(RealWorldSpec):
    name = "realworld_pose_estimation"
    title = "Human Pose Estimation (real-world: BlazePose)"
    wants_mask = False

    @property
    def kind(self):
        return pose_estimation.SPEC

    def decode(self, out, image_size, input_size, thresholds):
        if out.pose is None:  # nobody: every keypoint at score 0
            k = len(KEYPOINT_NAMES)
            return Prediction2D(keypoints=np.zeros((k, 2)), keypoint_scores=np.zeros(k))
        uv, scores = realworld.project_keypoints(out.pose)
        return Prediction2D(keypoints=uv, keypoint_scores=scores)


SPEC = RealWorldPoseEstimation()
