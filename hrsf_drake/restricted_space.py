"""The robot's restricted space: the part of its reach that a safety-rated workspace limit confines it
to for one task (ISO 10218-2's restricted space), here the volume its bounding spheres sweep along the
task's path, tool included (the tool's geometry is part of the robot's spheres).

A safety-rated limit is set as a simple volume about the robot's base; this module gives the smallest
vertical cylinder about the base axis that holds the swept volume: its radius (the horizontal reach)
and its height span. The path is sampled on a grid of s; between two grid points no sphere moves
further than the path's largest point speed g(s) (`path_speed.PathSpeedTable`, per unit s) times the
grid step, so the cylinder is grown by that bound and encloses every point of the swept volume, not
only the sampled ones.

Drake model code (MultibodyPlant kinematics); no Diagram.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrsf_drake.path_speed import (
    PathSpeedTable, RobotKinematics, path_grid, sphere_centres_along)
from hrsf_drake.robot_geometry import RobotSpheres


@dataclasses.dataclass(frozen=True)
class RestrictedSpace:
    """A vertical cylinder about the robot's base axis that holds the task's swept volume."""

    axis_xy: np.ndarray  # (2,) m, the base axis in the floor plane (world x, y)
    radius: float  # m, horizontal, from the base axis
    z_min: float  # m, world
    z_max: float  # m, world
    sampling_margin: float  # m, included in the three figures above (see the module docstring)


def task_restricted_space(plant, kinematics: RobotKinematics, spheres: RobotSpheres, path,
                          speed_table: PathSpeedTable, base_W: np.ndarray,
                          step: float = 0.002) -> RestrictedSpace:
    """The restricted space of the robot following `path` (a GeometricPath, q(s) on [0, s_end]):
    the spheres' positions on a grid of `step` in s, grown by the most any point can move between
    two grid points (max g times `step`). `base_W` is a point of the base axis in world."""
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be > 0, got {step}")
    base_W = np.asarray(base_W, dtype=float)
    if base_W.shape != (3,) or not np.all(np.isfinite(base_W)):
        raise ValueError(f"base_W must be a finite 3-vector, got {base_W!r}")
    s_grid = path_grid(path.s_end, step)
    radius, z_min, z_max = 0.0, math.inf, -math.inf
    for centres in sphere_centres_along(plant, kinematics, spheres, path, s_grid):
        horizontal = np.hypot(centres[:, 0] - base_W[0], centres[:, 1] - base_W[1])
        radius = max(radius, float(np.max(horizontal + spheres.radii)))
        z_min = min(z_min, float(np.min(centres[:, 2] - spheres.radii)))
        z_max = max(z_max, float(np.max(centres[:, 2] + spheres.radii)))
    # Grid spacing in s, times the largest point speed per unit s: the furthest any point moves
    # between two samples (each point of the path is within half of it of a sample; the whole is
    # kept as a margin).
    margin = speed_table.sampling_margin(s_grid[1] - s_grid[0])
    return RestrictedSpace(axis_xy=base_W[:2].copy(), radius=radius + margin,
                           z_min=z_min - margin, z_max=z_max + margin, sampling_margin=margin)
