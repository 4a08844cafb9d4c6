"""The judge's pair bounds: enclosing capsules are lower bounds of Drake's signed distance, and the
region search with them gives the brute-force distances."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import (Box, Capsule, Cylinder, Ellipsoid, FramePoseVector, GeometryFrame,
                              GeometryInstance, HalfSpace, ProximityProperties, SceneGraph, Sphere)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from hrsf_drake.bounding_capsules import (capsule_segments, enclosing_capsule,
                                          segment_distances)

SHAPES = (Sphere(0.1), Capsule(0.05, 0.3), Cylinder(0.07, 0.25), Box(0.3, 0.1, 0.05),
          Box(0.04, 0.04, 0.2), Ellipsoid(0.2, 0.06, 0.1), Ellipsoid(0.05, 0.05, 0.05))


def _brute_segment_distance(p1, q1, p2, q2, n=401):
    s = np.linspace(0.0, 1.0, n)
    a = p1 + s[:, None] * (q1 - p1)
    b = p2 + s[:, None] * (q2 - p2)
    return np.min(np.linalg.norm(a[:, None] - b[None], axis=2))


def test_segment_distances_match_a_dense_search_also_for_points_and_parallel_segments():
    rng = np.random.default_rng(3)
    cases = [rng.normal(size=(4, 3)) for _ in range(40)]
    p = rng.normal(size=3)
    cases += [np.array([p, p, [1, 0, 0], [1, 1, 0]]),  # a point and a segment
              np.array([[0, 0, 0], [1, 0, 0], p, p]),
              np.array([p, p, p + 1, p + 1]),  # two points
              np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [2, 1, 0]]),  # parallel, overlapping
              np.array([[0, 0, 0], [1, 0, 0], [3, 1, 0], [2, 1, 0]]),  # parallel, apart
              np.array([[0, 0, 0], [1, 0, 0], [0.5, -1, 0], [0.5, 1, 0]])]  # crossing: 0
    for p1, q1, p2, q2 in cases:
        got = segment_distances(p1, q1, p2, q2)[0, 0]
        # The dense search overestimates by at most half a step along each segment; the
        # expanded products round to about 1e-7 m.
        step = (np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2)) / 400
        brute = _brute_segment_distance(p1, q1, p2, q2)
        assert brute - step - 1e-7 <= got <= brute + 1e-7
    # Every segment of one set against every one of the other.
    p1, q1 = rng.normal(size=(2, 4, 3))
    p2, q2 = rng.normal(size=(2, 3, 3))
    grid = segment_distances(p1, q1, p2, q2)
    assert grid.shape == (4, 3)
    assert grid[1, 2] == pytest.approx(segment_distances(p1[1], q1[1], p2[2], q2[2])[0, 0])


def test_enclosing_capsules_bound_drakes_signed_distance_and_are_exact_for_capsules():
    scene_graph = SceneGraph()
    source = scene_graph.RegisterSource("shapes")
    frames, ids = [], []
    for k, shape in enumerate(SHAPES):
        frame = scene_graph.RegisterFrame(source, GeometryFrame(f"f{k}"))
        geometry = scene_graph.RegisterGeometry(
            source, frame, GeometryInstance(RigidTransform(), shape, f"g{k}"))
        scene_graph.AssignRole(source, geometry, ProximityProperties())
        frames.append(frame)
        ids.append(geometry)
    context = scene_graph.CreateDefaultContext()
    rng = np.random.default_rng(11)
    capsules = [enclosing_capsule(shape) for shape in SHAPES]
    checked = exact = 0
    for _ in range(60):
        X = [RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-0.3, 0.3, 3))
             for _ in SHAPES]
        poses = FramePoseVector()
        for frame, X_WF in zip(frames, X):
            poses.set_value(frame, X_WF)
        scene_graph.get_source_pose_port(source).FixValue(context, poses)
        query = scene_graph.get_query_output_port().Eval(context)
        pose_array = np.array([x.GetAsMatrix34() for x in X])
        start, direction = capsule_segments(pose_array, np.array([c[0] for c in capsules]),
                                            np.array([c[1] for c in capsules]))
        end = start + direction
        radii = np.array([c[2] for c in capsules])
        for i in range(len(SHAPES)):
            for j in range(i + 1, len(SHAPES)):
                if isinstance(SHAPES[i], Box) and isinstance(SHAPES[j], Box):
                    continue  # no box-box signed distance in Drake beyond penetration
                try:
                    d = query.ComputeSignedDistancePairClosestPoints(ids[i], ids[j]).distance
                except RuntimeError:
                    continue  # a pair Drake cannot compute (e.g. ellipsoid-ellipsoid)
                bound = (segment_distances(start[i], end[i], start[j], end[j])[0, 0]
                         - radii[i] - radii[j])
                assert bound <= d + 1e-7, (SHAPES[i], SHAPES[j])
                checked += 1
                if (isinstance(SHAPES[i], (Capsule, Sphere))
                        and isinstance(SHAPES[j], (Capsule, Sphere))):
                    assert bound == pytest.approx(d, abs=1e-6)
                    exact += 1
    assert checked > 500 and exact > 40
    with pytest.raises(ValueError, match="HalfSpace"):
        enclosing_capsule(HalfSpace())


def test_the_region_search_gives_the_brute_force_distance_of_every_region():
    from hrsf_drake.cell_model import add_robot_and_cell
    from hrsf_drake.diagrams.truth_monitors import truth_geometries
    from hrsf_drake.mannequin import add_mannequin
    from hrsf_drake.systems.region_distances import REGIONS, RegionDistanceSearch

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    cell = add_robot_and_cell(plant)
    human = add_mannequin(plant, scene_graph)
    plant.Finalize()
    diagram = builder.Build()
    geometries = truth_geometries(scene_graph, plant, cell.robot, plant, [human])
    pair_distance = 3.0
    search = RegionDistanceSearch(robot_geometries=geometries.robot_ids,
                                  human_geometries=geometries.human_regions,
                                  geometry_bounds=geometries.bounds,
                                  pair_distance=pair_distance)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(5)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    near = 0
    for _ in range(25):
        q = np.where(np.isfinite(lower) & np.isfinite(upper),
                     rng.uniform(np.nan_to_num(lower), np.nan_to_num(upper)), 0.0)
        plant.SetPositions(plant_context, q)
        plant.SetPositions(plant_context, human,
                           _human_pose(plant.GetPositions(plant_context, human), rng))
        query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
        found = search.search(query)
        for k, region in enumerate(REGIONS):
            ids = [g for g, r in geometries.human_regions.items() if r is region]
            exact = min(query.ComputeSignedDistancePairClosestPoints(h, r).distance
                        for h in ids for r in geometries.robot_ids)
            if exact <= pair_distance:
                assert found.distances[k] == pytest.approx(exact, abs=1e-12), region
                assert found.witnesses[k] is not None
                near += 1
            else:  # far: a lower bound of the true distance, beyond pair_distance
                assert pair_distance < found.distances[k] <= exact + 1e-9
    assert near > 100


def _human_pose(q, rng):
    """The mannequin's positions (random joints within their limits) moved to a random spot and
    heading around the robot (its first joints: base_x, base_y, base_yaw)."""
    q = q.copy()
    q[:3] = [rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)]
    return q
