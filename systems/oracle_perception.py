"""OraclePerception: body points from ground truth with a configurable error model and latency."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import (
    KEYPOINTS, NEIGHBOUR_KEYPOINTS, BodyRegion, keypoint_frame_name)
from hrsf_drake.mannequin import MannequinModel, body_surface_points
from hrsf_drake.perception.error_model import ErrorDistribution, target_name
from hrsf_drake.perception.method_specs.base import TruthPoints
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.systems.perception_pipeline import FrameResult, PerceptionPipeline
from hrsf_drake.systems.plant_context_cache import declare_positions_cache


@dataclasses.dataclass(frozen=True)
class OracleErrorModel:
    """Errors added to the true points, per axis of the camera frame C (x right, y down, z depth).

    Each frame, each reported point gets its own draw from `distribution` for its target (its
    region, or the whole body), unclipped: the tails that Z_d's quantile leaves out occur too
    (`perception.error_model`: recorded errors for measured presets, per-axis normals for the
    paper's). None: exact points. Each frame is dropped (a FAILED output) with
    `dropout_probability`.
    """

    distribution: ErrorDistribution | None = None
    dropout_probability: float = 0.0

    def __post_init__(self):
        if not 0 <= self.dropout_probability <= 1:
            raise ValueError(f"dropout_probability must be in [0, 1], got "
                             f"{self.dropout_probability}")


@dataclasses.dataclass(frozen=True)
class CameraView:
    """What the oracle can see: the camera's pose and its field of view."""

    X_WC: RigidTransform
    fov_x: float  # rad, full horizontal field of view
    fov_y: float  # rad, full vertical field of view
    max_depth: float = 10.0

    def visible(self, p_W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(mask of points inside the view frustum, the points in the camera frame)."""
        p_C = self.X_WC.inverse().multiply(np.asarray(p_W).T).T
        z = p_C[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            inside = ((z > 0.05) & (z <= self.max_depth)
                      & (np.abs(p_C[:, 0] / z) <= np.tan(self.fov_x / 2))
                      & (np.abs(p_C[:, 1] / z) <= np.tan(self.fov_y / 2)))
        return inside, p_C


class OraclePerception(PerceptionPipeline):
    """Ground-truth stand-in for one of the paper's perception methods.

    .. pydrake_system::

        name: OraclePerception
        input_ports:
        - human_position
        - hull
        output_ports:
        - body_points

    - ``human_position`` (n): the mannequin's true joint positions (its model instance's order);
      with several workers (`MannequinModel.instances`), theirs one after the other.
    - ``hull`` (6): the robot's protective cuboid (x_min, x_max, y_min, y_max, z_min, z_max).
    - ``body_points`` (abstract): `PerceptionOutput` (see PerceptionPipeline for the timing).

    At each frame the true body is posed from the joint positions, and only what lies in the
    camera's field of view counts (occlusion is ignored: the oracle sees through the robot and
    the clutter). With several workers, each region's point is the closest over all of them.
    The method's spec says which true points count (`truth_points`: the body's surface or its
    keypoints) and whether one point per region or one whole-body point is reported
    (`per_region`):
    - body_recognition, body_segmentation: one whole-body point, the surface point closest to the
      hull (ties: closest to its centre);
    - body_part_segmentation: per region, its surface point closest to the hull;
    - pose_estimation: per region, its keypoint (a joint centre, `body_regions.KEYPOINTS`) closest
      to the hull; face and abdomen, which have none, at their neighbours' keypoints
      (`body_regions.NEIGHBOUR_KEYPOINTS`).
    The error model's errors and dropouts are drawn from the seed and the frame's index, so a run
    repeats exactly.
    """

    def __init__(self, *, method: Method, mannequin: MannequinModel, camera: CameraView,
                 frame_period: float, processing_time: float, error: OracleErrorModel,
                 seed: int, surface_spacing: float = 0.04,
                 stall: tuple[float, float] | None = None):
        super().__init__(method=f"oracle_{method.value}", frame_period=frame_period,
                         processing_time=processing_time, stall=stall)
        self._spec = method.spec
        self._plant = mannequin.plant
        self._instance = mannequin.instance
        self._camera = camera
        self._error = error
        self._seed_index = self.DeclareAbstractParameter(AbstractValue.Make(int(seed)))

        # Every worker's points (mannequin.instances): a region's closest point is chosen over all.
        inspector = mannequin.scene_graph.model_inspector()
        instances = mannequin.instances
        parts = [part for instance in instances for part in body_surface_points(
            self._plant, inspector, instance, surface_spacing)]
        self._part_bodies = [body for body, _, _ in parts]
        self._part_points_B = [p_B for _, p_B, _ in parts]
        self._part_regions = [region for _, _, region in parts]
        # The keypoints, then those that stand in for regions without one (face, abdomen).
        keypoints = list(KEYPOINTS.items()) + [(k, region) for region, names in
                                               NEIGHBOUR_KEYPOINTS.items() for k in names]
        self._keypoint_frames = [self._plant.GetFrameByName(keypoint_frame_name(k), instance)
                                 for instance in instances for k, _ in keypoints]
        self._keypoint_regions = [region for _, region in keypoints] * len(instances)

        n = sum(self._plant.num_positions(instance) for instance in instances)
        self._q_port = self.DeclareVectorInputPort("human_position", n)
        self._hull_port = self.DeclareVectorInputPort("hull", hull_math.CUBOID_SIZE)
        self._scratch = declare_positions_cache(self, self._plant, instances, self._q_port)

    @property
    def camera(self) -> CameraView:
        """The camera's pose and field of view the oracle sees through."""
        return self._camera

    def true_points(self, context) -> tuple[np.ndarray, list[BodyRegion]]:
        """The candidate ground-truth points (surface or keypoints, as the method's
        `truth_points`) in W and their regions."""
        plant_context = self._scratch.Eval(context).context
        if self._spec.truth_points is TruthPoints.KEYPOINTS:
            return self._keypoint_points(plant_context)
        return self._surface_points(plant_context)

    def _keypoint_points(self, plant_context) -> tuple[np.ndarray, list[BodyRegion]]:
        points = np.array([f.CalcPoseInWorld(plant_context).translation()
                           for f in self._keypoint_frames])
        return points, list(self._keypoint_regions)

    def _surface_points(self, plant_context) -> tuple[np.ndarray, list[BodyRegion]]:
        points, regions = [], []
        for body, p_B, region in zip(self._part_bodies, self._part_points_B, self._part_regions):
            X_WB = self._plant.EvalBodyPoseInWorld(plant_context, self._plant.get_body(
                BodyIndex(body)))
            points.append(X_WB.multiply(p_B.T).T)
            regions.extend([region] * len(p_B))
        return np.vstack(points), regions

    def seed(self, context) -> int:
        return context.get_abstract_parameter(self._seed_index).get_value()

    def set_seed(self, context, seed: int) -> None:
        """Draws this Context's errors from another seed."""
        context.get_mutable_abstract_parameter(self._seed_index).set_value(int(seed))

    def _process(self, context, capture_time: float) -> FrameResult:
        frame_index = int(round(capture_time / self.frame_period))
        seed = self.seed(context)
        rng = np.random.default_rng([seed, 1, frame_index])
        if rng.random() < self._error.dropout_probability:
            return FrameResult(PerceptionStatus.FAILED, message="frame dropped (error model)")
        hull = hull_math.check_cuboid(self._hull_port.Eval(context))
        points_W, regions = self.true_points(context)
        inside, _ = self._camera.visible(points_W)
        if not inside.any():
            return FrameResult(PerceptionStatus.NO_PERSON)
        points_W = points_W[inside]
        regions = [r for r, keep in zip(regions, inside) if keep]
        chosen: list[tuple[BodyRegion | None, np.ndarray]] = []
        if self._spec.per_region:
            region_array = np.array([r.value for r in regions])
            for region in BodyRegion:
                mask = region_array == region.value
                if mask.any():
                    candidates = points_W[mask]
                    chosen.append((region, candidates[hull_math.closest_to_cuboid(candidates,
                                                                                   hull)]))
        else:
            chosen.append((None, points_W[hull_math.closest_to_cuboid(points_W, hull)]))
        X_WC = self._camera.X_WC
        distribution = self._error.distribution
        results = []
        for region, p_W in chosen:
            p_C = X_WC.inverse().multiply(p_W)
            if distribution is not None:
                p_C = p_C + distribution.draw(rng, target_name(region))
            results.append((region, X_WC.multiply(p_C), float(p_C[2]), 1.0))
        return FrameResult(PerceptionStatus.OK, tuple(results))
