"""The physical worker's part of the screwing Diagram: the PD-driven mannequin in the robot's plant
following its script, the robot's collision stop and its reaction, and the contact monitor.

    HumanMotion ──human_state──▶ human_desired_state ──▶ plant (mannequin's desired state)
    plant ──generalized_contact_forces (robot)──▶ ExternalTorqueStop ──stop──▶ CollisionReaction
    plant ──generalized_contact_forces, state (robot)──▶ CollisionReaction
    TrajectoryTimeScaler ──desired_state, desired_acceleration──▶ CollisionReaction ──▶ controller
    plant ──contact_results──▶ ContactMonitor

`hrsf_screwing.build_hrsf_screwing_diagram` calls these where `human.physical` is set.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import Role
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from hrsf_drake import iso15066
from hrsf_drake.adversary_scripts import worker_scripts
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.laser_scanner import bounding_radius
from hrsf_drake.physical_mannequin import PhysicalMannequin
from hrsf_drake.scenario import Scenario
from hrsf_drake.scene_geometry import instance_geometries
from hrsf_drake.diagrams.robot_station import JointController, RobotPlant
from hrsf_drake.systems.contact_monitor import ContactAttribution, ContactMonitor
from hrsf_drake.systems.external_torque_stop import ExternalTorqueStop
from hrsf_drake.systems.human_motion import HumanMotion, mannequin_position_order
from hrsf_drake.systems.collision_reaction import CollisionReaction
from hrsf_drake.systems.trajectory_time_scaler import TrajectoryTimeScaler


def _actuator_order(plant: MultibodyPlant, physical: PhysicalMannequin) -> np.ndarray:
    """The matrix that maps the mannequin instance's [q; v] to its desired-state port's order."""
    n = plant.num_positions(physical.instance)
    global_of_local = plant.GetPositionsFromArray(
        physical.instance, np.arange(plant.num_positions(), dtype=float)).astype(int)
    local = {g: i for i, g in enumerate(global_of_local)}
    P = np.zeros((2 * len(physical.joint_names), 2 * n))
    for row, name in enumerate(physical.joint_names):
        joint = plant.GetJointByName(name, physical.instance)
        i = local[joint.position_start()]
        P[row, i] = 1.0
        P[len(physical.joint_names) + row, n + i] = 1.0
    return P


@dataclasses.dataclass
class PhysicalWorker:
    human_motion: HumanMotion
    position: OutputPort  # the mannequin's true joint positions (contacts push it off its script)


def add_physical_worker(builder: DiagramBuilder, scenario: Scenario, seed: int,
                        plant: MultibodyPlant, physical: PhysicalMannequin) -> PhysicalWorker:
    """The worker's script driving the mannequin's PD actuators (their desired state)."""
    human = physical.instance
    (script,) = worker_scripts(scenario.human, seed, duration=scenario.simulation.max_time)
    human_motion = builder.AddNamedSystem(
        "human_motion", HumanMotion(script, mannequin_position_order(plant, human),
                                    period=scenario.human.sample_period,
                                    reaction_delay=scenario.human.physical_reaction_delay,
                                    withdraw_time=scenario.human.physical_withdraw_time))
    n_human = plant.num_positions(human)
    to_actuators = builder.AddNamedSystem("human_desired_state", MatrixGain(
        _actuator_order(plant, physical)))
    builder.Connect(human_motion.GetOutputPort("human_state"), to_actuators.get_input_port())
    builder.Connect(to_actuators.get_output_port(), plant.get_desired_state_input_port(human))
    split = builder.AddNamedSystem("human_state_split", Demultiplexer([n_human, n_human]))
    builder.Connect(plant.get_state_output_port(human), split.get_input_port())
    return PhysicalWorker(human_motion=human_motion, position=split.get_output_port(0))


@dataclasses.dataclass
class CollisionReactionParts:
    stop: ExternalTorqueStop
    reaction: CollisionReaction


def robot_reach(robot: RobotPlant) -> float:
    """An upper bound (m) of the distance from any of the robot's joint axes to any point of its
    proximity geometry outboard of that joint, in every configuration: along the kinematic tree,
    the fixed offsets from each body's inboard joint point to its child joints' points, plus the
    farthest geometry point of a body (bounding spheres) from its inboard joint point."""
    plant, inspector = robot.plant, robot.scene_graph.model_inspector()
    children: dict[int, list] = {}
    for index in plant.GetJointIndices(robot.model.robot):
        joint = plant.get_joint(index)
        children.setdefault(int(joint.parent_body().index()), []).append(joint)

    def reach_from(joint) -> float:
        """From the point of `joint` (its frame on the child body) to the farthest outboard point."""
        body = joint.child_body()
        p_BJ = joint.frame_on_child().GetFixedPoseInBodyFrame().translation()
        far = 0.0
        for g in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()),
                                         Role.kProximity):
            p_BG = inspector.GetPoseInFrame(g).translation()
            far = max(far, float(np.linalg.norm(p_BG - p_BJ))
                      + bounding_radius(inspector.GetShape(g)))
        for child in children.get(int(body.index()), []):
            p_BC = child.frame_on_parent().GetFixedPoseInBodyFrame().translation()
            far = max(far, float(np.linalg.norm(p_BC - p_BJ)) + reach_from(child))
        return far

    moving = [plant.get_joint(i) for i in plant.GetJointIndices(robot.model.robot)
              if plant.get_joint(i).num_velocities() > 0]
    if not moving:
        raise ValueError("the robot has no moving joint")
    return max(reach_from(joint) for joint in moving)


def add_collision_reaction(builder: DiagramBuilder, scenario: Scenario, robot: RobotPlant,
                           control: JointController, scaler: TrajectoryTimeScaler
                           ) -> CollisionReactionParts:
    """The robot's own collision stop (the paper's 20 Nm), then its reaction
    (`scenario.safety.collision_reaction`, hrsf_drake/collision_stop.py), between the path's
    reference and the joint controller."""
    n_robot = robot.plant.num_velocities(robot.model.robot)
    reaction_config = scenario.safety.collision_reaction
    if reaction_config.kind == "compliant_hold" and scenario.robot.ki != 0:
        raise ValueError(f"safety.collision_reaction.kind: compliant_hold needs robot.ki = 0 (the "
                         f"controller's integral term would stiffen the hold), got "
                         f"{scenario.robot.ki}")
    torque_stop = builder.AddNamedSystem("collision_stop", ExternalTorqueStop(
        n_robot, scenario.safety.collision_torque_limit, scenario.robot.time_step))
    external_torque = robot.plant.get_generalized_contact_forces_output_port(robot.model.robot)
    builder.Connect(external_torque, torque_stop.get_input_port())
    reaction = builder.AddNamedSystem("collision_reaction", CollisionReaction(
        n_robot, scenario.robot.time_step, reaction_config, kp=scenario.robot.kp,
        kd=scenario.robot.kd,
        reach=robot_reach(robot) if reaction_config.kind == "retract" else None))
    builder.Connect(scaler.GetOutputPort("desired_state"), reaction.GetInputPort("desired_state"))
    builder.Connect(scaler.GetOutputPort("desired_acceleration"),
                    reaction.GetInputPort("desired_acceleration"))
    builder.Connect(robot.plant.get_state_output_port(robot.model.robot),
                    reaction.GetInputPort("measured_state"))
    builder.Connect(torque_stop.GetOutputPort("stop"), reaction.GetInputPort("stop"))
    builder.Connect(external_torque, reaction.GetInputPort("external_torque"))
    builder.Connect(reaction.GetOutputPort("held_state"),
                    control.desired_state)
    builder.Connect(reaction.GetOutputPort("held_acceleration"),
                    control.desired_acceleration)
    return CollisionReactionParts(stop=torque_stop, reaction=reaction)


def add_contact_monitor(builder: DiagramBuilder, robot: RobotPlant, physical: PhysicalMannequin,
                        stop: OutputPort, human_motion: HumanMotion) -> ContactMonitor:
    """The force and pressure on each body region from the robot's contacts with the worker, and
    each contact's attribution (`contact_classes`): the bodies' velocities at the contact, the
    robot's collision stop (`stop`), the cell's geometries for clamping. A worker who reacts
    (`human.physical_reaction_delay`) feels the forces."""
    plant, inspector = robot.plant, robot.scene_graph.model_inspector()
    bodies = {g: int(plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index())
              for g in list(physical.geometry_regions) + list(physical.robot_geometries)}
    cell = tuple(instance_geometries(plant, inspector, robot.model.cell, Role.kProximity))
    robot_mass = iso15066.pfl_robot(robot.model.spec).effective_mass
    impacts = tuple(iso15066.impact_duration(region, robot_mass) for region in BodyRegion)
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(
        physical.geometry_regions, plant.time_step(), partners=physical.robot_geometries,
        attribution=ContactAttribution(bodies=bodies, cell_geometries=cell,
                                       impact_durations=impacts)))
    builder.Connect(plant.get_contact_results_output_port(),
                    monitor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), monitor.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    monitor.GetInputPort("body_spatial_velocities"))
    builder.Connect(stop, monitor.GetInputPort("stop"))
    builder.Connect(robot.scene_graph.get_query_output_port(),
                    monitor.GetInputPort("query_object"))
    if human_motion.HasInputPort("contact_force"):
        builder.Connect(monitor.GetOutputPort("contact_force"),
                        human_motion.GetInputPort("contact_force"))
    return monitor
