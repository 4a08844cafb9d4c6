"""Enclosing capsules of Drake shapes and the distances between capsules: lower bounds of the
signed distance between two geometries, tight where both are capsules.

A capsule here is a segment along one axis of the geometry's frame (``axis``: 0, 1 or 2), of
half-length ``half_length`` about the frame's origin, grown by ``radius``. It encloses the shape:

- Sphere: a point (half-length 0) with the sphere's radius.
- Capsule: itself (along z).
- Cylinder: its axis segment (along z) with its radius: every point of the cylinder lies within
  its radius of the axis segment.
- Box: the segment along its longest axis, as long as the box, with the half-diagonal of the other
  two sides as radius.
- Ellipsoid (semi-axes sorted a >= b >= c): the segment along a's axis of half-length a - b with
  radius b. A point of the ellipsoid with |x| <= a - b is within b of the axis (y^2 + z^2 <= b^2);
  beyond, its squared distance to the segment's end, (x - a + b)^2 + y^2 + z^2, is at most b^2
  (expand with y^2 + z^2 <= b^2 (1 - x^2 / a^2) and x = a - u, 0 <= u < b).

Since each geometry lies inside its capsule, the distance between the two capsules (their segments'
distance less both radii) is at most the geometries' signed distance, also when they overlap (the
capsules then overlap at least as deep).

A geometry's enclosing sphere (`GeometryBound.sphere_radius`) is the cheaper and looser bound.

Plain numpy and Drake shape classes; no Diagram.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere

from hrsf_drake.laser_scanner import bounding_radius


class GeometryBound(NamedTuple):
    """A geometry's enclosing capsule (axis, half_length, radius) and enclosing sphere about its
    frame's origin (`laser_scanner.bounding_radius`), in its own frame."""

    axis: int
    half_length: float
    radius: float
    sphere_radius: float


def geometry_bound(shape) -> GeometryBound:
    return GeometryBound(*enclosing_capsule(shape), bounding_radius(shape))


def enclosing_capsule(shape) -> tuple[int, float, float]:
    """(axis, half_length, radius) of a capsule in the shape's frame that encloses it."""
    if isinstance(shape, Sphere):
        return 2, 0.0, shape.radius()
    if isinstance(shape, (Capsule, Cylinder)):
        return 2, 0.5 * shape.length(), shape.radius()
    if isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        axis = int(np.argmax(half))
        others = np.delete(half, axis)
        return axis, float(half[axis]), math.hypot(*others)
    if isinstance(shape, Ellipsoid):
        semi = np.array([shape.a(), shape.b(), shape.c()])
        order = np.argsort(semi)[::-1]
        a, b = semi[order[0]], semi[order[1]]
        return int(order[0]), float(a - b), float(b)
    raise ValueError(f"no enclosing capsule for a {type(shape).__name__} (Sphere, Capsule, "
                     f"Cylinder, Box and Ellipsoid are supported)")


def capsule_segments(poses: np.ndarray, axes: np.ndarray, half_lengths: np.ndarray):
    """The capsules' segments in W as start points and direction vectors (end - start), each
    (k, 3), from their geometries' poses [R_WG | p_WG] (k, 3, 4)."""
    half = poses[np.arange(len(poses)), :, axes] * half_lengths[:, None]
    return poses[:, :, 3] - half, 2.0 * half


def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray,
                      q2: np.ndarray) -> np.ndarray:
    """The distance between every segment p1[i]-q1[i] (n, 3) and every p2[j]-q2[j] (m, 3), as an
    (n, m) array (see `segment_distances_from`)."""
    p1, q1, p2, q2 = (np.asarray(x, dtype=float).reshape(-1, 3) for x in (p1, q1, p2, q2))
    return segment_distances_from(p1, q1 - p1, p2, q2 - p2)


def segment_distances_from(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray,
                           d2: np.ndarray) -> np.ndarray:
    """The distance between every segment p1[i] + s d1[i] (s in [0, 1]; arrays (n, 3)) and every
    p2[j] + t d2[j] ((m, 3)), as an (n, m) array, after Ericson, Real-Time Collision Detection,
    5.1.9 (degenerate segments, points, included). The dot products are expanded into matrix
    products, so that a distance near zero is accurate to about 1e-7 m (the square root of the
    rounding of the squared coordinates)."""
    a = np.einsum("ij,ij->i", d1, d1)[:, None]
    e = np.einsum("ij,ij->i", d2, d2)[None, :]
    inv_a = np.divide(1.0, a, out=np.zeros_like(a), where=a > 1e-18)
    inv_e = np.divide(1.0, e, out=np.zeros_like(e), where=e > 1e-18)
    b = d1 @ d2.T
    # With r = p1 - p2: c = d1 . r, f = d2 . r, rr = r . r.
    c = np.einsum("ij,ij->i", d1, p1)[:, None] - d1 @ p2.T
    f = p1 @ d2.T - np.einsum("ij,ij->i", d2, p2)[None, :]
    rr = (np.einsum("ij,ij->i", p1, p1)[:, None] + np.einsum("ij,ij->i", p2, p2)[None, :]
          - 2.0 * (p1 @ p2.T))
    ae = a * e
    denom = ae - b * b
    # The closest point on line 1 to line 2 (s = 0 for parallel lines or a point), t from it,
    # then s again where t had to be clamped.
    crossing = denom > 1e-12 * ae
    s = np.zeros_like(b)
    np.divide(b * f - c * e, denom, out=s, where=crossing)
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    t = (b * s + f) * inv_e
    s = np.where(t < 0.0, -c * inv_a, np.where(t > 1.0, (b - c) * inv_a, s))
    if not np.all(e > 1e-18):  # a point as segment 2: t = 0, s its projection
        s = np.where(e > 1e-18, s, -c * inv_a)
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    # |r + s d1 - t d2|^2, expanded.
    squared = rr + s * (s * a + 2.0 * (c - t * b)) + t * (t * e - 2.0 * f)
    return np.sqrt(np.maximum(squared, 0.0))
