"""The Diagram of one contact experiment: the iiwa drives its tool into a body-region specimen.

    path_motion (q, v) ──▶ iiwa_controller ──▶ plant (iiwa + cell + specimen) ──┬─ contact_results ──▶ contact_monitor
    path_motion (q̈) ─────▶       ▲                    │ generalized_contact_forces(iiwa)
           ▲                     └────── state ───────┘                    │
           └────────── stop ◀── torque_stop ◀─────────────────────────────┘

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

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import ContactModel, DiscreteContactApproximation
from pydrake.systems.framework import Diagram, DiagramBuilder

from hrsf_drake import contact_experiment as cx
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_study import ContactStudyConfig
from hrsf_drake.diagrams.robot_station import (
    JointController, RobotPlant, add_joint_controller, add_robot_plant)
from hrsf_drake.iso15066 import Contact
from hrsf_drake.line_path import LinePath, TrapezoidProfile
from hrsf_drake.systems.contact_monitor import ContactMonitor
from hrsf_drake.systems.path_motion import StoppablePathMotion
from hrsf_drake.systems.torque_stop import ExternalTorqueStop

# Start at least this far (m) before the contact beyond the approach's ramp and cruise.
START_MARGIN = 0.001


@dataclasses.dataclass(frozen=True)
class ExperimentRun:
    """What distinguishes one run of an experiment."""

    region: BodyRegion
    contact: Contact
    speed: float  # commanded TCP speed, m/s
    time_step: float  # s
    p_WC: np.ndarray  # nominal contact point on the path's line, m
    lateral_offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # m
    start_phase: float = 0.0  # in [0, 1): extra approach distance, in safety periods at speed


@dataclasses.dataclass
class ContactExperimentDiagram:
    diagram: Diagram
    robot: RobotPlant
    control: JointController
    specimen: cx.Specimen
    motion: StoppablePathMotion
    torque_stop: ExternalTorqueStop
    monitor: ContactMonitor
    profile: TrapezoidProfile
    contact_time: float  # s, when the nominal reference reaches the contact point
    q_start: np.ndarray  # the iiwa's initial joint positions


def approach_distance(config: ContactStudyConfig, speed: float, start_phase: float = 0.0) -> float:
    """How far before the contact point (m) the approach starts: the ramp to `speed`, the cruise,
    the start phase and a margin."""
    ramp = speed ** 2 / (2.0 * config.approach_acceleration)
    return (ramp + speed * config.cruise_time + start_phase * speed * config.safety_period
            + START_MARGIN)


def lateral_basis(u_W) -> np.ndarray:
    """Two unit vectors (columns) perpendicular to `u_W`."""
    R = RotationMatrix.MakeFromOneVector(np.asarray(u_W, dtype=float), 2).matrix()
    return R[:, :2]


def build_contact_experiment(config: ContactStudyConfig, path: LinePath,
                             run: ExperimentRun) -> ContactExperimentDiagram:
    """The Diagram of `run`: the iiwa following `path` (whose line passes through `run.p_WC`) at
    `run.speed` into the specimen of `run.region`, with the torque stop and the ContactMonitor."""
    builder = DiagramBuilder()
    robot_config = dataclasses.replace(config.robot, time_step=run.time_step)
    robot = add_robot_plant(builder, robot_config)
    plant, scene_graph, iiwa = robot.plant, robot.scene_graph, robot.model.iiwa
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
    probe_id = cx.add_contact_probe(plant, scene_graph, iiwa,
                                    contact_area_cm2=config.probe_area_cm2)
    u_W = path.direction
    p_WC = np.asarray(run.p_WC, dtype=float) + lateral_basis(u_W) @ np.asarray(run.lateral_offset)
    specimen = cx.add_specimen(plant, run.region, run.contact, p_WC=p_WC, u_W=u_W,
                               contact_area_cm2=config.probe_area_cm2)
    specimen_body = plant.GetBodyByName(specimen.body_name)
    cell_bodies = cx.instance_bodies(plant, robot.model.cell)
    robot_bodies = cx.instance_bodies(plant, iiwa)
    cx.exclude_collisions(plant, scene_graph, robot_bodies, cell_bodies)
    cx.exclude_collisions(plant, scene_graph, [specimen_body], cell_bodies)
    # Only the probe touches the specimen (the rest of the arm and tool is far behind it).
    inspector = scene_graph.model_inspector()
    robot_geometries = [g for body in robot_bodies for g in inspector.GetGeometries(
        plant.GetBodyFrameIdOrThrow(body.index()), Role.kProximity)]
    scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet([g for g in robot_geometries if g != probe_id]),
        GeometrySet(specimen.geometry_id)))
    plant.Finalize()

    control = add_joint_controller(builder, robot, robot_config)
    s_contact = path.s_of_point(run.p_WC)
    s_start = s_contact - approach_distance(config, run.speed, run.start_phase)
    s_end = min(s_contact + config.overtravel, path.length)
    if s_start < 0:
        raise ValueError(f"the path starts {s_contact:.3f} m before the contact; the approach at "
                         f"{run.speed} m/s needs {s_contact - s_start:.3f} m")
    profile = TrapezoidProfile(s_start, s_end, run.speed, config.approach_acceleration)
    motion = builder.AddNamedSystem("path_motion", StoppablePathMotion(
        path, profile, period=config.safety_period, stop_deceleration=config.stop_deceleration))
    builder.Connect(motion.GetOutputPort("desired_state"),
                    control.controller.get_input_port_desired_state())
    builder.Connect(motion.GetOutputPort("desired_acceleration"),
                    control.controller.get_input_port_desired_acceleration())
    torque_stop = builder.AddNamedSystem("torque_stop", ExternalTorqueStop(
        plant.num_velocities(iiwa), config.torque_limit, config.safety_period))
    builder.Connect(plant.get_generalized_contact_forces_output_port(iiwa),
                    torque_stop.GetInputPort("external_torque"))
    builder.Connect(torque_stop.GetOutputPort("stop"), motion.GetInputPort("stop"))

    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(
        {specimen.geometry_id: run.region}, run.time_step, partners=[probe_id]))
    builder.Connect(plant.get_contact_results_output_port(),
                    monitor.GetInputPort("contact_results"))
    diagram = builder.Build()
    diagram.set_name(f"contact_experiment_{run.contact.value}_{run.region.value}")
    return ContactExperimentDiagram(
        diagram=diagram, robot=robot, control=control, specimen=specimen, motion=motion,
        torque_stop=torque_stop, monitor=monitor, profile=profile,
        contact_time=profile.time_at(s_contact), q_start=path.q(s_start))
