"""Ray casting against primitive shapes, vectorised over rays (for the laser scanner's beams).

Every function takes rays with origin o (3,) and unit directions u (M, 3) in the shape's frame and
returns, per ray, the distance t >= 0 to the first intersection, or +inf. A ray that starts inside a
shape hits it at t = 0.

Plain numpy (the pose and the shape parameters come from the caller); no Drake.
"""

from __future__ import annotations

import numpy as np

_INF = np.inf


def _first_nonnegative(*candidates: np.ndarray) -> np.ndarray:
    stacked = np.stack(candidates)
    stacked = np.where(stacked >= 0, stacked, _INF)
    return stacked.min(axis=0)


def ray_sphere(o: np.ndarray, u: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    oc = o - center
    c = oc @ oc - radius * radius
    if c <= 0:  # the origin is inside
        return np.zeros(len(u))
    b = u @ oc
    disc = b * b - c
    t0 = -b - np.sqrt(np.maximum(disc, 0.0))
    return np.where((disc >= 0) & (t0 >= 0), t0, _INF)


def ray_ellipsoid(o: np.ndarray, u: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """An ellipsoid with semi-axes `axes` centred at the origin of its frame."""
    o_s = o / axes
    u_s = u / axes
    c = o_s @ o_s - 1.0
    if c <= 0:
        return np.zeros(len(u))
    a = np.sum(u_s * u_s, axis=1)
    b = u_s @ o_s
    disc = b * b - a * c
    t0 = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    return np.where((disc >= 0) & (t0 >= 0), t0, _INF)


def ray_box(o: np.ndarray, u: np.ndarray, half: np.ndarray) -> np.ndarray:
    """An axis-aligned box of half sizes `half` centred at the origin of its frame (slab method)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / u
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    t1 = np.where(np.isnan(t1), -_INF, t1)
    t2 = np.where(np.isnan(t2), _INF, t2)
    t_near = np.minimum(t1, t2).max(axis=1)
    t_far = np.maximum(t1, t2).min(axis=1)
    hit = (t_far >= np.maximum(t_near, 0.0))
    return np.where(hit, np.maximum(t_near, 0.0), _INF)


def _ray_infinite_cylinder_z(o: np.ndarray, u: np.ndarray, radius: float,
                             half_length: float) -> np.ndarray:
    """The side of a cylinder about z of the given radius, |z| <= half_length."""
    a = u[:, 0] ** 2 + u[:, 1] ** 2
    b = u[:, 0] * o[0] + u[:, 1] * o[1]
    c = o[0] ** 2 + o[1] ** 2 - radius * radius
    disc = b * b - a * c
    ok = (disc >= 0) & (a > 1e-15)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    safe_a = np.where(a > 1e-15, a, 1.0)
    result = np.full(len(u), _INF)
    for t in ((-b - sq) / safe_a, (-b + sq) / safe_a):
        z = o[2] + t * u[:, 2]
        valid = ok & (t >= 0) & (np.abs(z) <= half_length)
        result = np.where(valid & (t < result), t, result)
    inside = (c <= 0) & (abs(o[2]) <= half_length)
    return np.where(inside, 0.0, result)


def ray_cylinder(o: np.ndarray, u: np.ndarray, radius: float, length: float) -> np.ndarray:
    """A cylinder about z of the given radius and length, centred at the origin of its frame."""
    half = 0.5 * length
    side = _ray_infinite_cylinder_z(o, u, radius, half)
    caps = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for z in (-half, half):
            t = (z - o[2]) / u[:, 2]
            p = o[:2] + t[:, None] * u[:, :2]
            caps.append(np.where(np.isfinite(t) & (np.sum(p * p, axis=1) <= radius * radius), t,
                                 -1.0))
    return _first_nonnegative(side, *caps)


def ray_capsule(o: np.ndarray, u: np.ndarray, radius: float, length: float) -> np.ndarray:
    """A capsule about z (a cylinder of `length` with hemispherical ends), centred at the origin."""
    half = 0.5 * length
    side = _ray_infinite_cylinder_z(o, u, radius, half)
    ends = [ray_sphere(o, u, np.array([0.0, 0.0, z]), radius) for z in (-half, half)]
    return np.minimum(side, np.minimum(*ends))
