"""The Cartesian speed of the robot along a path, per unit of path speed: g(s).

For a path q(s) followed at path speed s_dot, every robot point moves at s_dot times its speed for
q_dot = q'(s). g(s) is the largest such speed over the robot's bounding spheres (its whole surface,
not only frame origins), so that s_dot <= cap / g(s) keeps every point at or below the cap. The table
is computed once per path on a grid of s.

Drake model code (MultibodyPlant kinematics); no Diagram.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.tree import BodyIndex

from hrsf_drake.robot_geometry import RobotSpheres

# Below this g (m/s per unit s_dot) the robot is taken to be at rest (a waypoint).
MIN_PATH_SPEED = 1e-6


@dataclasses.dataclass(frozen=True)
class PathSpeedTable:
    s: np.ndarray  # (N,) grid of path parameter values
    g: np.ndarray  # (N,) max point speed (m/s) at s_dot = 1

    def at(self, s: float) -> float:
        return float(np.interp(s, self.s, self.g))

    def sampling_margin(self, step: float) -> float:
        """The furthest (m) any point of the robot moves between two samples `step` apart in s:
        the path's largest point speed per unit s_dot times the step."""
        return float(np.max(self.g)) * float(step)

    def window_max(self, s0: float, s1: float) -> np.ndarray:
        """The table entries with s in [s0, s1] (at least the one nearest s0)."""
        i0 = max(0, int(np.searchsorted(self.s, s0, side="right")) - 1)
        i1 = max(i0 + 1, int(np.searchsorted(self.s, s1, side="right")) + 1)
        return self.s[i0:i1], self.g[i0:i1]


class RobotKinematics:
    """Body poses and velocities of the robot's bounding spheres' bodies, from a plant context."""

    def __init__(self, plant, spheres: RobotSpheres):
        self._plant = plant
        self._spheres = spheres
        self._bodies = [plant.get_body(BodyIndex(i)) for i in spheres.body_indices]

    def poses(self, context) -> tuple[np.ndarray, np.ndarray]:
        """R_WB (n, 3, 3) and p_WB (n, 3) of the bodies."""
        M = np.array([self._plant.EvalBodyPoseInWorld(context, body).GetAsMatrix4()
                      for body in self._bodies])
        return M[:, :3, :3], M[:, :3, 3]

    def velocities(self, context) -> tuple[np.ndarray, np.ndarray]:
        """w_WB (n, 3) and v_WB (n, 3) of the bodies."""
        V = np.array([self._plant.EvalBodySpatialVelocityInWorld(context, body).get_coeffs()
                      for body in self._bodies])
        return V[:, :3], V[:, 3:]

    def max_point_speed(self, context) -> float:
        R, p = self.poses(context)
        w, v = self.velocities(context)
        return float(self._spheres.point_speeds(R, p, w, v).max())


def sphere_centres_along(plant, kinematics: RobotKinematics, spheres: RobotSpheres, path,
                         s_values):
    """Yields the robot's sphere centres in W (K, 3) at each s of `s_values` on a GeometricPath
    (the plant's positions are the robot's alone: the cell is welded)."""
    context = plant.CreateDefaultContext()
    for s in s_values:
        plant.SetPositions(context, path.evaluate(s)[0])
        yield spheres.centers_W(*kinematics.poses(context))


def path_grid(s_end: float, step: float) -> np.ndarray:
    """A uniform grid over [0, s_end] no coarser than `step` (at least its two ends)."""
    return np.linspace(0.0, s_end, max(2, int(np.ceil(s_end / step)) + 1))


def path_speed_table(plant, kinematics: RobotKinematics, path,
                     step: float = 0.002) -> PathSpeedTable:
    """g(s) on a grid of `step` over [0, s_end] for a GeometricPath."""
    context = plant.CreateDefaultContext()
    s_grid = path_grid(path.s_end, step)
    g = np.empty_like(s_grid)
    for i, s in enumerate(s_grid):
        q, dq, _ = path.evaluate(s)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, dq)
        g[i] = kinematics.max_point_speed(context)
    return PathSpeedTable(s_grid, g)
