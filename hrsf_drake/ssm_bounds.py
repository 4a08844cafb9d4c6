"""The S_p terms as bounds: the robot's reaction, its braking, the position error's quantile, C.

`hrsf_drake.ssm` adds the six terms up; this module computes the inputs that make each one a bound
for this project's robot and perception rather than an assumption:

(S_r's robot reaction time is `hrsf_drake.timing.robot_reaction_time`.)
- `braking_bound`: the largest braking distance S_s and the longest braking time T_s that the time
  scaler's braking law (|s_ddot| <= a per step of h, `next_path_speed`) can produce from each s of
  the path's speed table, down to a region's z_dot_max.
- `norm_quantile`, `normal_norm_quantile`: Z_d as a high quantile (p99) of the position error's
  norm, from recorded errors or from per-axis normal distributions.
- `pixel_footprint`, `farthest_range`, `detection_capability`: ISO 13855's d for a camera, at least
  two pixels' footprint at the farthest distance that matters (C itself is `iso13855`).

Distances in m, times in s, speeds in m/s. Plain numpy: no Drake.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

# The quantile of the position error's norm used for Z_d.
Z_D_QUANTILE = 0.99
# Pixels a part of a person must cover to be detected reliably (the clarification: "at least two
# pixels' footprint").
DETECTION_PIXELS = 2
# Below this g (m/s per unit s_dot) the robot is taken to be at rest (as `path_speed`).
_MIN_PATH_SPEED = 1e-6


def _check(name: str, value: float, positive: bool = False) -> None:
    if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
        raise ValueError(f"{name} must be finite and {'>' if positive else '>='} 0, got {value}")


def next_path_speed(sdot, target, max_path_acceleration: float, period: float):
    """The time scaler's braking law, one step: s_dot moves towards `target` by at most a h and
    stays >= 0 (`TrajectoryTimeScaler` uses it; works on arrays)."""
    step = max_path_acceleration * period
    return np.maximum(0.0, np.minimum(np.maximum(target, sdot - step), sdot + step))


@dataclasses.dataclass(frozen=True)
class BrakingBound:
    """The worst braking of the time scaler down to one speed z (m/s)."""

    z: float  # m/s, the speed to get below
    stopping_time: float  # s, T_s: the longest time from the cap's drop until speed <= z
    stopping_distance: float  # m, S_s: the longest travel of any robot point meanwhile
    worst_s: float  # the path parameter where the braking distance is largest
    start_speed: float  # m/s, the robot's speed at worst_s before braking


def braking_bound(s_grid: np.ndarray, g: np.ndarray, *, max_path_acceleration: float,
                  period: float, z: float, full_speed: float) -> BrakingBound:
    """T_s and S_s for a drop of the cap to `z`, from every s of the speed table (s_grid, g).

    Before the drop the robot moves at most at s_dot0 = min(1, full_speed / g(s)). After it the
    time scaler's s_dot falls by at most a h per update (`next_path_speed`; it may follow a lower
    target, which only brakes harder while g(s) s_dot > z: the scaler's target is <= z / g there), so
    the slowest braking from s0 is s_dot_k = s_dot0 - k a h with s_{k+1} = s_k + h (s_dot_k +
    s_dot_{k+1}) / 2, until g(s_k) s_dot_k <= z. The braking distance of any robot point is at most
    the sum of g(s) ds over it (g bounds every point's speed), taken with the larger g of each
    step's ends (g is linear between grid points); dwells and the path's end only stop it sooner.
    Simulated for all starts at once.
    """
    s_grid = np.asarray(s_grid, dtype=float)
    g = np.asarray(g, dtype=float)
    if s_grid.ndim != 1 or s_grid.shape != g.shape or len(s_grid) < 2:
        raise ValueError("the speed table needs matching 1-D arrays s and g of >= 2 entries")
    _check("max_path_acceleration", max_path_acceleration, positive=True)
    _check("period", period, positive=True)
    _check("z", z)
    _check("full_speed", full_speed, positive=True)
    sdot = np.minimum(1.0, full_speed / np.maximum(g, _MIN_PATH_SPEED))
    s = s_grid.copy()
    speed = g * sdot
    start_speed = speed.copy()
    active = speed > z
    distance = np.zeros_like(s)
    time = np.zeros_like(s)
    s_end = s_grid[-1]
    steps = int(math.ceil(1.0 / (max_path_acceleration * period))) + 2
    for _ in range(steps):
        if not active.any():
            break
        sdot_new = np.where(active, next_path_speed(sdot, -np.inf, max_path_acceleration, period),
                            sdot)
        s_new = np.minimum(s + 0.5 * period * (sdot + sdot_new), s_end)
        g_new = np.interp(s_new, s_grid, g)
        # The largest g over [s, s_new]: at an end or a grid point between.
        g_step = np.maximum(np.interp(s, s_grid, g), g_new)
        i0 = np.searchsorted(s_grid, s, side="right")
        i1 = np.searchsorted(s_grid, s_new, side="left")
        for j in range(int((i1 - i0).max(initial=0))):
            inside = active & (i0 + j < i1)
            g_step = np.where(inside, np.maximum(g_step, g[np.minimum(i0 + j, len(g) - 1)]),
                              g_step)
        distance = np.where(active, distance + g_step * (s_new - s), distance)
        time = np.where(active, time + period, time)
        s, sdot = np.where(active, s_new, s), sdot_new
        active = active & (g_new * sdot > z) & (s < s_end)
    worst = int(np.argmax(distance))
    return BrakingBound(z=float(z), stopping_time=float(time.max()),
                        stopping_distance=float(distance[worst]), worst_s=float(s_grid[worst]),
                        start_speed=float(start_speed[worst]))


def norm_quantile(errors: np.ndarray, q: float = Z_D_QUANTILE) -> float:
    """The q-quantile (m) of the norms of recorded error vectors (N x 3, m)."""
    errors = np.asarray(errors, dtype=float).reshape(-1, 3)
    if not len(errors):
        raise ValueError("no recorded errors to take a quantile of")
    if not 0 < q < 1:
        raise ValueError(f"quantile must be in (0, 1), got {q}")
    return float(np.quantile(np.linalg.norm(errors, axis=1), q))


def normal_norm_quantile(mean, std, q: float = Z_D_QUANTILE, *, samples: int = 400_000,
                         seed: int = 0) -> float:
    """The q-quantile (m) of |e| for e with independent axes e_i ~ N(mean_i, std_i^2), by a seeded
    Monte Carlo of `samples` draws (the same number on every call)."""
    mean = np.asarray(mean, dtype=float).reshape(3)
    std = np.asarray(std, dtype=float).reshape(3)
    if not (np.all(np.isfinite(mean)) and np.all(std >= 0)):
        raise ValueError(f"normal errors need finite means and stds >= 0, got {mean}, {std}")
    draws = np.random.default_rng(seed).normal(size=(samples, 3)) * std + mean
    return norm_quantile(draws, q)


def pixel_footprint(distance: float, focal_px: float) -> float:
    """The side (m) of one pixel's footprint at `distance` (m) for a focal length in pixels."""
    _check("distance", distance)
    _check("focal_px", focal_px, positive=True)
    return distance / focal_px


def farthest_range(camera_position: np.ndarray, hull_boxes: np.ndarray, s_p: float) -> float:
    """The largest distance (m) from the camera to a point within `s_p` of any hull cuboid
    (rows x_min, x_max, y_min, y_max, z_min, z_max): the farthest corner plus s_p."""
    boxes = np.asarray(hull_boxes, dtype=float).reshape(-1, 6)
    _check("s_p", s_p)
    p = np.asarray(camera_position, dtype=float).reshape(3)
    far = np.maximum(np.abs(boxes[:, 0::2] - p), np.abs(boxes[:, 1::2] - p))
    return float(np.linalg.norm(far, axis=1).max() + s_p)


def detection_capability(distance: float, focal_px: float,
                         pixels: int = DETECTION_PIXELS) -> float:
    """ISO 13855's d (m) for a camera: the smallest part it detects reliably at `distance`, taken
    as `pixels` pixels' footprint there."""
    return pixels * pixel_footprint(distance, focal_px)
