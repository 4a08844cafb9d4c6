"""Coverage of the cell: what each sensor monitors, what the guards close, and where the worker can
get to unseen (the static half of coverage: the cell's geometry, before any frame; the per-frame
half, a tracked person who vanishes, is `hrsf_drake.presence`).

On a floor grid (`FloorGrid`, the scenario's `cell.grid_*`):
- a grid cell is *monitored* by a sensor where its column from the floor to `COLUMN_HEIGHT` (2 m,
  above every worker) lies inside the sensor's view and valid range: the camera's frustum
  (`camera_monitored`) within the D435i's usable depth 0.5-8 m, the laser scanner's 2D protective
  field where its beams are not shadowed by the cell's static parts (`scanner_monitored`). The test
  is at the columns of the cell's centre and its four corners; occlusion (by the robot, and by the
  table for the camera) is not modelled here: the robot's is left to the run-time presence logic;
- a cell is *guarded* where a guard (fence, wall, light curtain: `cell_config`) stands on it
  (`guard_cells`, every cell the guard's footprint touches, so that nothing slips diagonally);
- the *S_p envelope* of an approach is the set of cells whose walking distance to the robot's
  protective hull (the union of the cuboid P_q^R over the whole path, projected on the floor) is at
  most the approach's largest S_p; walking distance goes around guards (`walking_distance`), as the
  worker must;
- the worker can be anywhere *reachable* from outside the grid and from his scripted spots (start,
  work_spot, cooperation_spot) without crossing a guard or a monitored cell (`reachable`).

`check_coverage` refuses a cell where that unseen reach meets the S_p envelope: a worker could stand
within S_p of the robot without ever having been seen (the run-time presence logic can only keep
track of a person it saw entering). It also refuses a worker spot that stands inside a guard.
Approaches: the camera's coverage for the HRSF approaches (oracles and networks), the scanner's for
the laser scanner, none for no_safety and safety_off.

`CoverageMap.presence_area` is the zone the presence tracker keeps a vanished person in.

`python -m hrsf_drake.coverage [--scenario_name N] [--out map.png]` draws the map
(`coverage_plot`). Plain numpy, the grid's rasters in `floor_grid` (the CLI builds the study's
models: `hrsf_drake.diagrams.cell_coverage`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrsf_drake.floor_grid import (  # noqa: F401  (the grid's API, re-exported)
    CAMERA_DEPTH_RANGE, COLUMN_HEIGHT, STEPS, FloorGrid, camera_monitored, guard_cells, shifted,
    reachable, rectangles_cells, scanner_monitored, segment_distance, segments_cross,
    walking_distance)


class CoverageError(ValueError):
    """A cell whose worker can reach the S_p envelope through unmonitored, unguarded space."""


class MonitoredArea:
    """The floor cells a sensor monitors (outside the grid: not monitored)."""

    def __init__(self, grid: FloorGrid, monitored: np.ndarray, sensor: str = ""):
        self.grid = grid
        self.monitored = np.asarray(monitored, dtype=bool).reshape(grid.shape)
        self.sensor = sensor
        self._edges = self._edge_segments()

    def _edge_segments(self) -> np.ndarray:
        """The cell sides between a monitored and an unmonitored cell (M, 2, 2)."""
        g, m = self.grid, np.pad(self.monitored, 1)
        res, segments = g.resolution, []
        for axis in (0, 1):
            diff = np.diff(m, axis=axis)
            for i, j in np.argwhere(diff):
                if axis == 0:  # the side between rows i - 1 and i, at x = x_min + i res
                    x, y = g.x_min + i * res, g.y_min + (j - 1) * res
                    segments.append([[x, y], [x, y + res]])
                else:
                    x, y = g.x_min + (i - 1) * res, g.y_min + j * res
                    segments.append([[x, y], [x + res, y]])
        return np.asarray(segments, dtype=float).reshape(-1, 2, 2)

    def is_monitored(self, xy) -> np.ndarray | bool:
        """Whether the point(s) (2,) or (N, 2) lie in a monitored cell."""
        i, j, inside = self.grid.index(xy)
        result = inside & self.monitored[i, j]
        return bool(result[0]) if np.ndim(xy) == 1 else result

    def distance_to_edge(self, xy) -> np.ndarray | float:
        """Signed distance (m) of the point(s) (2,) or (N, 2) to the edge of the monitored zone:
        positive inside it, negative outside; -inf everywhere if nothing is monitored."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(self._edges) == 0:
            d = np.full(len(p), np.inf)
        else:
            a, b = self._edges[:, 0], self._edges[:, 1]
            ab = b - a
            t = np.clip(np.einsum("nmk,mk->nm", p[:, None, :] - a[None], ab) /
                        np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
            closest = a[None] + t[..., None] * ab[None]
            d = np.linalg.norm(p[:, None, :] - closest, axis=2).min(axis=1)
        inside = np.atleast_1d(self.is_monitored(p))
        d = np.where(inside, d, -d)
        return float(d[0]) if np.ndim(xy) == 1 else d


class PresenceZone(MonitoredArea):
    """A MonitoredArea whose distance to the edge is the walking distance (around guards) to the
    nearest cell outside it: a person next to a fence is not next to an exit."""

    def __init__(self, grid: FloorGrid, zone: np.ndarray, guarded: np.ndarray, sensor: str = ""):
        super().__init__(grid, zone, sensor)
        self._walk = walking_distance(grid, ~self.monitored, guarded & self.monitored)

    def distance_to_edge(self, xy) -> np.ndarray | float:
        """Inside: the walking distance (m, cell to cell) to the nearest cell outside the zone,
        inf where none can be reached (a closed zone); outside: the (negative) distance to the
        zone's edge."""
        euclid = np.atleast_1d(super().distance_to_edge(xy))
        i, j, inside = self.grid.index(xy)
        walk = np.where(inside, self._walk[i, j], 0.0)
        d = np.where(euclid > 0, np.maximum(walk, euclid), euclid)
        return float(d[0]) if np.ndim(xy) == 1 else d


@dataclasses.dataclass
class CoverageMap:
    """One approach's coverage: the grid's masks and the envelope's radius."""

    approach: str
    grid: FloorGrid
    monitored: MonitoredArea | None  # None: the approach needs no coverage
    guarded: np.ndarray
    hull: np.ndarray  # the hull's footprint over the path
    hull_distance: np.ndarray  # walking distance (m) to the hull's footprint
    protective_distance: float  # the approach's largest S_p (m)
    spots: dict[str, tuple[float, float]]  # the worker's scripted spots, in the order walked
    guards: list = dataclasses.field(default_factory=list)  # (start, end) of each guard

    @property
    def envelope(self) -> np.ndarray:
        return self.hull_distance <= self.protective_distance

    @property
    def unseen_reach(self) -> np.ndarray:
        """Cells the worker can get to without crossing a guard or a monitored cell."""
        seen = self.monitored.monitored if self.monitored is not None else \
            np.zeros(self.grid.shape, dtype=bool)
        return reachable(self.grid, ~self.guarded & ~seen, np.array(list(self.spots.values())))

    def presence_area(self) -> MonitoredArea:
        """The zone in which a person who vanishes must be taken to be still there (for the
        presence tracker's `distance_to_edge`): every cell but the *safe* ones, the unmonitored,
        unguarded cells from which the S_p envelope cannot be reached unseen. So its edge is where
        a person can really leave: towards the outside, not into a guard nor into a blind pocket
        within (or leading into) S_p, such as the unmonitored floor beside the robot inside the
        fences."""
        seen = self.monitored.monitored if self.monitored is not None else \
            np.zeros(self.grid.shape, dtype=bool)
        blind = ~seen & ~self.guarded
        pockets = reachable(self.grid, blind, [], from_outside=False,
                            seed_cells=blind & self.envelope)
        sensor = self.monitored.sensor if self.monitored is not None else "none"
        return PresenceZone(self.grid, ~(blind & ~pockets), self.guarded,
                            f"{sensor} (presence zone)")

    def uncovered(self) -> np.ndarray:
        """Envelope cells the worker can reach unseen (none if the approach needs no coverage)."""
        if self.monitored is None:
            return np.zeros(self.grid.shape, dtype=bool)
        return self.envelope & self.unseen_reach


def _field(spot: str) -> str:
    """The scenario field of a worker spot ("start" -> "human.start")."""
    return f"human.{spot}"


def check_coverage(coverage: CoverageMap) -> None:
    """Raises CoverageError naming a worker spot that stands in a guard; else the approach and the
    first uncovered point (x, y) of its envelope (`_first_uncovered`); else a walk of the worker
    between his spots that crosses a guard."""
    grid = coverage.grid
    for name, xy in coverage.spots.items():
        i, j, inside = grid.index(xy)
        if inside[0] and coverage.guarded[i[0], j[0]]:
            raise CoverageError(
                f"{_field(name)} {list(xy)} stands inside a guard of cell.guards (cell "
                f"{grid.point(i[0], j[0])}): the worker cannot be there")
    bad = coverage.uncovered()
    if not bad.any():
        names = list(coverage.spots)
        for a, b in zip(names, names[1:]):
            for k, (g0, g1) in enumerate(coverage.guards):
                if segments_cross(coverage.spots[a], coverage.spots[b], g0, g1):
                    raise CoverageError(
                        f"the worker's walk from {_field(a)} {list(coverage.spots[a])} to {_field(b)} "
                        f"{list(coverage.spots[b])} crosses cell.guards[{k}]: it would walk "
                        f"through the guard")
        return
    i, j, where = _first_uncovered(coverage, bad)
    sensor = coverage.monitored.sensor
    raise CoverageError(
        f"coverage of {coverage.approach}: the worker can reach {grid.point(i, j)} m{where}, "
        f"{coverage.hull_distance[i, j]:.2f} m walking from the robot's hull (inside its S_p of "
        f"{coverage.protective_distance:.2f} m), without being seen by the {sensor} or stopped by "
        f"a guard ({int(bad.sum())} such floor cells of {grid.resolution:g} m); guard it "
        f"(cell.guards) or move the worker (human.*)")


def _first_uncovered(coverage: CoverageMap, bad: np.ndarray) -> tuple[int, int, str]:
    """The uncovered cell to name: a worker spot in one; else where the unseen worker first steps
    into the envelope (an uncovered cell beside unseen space outside it, the one nearest the hull);
    else the uncovered cell nearest the hull."""
    grid = coverage.grid
    for name, xy in coverage.spots.items():
        i, j, inside = grid.index(xy)
        if inside[0] and bad[i[0], j[0]]:
            return int(i[0]), int(j[0]), f" ({_field(name)} {list(xy)})"
    outside = coverage.unseen_reach & ~coverage.envelope
    beside = np.zeros(grid.shape, dtype=bool)
    for di, dj in STEPS[:4]:
        beside |= shifted(outside, di, dj, False)
    entry = bad & beside
    where = " (where the worker enters S_p unseen)" if entry.any() else ""
    d = np.where(entry if entry.any() else bad, coverage.hull_distance, np.inf)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    return int(i), int(j), where
