"""The HRSF on a real camera's frames: a RealSense source (or any source with a camera's image ports)
feeding the study's `Perception`, presence tracking, SSM per region and the limiter, against a
robot posture (fixed, or played back from a joint-state log).

    image source ──color_image──▶ perception ──body_points──▶ presence_tracker ──▶ separation_monitor
                 ──depth_image──▶     ▲ hull                                           │ violation
    robot_position ──▶ protective_hull ┘──────────────────────────────────────▶ velocity_limiter ──▶

The chain downstream of the perception is the study's own (`approach_hrsf.add_hrsf_chain`), with the
S_p terms of the network approach of the method (`ssm_terms`, its measured preset) in the study's
scenario, the camera's pose and intrinsics replaced by the real camera's (`camera_setup`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake import ssm
from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.mutations import NO_MUTATION
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.methods import Method
from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.timing import network_sensing
from hrsf_drake.diagrams.approach_base import ApproachInputs, ApproachParts
from hrsf_drake.diagrams.approach_hrsf import add_hrsf_chain
from hrsf_drake.diagrams.study_setup import StudySetup, method_preset
from hrsf_drake.systems.log_playback import LogPlayback
from hrsf_drake.systems.perception import Perception
from hrsf_drake.systems.protective_hull import ProtectiveHull


def camera_setup(setup: StudySetup, intrinsics: CameraIntrinsics, X_WC: RigidTransform,
                 fps: float) -> StudySetup:
    """The study's setup with the real camera: its pose X_WC (for C, the monitored area and the 3D
    extraction) and its intrinsics and rate in the scenario's camera (one focal length: the smaller
    of fx and fy, which makes C the larger). The caller's setup is not changed."""
    scenario = setup.scenario
    camera = dataclasses.replace(
        scenario.perception.camera, width=intrinsics.width, height=intrinsics.height,
        fps=float(fps), focal=min(intrinsics.fx, intrinsics.fy), center_x=intrinsics.cx,
        center_y=intrinsics.cy, label=False)
    camera.validate()
    perception = dataclasses.replace(scenario.perception, camera=camera)
    return dataclasses.replace(setup, scenario=dataclasses.replace(scenario, perception=perception),
                               X_WC=X_WC)


def network_method(method: Method | str) -> SafetyMethod:
    """The study's network approach of a perception method (its S_p terms: the measured preset)."""
    method = Method.parse(method) if isinstance(method, str) else method
    return SafetyMethod(method.value, SafetyKind.MODEL, method, title=f"{method.title} (network)")


@dataclasses.dataclass
class RealSenseDiagram:
    diagram: object
    source: LeafSystem
    perception: Perception
    parts: ApproachParts
    robot_log: LogPlayback | None
    frame_period: float
    latency: float  # s, the perception's configured processing time

    def simulator(self, joint_log: tuple[np.ndarray, np.ndarray] | None = None) -> Simulator:
        """A Simulator of a new Context, the joint-state log set where the robot plays one back;
        initialized (the source has read its first frame)."""
        simulator = Simulator(self.diagram)
        if self.robot_log is not None:
            if joint_log is None:
                raise ValueError("this diagram plays back a joint-state log: pass joint_log")
            self.robot_log.set_log(self.robot_log.GetMyMutableContextFromRoot(
                simulator.get_mutable_context()), *joint_log)
        simulator.Initialize()
        return simulator


def build_realsense_diagram(setup: StudySetup, method: Method | str, source: LeafSystem, *,
                            intrinsics: CameraIntrinsics, X_WC: RigidTransform, fps: float,
                            posture: np.ndarray | None = None, latency: float | None = None,
                            weights=None, threads: int = 2, backend: str = "auto",
                            runner: PerceptionMethod | None = None) -> RealSenseDiagram:
    """The Diagram above. `setup` is the study's (`prepare_study`); `source` has the ports
    ``color_image`` and ``depth_image`` (`RealSenseSource`, or `ImagePlayback` for frames fed
    directly); `posture` (the robot's joint positions) fixes the robot, None plays back a joint
    log (`RealSenseDiagram.simulator(joint_log)`). The perception processes every frame: its
    latency is configured (`latency`, default half a frame period; the real inference time is in
    each output's timings), while S_h takes the method's measured t_Lat-Max, as the study's
    network approach does. `runner`: a loaded PerceptionMethod to reuse (else one is made)."""
    method = Method.parse(method) if isinstance(method, str) else method
    if setup.scenario.safety.directed_speeds:
        raise ValueError("safety.directed_speeds needs the robot's path state, which a real "
                         "camera's run has not: set it false")
    setup = camera_setup(setup, intrinsics, X_WC, fps)
    scenario = setup.scenario
    period = 1.0 / fps
    latency = 0.5 * period if latency is None else float(latency)
    if not 0 <= latency <= period:
        raise ValueError(f"latency must be in [0, {period:.4f}] s (one frame period) so that "
                         f"every frame is processed, got {latency}")
    builder = DiagramBuilder()
    builder.AddNamedSystem("camera", source)
    n = setup.robot_model.plant.num_positions(setup.robot_model.model.robot)
    robot_log = None
    if posture is not None:
        posture = np.asarray(posture, dtype=float)
        if posture.shape != (n,):
            raise ValueError(f"posture needs {n} joint positions, got {posture.shape}")
        q_source = builder.AddNamedSystem("robot_position", ConstantVectorSource(posture))
    else:
        q_source = robot_log = builder.AddNamedSystem("robot_position", LogPlayback(n))
    hull = builder.AddNamedSystem("protective_hull", ProtectiveHull(
        setup.robot_model, setup.spheres, margin=scenario.safety.hull_margin))
    builder.Connect(q_source.get_output_port(), hull.get_input_port())
    if runner is None:
        runner = PerceptionMethod(method, intrinsics, X_WC, weights=weights, threads=threads,
                                  backend=backend)
    elif runner.intrinsics != intrinsics or runner.method is not method:
        raise ValueError("runner: another method or camera than the diagram's")
    perception = builder.AddNamedSystem("perception", Perception(
        runner, frame_period=period, latency=latency, t_cap=0.0))
    builder.Connect(source.GetOutputPort("color_image"), perception.GetInputPort("color_image"))
    builder.Connect(source.GetOutputPort("depth_image"), perception.GetInputPort("depth_image"))
    safety_method = network_method(method)
    preset = method_preset(safety_method, scenario)
    sensing = network_sensing(preset.max_latency, plc_delay=scenario.safety.plc_delay,
                              frame_period=period)
    parts = add_hrsf_chain(ApproachInputs(
        builder=builder, setup=setup, method=safety_method, seed=0, robot=None, hull=hull,
        human_position=None, mutation=NO_MUTATION, monitored_area=None), perception, sensing,
        preset)
    parts.systems["hull"] = hull
    return RealSenseDiagram(builder.Build(), source, perception, parts, robot_log, period,
                            latency)


@dataclasses.dataclass(frozen=True)
class FrameRecord:
    """What the safety logic made of one camera frame, at the frame's release time."""

    index: int
    capture_time: float  # s, the frame time (simulation)
    image_time: float  # s, the source's capture time of the frame (NaN without a frame)
    status: str  # the perception's PerceptionStatus name (FAILED for an unusable frame)
    message: str  # why it failed
    points: tuple  # (region name or "whole_body", p_W (3,), depth m, confidence) per point
    tracked_status: str  # the status after the presence tracker
    separation: np.ndarray  # (13,) m per slot (inf: not seen; NaN: untrusted frame)
    terms: dict  # S_p term name (s_h, ..., z_r, s_p) -> (13,) m per slot
    violation: np.ndarray  # (13,)
    speed_cap: float  # m/s
    limiting_slot: int
    fail_safe: int  # velocity_limiter.FailSafe code
    timings: dict  # the perception's stage times (s): t_alg, t_3d
    color: np.ndarray | None = None  # the frame's colour image, where `keep_color` asked for it


def run_frames(rs: RealSenseDiagram, simulator: Simulator, count: int | None = None, *,
               keep_color=None) -> list[FrameRecord]:
    """Advances `simulator` (from `rs.simulator()`) over `count` frames (None: until the source
    has no more, `RealSenseSource.ended`) and records each at its release time (frame time + the
    perception's latency). `keep_color(k)` True keeps frame k's colour image in its record."""
    root = simulator.get_mutable_context()
    systems = rs.parts.systems
    monitor, limiter, tracker = (systems["separation_monitor"], systems["limiter"],
                                 systems["presence_tracker"])
    contexts = {name: system.GetMyContextFromRoot(root) for name, system in (
        ("monitor", monitor), ("limiter", limiter), ("tracker", tracker),
        ("perception", rs.perception), ("source", rs.source))}
    records = []
    start = root.get_time()
    ended = getattr(rs.source, "ended", None)
    if count is None and ended is None:
        raise ValueError("count None needs a source that knows its end (RealSenseSource)")
    k = 0
    while count is None or k < count:
        t = start + k * rs.frame_period
        simulator.AdvanceTo(t)
        if ended is not None and ended(contexts["source"]):
            break
        image_time = np.nan
        if rs.source.HasOutputPort("image_time"):
            image_time = float(rs.source.GetOutputPort("image_time").Eval(contexts["source"])[0])
        color = None
        if keep_color is not None and keep_color(k):
            try:
                color = rs.source.GetOutputPort("color_image").Eval(
                    contexts["source"]).data[:, :, :3].copy()
            except Exception:  # noqa: BLE001 - an unusable frame has no image to keep
                color = None
        simulator.AdvanceTo(t + rs.latency)
        raw = rs.perception.GetOutputPort("body_points").Eval(contexts["perception"])
        tracked = tracker.GetOutputPort("body_points").Eval(contexts["tracker"])
        cap, slot, code = limiter.decide(contexts["limiter"])

        def vector(name):
            return np.array(monitor.GetOutputPort(name).Eval(contexts["monitor"]), dtype=float)

        records.append(FrameRecord(
            index=k, capture_time=t, image_time=image_time,
            status="NONE" if raw is None else raw.status.name,
            message="" if raw is None else raw.message,
            points=() if raw is None else tuple(
                (p.region.value if p.region is not None else "whole_body",
                 np.asarray(p.p_W, float), float(p.depth), float(p.confidence))
                for p in raw.points),
            tracked_status="NONE" if tracked is None else tracked.status.name,
            separation=vector("separation"),
            terms={name: vector(name) for name in ssm.TERM_NAMES}
            | {"s_p": vector("protective_distance")},
            violation=vector("violation"), speed_cap=float(cap), limiting_slot=int(slot),
            fail_safe=int(code), timings={} if raw is None else dict(raw.timings), color=color))
        k += 1
    return records
