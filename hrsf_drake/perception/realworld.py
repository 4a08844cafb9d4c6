"""The real-world pretrained backend: BlazePose and the selfie segmentation (mediapipe's models,
trained on real people; `blazepose`, `selfie`) as this project's 2D results.

`RealWorldNet` runs on one RGB image and gives a `RealWorldResult`: the pose (or None) and, where
asked, the person probability: BlazePose's own segmentation inside its ROI where it found a person
(mediapipe's pose segmentation), else nothing. The selfie segmentation of the whole frame can fill
in where BlazePose finds nobody (`selfie_fallback`), but it is off by default: on 45 rendered frames
of the cell (seed 7), BlazePose's segmentation overlapped the true mask at IoU above 0.8 on 24 of
the 26 frames where it found the person, while the selfie model, made for one person near the
camera, gave IoU 0.0-0.4 on most frames the pose missed and labelled the robot arm as a person on
several of them.

The mapping to this project:

- keypoints (`project_keypoints`): the 18 of `body_regions.KEYPOINTS` from BlazePose's 33 landmarks
  (`KEYPOINT_RECIPES`): most are one landmark; head, neck, chest and pelvis centres and the hands
  are weighted means of landmarks, with the lowest visibility of those as their score;
- body parts (`part_map`): every person pixel takes the region of the nearest limb of the skeleton
  (`LIMBS`: segments between landmarks or their means); the torso is cut along the spine into
  chest, abdomen and pelvis, the head at the eyes into skull and face, and the ends of the shoulder
  line are the back and shoulders.

`load(method, folder)` gives the `weights.LoadedModel` that `inference.Detector` runs.

Plain numpy and OpenCV, plus `ai_edge_litert`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.perception import litert_models
from hrsf_drake.perception.blazepose import LANDMARK_NAMES, BlazePose, Pose
from hrsf_drake.perception.extraction import KEYPOINT_NAMES, REGIONS
from hrsf_drake.perception.selfie import SelfieSegmentation

# The decision thresholds of the real-world methods (the `Thresholds` of their model metadata): a
# landmark counts at a visibility of 0.5, as mediapipe's drawing utilities use it.
THRESHOLDS = {"box": 0.5, "mask": 0.5, "keypoint": 0.5}

# Each project keypoint as weights of BlazePose landmarks.
KEYPOINT_RECIPES: dict[str, dict[str, float]] = {
    "head": {"left_ear": 0.5, "right_ear": 0.5},
    "neck": {"left_shoulder": 0.35, "right_shoulder": 0.35, "left_ear": 0.15, "right_ear": 0.15},
    "chest_center": {"left_shoulder": 0.35, "right_shoulder": 0.35, "left_hip": 0.15,
                     "right_hip": 0.15},
    "pelvis_center": {"left_hip": 0.5, "right_hip": 0.5},
    "hand_left": {"left_pinky": 1 / 3, "left_index": 1 / 3, "left_thumb": 1 / 3},
    "hand_right": {"right_pinky": 1 / 3, "right_index": 1 / 3, "right_thumb": 1 / 3},
    **{f"{joint}_{side}": {f"{side}_{joint}": 1.0} for side in ("left", "right")
       for joint in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle")},
}
assert set(KEYPOINT_RECIPES) == set(KEYPOINT_NAMES)
# More points of the part map's skeleton.
POINTS = {**KEYPOINT_RECIPES,
          "shoulder_center": {"left_shoulder": 0.5, "right_shoulder": 0.5},
          "eye_center": {"left_eye": 0.5, "right_eye": 0.5}}

# The limbs of the part map: (from, to, region); a point is a landmark or one of POINTS.
# "torso" limbs are split along the spine (TORSO_SPLITS), "head" (the point between the ears) at
# the eyes.
LIMBS = (
    ("head", "head", "head"), ("neck", "shoulder_center", BodyRegion.NECK),
    ("shoulder_center", "pelvis_center", "torso"),
    ("left_shoulder", "left_hip", "torso"), ("right_shoulder", "right_hip", "torso"),
    ("left_hip", "right_hip", "torso"),
    ("left_shoulder", "right_shoulder", "shoulders"),
    ("left_shoulder", "left_elbow", BodyRegion.UPPER_ARMS),
    ("right_shoulder", "right_elbow", BodyRegion.UPPER_ARMS),
    ("left_elbow", "left_wrist", BodyRegion.LOWER_ARMS),
    ("right_elbow", "right_wrist", BodyRegion.LOWER_ARMS),
    ("left_wrist", "left_index", BodyRegion.HANDS),
    ("right_wrist", "right_index", BodyRegion.HANDS),
    ("left_hip", "left_knee", BodyRegion.THIGHS), ("right_hip", "right_knee", BodyRegion.THIGHS),
    ("left_knee", "left_ankle", BodyRegion.LOWER_LEGS),
    ("right_knee", "right_ankle", BodyRegion.LOWER_LEGS),
    ("left_ankle", "left_foot_index", BodyRegion.LOWER_LEGS),
    ("right_ankle", "right_foot_index", BodyRegion.LOWER_LEGS),
)
# Along the spine from the shoulders' centre (0) to the hips' centre (1): chest, then abdomen,
# then pelvis.
TORSO_SPLITS = ((0.45, BodyRegion.CHEST), (0.8, BodyRegion.ABDOMEN), (np.inf, BodyRegion.PELVIS))
# The shoulder line's pixels within this fraction of it from either end are the shoulders.
SHOULDER_END = 0.3


@dataclasses.dataclass
class RealWorldResult:
    """The raw result of the real-world backend on one image (what `Detector.forward` returns)."""

    pose: Pose | None
    mask_prob: np.ndarray | None  # H x W, or None when not asked for


class RealWorldNet:
    """BlazePose, and the segmentation where `wants_mask`, on one RGB uint8 image; the selfie
    segmentation where BlazePose finds nobody if `selfie_fallback`. Models load per thread count."""

    def __init__(self, folder=None, wants_mask: bool = True, selfie_fallback: bool = False):
        self.folder = folder
        self.wants_mask = wants_mask
        self.selfie_fallback = selfie_fallback
        self._pose: dict[int | None, BlazePose] = {}
        self._selfie: dict[int | None, SelfieSegmentation] = {}
        self.pose_model(None)  # load now: a bad file fails at load time, not on the first frame
        self.selfie_model(None)

    def pose_model(self, threads: int | None) -> BlazePose:
        if threads not in self._pose:
            self._pose[threads] = BlazePose(self.folder, threads)
        return self._pose[threads]

    def selfie_model(self, threads: int | None) -> SelfieSegmentation:
        if threads not in self._selfie:
            self._selfie[threads] = SelfieSegmentation(self.folder, threads)
        return self._selfie[threads]

    def __call__(self, color: np.ndarray, threads: int | None = None) -> RealWorldResult:
        pose = self.pose_model(threads)(color)
        if not self.wants_mask:
            return RealWorldResult(pose, None)
        if pose is not None:
            return RealWorldResult(pose, pose.mask_prob(color.shape[:2]))
        if self.selfie_fallback:
            return RealWorldResult(None, self.selfie_model(threads)(color))
        return RealWorldResult(None, np.zeros(color.shape[:2], np.float32))


def _point(pose: Pose, name: str) -> tuple[np.ndarray, float]:
    """A landmark, or one of POINTS: its pixel and visibility."""
    if name in LANDMARK_NAMES:
        return pose.landmark(name)
    recipe = POINTS[name]
    index = [LANDMARK_NAMES.index(n) for n in recipe]
    weights = np.array(list(recipe.values()))
    return weights @ pose.landmarks[index], float(pose.visibility[index].min())


def project_keypoints(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """(uv 18 x 2, scores 18) in KEYPOINT_NAMES order, from BlazePose's landmarks."""
    found = [_point(pose, name) for name in KEYPOINT_NAMES]
    return np.array([uv for uv, _ in found]), np.array([score for _, score in found])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances of points p (N x 2) to segment a-b, and their parameter t along it (unclipped)."""
    ab = b - a
    t = ((p - a) @ ab) / max(float(ab @ ab), 1e-9)
    closest = a + np.clip(t, 0.0, 1.0)[:, None] * ab
    return np.linalg.norm(p - closest, axis=1), t


def part_map(pose: Pose, mask: np.ndarray) -> np.ndarray:
    """The region index image (0 not a person, i + 1 for `extraction.REGIONS[i]`) of the person
    pixels of `mask`: each takes the region of its nearest limb (`LIMBS`)."""
    parts = np.zeros(mask.shape, np.uint8)
    vs, us = np.nonzero(mask)
    if not len(vs):
        return parts
    p = np.stack([us, vs], axis=1).astype(float)
    distances, params = [], []
    for start, end, _ in LIMBS:
        d, t = _segment_distance(p, _point(pose, start)[0], _point(pose, end)[0])
        distances.append(d)
        params.append(t)
    nearest = np.argmin(np.stack(distances), axis=0)
    labels = np.zeros(len(p), np.uint8)
    index = {region: REGIONS.index(region) + 1 for region in REGIONS}
    shoulders, hips = _point(pose, "shoulder_center")[0], _point(pose, "pelvis_center")[0]
    _, spine_t = _segment_distance(p, shoulders, hips)
    below_eyes = (p - _point(pose, "eye_center")[0]) @ (shoulders - hips) < 0
    for i, (_, _, region) in enumerate(LIMBS):
        mine = nearest == i
        if region == "head":
            labels[mine] = np.where(below_eyes[mine], index[BodyRegion.FACE],
                                    index[BodyRegion.SKULL_FOREHEAD])
        elif region in ("torso", "shoulders"):
            torso = np.full(int(mine.sum()), index[BodyRegion.PELVIS], np.uint8)
            for limit, part in reversed(TORSO_SPLITS[:-1]):
                torso[spine_t[mine] < limit] = index[part]
            if region == "shoulders":
                t = params[i][mine]
                ends = (t < SHOULDER_END) | (t > 1 - SHOULDER_END)
                torso[ends] = index[BodyRegion.BACK_SHOULDERS]
            labels[mine] = torso
        else:
            labels[mine] = index[region]
    parts[vs, us] = labels
    return parts


def load(method, folder=None):
    """The `weights.LoadedModel` of a real-world method (its models from `folder`, default the
    packaged `models/blazepose/`).

    Raises:
        litert_models.RealWorldModelError: a missing or corrupt model file (the message names it).
    """
    from hrsf_drake.perception.weights import LoadedModel

    net = RealWorldNet(folder, wants_mask=method.spec.wants_mask)
    # The models take an image of any size; "input_size" is the camera's default resolution, into
    # which photographs are fitted (`detect.letterbox`) as for the trained networks.
    camera = CameraConfig()
    metadata = {"input_size": [camera.width, camera.height], "thresholds": dict(THRESHOLDS),
                "backend": "litert", "models": "mediapipe 0.10.14 (Apache-2.0)"}
    path = Path(folder) if folder is not None else litert_models.models_folder()
    return LoadedModel(method, net, metadata, path)
