"""Directed robot travel for S_r and S_s: how far the protective cuboid can come towards a point.

ISO/TS 15066 (5.5.4.2.3) takes the robot's speed *in the direction of the person* for S_r and S_s;
the default S_p takes the robot's largest point speed instead (every direction at once). Here the
robot's travel towards one body point over its reaction and braking is bounded from the path itself:
the robot follows its planned path q(s), and the path parameter advances at most as fast as the
path's own full-speed timing (s_dot <= 1, `systems/trajectory_time_scaler.py`), so within T seconds
from s it is somewhere on the path between s and s + T.

For a convex set K and a point p outside it, with u the unit vector from K's closest point to p,
dist(p, K) = p . u - h_K(u), h_K the support function, and for any other convex set K',
dist(p, K') >= p . u - h_K'(u) = dist(p, K) - (h_K'(u) - h_K(u)). The cuboid of the robot's spheres
(`hull.cuboid_from_spheres`) has the support h(u) = sum over axes of max(u_a upper_a, u_a lower_a).
So the travel towards p within T is bounded by

    D(p, T) = max(0, max over s' in [s_0, s + T] of h_{K(s')}(u) - h_{K_now}(u)) + margin,

K_now the cuboid from the measured state, K(s') the cuboids along the path on a grid of s, s_0 the
last grid point at or before s, and margin the furthest any sphere moves between two grid points
(max g(s) times the grid step), so that the positions between grid points are bounded too. A
robot moving away from the point has D = margin; one moving straight at it, D = its travel. Points
inside the cuboid (no direction) get no directed bound: the caller keeps the undirected one.

numpy only: no Drake.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class PathCuboids:
    """The protective cuboid on a grid of the path parameter s."""

    s: np.ndarray  # (K,) increasing grid of s (s of the path's full-speed timing)
    lower: np.ndarray  # (K, 3) m, the cuboid's x_min, y_min, z_min at each s
    upper: np.ndarray  # (K, 3) m, x_max, y_max, z_max
    margin: float  # m, the furthest any point of the robot moves between two grid points

    def __post_init__(self):
        s = np.asarray(self.s, dtype=float)
        if s.ndim != 1 or len(s) < 2 or not np.all(np.diff(s) > 0):
            raise ValueError("s must be an increasing grid of at least two values")
        for name in ("lower", "upper"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (len(s), 3) or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be finite, one (x, y, z) per grid point")
        if not np.all(np.asarray(self.upper) >= np.asarray(self.lower)):
            raise ValueError("upper must be >= lower")
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise ValueError(f"margin must be >= 0, got {self.margin}")

    @classmethod
    def from_boxes(cls, s: np.ndarray, boxes: np.ndarray, margin: float) -> PathCuboids:
        """From cuboids in the hull's layout (rows x_min, x_max, y_min, y_max, z_min, z_max)."""
        boxes = np.asarray(boxes, dtype=float)
        return cls(s=np.asarray(s, dtype=float), lower=boxes[:, 0::2], upper=boxes[:, 1::2],
                   margin=float(margin))

    def travel(self, directions: np.ndarray, hull_now: np.ndarray, s_now: float,
               durations: np.ndarray) -> np.ndarray:
        """(P, M): D(p, T) of the module docstring for P unit `directions` (P, 3) and, per point,
        M durations (P, M) in s; `hull_now` is the measured cuboid (6, the hull's layout)."""
        u = np.asarray(directions, dtype=float).reshape(-1, 3)
        durations = np.asarray(durations, dtype=float).reshape(len(u), -1)
        if not (math.isfinite(s_now) and np.all(durations >= 0)):
            raise ValueError("s_now must be finite and the durations >= 0")
        hull_now = np.asarray(hull_now, dtype=float)
        now = _support(u, hull_now[0::2][None], hull_now[1::2][None])[:, 0]  # (P,)
        k0 = max(0, int(np.searchsorted(self.s, s_now, side="right")) - 1)
        k1 = int(np.searchsorted(self.s, s_now + durations.max(), side="right"))
        k1 = min(len(self.s), max(k1, k0 + 1) + 1)  # the grid point after the window's end too
        window = _support(u, self.lower[k0:k1], self.upper[k0:k1])  # (P, W)
        running = np.maximum.accumulate(window, axis=1)
        # Per duration, the last grid point at or after s_now + T (the path between the two
        # grid points around s_now + T is within `margin` of either).
        ends = np.searchsorted(self.s[k0:k1], s_now + durations, side="left")
        ends = np.minimum(ends, k1 - k0 - 1)
        reached = np.take_along_axis(running, ends, axis=1)
        return np.maximum(reached - now[:, None], 0.0) + self.margin


def _support(u: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(P, W): the support function of W cuboids (lower, upper: (W, 3)) along P directions."""
    return np.maximum(u[:, None, :] * upper[None], u[:, None, :] * lower[None]).sum(axis=2)


def closest_directions(points_W: np.ndarray, hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per point (N, 3): the unit vector from the cuboid's closest point to it, and whether it is
    outside the cuboid (inside, the direction is undefined: a zero vector)."""
    p = np.asarray(points_W, dtype=float).reshape(-1, 3)
    hull = np.asarray(hull, dtype=float)
    offset = p - np.clip(p, hull[0::2], hull[1::2])
    norm = np.linalg.norm(offset, axis=1)
    outside = norm > 0
    u = np.zeros_like(p)
    u[outside] = offset[outside] / norm[outside, None]
    return u, outside
