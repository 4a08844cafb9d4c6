"""A screwing run replayed in a browser: one self-contained Meshcat HTML page from the run's logs.

`write_replay(run, setup, path)` poses the robot, the cell and the worker(s) from the logs of a run
(`diagrams/screwing_runs.ScrewingRun`) in a SceneGraph of their own, records them with a
`MeshcatVisualizer` into a Meshcat animation at the frames of `replay_frames.frame_times` (the last
frame at the run's end), and adds, per frame:
- the protective hull (grey: the cuboid P_q^R, or the per-link capsules with `safety.hull:
  capsules`; `ProtectiveHull` at the robot's state T_r before the frame, as the loop sees it);
- the S_p envelope of the limiting region (or of the closest one when none limits; with nobody in
  view or no trusted frame, the largest S_p of all regions): the hull grown by that S_p (for the
  cuboid, a box around the exact envelope, whose edges are rounded; for capsules, exactly the grown
  capsules, each a cylinder and two spheres), green / orange / red as the speed cap is full /
  reduced / zero (`replay_frames.CapState`); absent for approaches without S_p (laser scanner, no
  safety, human absent);
- for the laser scanner, its protective field instead (`field_mesh`: a fan of triangles in the
  scan plane, out to the field's edge on each beam), coloured by the cap's state as the envelope
  is;
- the speed cap, its state, the region, its distance and S_p as text over the scene
  (`replay_frames.overlay_html`).
Then `Meshcat.StaticHtml()` gives the page: the scene and the animation inline, no network resource.

Drawn after the run from its logs, so the simulation itself runs without Meshcat.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box, Cylinder, Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role, SceneGraph,
    Sphere)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from hrsf_drake.body_slots import FAIL_SAFE, SLOT_NAMES
from hrsf_drake.cell_model import add_robot_and_cell
from hrsf_drake.mannequin import add_mannequin, worker_model_name
from hrsf_drake.safety_methods import SafetyKind
from hrsf_drake.replay_frames import (
    DEFAULT_FPS, STATE_RGBA, CapState, FrameText, add_overlay, cap_state, frame_times, held,
    overlay_html)
from hrsf_drake.systems.protective_hull import ProtectiveHull
from hrsf_drake.diagrams.approach_scanner import scanner_geometry
from hrsf_drake.diagrams.screwing_runs import ScrewingRun

# Meshcat paths of what the replay adds beside the visualizer's scene.
SCENE_PREFIX = "scene"
HULL_PATH = "/hrsf/protective_hull"
ENVELOPE_PATH = "/hrsf/s_p_envelope"
FIELD_PATH = "/hrsf/laser_field"
_HULL_RGBA = Rgba(0.35, 0.35, 0.4, 0.35)
# A view of the cell from above its open side, where the worker comes in.
_CAMERA_IN_WORLD = np.array([5.2, -2.6, 3.4])
_TARGET_IN_WORLD = np.array([0.6, 0.0, 0.6])
# Context times sit this far after a frame's time, so that Meshcat's floor(t * fps) is that frame.
_FRAME_EPSILON = 1e-7
_MIN_SCALE = 1e-6  # m: Meshcat draws nothing sensible at scale 0


class _Scene:
    """The robot, the cell and the workers in a SceneGraph with a MeshcatVisualizer, posed by
    fixed positions."""

    def __init__(self, setup, worker_count: int, meshcat: Meshcat, fps: float):
        scenario = setup.scenario
        builder = DiagramBuilder()
        scene_graph = builder.AddSystem(SceneGraph())
        self.plant = MultibodyPlant(0.0)
        self.plant.RegisterAsSourceForSceneGraph(scene_graph)
        self.model = add_robot_and_cell(self.plant, scenario.cell, scenario.robot.spec)
        self.plant.Finalize()
        self.human_plant = MultibodyPlant(0.0)
        self.human_plant.RegisterAsSourceForSceneGraph(scene_graph)
        for i in range(worker_count):
            add_mannequin(self.human_plant, scene_graph, model_name=worker_model_name(i),
                          stature=setup.mannequin.stature)
        self.human_plant.Finalize()
        self._inputs = []
        for plant in (self.plant, self.human_plant):
            to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
            builder.Connect(to_pose.get_output_port(),
                            scene_graph.get_source_pose_port(plant.get_source_id()))
            self._inputs.append(builder.ExportInput(to_pose.get_input_port()))
        params = MeshcatVisualizerParams(role=Role.kIllustration, prefix=SCENE_PREFIX,
                                         publish_period=1.0 / fps)
        self.visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.robot_positions = self.plant.num_positions()
        self.human_positions = self.human_plant.num_positions()

    def publish(self, t: float, q_robot: np.ndarray, q_human: np.ndarray) -> None:
        self.context.SetTime(t)
        self.diagram.get_input_port(self._inputs[0]).FixValue(self.context, q_robot)
        self.diagram.get_input_port(self._inputs[1]).FixValue(self.context, q_human)
        self.visualizer.ForcedPublish(self.visualizer.GetMyContextFromRoot(self.context))


def _region_names(run: ScrewingRun, times: np.ndarray) -> list[str]:
    """Per frame, the limiting region ("fail-safe" where the limiter failed safe), else the closest
    one in view, else ""."""
    if "limiting_slot" not in run.logs or "separation" not in run.logs:
        return [""] * len(times)
    slot = held(times, *run.logs["limiting_slot"])[0]
    separation = held(times, *run.logs["separation"])
    names = []
    for k, limiting in enumerate(slot):
        if limiting == FAIL_SAFE:
            names.append("fail-safe")
        elif math.isfinite(limiting) and limiting >= 0:
            names.append(SLOT_NAMES[int(limiting)])
        elif np.isfinite(separation[:, k]).any():
            names.append(SLOT_NAMES[int(np.nanargmin(np.where(np.isfinite(separation[:, k]),
                                                               separation[:, k], np.nan)))])
        else:
            names.append("")
    return names


def replay_frames(run: ScrewingRun, setup, fps: float = DEFAULT_FPS):
    """The frame times, the rate, and per frame its FrameText (the run's table held)."""
    times, rate = frame_times(run.simulated_time, fps)
    columns = run.table()
    t_log = columns["time"]

    def column(name):
        return held(times, t_log, columns[name])[0] if name in columns else np.full(len(times),
                                                                                   np.nan)
    cap = column("speed_cap")
    s_p, separation = column("term_s_p"), column("term_separation")
    full_speed = setup.scenario.safety.full_speed
    regions = _region_names(run, times)
    frames = [FrameText(time=float(t), speed_cap=float(cap[k]),
                        state=cap_state(float(cap[k]), full_speed),
                        region=regions[k], separation=float(separation[k]), s_p=float(s_p[k]))
              for k, t in enumerate(times)]
    return times, rate, frames


@dataclasses.dataclass(frozen=True)
class HullPart:
    """One unit shape (`kind`: box, cylinder or sphere; Drake's along z) of the hull or its
    envelope, placed at `X_WP` and scaled per axis by `scale`."""

    name: str
    kind: str
    X_WP: RigidTransform
    scale: tuple[float, float, float]


def hull_parts(hull_type: str, hull_value, grow: float = 0.0) -> list[HullPart]:
    """The shapes that draw the protective hull grown by `grow` (m): the cuboid (x_min, x_max, ...)
    as a box; each capsule (p_A, p_B, radius: ProtectiveHull's `capsules`) as a cylinder and two
    spheres of radius + grow, exactly the grown capsule."""
    if hull_type == "cuboid":
        box = np.asarray(hull_value, dtype=float)
        low, high = box[0::2] - grow, box[1::2] + grow
        return [HullPart("box", "box", RigidTransform((low + high) / 2),
                         tuple(np.maximum(high - low, _MIN_SCALE)))]
    p_A, p_B, radii = hull_value
    parts = []
    for i, (a, b, r) in enumerate(zip(p_A, p_B, radii)):
        axis = b - a
        length = float(np.linalg.norm(axis))
        R_WP = (RotationMatrix.MakeFromOneVector(axis / length, 2) if length > _MIN_SCALE
                else RotationMatrix())
        radius = max(float(r) + grow, _MIN_SCALE)
        parts += [HullPart(f"link_{i}", "cylinder", RigidTransform(R_WP, (a + b) / 2),
                           (radius, radius, max(length, _MIN_SCALE))),
                  HullPart(f"link_{i}_a", "sphere", RigidTransform(a), (radius,) * 3),
                  HullPart(f"link_{i}_b", "sphere", RigidTransform(b), (radius,) * 3)]
    return parts


def field_mesh(geometry) -> tuple[np.ndarray, np.ndarray]:
    """The scanner's protective field (`laser_scanner.ScannerGeometry`) as a triangle fan in its
    scan plane: vertices (3 x (M + 1): the scanner's origin, then the field's edge on each of the M
    beams) and faces (3 x (M - 1), each two neighbouring beams and the origin; a 360 degree scan
    also closes the fan)."""
    ends = geometry.origin_W + geometry.field[:, None] * geometry.directions_W
    vertices = np.vstack([geometry.origin_W, ends]).T
    m = len(ends)
    faces = [[0, i, i + 1] for i in range(1, m)]
    spacing = np.arccos(np.clip(geometry.directions_W[0] @ geometry.directions_W[1], -1, 1)) \
        if m > 1 else 0.0
    if m > 2 and (m + 0.5) * spacing >= 2 * math.pi:
        faces.append([0, m, 1])
    return vertices, np.asarray(faces, dtype=np.int32).T.copy(order="F")


def _unit_shape(kind: str):
    return {"box": Box(1.0, 1.0, 1.0), "cylinder": Cylinder(1.0, 1.0), "sphere": Sphere(1.0)}[kind]


def _show_state(animation, frame: int, path: str, state: CapState) -> None:
    """At `frame`, shows the copy `path/<state>` of an object drawn once per CapState (its colour)
    and hides the others."""
    for state_ in CapState:
        animation.SetProperty(frame, f"{path}/{state_.value}", "visible", state_ == state)


def _place(animation, frame: int, path: str, part: HullPart) -> None:
    animation.SetTransform(frame, path, part.X_WP)
    animation.SetProperty(frame, path, "scale", list(part.scale))


def write_replay(run: ScrewingRun, setup, path, *, fps: float = DEFAULT_FPS,
                 meshcat: Meshcat | None = None) -> Path:
    """Writes the run's replay page to `path` (see the module docstring); returns the path."""
    if run.worker_positions is None:
        raise ValueError(f"{run.method.name} seed {run.seed}: a replay needs the workers' logged "
                         "positions (ScrewingRun.worker_positions; a run with the truth blocks "
                         "in the loop and a kinematic worker has none)")
    meshcat = meshcat or Meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    t_worker, q_worker = run.worker_positions
    scene = _Scene(setup, worker_count=len(setup.mannequin.instances), meshcat=meshcat, fps=fps)
    if q_worker.shape[0] != scene.human_positions:
        raise ValueError(f"the logged worker positions have {q_worker.shape[0]} rows, the "
                         f"replay's workers {scene.human_positions}")
    times, rate, frames = replay_frames(run, setup, fps)
    t_state, state = run.logs["iiwa_state"]
    n = scene.robot_positions
    q_robot = held(times, t_state, state[:n])
    q_human = held(times, t_worker, q_worker)
    # The hull the loop saw: the robot's state T_r before each frame.
    latency = setup.scenario.safety.robot_state_latency
    q_hull = held(np.maximum(times - latency, 0.0), t_state, state[:n])
    hull = ProtectiveHull(setup.robot_model, setup.spheres,
                          margin=setup.scenario.safety.hull_margin)
    hull_context = hull.CreateDefaultContext()
    hull_type = setup.scenario.safety.hull
    hull_port = hull.GetOutputPort("hull" if hull_type == "cuboid" else "capsules")

    def hull_at(k: int):
        hull.get_input_port().FixValue(hull_context, q_hull[:, k])
        return hull_port.Eval(hull_context)
    draw_envelope = run.protective_distance is not None
    draw_field = run.method.kind is SafetyKind.SCANNER
    if draw_field:
        vertices, faces = field_mesh(scanner_geometry(setup, setup.scenario))
        for state_ in CapState:
            meshcat.SetTriangleMesh(f"{FIELD_PATH}/{state_.value}", vertices, faces,
                                    Rgba(*STATE_RGBA[state_]))
    for part in hull_parts(hull_type, hull_at(0)):
        shape = _unit_shape(part.kind)
        meshcat.SetObject(f"{HULL_PATH}/{part.name}", shape, _HULL_RGBA)
        for state_ in CapState if draw_envelope else ():
            meshcat.SetObject(f"{ENVELOPE_PATH}/{part.name}/{state_.value}", shape,
                              Rgba(*STATE_RGBA[state_]))
    animation = scene.visualizer.StartRecording(set_transforms_while_recording=False)
    for k, t in enumerate(times):
        scene.publish(float(t) + _FRAME_EPSILON, q_robot[:, k], q_human[:, k])
        value = hull_at(k)
        for part in hull_parts(hull_type, value):
            _place(animation, k, f"{HULL_PATH}/{part.name}", part)
        frame = frames[k]
        if draw_field:
            _show_state(animation, k, FIELD_PATH, frame.state)
        if not draw_envelope:
            continue
        s_p = frame.s_p if math.isfinite(frame.s_p) else run.protective_distance
        for part in hull_parts(hull_type, value, s_p):
            _place(animation, k, f"{ENVELOPE_PATH}/{part.name}", part)
            _show_state(animation, k, f"{ENVELOPE_PATH}/{part.name}", frame.state)
    scene.visualizer.StopRecording()
    scene.visualizer.PublishRecording()
    meshcat.SetCameraPose(_CAMERA_IN_WORLD, _TARGET_IN_WORLD)
    title = f"{run.method.title}, seed {run.seed}"
    page = add_overlay(meshcat.StaticHtml(),
                       overlay_html(title, frames, rate, key="S_p envelope" if draw_envelope
                                    else "protective field" if draw_field else None))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page)
    return path




def replay_name(run: ScrewingRun) -> str:
    """The file name of a run's replay: `<approach>_seed<seed>.html`, beside its CSV's name."""
    return f"{run.method.name}_seed{run.seed}.html"


def write_replays(runs, setup, folder, *, fps: float = DEFAULT_FPS) -> list[Path]:
    """Writes each run's replay (`write_replay`) into `folder` as `replay_name(run)`, with one
    Meshcat server for all."""
    meshcat = Meshcat()
    return [write_replay(run, setup, Path(folder) / replay_name(run), fps=fps, meshcat=meshcat)
            for run in runs]
