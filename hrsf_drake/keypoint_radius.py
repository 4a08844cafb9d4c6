"""How far a body region's surface lies from the keypoints that pose estimation reports it by.

Pose estimation gives joint centres (`body_regions.KEYPOINTS`), inside the body; face and abdomen
have none and are reported at their neighbours' keypoints (`body_regions.NEIGHBOUR_KEYPOINTS`). The
region's surface point closest to the robot can lie up to

    r = max over the region's surface points x of (min over its keypoints k of |x - p_k|)

nearer than the keypoint that is reported (the closest keypoint to the hull is at most as far as
the keypoint nearest to the surface's closest point, which is at most r further than that point).
r is taken over the mannequin's named poses (standing, sitting), for Z_d's body-radius term, on
the model of the worker's stature (`MannequinModel.stature`): r grows with the body (x s), so the
study of a worker uses that worker's r, never a smaller one.

Drake model code (MultibodyPlant kinematics of the mannequin model); no Diagram.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Role

from hrsf_drake.body_regions import BodyRegion, keypoint_frame_name, keypoints_of, region_of_geometry
from hrsf_drake.mannequin import MannequinModel, sitting_pose, standing_pose
from hrsf_drake.scene_geometry import body_geometries
from hrsf_drake.surface_points import surface_points


def keypoint_radii(mannequin: MannequinModel, spacing: float = 0.01) -> dict[BodyRegion, float]:
    """r (m) per body region that pose estimation reports (see the module docstring)."""
    plant, instance = mannequin.plant, mannequin.instance
    inspector = mannequin.scene_graph.model_inspector()
    parts = []  # (body, points in the body frame, region)
    for body_index, geometry_ids in body_geometries(plant, inspector, instance, Role.kProximity):
        for geometry_id in geometry_ids:
            region = region_of_geometry(inspector.GetName(geometry_id))
            local = surface_points(inspector.GetShape(geometry_id), spacing)
            parts.append((plant.get_body(body_index),
                          inspector.GetPoseInFrame(geometry_id).multiply(local.T).T, region))
    context = plant.CreateDefaultContext()
    radii = {}
    for q in (standing_pose(plant, instance), sitting_pose(plant, instance, mannequin.stature)):
        plant.SetPositions(context, instance, q)
        for region in BodyRegion:
            names = keypoints_of(region)
            if not names:
                continue
            keypoints = np.array([
                plant.GetFrameByName(keypoint_frame_name(k), instance)
                .CalcPoseInWorld(context).translation() for k in names])
            points = np.vstack([plant.EvalBodyPoseInWorld(context, body).multiply(p.T).T
                                for body, p, r in parts if r is region])
            gaps = np.linalg.norm(points[:, None, :] - keypoints[None, :, :], axis=2).min(axis=1)
            radii[region] = max(radii.get(region, 0.0), float(gaps.max()))
    return radii
