"""The RGB-D camera in a Diagram: Drake's RgbdSensor at the cell's camera mount, and its depth noise.

    scene_graph ──query──▶ rgbd_sensor ──color_image──────────────────────────▶
                                       ──depth_image_32f──▶ [depth_noise] ──▶ depth image
                                       ──label_image──────────────────────────▶

The sensor renders on demand: an image is rendered when a consumer evaluates the port (a perception
system that processes frames at the camera's fps, a logger), so frames that are not processed cost
nothing. Colour and depth share the colour intrinsics (depth aligned to colour).
"""

from __future__ import annotations

import dataclasses
import logging
import os

from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineGl,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineGlParams,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from hrsf_drake import display
from hrsf_drake.camera_config import CameraConfig, CameraIntrinsics
from hrsf_drake.systems.depth_noise import DepthNoise

_log = logging.getLogger(__name__)

GL_HELP = ("RenderEngineGl needs an X display: set DISPLAY, or install Xvfb (Debian: xvfb), which is "
           "then started for the process, or run under `xvfb-run -a python ...`; or use the camera's "
           "renderer 'vtk' (headless) or 'auto' (gl where DISPLAY is set, else vtk)")


@dataclasses.dataclass
class Camera:
    config: CameraConfig
    intrinsics: CameraIntrinsics
    sensor: RgbdSensor
    renderer_name: str  # the SceneGraph renderer that it uses ("vtk" or "gl")
    color_image: OutputPort  # ImageRgba8U
    depth_image: OutputPort  # ImageDepth32F, with the noise model when it is enabled
    label_image: OutputPort | None  # ImageLabel16I, None when config.label is false
    depth_noise: DepthNoise | None


def vtk_params(**kwargs) -> RenderEngineVtkParams:
    """RenderEngineVtkParams(**kwargs) with the backend that can share a process with RenderEngineGl:
    GLX where an X display is set, else VTK's default (EGL, headless). (With a display, a VTK
    engine on EGL that has rendered makes RenderEngineGl's first glXMakeCurrent fail, and Xlib then
    exits the process; both backends give the same images.)"""
    return RenderEngineVtkParams(backend="GLX" if os.environ.get("DISPLAY") else "", **kwargs)


def ensure_renderer(scene_graph: SceneGraph, renderer: str) -> str:
    """Adds the render engine `renderer` ("vtk", "gl" or "auto") to `scene_graph` unless it has one of
    that name, and returns the name of the engine to use. An engine already added under the name
    "vtk" or "gl" (e.g. with custom lights) is used as it is.

    "gl" needs an X display: without $DISPLAY a private Xvfb is started for the process where one
    is installed (`hrsf_drake.display`). "auto" is "gl" where $DISPLAY is set (a desktop,
    `xvfb-run`, or `display.ensure_x_display()` called before, as sims/bench_loop.py does), else
    "vtk", so that a process that renders with VTK first (EGL) never gets a GL engine unasked.

    Raises:
        RuntimeError: for "gl" where RenderEngineGl cannot be created (no X display, no Xvfb).
    """
    if renderer == "auto":
        if scene_graph.HasRenderer("gl"):
            return "gl"
        if not os.environ.get("DISPLAY"):
            _log.info("camera renderer 'auto': no X display (DISPLAY unset); using vtk")
            return ensure_renderer(scene_graph, "vtk")
        try:
            return ensure_renderer(scene_graph, "gl")
        except RuntimeError as e:
            _log.warning("camera renderer 'auto': RenderEngineGl unavailable (%s); using vtk", e)
            return ensure_renderer(scene_graph, "vtk")
    if scene_graph.HasRenderer(renderer):
        return renderer
    if renderer == "vtk":
        scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(vtk_params()))
    elif renderer == "gl":
        if display.ensure_x_display() is None:
            raise RuntimeError(f"camera renderer 'gl': no X display (DISPLAY is unset) and no "
                               f"{display.XVFB} installed. {GL_HELP}")
        try:
            engine = MakeRenderEngineGl(RenderEngineGlParams())
        except RuntimeError as e:
            raise RuntimeError(f"camera renderer 'gl': {e}. {GL_HELP}") from None
        scene_graph.AddRenderer("gl", engine)
    else:
        raise ValueError(f"unknown renderer {renderer!r}; expected vtk, gl or auto")
    return renderer


def make_render_cameras(config: CameraConfig, renderer_name: str
                        ) -> tuple[ColorRenderCamera, DepthRenderCamera]:
    k = config.intrinsics()
    # Drake's image coordinates put pixel i's centre at i + 0.5 (measured: a rendered sphere's
    # silhouette); CameraIntrinsics puts it at i. So Drake's principal point is ours + 0.5.
    info = CameraInfo(k.width, k.height, k.fx, k.fy, k.cx + 0.5, k.cy + 0.5)
    core = RenderCameraCore(renderer_name, info,
                            ClippingRange(config.clipping_near, config.clipping_far),
                            RigidTransform())
    return (ColorRenderCamera(core, False),
            DepthRenderCamera(core, DepthRange(config.depth_min, config.depth_max)))


def add_camera(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
               config: CameraConfig, *, name: str = "camera") -> Camera:
    """Adds an RgbdSensor named `name` (and `name`_depth_noise when the noise is enabled).

    The sensor is fixed to the body of the plant frame `config.frame` (the cell's `camera_mount`)
    at that frame's pose, so X_WC is the frame's pose in the world. `plant` must be finalized and
    registered with `scene_graph`.
    """
    config.validate()
    if not plant.is_finalized():
        raise RuntimeError("add_camera() needs a finalized plant")
    if not plant.HasFrameNamed(config.frame):
        raise ValueError(f"camera frame {config.frame!r} is not a frame of the plant")
    frame = plant.GetFrameByName(config.frame)
    renderer_name = ensure_renderer(scene_graph, config.renderer)
    color_camera, depth_camera = make_render_cameras(config, renderer_name)
    parent_id = plant.GetBodyFrameIdOrThrow(frame.body().index())
    sensor = builder.AddNamedSystem(name, RgbdSensor(
        parent_id, frame.GetFixedPoseInBodyFrame(), color_camera, depth_camera))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    depth_port = sensor.depth_image_32F_output_port()
    noise = None
    if config.depth_noise.enabled:
        noise = builder.AddNamedSystem(f"{name}_depth_noise", DepthNoise(
            config.depth_noise, width=config.width, height=config.height, fps=config.fps))
        builder.Connect(depth_port, noise.get_input_port())
        depth_port = noise.get_output_port()
    return Camera(
        config=config, intrinsics=config.intrinsics(), sensor=sensor, renderer_name=renderer_name,
        color_image=sensor.color_image_output_port(), depth_image=depth_port,
        label_image=sensor.label_image_output_port() if config.label else None,
        depth_noise=noise)


def camera_pose_in_world(plant: MultibodyPlant, plant_context, config: CameraConfig) -> RigidTransform:
    """X_WC of the camera (the pose of its plant frame)."""
    return plant.GetFrameByName(config.frame).CalcPoseInWorld(plant_context)
