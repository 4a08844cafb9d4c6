"""The worker mannequin in a MultibodyPlant: loading it, labelling its body regions, posing it.

The model is `models/mannequin/mannequin.urdf` (`model_paths.MANNEQUIN_URL`), written by
`models/mannequin/make_mannequin.py`: a 50th-percentile adult (stature 1.75 m, 75 kg) made of one
primitive per body part, each part's visual and collision geometry named by its part name in
`body_regions.MANNEQUIN_PARTS`. Keypoint frames are named `body_regions.keypoint_frame_name(kp)`.
A worker of another stature (`human.stature`, 1.50-1.95 m) is that model scaled uniformly
(`mannequin_scaling`); the joint conventions below hold for every stature, with the lengths scaled.

Conventions. The base frame B (body "base") is on the floor under the pelvis. At base_yaw = 0 the
mannequin faces +Bx, its left is +By and up is +Bz. The all-zero configuration is standing upright,
arms hanging at the sides with the palms towards the thighs, soles at Bz = 0, facing +Bx. Joints:

- `base_x`, `base_y`: prismatic, the base along world x and y (±10 m); `base_yaw`: revolute
  about world z (±2π); `pelvis_height`: prismatic along z, 0 standing, negative lowers the pelvis
  (sitting is about -0.42), [-0.6, 0.05] m.
- `lumbar_pitch` (+ bends the torso forward), `lumbar_roll` (+ tilts the torso to its right),
  `lumbar_yaw` (+ turns the torso left): pelvis → torso, at the navel.
- `neck_pitch` (+ looks down, about the base of the neck), `neck_yaw` (+ turns the head left).
- per side s in {left, right}: `shoulder_s_flexion` (+ raises the arm forward),
  `shoulder_s_abduction` (+ raises the arm sideways, away from the midline),
  `shoulder_s_rotation` (+ internal rotation), `elbow_s` (+ flexes the forearm forward and up),
  `wrist_s` (+ flexes the palm towards the body), `hip_s_flexion` (+ raises the thigh forward),
  `hip_s_abduction` (+ moves the leg away from the midline), `knee_s` (+ bends the knee, the foot
  moves backwards). Abduction axes differ in sign between the sides so that the meaning does not.

Every mannequin body ignores collisions with every other (a collision filter group in the URDF).

This module may use Drake but builds no Diagrams.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from pydrake.geometry import (
    GeometryId, PerceptionProperties, RenderLabel, Role, RoleAssign, SceneGraph)
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from hrsf_drake import model_paths
from hrsf_drake.cell_model import standalone_plant
from hrsf_drake.body_regions import BodyRegion, region_of_geometry
from hrsf_drake.mannequin_scaling import (
    REFERENCE_STATURE, check_stature, scaled_mannequin_urdf, scaled_posture)
from hrsf_drake.scene_geometry import body_geometries, instance_geometries
from hrsf_drake.surface_points import surface_points

MODEL_NAME = "mannequin"

# The joints of the model, in the order of the URDF (and of MultibodyPlant's joint indices).
_JOINT_NAMES = (
    "base_x", "base_y", "base_yaw", "pelvis_height",
    "lumbar_pitch", "lumbar_roll", "lumbar_yaw",
    "neck_pitch", "neck_yaw",
) + tuple(
    name
    for side in ("left", "right")
    for name in (
        f"shoulder_{side}_flexion", f"shoulder_{side}_abduction", f"shoulder_{side}_rotation",
        f"elbow_{side}", f"wrist_{side}",
        f"hip_{side}_flexion", f"hip_{side}_abduction", f"knee_{side}",
    )
)

# Named poses, as joint positions (joints not named are 0).
STANDING: Mapping[str, float] = {}
# Sitting on a chair with a seat 0.43 m high: thighs horizontal, shanks vertical, soles on the
# floor, forearms forward and horizontal (as at a workbench). For the reference stature; another
# worker's is `sitting_posture(stature)` (the pelvis lowered in proportion).
SITTING: Mapping[str, float] = {
    "pelvis_height": -0.42,
    "hip_left_flexion": math.pi / 2,
    "hip_right_flexion": math.pi / 2,
    "knee_left": math.pi / 2,
    "knee_right": math.pi / 2,
    "elbow_left": math.pi / 2,
    "elbow_right": math.pi / 2,
}

# Joint positions may exceed their limits by this much (rounding in the named poses).
_LIMIT_TOLERANCE = 1e-9


def sitting_posture(stature: float = REFERENCE_STATURE) -> dict[str, float]:
    """`SITTING` for a worker of `stature` (m): the same angles, `pelvis_height` scaled, so that
    the soles stay on the floor (a seat at 0.43 m x stature / 1.75)."""
    return scaled_posture(SITTING, stature)


def joint_names() -> tuple[str, ...]:
    """The names of the mannequin's joints (all single-DOF), in model order."""
    return _JOINT_NAMES


def add_mannequin(plant, scene_graph=None, *, model_name: str = MODEL_NAME,
                  stature: float = REFERENCE_STATURE) -> ModelInstanceIndex:
    """Adds the mannequin to `plant` as a model instance named `model_name` and returns it.

    The model is parsed from `model_paths.MANNEQUIN_URL`, scaled to `stature` (m, in [1.50, 1.95];
    `mannequin_scaling`) unless that is the reference 1.75 m. When `plant` is registered with a
    SceneGraph (given as `scene_graph`, or the one the plant is already registered with), the
    perception properties of every mannequin geometry are replaced by a copy whose render label
    `("label", "id")` is the label of the geometry's body region (`BodyRegion.label`), so that a
    label image shows body regions rather than the plant's default body-index labels. All other
    perception properties (e.g. `("phong", "diffuse")`) are kept.

    Must be called before `plant.Finalize()`. The base joint `base_x` is attached to the world, so
    the mannequin is not a floating body.

    Args:
        plant: a MultibodyPlant that is not yet finalized.
        scene_graph: the SceneGraph to register geometry with, if `plant` is not registered yet.
        model_name: the name of the new model instance; must not exist in `plant` yet.

    Raises:
        RuntimeError: if `plant` is finalized or already has a model instance `model_name`.
        ValueError: if a mannequin geometry's name is not a part of `MANNEQUIN_PARTS`, or for a
            stature outside [1.50, 1.95] m.
    """
    check_stature(stature)
    if plant.is_finalized():
        raise RuntimeError("add_mannequin() must be called before plant.Finalize()")
    if plant.HasModelInstanceNamed(model_name):
        raise RuntimeError(f"the plant already has a model instance named {model_name!r}")
    parser = Parser(plant, scene_graph)
    model_paths.configure_parser(parser)
    # The URDF's robot is named MODEL_NAME; auto-renaming lets a second mannequin be parsed
    # before it is renamed to `model_name`.
    parser.SetAutoRenaming(True)
    if stature == REFERENCE_STATURE:
        (instance,) = parser.AddModels(url=model_paths.MANNEQUIN_URL)
    else:
        (instance,) = parser.AddModelsFromString(scaled_mannequin_urdf(stature), "urdf")
    if plant.GetModelInstanceName(instance) != model_name:
        plant.RenameModelInstance(instance, model_name)
    sg = parser.scene_graph()
    if sg is not None:
        _label_perception_geometries(plant, sg, instance)
    return instance


def _label_perception_geometries(plant, scene_graph, instance: ModelInstanceIndex) -> None:
    inspector = scene_graph.model_inspector()
    source_id = plant.get_source_id()
    for geometry_id in instance_geometries(plant, inspector, instance, Role.kPerception):
        region = _region_or_throw(inspector, geometry_id)
        properties = PerceptionProperties(inspector.GetPerceptionProperties(geometry_id))
        properties.UpdateProperty("label", "id", RenderLabel(region.label))
        # SceneGraph cannot kReplace perception properties: remove the role, assign anew.
        scene_graph.RemoveRole(source_id, geometry_id, Role.kPerception)
        scene_graph.AssignRole(source_id, geometry_id, properties, RoleAssign.kNew)


def _region_or_throw(inspector, geometry_id: GeometryId) -> BodyRegion:
    name = inspector.GetName(geometry_id)
    region = region_of_geometry(name)
    if region is None:
        raise ValueError(
            f"mannequin geometry {name!r} is not a body part: its name must be one of "
            "body_regions.MANNEQUIN_PARTS")
    return region


@dataclasses.dataclass
class MannequinModel:
    """A finalized plant holding only the mannequin, with its own SceneGraph: for ground truth
    (forward kinematics and the shapes of the body parts) outside any Diagram."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    instance: ModelInstanceIndex
    # Every worker's instance (the first is `instance`), for scenes with several workers.
    instances: tuple[ModelInstanceIndex, ...] = ()
    stature: float = REFERENCE_STATURE  # m, of every worker in the plant

    def __post_init__(self):
        if not self.instances:
            self.instances = (self.instance,)


def worker_model_name(worker: int) -> str:
    """The model instance name of worker `worker` (0: `MODEL_NAME`, then mannequin_2, ...)."""
    return MODEL_NAME if worker == 0 else f"{MODEL_NAME}_{worker + 1}"


def make_mannequin_model(workers: int = 1, stature: float = REFERENCE_STATURE) -> MannequinModel:
    """A standalone plant with `workers` mannequins of `stature` (m) (instances
    `worker_model_name(i)`)."""
    plant, scene_graph = standalone_plant()
    instances = tuple(add_mannequin(plant, scene_graph, model_name=worker_model_name(i),
                                    stature=stature)
                      for i in range(workers))
    plant.Finalize()
    return MannequinModel(plant, scene_graph, instances[0], instances, stature)


def region_geometries(plant, scene_graph_inspector, model_instance: ModelInstanceIndex,
                      role: Role = Role.kProximity) -> dict[GeometryId, BodyRegion]:
    """The body region of every geometry with `role` on the bodies of `model_instance`.

    Args:
        plant: the MultibodyPlant holding the mannequin (finalized or not).
        scene_graph_inspector: the SceneGraphInspector of the plant's SceneGraph (the model's,
            `scene_graph.model_inspector()`, or a context's, `query_object.inspector()`).
        model_instance: the mannequin's model instance.
        role: the role of the geometries to map.

    Raises:
        ValueError: if such a geometry's name is not a part of `MANNEQUIN_PARTS`.
    """
    return {geometry_id: _region_or_throw(scene_graph_inspector, geometry_id)
            for geometry_id in instance_geometries(plant, scene_graph_inspector, model_instance, role)}


def pose_vector(plant, model_instance: ModelInstanceIndex, **joint_angles: float) -> np.ndarray:
    """The generalized positions q of `model_instance` with the named joints set and others 0.

    Each keyword names a single-DOF joint of `model_instance` (see `joint_names()`) and gives its
    position (rad or m). The result has `plant.num_positions(model_instance)` entries, ordered as
    `plant.SetPositions(context, model_instance, q)` expects. `plant` must be finalized.

    Raises:
        ValueError: for a name that is not a joint of `model_instance`, or a position outside the
            joint's limits.
    """
    q = np.zeros(plant.num_positions())
    for name, value in joint_angles.items():
        if not plant.HasJointNamed(name, model_instance):
            raise ValueError(
                f"{name!r} is not a joint of model instance "
                f"{plant.GetModelInstanceName(model_instance)!r}; expected one of "
                f"{list(joint_names())}")
        joint = plant.GetJointByName(name, model_instance)
        if joint.num_positions() != 1:
            raise ValueError(f"joint {name!r} has {joint.num_positions()} positions, not 1")
        lower = joint.position_lower_limits()[0]
        upper = joint.position_upper_limits()[0]
        value = float(value)
        if not lower - _LIMIT_TOLERANCE <= value <= upper + _LIMIT_TOLERANCE:
            raise ValueError(
                f"{name} = {value} is outside the joint's limits [{lower}, {upper}]")
        q[joint.position_start()] = value
    return plant.GetPositionsFromArray(model_instance, q)


def standing_pose(plant, model_instance: ModelInstanceIndex) -> np.ndarray:
    """q of `model_instance` standing at the origin facing +x (all zeros; see `pose_vector`)."""
    return pose_vector(plant, model_instance, **STANDING)


def sitting_pose(plant, model_instance: ModelInstanceIndex,
                 stature: float = REFERENCE_STATURE) -> np.ndarray:
    """q of `model_instance` (a mannequin of `stature`) sitting (see `sitting_posture`): the hip
    joint centres 0.50 m x stature / 1.75 above the floor, thighs horizontal, shanks vertical,
    soles on the floor, forearms forward."""
    return pose_vector(plant, model_instance, **sitting_posture(stature))


def body_surface_points(plant, scene_graph_inspector, model_instance: ModelInstanceIndex,
                        spacing: float) -> list[tuple[int, np.ndarray, BodyRegion]]:
    """Points on the surface of every proximity geometry of `model_instance`, `spacing` m apart:
    per geometry (body index, the points in the body's frame (K x 3), its body region)."""
    result = []
    for body_index, geometry_ids in body_geometries(plant, scene_graph_inspector, model_instance,
                                                    Role.kProximity):
        for geometry_id in geometry_ids:
            region = _region_or_throw(scene_graph_inspector, geometry_id)
            local = surface_points(scene_graph_inspector.GetShape(geometry_id), spacing)
            X_BG = scene_graph_inspector.GetPoseInFrame(geometry_id)
            result.append((int(body_index), X_BG.multiply(local.T).T, region))
    return result
