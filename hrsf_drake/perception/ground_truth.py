"""Exact ground truth for the perception models, from the label image, the depth image and the model.

- parts: a region index image (0: not a person, i + 1: `extraction.REGIONS[i]`) from the label image,
  whose human labels are the region labels of `body_regions` (`mannequin.add_mannequin`);
- person mask and box: the visible person's pixels and their bounding box;
- keypoints: the mannequin's `kp_<name>` frames in the world, projected through the camera; a
  keypoint is visible where it projects inside the image and nothing stands in front of it by more
  than `OCCLUSION_MARGIN`;
- closest points: per region and for the whole body, the visible point closest to the robot's hull
  cuboid (the same rule as the extraction, `extraction.closest_point_per_part`, on the exact depth);
- the hull: the axis-aligned box around the oriented bounding boxes of the robot's collision
  geometries at its pose (`robot_hull_cuboid`), the paper's cuboid P_q^R without a margin.

May use Drake; builds no Diagrams.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import Role

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import HUMAN_LABEL_BASE, keypoint_frame_name
from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception import extraction
from hrsf_drake.perception.extraction import KEYPOINT_NAMES, NUM_PART_CLASSES, REGIONS
from hrsf_drake.scene_geometry import instance_geometries

# A keypoint is hidden when the depth image at its pixel is nearer than its own depth by more than
# this (m): the joint centres lie inside the body, up to about a torso's half-depth behind the
# visible surface.
OCCLUSION_MARGIN = 0.25
# Ground truth takes every positive finite depth.
GT_MIN_DEPTH = 1e-6


def region_index_image(label_image: np.ndarray) -> np.ndarray:
    """uint8 H x W: 0 for every non-human label, i + 1 for REGIONS[i]'s label."""
    labels = np.asarray(label_image)
    if labels.ndim == 3:
        labels = labels[:, :, 0]
    index = labels.astype(np.int64) - HUMAN_LABEL_BASE + 1
    index[(index < 1) | (index >= NUM_PART_CLASSES)] = 0
    return index.astype(np.uint8)


def model_labels(plant, instances) -> np.ndarray:
    """The render labels of the geometries of the model `instances`: MultibodyPlant labels each
    geometry with its body's index (`body_regions`)."""
    return np.array(sorted(int(i) for instance in instances for i in plant.GetBodyIndices(instance)),
                    dtype=np.int64)


def label_mask(label_image: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """H x W bool: the pixels whose render label is one of `labels` (e.g. where the robot or the
    cell is seen, for the perception's known-scene filter)."""
    image = np.asarray(label_image)
    if image.ndim == 3:
        image = image[:, :, 0]
    return np.isin(image, labels)


def box_from_mask(mask: np.ndarray) -> np.ndarray | None:
    """(x0, y0, x1, y1) of the mask's pixels (edges included), or None for an empty mask."""
    rows = np.flatnonzero(np.any(mask, axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(np.any(mask, axis=0))
    return np.array([cols[0], rows[0], cols[-1], rows[-1]], dtype=float)


def keypoints_in_world(plant, plant_context, instance) -> np.ndarray:
    """(K, 3) positions of the mannequin's keypoint frames, rows in KEYPOINT_NAMES order."""
    return np.array([plant.GetFrameByName(keypoint_frame_name(name), instance)
                     .CalcPoseInWorld(plant_context).translation() for name in KEYPOINT_NAMES])


def robot_hull_cuboid(plant, query_object, instance, margin: float = 0.0) -> np.ndarray:
    """The cuboid (x_min, x_max, y_min, y_max, z_min, z_max) around the oriented bounding boxes of the
    collision geometries of model instance `instance` (the robot and its tool) at the query's pose."""
    inspector = query_object.inspector()
    corners = []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    for geometry_id in instance_geometries(plant, inspector, instance, Role.kProximity):
        obb = query_object.ComputeObbInWorld(geometry_id)
        if obb is None:
            continue
        X = obb.pose()
        local = signs * obb.half_width()
        corners.append(local @ X.rotation().matrix().T + X.translation())
    if not corners:
        raise ValueError("the robot has no collision geometry to bound")
    return hull_math.cuboid_from_spheres(np.vstack(corners), np.zeros(8 * len(corners)), margin)


@dataclasses.dataclass(frozen=True)
class KeypointTruth:
    p_W: np.ndarray  # (K, 3)
    uv: np.ndarray  # (K, 2) pixel coordinates
    depth: np.ndarray  # (K,) z in the camera frame
    in_image: np.ndarray  # (K,) bool
    visible: np.ndarray  # (K,) bool: in the image, in front of the camera, not occluded


def keypoint_truth(p_W: np.ndarray, depth_image: np.ndarray, intrinsics: CameraIntrinsics,
                   X_WC, occlusion_margin: float = OCCLUSION_MARGIN) -> KeypointTruth:
    depth_image = extraction.depth_2d(depth_image)
    p_C = extraction.to_camera(p_W, X_WC)
    z = p_C[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = intrinsics.project(p_C)
    h, w = depth_image.shape
    in_image = (z > 0) & np.all(np.isfinite(uv), axis=1) & (uv[:, 0] >= -0.5) & \
        (uv[:, 0] < w - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] < h - 0.5)
    visible = np.zeros(len(z), dtype=bool)
    for k in np.flatnonzero(in_image):
        col = int(np.clip(np.floor(uv[k, 0] + 0.5), 0, w - 1))
        row = int(np.clip(np.floor(uv[k, 1] + 0.5), 0, h - 1))
        d = depth_image[row, col]
        # No depth there (beyond range) counts as not occluded.
        visible[k] = not (np.isfinite(d) and 0 < d < z[k] - occlusion_margin)
    return KeypointTruth(np.asarray(p_W, float), uv, z, in_image, visible)


def closest_points_truth(parts: np.ndarray, depth_image: np.ndarray, intrinsics: CameraIntrinsics,
                         X_WC, hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(13, 3) points and (13,) depths: row 0 the whole body's visible point closest to the hull,
    row i the closest visible point of REGIONS[i - 1]; NaN where nothing of it is visible."""
    points = np.full((NUM_PART_CLASSES, 3), np.nan)
    depths = np.full(NUM_PART_CLASSES, np.nan)
    whole = extraction.closest_point_in_mask(depth_image, parts > 0, intrinsics, X_WC, hull,
                                             d_thres=GT_MIN_DEPTH, d_max=np.inf)
    if whole is not None:
        points[0], depths[0] = whole.p_W, whole.depth
    per_part = extraction.closest_point_per_part(depth_image, parts, intrinsics, X_WC, hull,
                                                 d_thres=GT_MIN_DEPTH, d_max=np.inf)
    for region, point in per_part.items():
        i = REGIONS.index(region) + 1
        points[i], depths[i] = point.p_W, point.depth
    return points, depths
