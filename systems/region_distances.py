"""The true distance of each body region to the robot, and its witness points: one search for the
ground-truth blocks beside the loop (SafetyMonitor, JudgeRecorder).

Not a system: the blocks own the QueryObject input and call `RegionDistanceSearch.search` on its
value.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.bounding_capsules import capsule_segments, segment_distances_from

REGIONS = tuple(BodyRegion)
# m: taken off every capsule bound, so that rounding cannot lift it above its exact distance
# (bounding_capsules.segment_distances is accurate to about 1e-7 m).
_ROUNDING = 1e-6


class Witness(typing.NamedTuple):  # a NamedTuple: one is made per region and sample
    """The closest pair of one region: the human geometry A and the robot geometry B, their closest
    points in the geometries' own frames (p_ACa, p_BCb), and the unit normal from B to A in world
    (nhat_BA_W: the direction in which the region lies as seen from the robot)."""

    human_id: object  # GeometryId
    robot_id: object  # GeometryId
    p_ACa: np.ndarray  # (3,) in A's frame
    p_BCb: np.ndarray  # (3,) in B's frame
    nhat_BA_W: np.ndarray  # (3,)


@dataclasses.dataclass(frozen=True)
class RegionDistances:
    distances: np.ndarray  # (12,) m, `BodyRegion` order; inf for a region without geometry
    witnesses: tuple  # (12,) Witness, or None where no pair was measured exactly
    # The searched geometries' poses in world, as [R_WG | p_WG] (n, 3, 4), and each id's row.
    poses: np.ndarray | None = None
    rows: dict | None = None

    def points_in_world(self, ids, p_G: np.ndarray) -> np.ndarray:
        """The points p_G (k, 3), each in the frame of its geometry in `ids` (k), in world."""
        X = self.poses[[self.rows[g] for g in ids]]
        return np.einsum("kij,kj->ki", X[:, :, :3], p_G) + X[:, :, 3]


class RegionDistanceSearch:
    """Per region, the smallest signed distance (m) of its geometries to the robot's.

    The pairs whose bounding spheres are within `pair_distance` are measured exactly; a region
    without such a pair reports the smallest bound of its pairs (it is far in any case; a lower
    bound of the true distance). Within a region the pairs are visited in the order of a lower
    bound (the larger of the distance between their bounding spheres and between their enclosing
    capsules, `hrsf_drake.bounding_capsules`: exact for two capsules), and the search stops when the
    bound reaches the best exact distance so far, so that most regions take one or two exact
    queries. `human_geometries` maps each human geometry id to its region, so several workers just
    work (a region's distance is the smallest over all of them). `geometry_bounds` maps every
    geometry id to its `GeometryBound` (`bounding_capsules.geometry_bound` of its shape).
    """

    def __init__(self, *, robot_geometries, human_geometries: dict, geometry_bounds: dict,
                 pair_distance: float):
        if not pair_distance > 0:
            raise ValueError(f"pair_distance must be > 0 m, got {pair_distance}")
        self._robot_ids = list(robot_geometries)
        self._human_ids = list(human_geometries)
        self._ids = self._human_ids + self._robot_ids
        self._rows = {g: k for k, g in enumerate(self._ids)}
        bounds = [geometry_bounds[g] for g in self._ids]
        self._axes = np.array([b.axis for b in bounds], dtype=int)
        self._half_lengths = np.array([b.half_length for b in bounds], dtype=float)
        n_h = len(self._human_ids)
        spheres = np.array([b.sphere_radius for b in bounds], dtype=float)
        self._sphere_radii = spheres[:n_h, None] + spheres[None, n_h:]
        capsules = np.array([b.radius for b in bounds], dtype=float)
        # Both radii, and a margin for rounding, off every pair's segment distance.
        self._capsule_radii = capsules[:n_h, None] + capsules[None, n_h:] + _ROUNDING
        regions = np.array([REGIONS.index(r) for r in human_geometries.values()], dtype=int)
        n_r = len(self._robot_ids)
        # The pairs (human row i, robot j) in flat order i * n_r + j, grouped by region (the
        # primary key of `search`'s one sort): each region's span of that order.
        self._pair_region = np.repeat(regions, n_r)
        self._pair_ids = [(h, r) for h in self._human_ids for r in self._robot_ids]
        self._spans = []
        start = 0
        for k in sorted(set(regions.tolist())):
            end = start + int(np.count_nonzero(regions == k)) * n_r
            self._spans.append((k, start, end))
            start = end
        self._span_starts = [first for _, first, _ in self._spans]
        self._pair_distance = pair_distance

    def search(self, query) -> RegionDistances:
        """The distances and witnesses from a SceneGraph QueryObject."""
        poses = np.array([query.GetPoseInWorld(g).GetAsMatrix34() for g in self._ids])
        n_h = len(self._human_ids)
        centers = poses[:, :, 3]
        sphere_gaps = (np.linalg.norm(centers[:n_h, None] - centers[None, n_h:], axis=2)
                       - self._sphere_radii).ravel()
        near = sphere_gaps <= self._pair_distance
        bound = sphere_gaps
        if near.any():  # the capsules' tighter bound, for the pairs to be measured
            start, direction = capsule_segments(poses, self._axes, self._half_lengths)
            capsule_gaps = (segment_distances_from(start[:n_h], direction[:n_h], start[n_h:],
                                                   direction[n_h:]) - self._capsule_radii)
            bound = np.where(near, np.maximum(sphere_gaps, capsule_gaps.ravel()), sphere_gaps)
        # Near pairs by increasing bound within their region, then the far ones by their sphere
        # bound (one sort for all: region, far, bound).
        order = np.lexsort((bound, ~near, self._pair_region))
        pairs = order.tolist()
        bounds = bound[order].tolist()
        near_counts = np.add.reduceat(near[order].astype(int), self._span_starts).tolist()
        result = np.full(len(REGIONS), np.inf)
        witnesses: list = [None] * len(REGIONS)
        for (region, first, last), n_near in zip(self._spans, near_counts):
            best = math.inf
            best_pair = None
            for k in range(first, first + n_near):
                if bounds[k] >= best:
                    break
                human, robot = self._pair_ids[pairs[k]]
                pair = query.ComputeSignedDistancePairClosestPoints(human, robot)
                if pair.distance < best:
                    best = pair.distance
                    best_pair = (pair, human)
            if first + n_near < last:  # the far pairs' smallest bound, where it is smaller
                best = min(best, bounds[first + n_near])
            if best_pair is not None:
                witnesses[region] = _witness(*best_pair)
            result[region] = best
        return RegionDistances(result, tuple(witnesses), poses, self._rows)


def _witness(pair, human_id) -> Witness:
    """The pair as (human A, robot B), whichever order SceneGraph reports it in (its vectors are
    read-only views that keep the pair alive: nothing copies them)."""
    p_ACa, p_BCb, nhat_BA_W = pair.p_ACa, pair.p_BCb, pair.nhat_BA_W
    if pair.id_A == human_id:
        return Witness(pair.id_A, pair.id_B, p_ACa, p_BCb, nhat_BA_W)
    return Witness(pair.id_B, pair.id_A, p_BCb, p_ACa, -nhat_BA_W)
