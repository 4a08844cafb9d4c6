"""A 2D safety laser scanner (SICK S30A-like) with a protective field from ISO 13855.

The scanner sits at the foot of the robot's table on the worker's side and scans a horizontal plane at
height H. Its protective field is sized as an integrator would for hazardous-area protection with a
parallel approach (ISO 13855 section 6.3, SICK's formula, reference_numbers.md section 6):

    S = 1600 mm/s (T_M + T_S) + C(H) + Z_G,   C(H) = 1200 mm - 0.4 H >= 850 mm

with T_M the time the robot needs to reach its reduced speed (the safety PLC's t_Adj plus braking),
T_S the scanner's response time and Z_G = 100 mm SICK's general supplement. The field covers every
point of the scan plane within S of the hazardous area, here the floor disc that the robot can reach
(radius `hazard_radius` around its base axis), as far as the scanner sees.

The scanner is not body-part aware: whatever crosses its plane (a shin, a thigh, a hand reaching low)
and lies inside the field is an intrusion; static parts of the cell that cross the plane (the table's
legs) shadow the beams behind them and are taught in as background.

Plain numpy and the ISO 13855 core; the shapes' poses come from the caller.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Role, Sphere

from hrsf_drake import iso13855, raycast
from hrsf_drake.scene_geometry import body_geometries

# SICK's general supplement Z_G for laser scanners (S3000/S300 operating instructions, S-M).
SICK_GENERAL_SUPPLEMENT = 0.1


@dataclasses.dataclass(frozen=True)
class ScannerGeometry:
    """The scanner's beams in the world frame, and its protective field along each beam."""

    origin_W: np.ndarray  # (3,)
    directions_W: np.ndarray  # (M, 3) unit, horizontal
    field: np.ndarray  # (M,) m, the protective field's extent along each beam
    field_distance: float  # S (m)
    static_range: np.ndarray  # (M,) m, distance to the cell's static obstacles (inf if none)

    @property
    def num_beams(self) -> int:
        return len(self.field)


# A leg's width (m): what of a person crossing the field's edge the scan plane still shows.
LEG_WIDTH = 0.1


def scanner_exit_margin(config) -> float:
    """The restart interlock's margin (m, `systems.laser_scanner.LaserScanner`): how far inside the
    field's outer edge a person who walks out can be seen for the last time: v_h over the scanner's
    response time (its scans between two reports) plus a leg's width."""
    return iso13855.WALKING_SPEED * config.response_time + LEG_WIDTH


def protective_field_distance(*, robot_reaction_time: float, response_time: float,
                              height: float, supplement: float = SICK_GENERAL_SUPPLEMENT) -> float:
    """S (m) for a horizontal field at `height` (ISO 13855 parallel approach) plus `supplement`."""
    return iso13855.minimum_distance_parallel(robot_reaction_time + response_time, height) + \
        supplement


def beam_directions(X_WS, scan_angle: float, angular_resolution: float) -> np.ndarray:
    """Unit directions (M, 3) in W of beams spread over `scan_angle` (rad) about the scanner's x."""
    n = int(round(scan_angle / angular_resolution)) + 1
    angles = np.linspace(-scan_angle / 2, scan_angle / 2, n)
    local = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(n)])
    return local @ X_WS.rotation().matrix().T


def field_extent(origin_W: np.ndarray, directions_W: np.ndarray, hazard_center_W: np.ndarray,
                 radius: float, max_range: float) -> np.ndarray:
    """Per beam, the distance to the boundary of the disc of `radius` around the hazard's centre
    (in the scan plane), capped at `max_range`; zero for beams that never enter the disc."""
    o = origin_W[:2] - hazard_center_W[:2]
    u = directions_W[:, :2]
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    b = u @ o
    c = o @ o - radius * radius
    disc = b * b - c
    exit_ = -b + np.sqrt(np.maximum(disc, 0.0))
    extent = np.where(disc >= 0, np.maximum(exit_, 0.0), 0.0)
    return np.minimum(extent, max_range)


def cast(origin_W: np.ndarray, directions_W: np.ndarray, shape, X_WG) -> np.ndarray:
    """Per beam, the distance to `shape` posed at X_WG (inf where the beam misses it)."""
    X_GW = X_WG.inverse()
    o = X_GW.multiply(origin_W)
    u = directions_W @ X_GW.rotation().matrix().T
    if isinstance(shape, Sphere):
        return raycast.ray_sphere(o, u, np.zeros(3), shape.radius())
    if isinstance(shape, Ellipsoid):
        return raycast.ray_ellipsoid(o, u, np.array([shape.a(), shape.b(), shape.c()]))
    if isinstance(shape, Box):
        return raycast.ray_box(o, u, 0.5 * np.array([shape.width(), shape.depth(), shape.height()]))
    if isinstance(shape, Cylinder):
        return raycast.ray_cylinder(o, u, shape.radius(), shape.length())
    if isinstance(shape, Capsule):
        return raycast.ray_capsule(o, u, shape.radius(), shape.length())
    raise ValueError(f"the scanner cannot see a {type(shape).__name__}")


def may_cross_plane(shape, X_WG, height: float) -> bool:
    """False when the shape lies entirely above or below the plane z = height (a quick cull)."""
    reach = bounding_radius(shape)
    return abs(X_WG.translation()[2] - height) <= reach


def bounding_radius(shape) -> float:
    if isinstance(shape, Sphere):
        return shape.radius()
    if isinstance(shape, Ellipsoid):
        return max(shape.a(), shape.b(), shape.c())
    if isinstance(shape, Box):
        return 0.5 * math.sqrt(shape.width() ** 2 + shape.depth() ** 2 + shape.height() ** 2)
    if isinstance(shape, (Cylinder, Capsule)):
        extra = shape.radius() if isinstance(shape, Capsule) else 0.0
        return math.hypot(shape.radius(), 0.5 * shape.length()) + extra
    raise ValueError(f"the scanner cannot see a {type(shape).__name__}")


def nearest_hits(origin_W: np.ndarray, directions_W: np.ndarray, shapes) -> np.ndarray:
    """Per beam, the distance to the nearest of `shapes` ((shape, X_WG) pairs)."""
    result = np.full(len(directions_W), np.inf)
    height = origin_W[2]
    for shape, X_WG in shapes:
        if may_cross_plane(shape, X_WG, height):
            result = np.minimum(result, cast(origin_W, directions_W, shape, X_WG))
    return result


def intrusions(geometry: ScannerGeometry, human_range: np.ndarray) -> np.ndarray:
    """Per beam, True where something other than the static background is inside the field."""
    visible = human_range < geometry.static_range
    return visible & (human_range <= geometry.field)


def cell_scanner_geometry(robot_model, *, scan_angle: float, angular_resolution: float,
                          max_range: float, hazard_radius: float,
                          field_distance: float) -> ScannerGeometry:
    """The scanner of the cell model: at its `laser_scanner` frame, its field around the hazardous
    disc of `hazard_radius` about the robot's base axis grown by `field_distance` (S), and the cell's
    static obstacles (every proximity geometry of the cell instance) as its taught background."""
    plant = robot_model.plant
    context = plant.CreateDefaultContext()
    X_WS = plant.GetFrameByName("laser_scanner").CalcPoseInWorld(context)
    origin = X_WS.translation()
    directions = beam_directions(X_WS, scan_angle, angular_resolution)
    base = plant.GetFrameByName("robot_base").CalcPoseInWorld(context).translation()
    field = field_extent(origin, directions, base, hazard_radius + field_distance, max_range)
    inspector = robot_model.scene_graph.model_inspector()
    static = []
    for body_index, geometry_ids in body_geometries(plant, inspector, robot_model.model.cell,
                                                    Role.kProximity):
        X_WB = plant.EvalBodyPoseInWorld(context, plant.get_body(body_index))
        for geometry_id in geometry_ids:
            static.append((inspector.GetShape(geometry_id),
                           X_WB.multiply(inspector.GetPoseInFrame(geometry_id))))
    return ScannerGeometry(origin_W=origin, directions_W=directions, field=field,
                           field_distance=field_distance,
                           static_range=nearest_hits(origin, directions, static))
