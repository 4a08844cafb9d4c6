"""Presence: what "nobody there" may mean for the safety logic, frame after frame.

A perception frame that shows nobody (NO_PERSON) does not prove that nobody is there: the person may
be occluded, missed by the network, or standing where the camera does not see. `track_presence`
turns each new frame into the frame the safety logic may act on, with a track of the person kept
between frames (`Track`):

- Seen (an OK frame): the person is tracked; the track remembers how far from the edge of the
  monitored area they were last seen (the largest `distance_to_edge` of the frame's points'
  floor projections: every seen part must be near the edge for the person to count as leaving).
- For the per-region methods (pose estimation, body-part segmentation) a region that is not in the
  frame is assumed at the person's closest seen point: it gets a copy of every seen point
  (relabelled), so that the SeparationMonitor's smallest distance per region is the distance of
  the seen point closest to the hull, whichever hull it uses, at the time it evaluates. With several
  people in one frame the points are one set: the closest point per region over all of them.
- NO_PERSON while a track exists:
  - last seen within `exit_margin` of the monitored area's edge (or beyond it, where the margin
    is negative): the person was seen leaving; the track is dropped and NO_PERSON passes (full
    speed allowed). The default margin (`default_exit_margin`) holds against the error's tail: it
    takes an exit only where every true position within Z_d of the last sighting could have
    walked out before the next frame, so one noisy point at the edge is not an exit;
  - last seen farther inside: the person is lost; the frame becomes PERSON_LOST (the most
    restrictive speed, `FailSafe.PERSON_LOST`) until they are seen again.
- NO_PERSON with no track (nobody was ever seen entering): passes.
- A missing output, a failed or invalid frame: passes unchanged (the limiter fails safe on it) and
  leaves the track as it was, since it shows nothing.

Limits: the frames carry no person identity, so there is one track for "somebody". One person
leaving while another is hidden inside is caught only if the hidden one was in the last frame
that showed anybody. A person hidden from the start (never seen) is the coverage check's
business: the monitored area must cover every way in.

Plain Python and numpy: no Drake.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from hrsf_drake import iso13855
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.perception.types import (
    MAX_VALID_DEPTH, MIN_VALID_DEPTH, BodyPoint, PerceptionOutput, PerceptionStatus)


class MonitoredArea(typing.Protocol):
    """The floor area the sensors monitor (hrsf_drake.coverage.MonitoredArea is one)."""

    def distance_to_edge(self, xy) -> float:
        """m from the floor point `xy` to the area's edge: > 0 inside, <= 0 outside."""


@dataclasses.dataclass(frozen=True)
class Track:
    """What the tracker remembers of the person between frames."""

    tracked: bool = False  # seen, and not seen leaving since
    lost: bool = False  # tracked, and not in the latest frame
    last_seen_time: float = math.nan  # s, capture time of the last frame that showed the person
    last_edge_distance: float = math.nan  # m, how far inside the area they were last seen

    def __deepcopy__(self, memo):
        return self  # immutable


@dataclasses.dataclass(frozen=True)
class PresenceStep:
    """One frame through the tracker."""

    track: Track
    output: PerceptionOutput | None  # the frame the safety logic sees
    filled: tuple[BodyRegion, ...] = ()  # regions assumed at the closest seen point

    def __deepcopy__(self, memo):
        return self  # immutable


def default_exit_margin(capture_interval: float, error_tail: float) -> float:
    """The exit margin (m): how far inside the edge of the monitored area a person must have been
    seen for the last time to count as gone. Between the capture of the last frame that shows them
    and that of the next frame processed (`capture_interval`, s) they walk at most v_h (ISO 13855's
    walking speed); the point seen may be off by up to `error_tail` (m, Z_d: the p99 of the
    position error's norm). So the margin is v_h Δt - Z_d: a person whose true position may lie Z_d
    deeper inside than seen is taken as gone only if from there, too, they could have left. It is
    negative where Z_d > v_h Δt (a coarse method takes an exit only from a sighting beyond the
    edge; else the person stays lost, at the restrictive speed, until seen again). The liberal
    margin v_h Δt + Z_d would take a worker stepping into a blind pocket, seen once at the edge
    through a large error, as gone (the 20-seed matrix found that: sims/mutations.py)."""
    if not (math.isfinite(capture_interval) and capture_interval >= 0):
        raise ValueError(f"capture_interval must be finite and >= 0 s, got {capture_interval}")
    if not (math.isfinite(error_tail) and error_tail >= 0):
        raise ValueError(f"error_tail must be finite and >= 0 m, got {error_tail}")
    return iso13855.WALKING_SPEED * capture_interval - error_tail


def check_exit_margin(exit_margin: float) -> float:
    """`exit_margin` if finite (m; negative: an exit needs a sighting beyond the edge)."""
    if not math.isfinite(exit_margin):
        raise ValueError(f"exit_margin must be finite (m), got {exit_margin}")
    return float(exit_margin)


def _edge_distance(area: MonitoredArea, points: tuple[BodyPoint, ...]) -> float:
    """The largest distance to the edge among the points' floor projections (NaN if any is NaN:
    counts as inside)."""
    distances = [float(area.distance_to_edge(np.asarray(p.p_W, dtype=float)[:2])) for p in points]
    return math.nan if any(math.isnan(d) for d in distances) else max(distances)


def _filled(points: tuple[BodyPoint, ...]) -> tuple[tuple[BodyPoint, ...], tuple[BodyRegion, ...]]:
    """Per-region points with every missing region at the seen points (see the module docstring);
    whole-body points (region None) unchanged."""
    if any(p.region is None for p in points):
        return points, ()
    seen = {p.region for p in points}
    missing = tuple(r for r in BodyRegion if r not in seen)
    extra = tuple(dataclasses.replace(p, region=r) for r in missing for p in points)
    return points + extra, missing


def track_presence(track: Track, output: PerceptionOutput | None, area: MonitoredArea, *,
                   exit_margin: float) -> PresenceStep:
    """The track after `output` and the frame the safety logic must see (module docstring)."""
    check_exit_margin(exit_margin)
    if output is None or output.problem() is not None:
        return PresenceStep(track, output)
    if output.status is PerceptionStatus.OK:
        points, filled = _filled(output.points)
        seen = Track(tracked=True, lost=False, last_seen_time=output.capture_time,
                     last_edge_distance=_edge_distance(area, output.points))
        return PresenceStep(seen, dataclasses.replace(output, points=points), filled)
    # NO_PERSON.
    if not track.tracked:
        return PresenceStep(track, output)
    if track.last_edge_distance <= exit_margin:  # seen leaving (NaN: not)
        return PresenceStep(Track(), output)
    message = (f"person last seen at t = {track.last_seen_time:.3f} s, "
               f"{track.last_edge_distance:.2f} m inside the monitored area's edge "
               f"(exit margin {exit_margin:.2f} m)")
    lost = dataclasses.replace(track, lost=True)
    return PresenceStep(lost, dataclasses.replace(
        output, status=PerceptionStatus.PERSON_LOST, message=message))


@dataclasses.dataclass(frozen=True)
class HalfPlaneArea:
    """A convex floor area: the points with a_i . xy <= b_i for every row i (|a_i| = 1)."""

    normals: np.ndarray  # (k, 2), unit
    offsets: np.ndarray  # (k,)

    def distance_to_edge(self, xy) -> float:
        if len(self.offsets) == 0:
            return -math.inf
        return float(np.min(self.offsets - self.normals @ np.asarray(xy, dtype=float)[:2]))

    def is_monitored(self, xy) -> bool:
        return self.distance_to_edge(xy) > 0


def rectangle_area(x_min: float, x_max: float, y_min: float, y_max: float) -> HalfPlaneArea:
    if not (x_min < x_max and y_min < y_max):
        raise ValueError(f"rectangle needs x_min < x_max and y_min < y_max, got "
                         f"{(x_min, x_max, y_min, y_max)}")
    return HalfPlaneArea(np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]]),
                         np.array([-x_min, x_max, -y_min, y_max]))


def camera_view_area(X_WC: np.ndarray, fov_x: float, fov_y: float, *,
                     min_depth: float = MIN_VALID_DEPTH, max_depth: float = MAX_VALID_DEPTH,
                     height: float = 0.0) -> HalfPlaneArea:
    """Stand-in for hrsf_drake.coverage's MonitoredArea (to be replaced by it): the floor points
    whose column from the floor to `height` (m; 0: the frustum's floor footprint) lies inside the
    camera's view frustum (full fields of view `fov_x`, `fov_y`, rad) between `min_depth` and
    `max_depth` (m). The frustum is convex, so a column is inside iff both its ends are: the area is
    the frustum's half-spaces cut at z = 0 and at z = height. `X_WC`: the camera's 4x4 pose (x
    right, y down, z along the optical axis)."""
    X_WC = np.asarray(X_WC, dtype=float)
    R_WC, p_WC = X_WC[:3, :3], X_WC[:3, 3]
    tx, ty = math.tan(fov_x / 2), math.tan(fov_y / 2)
    # Half-spaces n_C . p_C <= c in the camera frame.
    planes_C = [([0, 0, -1], -min_depth), ([0, 0, 1], max_depth), ([1, 0, -tx], 0.0),
                ([-1, 0, -tx], 0.0), ([0, 1, -ty], 0.0), ([0, -1, -ty], 0.0)]
    normals, offsets = [], []
    for n_C, c in planes_C:
        n_W = R_WC @ np.array(n_C, dtype=float)
        c_W = c + n_W @ p_WC
        for z in sorted({0.0, height}):
            a, b = n_W[:2], c_W - n_W[2] * z
            norm = float(np.linalg.norm(a))
            if norm < 1e-12:
                if b < 0:  # a horizontal plane that excludes this height: nothing is monitored
                    return HalfPlaneArea(np.zeros((0, 2)), np.zeros(0))
                continue
            normals.append(a / norm)
            offsets.append(b / norm)
    return HalfPlaneArea(np.array(normals), np.array(offsets))
