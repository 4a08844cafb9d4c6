"""Adds a deep-learning perception method to a Diagram, fed by the RGB-D camera.

    camera ──color_image──▶ perception_<method> ──body_points──▶ (the separation monitor)
           ──depth_image──▶        ▲
    (the protective hull) ──hull───┘
           ──label_image──▶ (the known-scene filter, with `known`)
"""

from __future__ import annotations

from collections.abc import Sequence

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder, OutputPort

from hrsf_drake.perception.ground_truth import model_labels
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.methods import Method
from hrsf_drake.diagrams.camera import Camera, camera_pose_in_world
from hrsf_drake.systems.perception import Perception


def add_perception(builder: DiagramBuilder, plant: MultibodyPlant, camera: Camera,
                   method: Method | str, *, hull: OutputPort | None = None, weights=None,
                   latency: float | None = None, t_cap: float | None = None, threads: int = 2,
                   backend: str = "auto",
                   known: Sequence[ModelInstanceIndex] | None = None, name: str | None = None,
                   stall: tuple[float, float] | None = None) -> Perception:
    """A `Perception` system for `method` with the committed weights (or `weights`), its image inputs
    connected to `camera`, its hull input to `hull` when given (else left for the caller).

    `latency` None measures the latency (t_cap + the real inference and extraction time); `t_cap`
    None takes one frame period of the camera (exposure and transfer of a frame). The camera's pose
    X_WC is read from `plant`'s default context: the camera must be on a body that does not move.
    `known` (the model instances of the robot and the cell) turns on the known-scene filter on the
    camera's label image (which the camera must then render). `stall`: a fault window in which no
    frame is taken (`PerceptionPipeline`). `backend`: the network's inference backend
    (`PerceptionMethod`).
    """
    method = Method.parse(method) if isinstance(method, str) else method
    X_WC = camera_pose_in_world(plant, plant.CreateDefaultContext(), camera.config)
    runner = PerceptionMethod(method, camera.intrinsics, X_WC, weights=weights, threads=threads,
                              backend=backend)
    system = builder.AddNamedSystem(name or f"perception_{method.value}", Perception(
        runner, frame_period=camera.config.period, latency=latency,
        t_cap=camera.config.period if t_cap is None else t_cap,
        known_labels=None if known is None else model_labels(plant, known), stall=stall))
    builder.Connect(camera.color_image, system.GetInputPort("color_image"))
    builder.Connect(camera.depth_image, system.GetInputPort("depth_image"))
    if known is not None:
        if camera.label_image is None:
            raise ValueError("the known-scene filter needs the camera's label image: set "
                             "CameraConfig.label")
        builder.Connect(camera.label_image, system.GetInputPort("label_image"))
    if hull is not None:
        builder.Connect(hull, system.GetInputPort("hull"))
    return system
