"""The SceneGraph geometries of a MultibodyPlant model instance, the one loop that finds them.

Every block that needs "the proximity (or perception) geometries of the robot, the cell or a
worker" asks this module: it walks the instance's bodies in `GetBodyIndices` order and, for each body
that has a SceneGraph frame, the frame's geometries with the role in the inspector's order.
"""

from __future__ import annotations

from pydrake.geometry import GeometryId, Role
from pydrake.multibody.tree import BodyIndex, ModelInstanceIndex


def body_geometries(plant, inspector, instance: ModelInstanceIndex,
                    role: Role) -> list[tuple[BodyIndex, list[GeometryId]]]:
    """Per body of `instance` with a SceneGraph frame (bodies in `GetBodyIndices` order): the body's
    index and the GeometryIds of its frame with `role` (possibly none).

    Args:
        plant: the MultibodyPlant (finalized or not) registered with the inspector's SceneGraph.
        inspector: a SceneGraphInspector (`scene_graph.model_inspector()` or a query's).
        instance: the model instance whose bodies to walk.
        role: the role of the geometries (`Role.kProximity`, `Role.kPerception`, ...).
    """
    result = []
    for body_index in plant.GetBodyIndices(instance):
        frame_id = plant.GetBodyFrameIdIfExists(body_index)
        if frame_id is not None:
            result.append((body_index, list(inspector.GetGeometries(frame_id, role))))
    return result


def instance_geometries(plant, inspector, instance: ModelInstanceIndex,
                        role: Role) -> list[GeometryId]:
    """The GeometryIds with `role` on the bodies of `instance`, body by body (see `body_geometries`)."""
    return [g for _, ids in body_geometries(plant, inspector, instance, role) for g in ids]
