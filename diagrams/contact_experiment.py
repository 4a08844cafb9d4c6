"""The Diagram of one contact experiment: the iiwa drives its tool into a body-region specimen.

    path_motion (q, v, q̈) ──▶ iiwa_controller ──▶ plant (iiwa, cell, specimen) ─▶ contact_monitor
           ▲                         ▲                 │ │ contact_results
           │                         └──── state ──────┘ │
           └──── stop ◀── torque_stop ◀── generalized_contact_forces (iiwa)

The stop is the iiwa's collision stop as `config.collision_stop` describes it
(`hrsf_drake.collision_stop`): the contact torques through the detection filter, the 20 Nm
threshold, the reaction latency (ExternalTorqueStop), then a category 1 stop that brakes the
reference along the path at `stop_deceleration` (StoppablePathMotion), so the robot overtravels
into the region by the distance it needs to stand.

The plant is the simulation plant of the screwing cell (`robot_station.add_robot_plant`: the same
iiwa, tool and cell, driven by the same `InverseDynamicsController`), so the robot's mass that the
contact feels is the plant's own, in the pose of the contact, not the ISO simplification M/2 + m_L.
Discrete SAP with relaxation time 0 (`body_compliance`), hydroelastic contact with point fallback.
Only the tool's contact probe can touch the specimen: the robot and the specimen ignore the cell
(the clamping specimen's support is its weld), and the rest of the arm, far behind the probe,
ignores the specimen.
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role
from pydrake.multibody.plant import ContactModel, DiscreteContactApproximation
from pydrake.systems.framework import Diagram, DiagramBuilder

from hrsf_drake import contact_experiment as cx
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_study import ContactStudyConfig
from hrsf_drake.diagrams.robot_station import (
    JointController, RobotPlant, add_joint_controller, add_robot_plant)
from hrsf_drake.iso15066 import Contact
from hrsf_drake.line_path import LinePath, TrapezoidProfile
from hrsf_drake.scene_geometry import instance_geometries
from hrsf_drake.systems.contact_monitor import ContactMonitor
from hrsf_drake.systems.stoppable_path_motion import StoppablePathMotion
from hrsf_drake.systems.external_torque_stop import ExternalTorqueStop

# Start at least this far (m) before the contact beyond the approach's ramp and cruise.
START_MARGIN = 0.001


@dataclasses.dataclass
class ContactExperimentDiagram:
    """The Diagram of one region and experiment; `prepare_run` sets a run up in a context."""

    diagram: Diagram
    robot: RobotPlant
    control: JointController
    specimen: cx.Specimen
    motion: StoppablePathMotion
    torque_stop: ExternalTorqueStop
    monitor: ContactMonitor
    path: LinePath
    region: BodyRegion
    contact: Contact
    time_step: float  # s
    s_contact: float  # m, the arc length of the nominal contact point on the path


@dataclasses.dataclass(frozen=True)
class RunTiming:
    profile: TrapezoidProfile
    contact_time: float  # s, when the reference reaches the nominal contact point


def approach_distance(config: ContactStudyConfig, speed: float, start_phase: float = 0.0) -> float:
    """How far before the contact point (m) the approach starts: the ramp to `speed`, the cruise,
    the start phase and a margin."""
    ramp = speed ** 2 / (2.0 * config.approach_acceleration)
    return (ramp + speed * config.cruise_time + start_phase * speed * config.safety_period
            + START_MARGIN)


def build_contact_experiment(config: ContactStudyConfig, path: LinePath, *, region: BodyRegion,
                             contact: Contact, time_step: float,
                             p_WC) -> ContactExperimentDiagram:
    """The Diagram of the iiwa following `path` (whose line passes through the nominal contact
    point `p_WC`) into the specimen of `region` for `contact`, with the torque stop and the
    ContactMonitor. Speed, start and the specimen's sideways offset are set per context by
    `prepare_run`, so that one Diagram serves every run of the region and experiment."""
    builder = DiagramBuilder()
    robot_config = dataclasses.replace(config.robot, time_step=time_step)
    robot = add_robot_plant(builder, robot_config)
    plant, scene_graph, iiwa = robot.plant, robot.scene_graph, robot.model.robot
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
    probe_id = cx.add_contact_probe(plant, scene_graph, iiwa,
                                    contact_area_cm2=config.probe_area_cm2)
    specimen = cx.add_specimen(plant, region, contact, p_WC=p_WC, u_W=path.direction,
                               contact_area_cm2=config.probe_area_cm2)
    specimen_body = plant.GetBodyByName(specimen.body_name)
    cell_bodies = cx.instance_bodies(plant, robot.model.cell)
    robot_bodies = cx.instance_bodies(plant, iiwa)
    cx.exclude_collisions(plant, scene_graph, robot_bodies, cell_bodies)
    cx.exclude_collisions(plant, scene_graph, [specimen_body], cell_bodies)
    # Only the probe touches the specimen (the rest of the arm and tool is far behind it).
    inspector = scene_graph.model_inspector()
    robot_geometries = instance_geometries(plant, inspector, iiwa, Role.kProximity)
    scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet([g for g in robot_geometries if g != probe_id]),
        GeometrySet(specimen.geometry_id)))
    plant.Finalize()

    control = add_joint_controller(builder, robot, robot_config)
    s_contact = path.s_of_point(p_WC)
    default_profile = TrapezoidProfile(0.0, path.length, 0.1, config.approach_acceleration)
    motion = builder.AddNamedSystem("path_motion", StoppablePathMotion(
        path, default_profile, period=config.safety_period,
        stop_deceleration=config.collision_stop.stop_deceleration))
    builder.Connect(motion.GetOutputPort("desired_state"),
                    control.desired_state)
    builder.Connect(motion.GetOutputPort("desired_acceleration"),
                    control.desired_acceleration)
    stop = config.collision_stop
    torque_stop = builder.AddNamedSystem("torque_stop", ExternalTorqueStop(
        plant.num_velocities(iiwa), stop.torque_limit, config.safety_period,
        filter_time_constant=stop.filter_time_constant,
        detection_latency=stop.detection_latency))
    builder.Connect(plant.get_generalized_contact_forces_output_port(iiwa),
                    torque_stop.GetInputPort("external_torque"))
    builder.Connect(torque_stop.GetOutputPort("stop"), motion.GetInputPort("stop"))
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(
        {specimen.geometry_id: region}, time_step, partners=[probe_id]))
    builder.Connect(plant.get_contact_results_output_port(),
                    monitor.GetInputPort("contact_results"))
    diagram = builder.Build()
    diagram.set_name(f"contact_experiment_{contact.value}_{region.value}")
    return ContactExperimentDiagram(
        diagram=diagram, robot=robot, control=control, specimen=specimen, motion=motion,
        torque_stop=torque_stop, monitor=monitor, path=path, region=region, contact=contact,
        time_step=time_step, s_contact=s_contact)


def prepare_run(parts: ContactExperimentDiagram, root_context, config: ContactStudyConfig, *,
                speed: float, lateral_offset=(0.0, 0.0), start_phase: float = 0.0) -> RunTiming:
    """Sets up one run in a fresh Diagram context: the approach at `speed` (m/s) from rest,
    `start_phase` (in [0, 1)) safety periods further out, the specimen shifted sideways by
    `lateral_offset` (m), the robot at rest at the start of the approach."""
    s_start = parts.s_contact - approach_distance(config, speed, start_phase)
    s_end = min(parts.s_contact + config.overtravel, parts.path.length)
    if s_start < 0:
        raise ValueError(f"the path starts {parts.s_contact:.3f} m before the contact; the "
                         f"approach at {speed} m/s needs {parts.s_contact - s_start:.3f} m")
    profile = TrapezoidProfile(s_start, s_end, speed, config.approach_acceleration)
    parts.motion.set_profile(parts.motion.GetMyMutableContextFromRoot(root_context), profile)
    plant = parts.robot.plant
    plant_context = plant.GetMyMutableContextFromRoot(root_context)
    plant.SetPositions(plant_context, parts.robot.model.robot, parts.path.q(s_start))
    cx.set_specimen_offset(plant, plant_context, parts.specimen, lateral_offset)
    return RunTiming(profile=profile, contact_time=profile.time_at(parts.s_contact))
