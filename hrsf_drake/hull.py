"""The robot's protective hull and distances to it (the paper's cuboid P_q^R, and per-link capsules).

The hull encloses the robot's geometry, described as a set of spheres in the world frame (a capsule
link is two spheres swept along a segment, a box its eight corners with radius 0), so that the same
description bounds both the hull and the speed of every robot point.

- cuboid: (x_min, x_max, y_min, y_max, z_min, z_max), the axis-aligned box enclosing every sphere,
  grown by a margin. A point's distance to it is zero inside.
- capsules: per link, a segment p_A-p_B with a radius; a point's distance is the smallest over the
  links of |p - segment| - radius, zero inside.

Plain numpy: no Drake.
"""

from __future__ import annotations

import numpy as np

CUBOID_SIZE = 6


def cuboid_from_spheres(centers_W: np.ndarray, radii: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """The cuboid (x_min, x_max, y_min, y_max, z_min, z_max) enclosing spheres, grown by `margin`."""
    centers_W = np.asarray(centers_W, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1, 1)
    if len(centers_W) == 0:
        raise ValueError("a hull needs at least one sphere")
    lower = (centers_W - radii).min(axis=0) - margin
    upper = (centers_W + radii).max(axis=0) + margin
    return np.array([lower[0], upper[0], lower[1], upper[1], lower[2], upper[2]])


def check_cuboid(hull: np.ndarray) -> np.ndarray:
    hull = np.asarray(hull, dtype=float)
    if hull.shape != (CUBOID_SIZE,) or not np.all(np.isfinite(hull)):
        raise ValueError(f"a cuboid hull is 6 finite numbers, got {hull}")
    if not (hull[0] <= hull[1] and hull[2] <= hull[3] and hull[4] <= hull[5]):
        raise ValueError(f"cuboid hull bounds are not ordered (min <= max): {hull}")
    return hull


def distance_to_cuboid(points_W: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """Euclidean distance (m) of each point (N x 3) to the cuboid, zero inside it."""
    hull = check_cuboid(hull)
    p = np.asarray(points_W, dtype=float).reshape(-1, 3)
    lower, upper = hull[0::2], hull[1::2]
    outside = np.maximum(lower - p, 0.0) + np.maximum(p - upper, 0.0)
    return np.linalg.norm(outside, axis=1)


def distance_to_cuboid_center(points_W: np.ndarray, hull: np.ndarray) -> np.ndarray:
    hull = check_cuboid(hull)
    center = 0.5 * (hull[0::2] + hull[1::2])
    return np.linalg.norm(np.asarray(points_W, dtype=float).reshape(-1, 3) - center, axis=1)


def closest_to_cuboid(points_W: np.ndarray, hull: np.ndarray) -> int:
    """The index of the point nearest the cuboid; among points inside it, the one nearest its
    centre."""
    points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
    if len(points_W) == 0:
        raise ValueError("no points")
    d = distance_to_cuboid(points_W, hull)
    candidates = np.flatnonzero(d == d.min())
    if len(candidates) == 1:
        return int(candidates[0])
    tie = distance_to_cuboid_center(points_W[candidates], hull)
    return int(candidates[np.argmin(tie)])


def distance_to_capsules(points_W: np.ndarray, p_A: np.ndarray, p_B: np.ndarray,
                         radii: np.ndarray) -> np.ndarray:
    """Distance (m) of each point (N x 3) to the nearest of K capsules (segments p_A[k]-p_B[k] with
    radii[k]), zero inside any."""
    p = np.asarray(points_W, dtype=float).reshape(-1, 1, 3)
    a = np.asarray(p_A, dtype=float).reshape(1, -1, 3)
    b = np.asarray(p_B, dtype=float).reshape(1, -1, 3)
    r = np.asarray(radii, dtype=float).reshape(1, -1)
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=2), 1e-18)
    t = np.clip(np.sum((p - a) * ab, axis=2) / denom, 0.0, 1.0)
    closest = a + t[..., None] * ab
    d = np.linalg.norm(p - closest, axis=2) - r
    return np.maximum(d.min(axis=1), 0.0)
