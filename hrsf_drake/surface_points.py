"""Points on the surface of primitive shapes, for ground truth on where a body region is.

Drake model code (shapes of pydrake.geometry); no Diagram.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere


def _fibonacci_sphere(n: int) -> np.ndarray:
    """n nearly evenly spread unit vectors."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = math.pi * (1.0 + 5.0 ** 0.5) * i
    return np.column_stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar),
                            np.cos(polar)])


def surface_points(shape, spacing: float = 0.02) -> np.ndarray:
    """Points (N x 3, in the shape's frame G) on the surface of `shape`, about `spacing` m apart."""
    if spacing <= 0:
        raise ValueError(f"spacing must be > 0 m, got {spacing}")
    if isinstance(shape, Sphere):
        r = shape.radius()
        return r * _fibonacci_sphere(max(8, int(4 * math.pi * r * r / spacing ** 2)))
    if isinstance(shape, Ellipsoid):
        axes = np.array([shape.a(), shape.b(), shape.c()])
        area = 4 * math.pi * (np.prod(axes) ** (2 / 3))
        return axes * _fibonacci_sphere(max(8, int(area / spacing ** 2)))
    if isinstance(shape, Capsule):
        r, half = shape.radius(), 0.5 * shape.length()
        caps = r * _fibonacci_sphere(max(8, int(4 * math.pi * r * r / spacing ** 2)))
        caps[:, 2] += np.where(caps[:, 2] >= 0, half, -half)
        return np.vstack([caps, _cylinder_side(r, shape.length(), spacing)])
    if isinstance(shape, Cylinder):
        r, length = shape.radius(), shape.length()
        side = _cylinder_side(r, length, spacing)
        disc = _disc(r, spacing)
        return np.vstack([side, disc + [0, 0, length / 2], disc - [0, 0, length / 2]])
    if isinstance(shape, Box):
        size = np.array([shape.width(), shape.depth(), shape.height()])
        faces = []
        for axis in range(3):
            u, v = [a for a in range(3) if a != axis]
            nu = max(2, int(math.ceil(size[u] / spacing)) + 1)
            nv = max(2, int(math.ceil(size[v] / spacing)) + 1)
            gu, gv = np.meshgrid(np.linspace(-size[u] / 2, size[u] / 2, nu),
                                 np.linspace(-size[v] / 2, size[v] / 2, nv))
            for sign in (-1, 1):
                face = np.zeros((gu.size, 3))
                face[:, u], face[:, v] = gu.ravel(), gv.ravel()
                face[:, axis] = sign * size[axis] / 2
                faces.append(face)
        return np.vstack(faces)
    raise ValueError(f"no surface sampling for {type(shape).__name__}")


def _cylinder_side(r: float, length: float, spacing: float) -> np.ndarray:
    n_around = max(8, int(2 * math.pi * r / spacing))
    n_along = max(2, int(math.ceil(length / spacing)) + 1)
    theta, z = np.meshgrid(np.linspace(0, 2 * math.pi, n_around, endpoint=False),
                           np.linspace(-length / 2, length / 2, n_along))
    return np.column_stack([r * np.cos(theta.ravel()), r * np.sin(theta.ravel()), z.ravel()])


def _disc(r: float, spacing: float) -> np.ndarray:
    points = [np.zeros(3)]
    for ring in np.arange(spacing, r + 1e-9, spacing):
        n = max(6, int(2 * math.pi * ring / spacing))
        theta = np.linspace(0, 2 * math.pi, n, endpoint=False)
        points.append(np.column_stack([ring * np.cos(theta), ring * np.sin(theta), np.zeros(n)]))
    return np.vstack(points)
