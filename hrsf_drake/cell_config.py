"""The cell's guarded space: fences, walls and light curtains on the floor (the scenario's `cell:`).

Each guard is a straight segment on the floor from `start` to `end` (world x-y, m) standing `height`
high. Fences and walls become a box of the cell model (`cell_model.add_robot_and_cell`: visual and
proximity geometry of the cell's body, so that cameras render it, the known-scene filter takes it as
cell, the laser scanner takes it as background and the monitors see it); a light curtain becomes its
two posts (its beams are not geometry).

For coverage (`hrsf_drake.coverage`) every guard closes the floor cells it stands on: a fence or a
wall is a physical barrier (taken as high enough that nobody reaches over it: the integrator sizes
it by ISO 13857), a light curtain is a barrier whose crossing stops the robot. The light curtain's
stop signal is not simulated in the loop: a cell that relies on one is modelled, not tested.

No `from __future__ import annotations` here: Drake's YAML loader needs real types. Plain Python.
"""

import dataclasses
import math
import typing

from hrsf_drake.config_loading import require

GUARD_KINDS = ("fence", "wall", "light_curtain")


def _point_ok(value) -> bool:
    return len(value) == 2 and all(math.isfinite(v) for v in value)


@dataclasses.dataclass
class GuardConfig:
    """One guard: a segment on the floor with a height."""

    kind: str = "fence"
    start: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    end: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0])
    height: float = 2.0  # m
    thickness: float = 0.05  # m, of the panel (fence, wall) or the posts (light curtain)

    def validate(self):
        require(self.kind in GUARD_KINDS, "kind",
                f"must be one of {list(GUARD_KINDS)}, got {self.kind!r}")
        require(_point_ok(self.start), "start", f"needs a finite [x, y] in m, got {self.start}")
        require(_point_ok(self.end), "end", f"needs a finite [x, y] in m, got {self.end}")
        require(math.dist(self.start, self.end) >= 0.01, "end",
                f"must be at least 0.01 m from start {self.start}, got {self.end}")
        require(math.isfinite(self.height) and 0.3 <= self.height <= 5, "height",
                f"must be in [0.3, 5] m, got {self.height}")
        require(math.isfinite(self.thickness) and 0.005 <= self.thickness <= 0.5, "thickness",
                f"must be in [0.005, 0.5] m, got {self.thickness}")

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def yaw(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])


def _fence(start, end) -> GuardConfig:
    return GuardConfig(kind="fence", start=list(start), end=list(end))


def default_guards() -> list[GuardConfig]:
    """The default cell's fences (2 m high): closed behind the robot and along both its sides,
    open towards the engine block's far side, where the camera sees the whole column from the
    floor to 2 m (see `python -m hrsf_drake.coverage`)."""
    back_left, back_right = (-1.0, 2.0), (-1.0, -2.0)
    return [
        _fence(back_right, back_left),  # behind the robot, in front of the camera's pole
        _fence(back_left, (3.6, 2.0)),  # the robot's left side
        _fence(back_right, (3.6, -2.0)),  # the robot's right side
    ]


@dataclasses.dataclass
class CellConfig:
    """The cell's guards and the floor grid on which coverage is checked."""

    guards: list[GuardConfig] = dataclasses.field(default_factory=default_guards)
    # The floor grid: cell size (m) and extent [x_min, x_max, y_min, y_max] (m); the worker is
    # taken to be able to come from anywhere outside it.
    grid_resolution: float = 0.1
    grid_extent: list[float] = dataclasses.field(default_factory=lambda: [-4.0, 8.0, -6.0, 6.0])
    # Refuse a scenario whose worker can reach the S_p envelope unseen (hrsf_drake.coverage). False
    # runs it anyway (to show what the run-time logic does with a blind spot), with a warning.
    enforce_coverage: bool = True
    # The robot's restricted space (ISO 10218-2): the radius (m) about its base axis to which a
    # safety-rated workspace limit confines it. null: the task's own (`hrsf_drake.restricted_space`:
    # the robot's spheres swept along the path, the tool included). The laser scanner sizes its
    # field from it where `scanner.hazard_radius` is null.
    restricted_space_radius: typing.Optional[float] = None

    def validate(self):
        r = self.restricted_space_radius
        require(r is None or (math.isfinite(r) and 0 < r <= 5), "restricted_space_radius",
                f"must be null (the task's) or in (0, 5] m, got {r}")
        require(math.isfinite(self.grid_resolution) and 0.02 <= self.grid_resolution <= 0.5,
                "grid_resolution", f"must be in [0.02, 0.5] m, got {self.grid_resolution}")
        e = self.grid_extent
        require(len(e) == 4 and all(math.isfinite(v) for v in e) and e[0] < e[1] and e[2] < e[3]
                and (e[1] - e[0]) * (e[3] - e[2]) / self.grid_resolution ** 2 <= 1e6,
                "grid_extent", f"needs [x_min, x_max, y_min, y_max] with min < max and at most "
                f"1e6 grid cells, got {e}")
