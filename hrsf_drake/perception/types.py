"""What a perception method delivers to the safety logic: body points in the world frame.

Every method, the deep-learning ones and the ground-truth oracle, produces one `PerceptionOutput` per
processed camera frame: a list of `BodyPoint`s, each the point of one body region (part methods) or of
the whole body (box and mask methods), in the world frame W, with the depth it was measured at, a
confidence and the time its image was captured. The safety logic trusts nothing else: a frame that is
missing, late, failed or holds an invalid point makes the speed limiter fall back to the most
restrictive speed.

Plain Python and numpy: no Drake.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math

import numpy as np

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import slot_of

# The paper's plausibility limits on depth (m): a point measured nearer or further is invalid.
MIN_VALID_DEPTH = 0.5
MAX_VALID_DEPTH = 8.0


class PerceptionStatus(enum.IntEnum):
    OK = 0  # the frame was processed; `points` holds what was found
    NO_PERSON = 1  # processed, and nobody is in view (no points)
    FAILED = 2  # the method failed on this frame (an exception, a dropped frame); never trusted
    # Set by the presence tracker (hrsf_drake/presence.py), never by a method: nobody is in view,
    # but a tracked person was last seen inside the monitored area. Never trusted as "nobody".
    PERSON_LOST = 3


@dataclasses.dataclass(frozen=True)
class BodyPoint:
    """One body point: of `region`, or of the whole body when `region` is None."""

    region: BodyRegion | None
    p_W: np.ndarray  # (3,) position in the world frame, m
    depth: float  # m, along the camera's optical axis (the depth image's value)
    confidence: float  # in [0, 1]
    capture_time: float  # s, simulation time at which the image was captured

    def __deepcopy__(self, memo):
        return self  # immutable

    def problem(self) -> str | None:
        """Why this point must not be trusted, or None if it is plausible."""
        return self._problem

    @functools.cached_property
    def _problem(self) -> str | None:
        p = np.asarray(self.p_W, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            return f"non-finite position {p.tolist()}"
        if not math.isfinite(self.depth):
            return f"non-finite depth {self.depth}"
        if not MIN_VALID_DEPTH <= self.depth <= MAX_VALID_DEPTH:
            return (f"depth {self.depth:.3f} m outside [{MIN_VALID_DEPTH}, {MAX_VALID_DEPTH}] m")
        if not 0.0 <= self.confidence <= 1.0:
            return f"confidence {self.confidence} outside [0, 1]"
        return None


@dataclasses.dataclass(frozen=True)
class PerceptionOutput:
    """The result of processing one camera frame."""

    method: str
    capture_time: float  # s, when the frame's image was captured
    release_time: float  # s, when the result became available (capture_time + latency)
    status: PerceptionStatus
    points: tuple[BodyPoint, ...] = ()
    message: str = ""  # why the frame failed, for logs
    # Measured or configured durations (s) of the pipeline's stages: t_cap, t_alg, t_3d.
    timings: tuple[tuple[str, float], ...] = ()

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of a Context share it

    def problem(self) -> str | None:
        """Why this frame must not be trusted, or None (computed once per frame)."""
        return self._problem

    @functools.cached_property
    def point_slots(self) -> tuple[np.ndarray, np.ndarray]:
        """The points' positions p_W (N, 3) and their slots (N,) (`body_slots.slot_of`),
        computed once per frame."""
        positions = np.array([p.p_W for p in self.points], dtype=float).reshape(-1, 3)
        return positions, np.array([slot_of(p.region) for p in self.points], dtype=int)

    @functools.cached_property
    def _problem(self) -> str | None:
        if self.status is PerceptionStatus.FAILED:
            return f"perception failed: {self.message or 'no reason given'}"
        if self.status is PerceptionStatus.PERSON_LOST:
            return f"tracked person out of sight: {self.message or 'no reason given'}"
        if self.status is PerceptionStatus.NO_PERSON and self.points:
            return "frame says nobody is in view but carries points"
        if self.status is PerceptionStatus.OK and not self.points:
            return "frame says a person was found but carries no points"
        for point in self.points:
            reason = point.problem()
            if reason is not None:
                name = point.region.value if point.region else "whole body"
                return f"invalid {name} point: {reason}"
            if point.capture_time != self.capture_time:
                return "a point's capture time differs from its frame's"
        return None
