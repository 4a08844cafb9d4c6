"""3D body points from a 2D detection and the aligned depth image, as the paper extracts them.

The paper's rules (section "Extraction of Depth Information"):

- depth below `d_thres` is rejected everywhere (stereo mismatches and aliasing give values near 0);
  so are pixels without depth (0 or +inf) and depth beyond `d_max`;
- box and mask (human body recognition, human body segmentation): of the valid depth pixels inside
  the box or the mask, the closest point gives one whole-body point;
- keypoints (human pose estimation): the mean valid depth in a 10 x 10 pixel window around each
  keypoint, at the keypoint's pixel, gives a point per keypoint, tagged with its body region; per
  region the closest of its keypoints' points is kept;
- parts (human body part segmentation): the closest point among each part's valid pixels gives a
  point per region.

"Closest" means closest to the robot's protective hull cuboid (`hrsf_drake.hull`: the paper's
P_q^R; distance 0 inside it); among equally close points (several inside the hull) the one
nearest the cuboid's centre wins. Pixel (u, v) = (column, row) back-projects through the intrinsics
at its integer coordinates, then goes to the world frame with the camera's extrinsics X_WC.

One step beyond the paper's rules, before the extraction of the mask and part methods: blobs of
person pixels smaller than `MIN_BLOB_FRACTION` of the largest blob are dropped (`main_blobs`). A
stray false positive on the robot is close to the hull by construction, so the "closest point"
rule would otherwise pick it.

The same functions compute the ground truth from a label image and the exact depth, so the
prediction and the truth follow one rule.

Plain numpy (and OpenCV's connected components): no Drake, no torch.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import KEYPOINTS, BodyRegion
from hrsf_drake.camera_config import CameraIntrinsics

# The paper's lower depth threshold d_thres (m): its plausibility limit on depth (types.py).
D_THRES = 0.5
D_MAX = 8.0
# The paper's region of interest around a keypoint: a 10 x 10 pixel window.
KEYPOINT_WINDOW = 10

REGIONS = tuple(BodyRegion)
# Region index images: 0 is "not a person", i + 1 is REGIONS[i].
NUM_PART_CLASSES = len(REGIONS) + 1
KEYPOINT_NAMES = tuple(KEYPOINTS)
# Masks and parts: connected blobs of person pixels smaller than this fraction of the largest blob
# are dropped (stray false positives, e.g. on the robot, would otherwise be "closest").
MIN_BLOB_FRACTION = 0.2


@dataclasses.dataclass(frozen=True)
class ExtractedPoint:
    region: BodyRegion | None  # None: the whole body
    p_W: np.ndarray  # (3,) m, world frame
    depth: float  # m, z-depth in the camera frame
    pixel: tuple[float, float]  # (u, v) of the point in the image
    confidence: float  # the detection's score in [0, 1]
    # The distance of p_W to the hull cuboid (m), zero inside.
    hull_distance: float


def as_pose_matrix(X_WC) -> np.ndarray:
    """X_WC as a 4 x 4 homogeneous matrix (from a 4 x 4 array or anything with GetAsMatrix4())."""
    if hasattr(X_WC, "GetAsMatrix4"):
        X_WC = X_WC.GetAsMatrix4()
    X = np.asarray(X_WC, dtype=float)
    if X.shape != (4, 4):
        raise ValueError(f"X_WC must be a 4 x 4 pose, got shape {X.shape}")
    return X


def depth_2d(depth: np.ndarray) -> np.ndarray:
    """A depth image as an H x W float array (accepts H x W x 1)."""
    depth = np.asarray(depth)
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[:, :, 0]
    if depth.ndim != 2:
        raise ValueError(f"a depth image is H x W (or H x W x 1), got shape {depth.shape}")
    return depth


def valid_depth(depth: np.ndarray, d_thres: float = D_THRES, d_max: float = D_MAX) -> np.ndarray:
    """Where the depth is usable: finite and in [d_thres, d_max]."""
    depth = depth_2d(depth)
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth >= d_thres) & (depth <= d_max)


def to_world(p_C: np.ndarray, X_WC) -> np.ndarray:
    X = as_pose_matrix(X_WC)
    return np.asarray(p_C, dtype=float).reshape(-1, 3) @ X[:3, :3].T + X[:3, 3]


def to_camera(p_W: np.ndarray, X_WC) -> np.ndarray:
    X = as_pose_matrix(X_WC)
    return (np.asarray(p_W, dtype=float).reshape(-1, 3) - X[:3, 3]) @ X[:3, :3]


def _closest_order_key(points_W: np.ndarray, hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return (hull_math.distance_to_cuboid(points_W, hull),
            hull_math.distance_to_cuboid_center(points_W, hull))


def _closest_of_pixels(us, vs, zs, intrinsics, X_WC, hull, region, confidence
                       ) -> ExtractedPoint | None:
    if len(zs) == 0:
        return None
    p_W = to_world(intrinsics.backproject(us, vs, zs), X_WC)
    d, d_center = _closest_order_key(p_W, hull)
    i = int(np.lexsort((d_center, d))[0])
    return ExtractedPoint(region, p_W[i], float(zs[i]), (float(us[i]), float(vs[i])),
                          float(confidence), float(d[i]))


def closest_point_in_mask(depth: np.ndarray, mask: np.ndarray, intrinsics: CameraIntrinsics,
                          X_WC, hull: np.ndarray, *, confidence: float = 1.0,
                          region: BodyRegion | None = None, d_thres: float = D_THRES,
                          d_max: float = D_MAX) -> ExtractedPoint | None:
    """The point of the mask's valid depth pixels closest to the hull, or None if it has none."""
    depth = depth_2d(depth)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != depth.shape:
        raise ValueError(f"mask shape {mask.shape} differs from the depth image's {depth.shape}")
    vs, us = np.nonzero(mask & valid_depth(depth, d_thres, d_max))
    return _closest_of_pixels(us, vs, depth[vs, us], intrinsics, X_WC, hull, region, confidence)


def box_mask(shape: tuple[int, int], box) -> np.ndarray:
    """The pixels of an image of `shape` (H, W) inside `box` (x0, y0, x1, y1), edges included,
    clipped to the image."""
    h, w = shape
    x0, y0, x1, y1 = (float(b) for b in box)
    mask = np.zeros((h, w), dtype=bool)
    c0, c1 = max(int(np.ceil(x0 - 1e-9)), 0), min(int(np.floor(x1 + 1e-9)), w - 1)
    r0, r1 = max(int(np.ceil(y0 - 1e-9)), 0), min(int(np.floor(y1 + 1e-9)), h - 1)
    if c0 <= c1 and r0 <= r1:
        mask[r0:r1 + 1, c0:c1 + 1] = True
    return mask


def closest_point_in_box(depth, box, intrinsics, X_WC, hull, *, confidence: float = 1.0,
                         d_thres: float = D_THRES, d_max: float = D_MAX) -> ExtractedPoint | None:
    """Human body recognition: the closest valid point inside the box (x0, y0, x1, y1)."""
    depth = depth_2d(depth)
    return closest_point_in_mask(depth, box_mask(depth.shape, box), intrinsics, X_WC, hull,
                                 confidence=confidence, d_thres=d_thres, d_max=d_max)


def closest_point_per_part(depth: np.ndarray, parts: np.ndarray, intrinsics: CameraIntrinsics,
                           X_WC, hull: np.ndarray, *, confidence: np.ndarray | None = None,
                           d_thres: float = D_THRES, d_max: float = D_MAX
                           ) -> dict[BodyRegion, ExtractedPoint]:
    """Human body part segmentation: per region (label i + 1 of `parts` for REGIONS[i]) the point of
    its valid depth pixels closest to the hull. Regions without a valid pixel are left out.

    `confidence` (H x W, optional) gives each pixel's class probability; a region's point carries
    the mean over the region's pixels (1 when not given).
    """
    depth = depth_2d(depth)
    parts = np.asarray(parts)
    if parts.shape != depth.shape:
        raise ValueError(f"parts shape {parts.shape} differs from the depth image's {depth.shape}")
    person = (parts > 0) & (parts < NUM_PART_CLASSES)
    vs, us = np.nonzero(person & valid_depth(depth, d_thres, d_max))
    result: dict[BodyRegion, ExtractedPoint] = {}
    if len(vs) == 0:
        return result
    zs = depth[vs, us]
    labels = parts[vs, us].astype(np.int64)
    p_W = to_world(intrinsics.backproject(us, vs, zs), X_WC)
    d, d_center = _closest_order_key(p_W, hull)
    # One sort orders every region's pixels by (label, distance, distance to the centre).
    order = np.lexsort((d_center, d, labels))
    first = order[np.r_[True, labels[order][1:] != labels[order][:-1]]]
    if confidence is not None:
        flat = parts.ravel().astype(np.int64)
        sums = np.bincount(flat, weights=np.asarray(confidence, float).ravel(),
                           minlength=NUM_PART_CLASSES)
        counts = np.maximum(np.bincount(flat, minlength=NUM_PART_CLASSES), 1)
        mean_confidence = np.clip(sums / counts, 0.0, 1.0)
    for i in first:
        region = REGIONS[labels[i] - 1]
        conf = float(mean_confidence[labels[i]]) if confidence is not None else 1.0
        result[region] = ExtractedPoint(region, p_W[i], float(zs[i]), (float(us[i]), float(vs[i])),
                                        conf, float(d[i]))
    return result


def window_mean_depth(depth: np.ndarray, u: float, v: float, window: int = KEYPOINT_WINDOW,
                      d_thres: float = D_THRES, d_max: float = D_MAX) -> float | None:
    """The mean valid depth in the window x window pixels around pixel (u, v) (the window's centre
    is the pixel corner nearest (u, v) for an even size), or None if none is valid."""
    depth = depth_2d(depth)
    h, w = depth.shape
    c0 = int(np.floor(u + 0.5)) - window // 2
    r0 = int(np.floor(v + 0.5)) - window // 2
    patch = depth[max(r0, 0):max(min(r0 + window, h), 0), max(c0, 0):max(min(c0 + window, w), 0)]
    good = valid_depth(patch, d_thres, d_max) if patch.size else np.zeros((0, 0), bool)
    if not good.any():
        return None
    return float(patch[good].mean())


def keypoint_points(depth: np.ndarray, keypoints_uv: np.ndarray, scores: np.ndarray,
                    intrinsics: CameraIntrinsics, X_WC, hull: np.ndarray, *,
                    min_score: float = 0.3, window: int = KEYPOINT_WINDOW,
                    d_thres: float = D_THRES, d_max: float = D_MAX
                    ) -> dict[BodyRegion, ExtractedPoint]:
    """Human pose estimation: for each keypoint (rows in KEYPOINT_NAMES order) with a score of at
    least `min_score` inside the image, the point at its pixel with the mean valid depth of the
    window around it; per region the one closest to the hull."""
    depth = depth_2d(depth)
    keypoints_uv = np.asarray(keypoints_uv, dtype=float).reshape(-1, 2)
    scores = np.asarray(scores, dtype=float).ravel()
    if len(keypoints_uv) != len(KEYPOINT_NAMES) or len(scores) != len(KEYPOINT_NAMES):
        raise ValueError(f"expected {len(KEYPOINT_NAMES)} keypoints and scores, got "
                         f"{len(keypoints_uv)} and {len(scores)}")
    h, w = depth.shape
    result: dict[BodyRegion, ExtractedPoint] = {}
    for name, (u, v), score in zip(KEYPOINT_NAMES, keypoints_uv, scores):
        if not (score >= min_score and np.isfinite(u) and np.isfinite(v)
                and -0.5 <= u < w - 0.5 and -0.5 <= v < h - 0.5):
            continue
        z = window_mean_depth(depth, u, v, window, d_thres, d_max)
        if z is None:
            continue
        p_W = to_world(intrinsics.backproject([u], [v], [z]), X_WC)[0]
        candidate = ExtractedPoint(KEYPOINTS[name], p_W, z, (float(u), float(v)),
                                   float(np.clip(score, 0, 1)),
                                   float(hull_math.distance_to_cuboid(p_W, hull)[0]))
        best = result.get(candidate.region)
        if best is None or _closer(candidate, best, hull):
            result[candidate.region] = candidate
    return result


def _closer(a: ExtractedPoint, b: ExtractedPoint, hull) -> bool:
    if a.hull_distance != b.hull_distance:
        return a.hull_distance < b.hull_distance
    (da, db) = hull_math.distance_to_cuboid_center(np.stack([a.p_W, b.p_W]), hull)
    return da < db


def main_blobs(mask: np.ndarray, min_fraction: float = MIN_BLOB_FRACTION) -> np.ndarray:
    """`mask` without its 8-connected blobs smaller than `min_fraction` of the largest one."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return mask
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(areas >= min_fraction * areas.max()) + 1
    return np.isin(labels, keep)
