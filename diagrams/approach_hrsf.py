"""The HRSF approaches: perception of the body parts, presence tracking, SSM per region, the limiter.

    perception ──body points──▶ PresenceTracker ──▶ SeparationMonitor ──violation──▶ VelocityLimiter
        ▲ hull                                          ▲ hull, capsules                  │ speed_cap

Two kinds share the chain: `oracle_<method>` (ground-truth perception standing in for one of the
paper's four methods, its latency and error from the method's preset) and `<method>` (the project's
trained network in the loop, on the images of the simulated RGB-D camera).
"""

from __future__ import annotations

import math

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from hrsf_drake import ssm
from hrsf_drake.perception.methods import PAPER_METHODS, Method, MethodPreset
from hrsf_drake.presence import default_exit_margin
from hrsf_drake.safety_methods import ORACLE_PREFIX, SafetyKind, SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.diagrams.approach_base import Approach, ApproachInputs, ApproachParts
from hrsf_drake.diagrams.camera import add_camera
from hrsf_drake.diagrams.cell_coverage import camera_area, camera_presence_area
from hrsf_drake.diagrams.perception import add_perception
from hrsf_drake.diagrams.robot_station import RobotPlant
from hrsf_drake.diagrams.ssm_terms import error_distribution, path_cuboids, ssm_terms
from hrsf_drake.diagrams.study_setup import method_preset
from hrsf_drake.systems.oracle_perception import CameraView, OracleErrorModel, OraclePerception
from hrsf_drake.systems.presence_tracker import PresenceTracker
from hrsf_drake.systems.region_swap import RegionSwap
from hrsf_drake.systems.separation_monitor import SeparationMonitor
from hrsf_drake.systems.velocity_limiter import VelocityLimiter
from hrsf_drake.timing import network_sensing, oracle_processing_time, perception_timing


def _add_oracle_perception(inputs: ApproachInputs, preset: MethodPreset):
    """The ground-truth perception of the method; returns it and its worst-case sensing latency."""
    builder, setup, scenario = inputs.builder, inputs.setup, inputs.scenario
    fov = scenario.perception.fov_radians()
    perception = builder.AddNamedSystem("perception", OraclePerception(
        method=inputs.method.perception, mannequin=setup.mannequin,
        camera=CameraView(setup.X_WC, fov[0], fov[1], scenario.perception.camera.depth_max),
        frame_period=1.0 / scenario.perception.fps,
        processing_time=oracle_processing_time(preset.max_latency, scenario.safety.plc_delay),
        error=OracleErrorModel(error_distribution(inputs.method, preset, scenario),
                               scenario.perception.dropout_probability),
        seed=inputs.seed, surface_spacing=scenario.perception.surface_spacing,
        stall=scenario.perception.stall_window))
    builder.Connect(inputs.human_position, perception.GetInputPort("human_position"))
    return perception, perception.worst_case_latency()


def _add_network_perception(builder: DiagramBuilder, robot: RobotPlant, method: SafetyMethod,
                            preset: MethodPreset, scenario: Scenario):
    """The RGB-D camera on the cell's mount and the method's trained network on its images, with
    the known-scene filter on the robot and the cell. Returns the Perception system, the camera and
    the worst-case sensing latency: the measured preset's t_Lat-Max without
    t_Adj (a frame that takes longer reaches the limiter stale and gives the restrictive speed)."""
    config = scenario.perception
    camera = add_camera(builder, robot.plant, robot.scene_graph, config.camera)
    perception = add_perception(builder, robot.plant, camera, method.perception,
                                latency=config.model_latency, threads=config.threads,
                                backend=config.backend,
                                known=(robot.model.robot, robot.model.cell), name="perception",
                                stall=config.stall_window)
    if config.model_latency is not None:
        return perception, camera, perception.worst_case_latency()
    return perception, camera, network_sensing(preset.max_latency,
                                               plc_delay=scenario.safety.plc_delay,
                                               frame_period=1.0 / config.fps)


def describe_network_inference(systems: dict) -> str | None:
    """"<backend> inference, <renderer> renderer" of a network approach's systems (`ApproachParts.
    systems`: its perception and camera), None for an approach without a network."""
    camera, perception = systems.get("camera"), systems.get("perception")
    runner = getattr(perception, "runner", None)
    if camera is None or runner is None:
        return None
    return f"{runner.detector.backend} inference, {camera.renderer_name} renderer"


def add_hrsf_chain(inputs: ApproachInputs, perception, sensing: float,
                   preset: MethodPreset) -> ApproachParts:
    """Everything downstream of a perception system: presence, SSM per region, the limiter."""
    builder, setup, method, mutation = inputs.builder, inputs.setup, inputs.method, inputs.mutation
    scenario = inputs.scenario
    safety = scenario.safety
    period = safety.control_period
    hull = inputs.hull
    builder.Connect(hull.GetOutputPort("hull"), perception.GetInputPort("hull"))
    timing = perception_timing(sensing, plc_delay=safety.plc_delay, control_period=period,
                               stopping_time=setup.stopping_time)
    terms = ssm_terms(setup, method, preset, timing)
    ssm_parameters = terms.parameters
    # "Nobody in view" is taken as nobody there only as the presence tracker allows.
    monitored_area = inputs.monitored_area
    if monitored_area is None:
        monitored_area = camera_presence_area(setup, method.name, ssm_parameters)
    exit_margin = safety.presence_exit_margin
    if exit_margin is None:  # frames are captured every (sensing - processing) s at most
        z_d = max(ssm_parameters.human_uncertainty)
        exit_margin = default_exit_margin(sensing - (perception.processing_time or 0.0), z_d)
        if mutation.liberal_exit:
            exit_margin += 2 * z_d
    tracker = builder.AddNamedSystem("presence_tracker", PresenceTracker(
        monitored_area, period=period, exit_margin=exit_margin))
    body_points = perception.GetOutputPort("body_points")
    if mutation.swapped_regions is not None:
        swap = builder.AddNamedSystem("mutation_region_swap",
                                      RegionSwap(*mutation.swapped_regions))
        builder.Connect(body_points, swap.get_input_port())
        body_points = swap.get_output_port()
    builder.Connect(body_points, tracker.get_input_port())
    if not mutation.no_person_clear:
        body_points = tracker.GetOutputPort("body_points")
    directed = path_cuboids(setup) if safety.directed_speeds else None
    monitor = builder.AddNamedSystem("separation_monitor", SeparationMonitor(
        ssm_parameters, hull_type=safety.hull, term_factors=mutation.factors, directed=directed))
    if directed is not None:
        builder.Connect(inputs.path_state, monitor.GetInputPort("path_state"))
    builder.Connect(body_points, monitor.GetInputPort("body_points"))
    builder.Connect(hull.GetOutputPort("hull"), monitor.GetInputPort("hull"))
    builder.Connect(hull.GetOutputPort("capsules"), monitor.GetInputPort("capsules"))
    limiter = builder.AddNamedSystem("velocity_limiter", VelocityLimiter(
        setup.preset, full_speed=safety.full_speed,
        max_age=math.inf if mutation.accept_stale else timing.staleness_budget))
    builder.Connect(body_points, limiter.GetInputPort("body_points"))
    builder.Connect(monitor.GetOutputPort("violation"), limiter.GetInputPort("violation"))
    logs = {}
    log_period = scenario.simulation.log_period
    for name, port in (("limiting_slot", limiter.GetOutputPort("limiting_slot")),
                       ("presence_track", tracker.GetOutputPort("track")),
                       ("fail_safe", limiter.GetOutputPort("fail_safe")),
                       ("min_separation", monitor.GetOutputPort("min_separation")),
                       ("separation", monitor.GetOutputPort("separation")),
                       ("protective_distance", monitor.GetOutputPort("protective_distance")),
                       *((name, monitor.GetOutputPort(name)) for name in ssm.TERM_NAMES)):
        logs[name] = LogVectorOutput(port, builder, log_period)
    return ApproachParts(
        speed_cap=limiter.GetOutputPort("speed_cap"), timing=timing,
        max_latency=preset.max_latency, ssm_parameters=ssm_parameters,
        systems={"ssm_terms": terms, "perception": perception, "separation_monitor": monitor,
                 "limiter": limiter, "presence_tracker": tracker}, logs=logs)


class _CameraApproach(Approach):
    """The HRSF on the cell's camera: coverage of the camera's view; the sensor's declared worst
    case is the method's t_Lat-Max from its preset table (t_Adj included)."""

    in_default_study = True

    def monitored_area(self, setup, parts):
        return camera_area(setup)

    def declared_sensing(self, method: SafetyMethod, scenario: Scenario) -> float:
        return method_preset(method, scenario).max_latency


class OracleApproach(_CameraApproach):
    """`oracle_<method>`: ground-truth perception with the method's latency and errors (the paper's
    four methods: a real-world method's oracle would be its paper method's)."""

    kind = SafetyKind.ORACLE

    def methods(self):
        return tuple(SafetyMethod(f"{ORACLE_PREFIX}{m.value}", self.kind, m,
                                  title=f"{m.title} (oracle)") for m in PAPER_METHODS)

    def add(self, inputs: ApproachInputs) -> ApproachParts:
        preset = method_preset(inputs.method, inputs.scenario)
        perception, sensing = _add_oracle_perception(inputs, preset)
        parts = add_hrsf_chain(inputs, perception, sensing, preset)
        parts.seeded.append(perception)
        return parts


class NetworkApproach(_CameraApproach):
    """`<method>`: the project's trained network, or a real-world pretrained model
    (`realworld_<method>`), in the loop on the rendered camera images."""

    kind = SafetyKind.MODEL
    in_default_study = False  # slower: every frame is rendered and inferred
    renders_worker = True

    def methods(self):
        return tuple(SafetyMethod(m.value, self.kind, m, title=f"{m.title} (network)")
                     for m in Method)

    def add(self, inputs: ApproachInputs) -> ApproachParts:
        preset = method_preset(inputs.method, inputs.scenario)
        perception, camera, sensing = _add_network_perception(
            inputs.builder, inputs.robot, inputs.method, preset, inputs.scenario)
        parts = add_hrsf_chain(inputs, perception, sensing, preset)
        parts.systems["camera"] = camera
        return parts
