"""A render-only Diagram of the cell for the perception dataset and evaluations: the iiwa in its cell,
the mannequin, clutter, a lit RenderEngineVtk and the RGB-D camera (`diagrams.camera`).

    plant (iiwa + cell + mannequin + clutter) ──▶ scene_graph ──▶ camera (colour, depth, label)

`RenderScene.render(sample)` poses the robot and the worker, recolours the worker's parts and the
floor in the Context (SceneGraph's context-modifying role API), renders the three images and computes
the exact ground truth (`hrsf_drake.perception.ground_truth`). The environment (lights, background
colour, clutter) is fixed when the scene is built: build a new scene for a new environment.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence

import numpy as np
from pydrake.geometry import (
    Box,
    LightParameter,
    MakeRenderEngineVtk,
    PerceptionProperties,
    RenderEngineVtkParams,
    Rgba,
    Role,
    RoleAssign,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from hrsf_drake import mannequin
from hrsf_drake.mannequin_scaling import REFERENCE_STATURE, scaled_posture
from hrsf_drake.camera_config import CameraConfig, CameraIntrinsics
from hrsf_drake.cell_model import add_robot_and_cell
from hrsf_drake.perception import ground_truth
from hrsf_drake.perception import scene_sampling as sampling
from hrsf_drake.perception.scene_sampling import Environment, SceneSample
from hrsf_drake.scene_geometry import instance_geometries
from hrsf_drake.diagrams.camera import Camera, add_camera, vtk_params

# Where the mannequin waits when nobody is in view: behind the camera, outside its view.
AWAY = {"base_x": -9.0, "base_y": -9.0}


@dataclasses.dataclass
class RenderedFrame:
    color: np.ndarray  # (H, W, 3) uint8 RGB
    depth: np.ndarray  # (H, W) float32 z-depth, m (0 too near, +inf no return)
    label: np.ndarray  # (H, W) int16 render labels
    parts: np.ndarray  # (H, W) uint8 region index (0: not a person)
    box: np.ndarray | None  # (4,) x0, y0, x1, y1 of the visible person, None if not visible
    keypoints: ground_truth.KeypointTruth | None
    closest_W: np.ndarray  # (13, 3): whole body, then REGIONS; NaN where not visible
    closest_depth: np.ndarray  # (13,)
    hull: np.ndarray  # (6,) the robot's cuboid
    known_mask: np.ndarray  # (H, W) bool, where the robot or the cell is seen (known scene)
    X_WC: np.ndarray  # (4, 4)


def _vtk_params(environment: Environment | None) -> RenderEngineVtkParams:
    if environment is None:
        return vtk_params()
    lights = []
    for light in environment.lights:
        kwargs = dict(type=light.type, color=Rgba(*light.color, 1.0), intensity=light.intensity,
                      frame=light.frame)
        if light.type == "directional":
            kwargs["direction"] = list(light.vector)
        else:
            kwargs["position"] = list(light.vector)
            kwargs["attenuation_values"] = [1.0, 0.0, 0.0]
        lights.append(LightParameter(**kwargs))
    return vtk_params(lights=lights, default_clear_color=list(environment.clear_color))


class RenderScene:
    """The cell, the mannequin (of `stature`, m) and a camera in a Diagram, with a Context to
    render frames from.

    `renderer`: "vtk" (the training data's renderer; with the `environment`'s lights and
    background), or "gl" / "auto" with Drake's default lights, as the camera in the loop renders
    (`diagrams.camera.ensure_renderer`)."""

    def __init__(self, camera_config: CameraConfig, environment: Environment | None = None, *,
                 stature: float = REFERENCE_STATURE, renderer: str = "vtk"):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        cell = add_robot_and_cell(plant)
        self.worker = mannequin.add_mannequin(plant, scene_graph, stature=stature)
        self.stature = stature
        self.robot_instance = cell.robot
        self.known_labels = ground_truth.model_labels(plant, (cell.robot, cell.cell))
        for i, c in enumerate(environment.clutter if environment else ()):
            X = RigidTransform(RollPitchYaw(0, 0, c.yaw), list(c.center))
            plant.RegisterVisualGeometry(plant.world_body(), X, Box(*c.size), f"clutter_{i}",
                                         np.array(c.color))
        plant.Finalize()
        config = dataclasses.replace(camera_config, renderer=renderer)
        if renderer == "vtk":
            scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(_vtk_params(environment)))
        elif environment is not None:
            raise ValueError("RenderScene: an Environment (lights, background) needs the renderer "
                             "'vtk'")
        self.camera: Camera = add_camera(builder, plant, scene_graph, config)
        self.plant, self.scene_graph = plant, scene_graph
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = scene_graph.GetMyMutableContextFromRoot(self.context)
        self.sensor_context = self.camera.sensor.GetMyContextFromRoot(self.context)
        self.intrinsics: CameraIntrinsics = self.camera.intrinsics
        self.X_WC = plant.GetFrameByName(config.frame).CalcPoseInWorld(self.plant_context)
        inspector = scene_graph.model_inspector()
        self._part_geometries: dict[str, list] = {}
        for g in instance_geometries(plant, inspector, self.worker, Role.kPerception):
            self._part_geometries.setdefault(inspector.GetName(g).rsplit("::", 1)[-1], []).append(g)
        self._floor = [g for g in inspector.GetGeometries(
            plant.GetBodyFrameIdOrThrow(plant.GetBodyByName("cell").index()), Role.kPerception)
            if inspector.GetName(g).endswith("floor")]
        self._defaults = {g: PerceptionProperties(inspector.GetPerceptionProperties(g))
                          for gs in [*self._part_geometries.values(), self._floor] for g in gs}
        self._source = plant.get_source_id()

    @property
    def view_yaw(self) -> float:
        """The heading of the camera's optical axis in the world's x-y plane (rad)."""
        z = self.X_WC.rotation().matrix()[:, 2]
        return math.atan2(z[1], z[0])

    @property
    def half_fov(self) -> float:
        return 0.5 * math.radians(self.intrinsics.fov_degrees()[0])

    def _recolor(self, geometry_id, rgba) -> None:
        properties = PerceptionProperties(self._defaults[geometry_id])
        if rgba is not None:
            properties.UpdateProperty("phong", "diffuse", Rgba(*rgba))
        self.scene_graph.RemoveRole(self.sg_context, self._source, geometry_id, Role.kPerception)
        self.scene_graph.AssignRole(self.sg_context, self._source, geometry_id, properties,
                                    RoleAssign.kNew)

    def pose(self, sample: SceneSample) -> None:
        """Sets the robot's and the worker's positions and the colours of `sample` (its lengths,
        the sitting pelvis height, scaled to the scene's stature)."""
        plant, ctx = self.plant, self.plant_context
        plant.SetPositions(ctx, self.robot_instance, np.asarray(sample.q_robot, float))
        worker = sample.worker
        joints = worker.joints if worker is not None else AWAY
        joints = scaled_posture(joints, self.stature)
        plant.SetPositions(ctx, self.worker, mannequin.pose_vector(plant, self.worker, **joints))
        colors = worker.colors if worker is not None else None
        for part, geometry_ids in self._part_geometries.items():
            for g in geometry_ids:
                self._recolor(g, None if colors is None else colors[part])
        for g in self._floor:
            self._recolor(g, sample.floor_color)

    def hull(self) -> np.ndarray:
        query = self.scene_graph.get_query_output_port().Eval(self.sg_context)
        return ground_truth.robot_hull_cuboid(self.plant, query, self.robot_instance)

    def render_images(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(colour RGB uint8, exact depth float32, labels int16) at the current pose."""
        ctx = self.sensor_context
        color = self.camera.color_image.Eval(ctx).data[:, :, :3].copy()
        depth = self.camera.sensor.depth_image_32F_output_port().Eval(ctx).data[:, :, 0].copy()
        label = self.camera.label_image.Eval(ctx).data[:, :, 0].copy()
        return color, depth, label

    def render(self, sample: SceneSample) -> RenderedFrame:
        self.pose(sample)
        color, depth, label = self.render_images()
        parts = ground_truth.region_index_image(label)
        hull = self.hull()
        X_WC = self.X_WC.GetAsMatrix4()
        keypoints = None
        if sample.worker is not None:
            p_W = ground_truth.keypoints_in_world(self.plant, self.plant_context, self.worker)
            keypoints = ground_truth.keypoint_truth(p_W, depth, self.intrinsics, X_WC)
        closest, closest_depth = ground_truth.closest_points_truth(parts, depth, self.intrinsics,
                                                                   X_WC, hull)
        return RenderedFrame(color, depth, label, parts, ground_truth.box_from_mask(parts > 0),
                             keypoints, closest, closest_depth, hull,
                             ground_truth.label_mask(label, self.known_labels), X_WC)


def render_random_frames(rng: np.random.Generator, camera: CameraConfig, count: int, *,
                         frames_per_environment: int, min_distance: float, max_distance: float,
                         pose_classes: Sequence[str | None] = (None,)
                         ) -> Iterator[tuple[RenderScene, SceneSample, RenderedFrame]]:
    """`count` random frames drawn from `rng`: a new environment (lights, background, clutter)
    every `frames_per_environment` frames, the worker at `min_distance` to `max_distance` from the
    camera in the pose class `pose_classes[i % len(pose_classes)]` (None: any). A pure function of
    its arguments: the dataset and the evaluation sets are reproducible from their seeds."""
    scene = environment = None
    for i in range(count):
        if i % frames_per_environment == 0:
            probe = scene or RenderScene(camera)
            environment = sampling.sample_environment(
                rng, p_WC=probe.X_WC.translation(), view_yaw=probe.view_yaw)
            scene = RenderScene(camera, environment)
        sample = sampling.sample_scene(
            rng, p_WC=scene.X_WC.translation(), view_yaw=scene.view_yaw, half_fov=scene.half_fov,
            min_distance=min_distance, max_distance=max_distance,
            pose_class=pose_classes[i % len(pose_classes)], clutter=environment.clutter)
        yield scene, sample, scene.render(sample)
