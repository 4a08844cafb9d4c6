"""The floor grid of the coverage check and its rasters: what a camera or a laser scanner monitors,
where guards stand, walking distance around them and reachability (see hrsf_drake.coverage).

Plain numpy.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

COLUMN_HEIGHT = 2.0  # m, the column above a floor cell that must lie in view
COLUMN_SAMPLES = 9  # heights sampled along the column
# The D435i's usable depth range for the camera's coverage (m): Intel's datasheet gives an ideal
# range of 0.3-3 m and a maximum range of about 10 m; 0.5-8 m keeps clear of both ends (a design
# choice, not a datasheet value).
CAMERA_DEPTH_RANGE = (0.5, 8.0)


@dataclasses.dataclass(frozen=True)
class FloorGrid:
    """Square cells of side `resolution`; cell (i, j) has its centre at
    (x_min + (i + 0.5) res, y_min + (j + 0.5) res)."""

    x_min: float
    y_min: float
    resolution: float
    nx: int
    ny: int

    @classmethod
    def from_extent(cls, extent, resolution: float) -> "FloorGrid":
        x0, x1, y0, y1 = (float(v) for v in extent)
        return cls(x0, y0, float(resolution), int(math.ceil((x1 - x0) / resolution)),
                   int(math.ceil((y1 - y0) / resolution)))

    @property
    def shape(self) -> tuple[int, int]:
        return (self.nx, self.ny)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (self.x_min, self.x_min + self.nx * self.resolution,
                self.y_min, self.y_min + self.ny * self.resolution)

    def centers(self) -> np.ndarray:
        """Cell centres (nx, ny, 2)."""
        x = self.x_min + (np.arange(self.nx) + 0.5) * self.resolution
        y = self.y_min + (np.arange(self.ny) + 0.5) * self.resolution
        X, Y = np.meshgrid(x, y, indexing="ij")
        return np.stack([X, Y], axis=-1)

    def index(self, xy) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(i, j, inside) of points (N, 2): their cell, and whether it lies on the grid."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        i = np.floor((p[:, 0] - self.x_min) / self.resolution).astype(int)
        j = np.floor((p[:, 1] - self.y_min) / self.resolution).astype(int)
        inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return np.clip(i, 0, self.nx - 1), np.clip(j, 0, self.ny - 1), inside

    def samples(self) -> np.ndarray:
        """Per cell its centre and its four corners (5, nx * ny, 2): a cell is monitored where all
        five are."""
        c = self.centers().reshape(-1, 2)
        h = self.resolution / 2
        return np.stack([c] + [c + [sx * h, sy * h] for sx in (-1, 1) for sy in (-1, 1)])

    def point(self, i: int, j: int) -> tuple[float, float]:
        return (round(float(self.x_min + (i + 0.5) * self.resolution), 3),
                round(float(self.y_min + (j + 0.5) * self.resolution), 3))


def camera_monitored(grid: FloorGrid, X_WC: np.ndarray, fov_x: float, fov_y: float, *,
                     depth_range=CAMERA_DEPTH_RANGE, column_height: float = COLUMN_HEIGHT
                     ) -> np.ndarray:
    """(nx, ny) bool: cells whose centre column (floor to `column_height`) lies in the camera's
    frustum (full fields of view fov_x, fov_y in rad; X_WC 4 x 4, z out of the lens) at z-depths
    within `depth_range`."""
    X = np.asarray(X_WC, dtype=float)
    R_CW, p_WC = X[:3, :3].T, X[:3, 3]
    ok = np.ones(grid.nx * grid.ny, dtype=bool)
    tx, ty = math.tan(fov_x / 2), math.tan(fov_y / 2)
    for c in grid.samples():
        for z in np.linspace(0.0, column_height, COLUMN_SAMPLES):
            p_C = (np.column_stack([c, np.full(len(c), z)]) - p_WC) @ R_CW.T
            d = p_C[:, 2]
            ok &= ((d >= depth_range[0]) & (d <= depth_range[1])
                   & (np.abs(p_C[:, 0]) <= tx * d) & (np.abs(p_C[:, 1]) <= ty * d))
    return ok.reshape(grid.shape)


def scanner_monitored(grid: FloorGrid, origin_W: np.ndarray, directions_W: np.ndarray,
                      field: np.ndarray, static_range: np.ndarray) -> np.ndarray:
    """(nx, ny) bool: cells whose centre and corners lie in the scanner's protective field: within
    the field's extent along the nearest beam's bearing and in front of the static obstacle on that
    beam."""
    o = np.asarray(origin_W, dtype=float)[:2]
    u = np.asarray(directions_W, dtype=float)[:, :2]
    beam_angle = np.arctan2(u[:, 1], u[:, 0])
    step = np.median(np.abs(np.diff(beam_angle))) if len(beam_angle) > 1 else math.pi
    ok = np.ones(grid.nx * grid.ny, dtype=bool)
    for c in grid.samples():
        c = c - o
        r = np.linalg.norm(c, axis=1)
        angle = np.arctan2(c[:, 1], c[:, 0])
        diff = np.abs((angle[:, None] - beam_angle[None, :] + math.pi) % (2 * math.pi) - math.pi)
        k = np.argmin(diff, axis=1)
        within = diff[np.arange(len(k)), k] <= step
        ok &= within & (r <= np.asarray(field)[k]) & (r < np.asarray(static_range)[k])
    return ok.reshape(grid.shape)


def guard_cells(grid: FloorGrid, guards) -> np.ndarray:
    """(nx, ny) bool: the cells any guard's footprint touches (a segment start-end grown by half its
    thickness; a cell counts where its square comes that close to the segment)."""
    c = grid.centers().reshape(-1, 2)
    blocked = np.zeros(len(c), dtype=bool)
    half_diagonal = grid.resolution / math.sqrt(2)
    for guard in guards:
        blocked |= segment_distance(c, guard.start, guard.end) <= \
            guard.thickness / 2 + half_diagonal
    return blocked.reshape(grid.shape)


def segment_distance(points: np.ndarray, a, b) -> np.ndarray:
    """Distance of points (N, 2) to the segment a-b."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(ab @ ab, 1e-18), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def segments_cross(p0, p1, q0, q1) -> bool:
    """Whether the segments p0-p1 and q0-q1 intersect (touching counts)."""
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))

    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    def on(a, b, c):
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and \
            min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    o1, o2, o3, o4 = orient(p0, p1, q0), orient(p0, p1, q1), orient(q0, q1, p0), orient(q0, q1, p1)
    if o1 != o2 and o3 != o4:
        return True
    return any(o == 0 and on(a, b, c) for o, a, b, c in
               ((o1, p0, p1, q0), (o2, p0, p1, q1), (o3, q0, q1, p0), (o4, q0, q1, p1)))


def rectangles_cells(grid: FloorGrid, rectangles: np.ndarray) -> np.ndarray:
    """(nx, ny) bool: cells that overlap any of the rectangles (K, 4: x_min, x_max, y_min, y_max)."""
    h = grid.resolution / 2
    c = grid.centers().reshape(-1, 2)
    out = np.zeros(len(c), dtype=bool)
    for x0, x1, y0, y1 in np.asarray(rectangles, dtype=float).reshape(-1, 4):
        out |= (c[:, 0] + h >= x0) & (c[:, 0] - h <= x1) & (c[:, 1] + h >= y0) & \
            (c[:, 1] - h <= y1)
    return out.reshape(grid.shape)


# The 8 neighbour steps (4-connected first).
STEPS = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]


def shifted(a: np.ndarray, di: int, dj: int, fill) -> np.ndarray:
    """a shifted so that out[i, j] = a[i - di, j - dj] (fill outside)."""
    out = np.full_like(a, fill)
    nx, ny = a.shape
    out[max(di, 0):nx + min(di, 0), max(dj, 0):ny + min(dj, 0)] = \
        a[max(-di, 0):nx + min(-di, 0), max(-dj, 0):ny + min(-dj, 0)]
    return out


def walking_distance(grid: FloorGrid, sources: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """(nx, ny) walking distance (m) from the `sources` cells through cells that are not `blocked`
    (8-connected, a diagonal step only where both its side cells are free); inf where none."""
    dist = np.where(sources & ~blocked, 0.0, np.inf)
    free = ~blocked
    for _ in range(4 * (grid.nx + grid.ny)):
        new = dist
        for di, dj in STEPS:
            step = grid.resolution * math.hypot(di, dj)
            cand = shifted(dist, di, dj, np.inf) + step
            if di and dj:  # no corner cutting past a guard
                cand = np.where(shifted(free, di, 0, False) & shifted(free, 0, dj, False),
                                cand, np.inf)
            new = np.minimum(new, cand)
        new = np.where(free, new, np.inf)
        if np.array_equal(new, dist):
            break
        dist = new
    return dist


def reachable(grid: FloorGrid, passable: np.ndarray, seeds, *, from_outside: bool = True,
              seed_cells: np.ndarray | None = None) -> np.ndarray:
    """(nx, ny) bool: cells reachable through `passable` cells (4-connected) from outside the grid
    (its border, unless not `from_outside`), from the seed points (N, 2) on the grid and from the
    `seed_cells` mask."""
    start = np.zeros(grid.shape, dtype=bool) if seed_cells is None else seed_cells.copy()
    if from_outside:
        start[0, :] = start[-1, :] = True
        start[:, 0] = start[:, -1] = True
    if len(seeds):
        i, j, inside = grid.index(seeds)
        start[i[inside], j[inside]] = True
    reach = start & passable
    while True:
        grown = reach.copy()
        for di, dj in STEPS[:4]:
            grown |= shifted(reach, di, dj, False)
        grown &= passable
        if np.array_equal(grown, reach):
            return reach
        reach = grown


