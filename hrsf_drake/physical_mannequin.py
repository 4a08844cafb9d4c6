"""The compliant mannequin inside the robot's MultibodyPlant, so that the robot can touch it.

A mannequin in a separate plant (for rendering) cannot push back on the robot. For contact in the
loop (PFL contact in the screwing study), `add_physical_mannequin` puts the mannequin into the robot's own plant,
with each body region compliant as in `body_compliance` (Table A.3's k; hydroelastic against the
robot's rigid hydroelastic geometries), and drives every mannequin joint with a PD-controlled
joint actuator (`JointActuator.set_controller_gains`, implicit in SAP) that tracks the plant's
desired-state input port of the mannequin instance: a person holding the pose that the scenario's
human motion prescribes, who yields where a contact pushes harder than the actuators' effort
limits.

Wiring (the lead's screwing Diagram): feed `plant.get_desired_state_input_port(instance)` with
`desired_state(q, v)` of the mannequin's joint positions (for example from HumanMotion), connect
the plant's `contact_results` to a `ContactMonitor(mannequin.geometry_regions, plant.time_step(),
partners=mannequin.robot_geometries)`. The actuation input of the instance may stay unconnected.

Choices, all arguments:
- Gains per joint from the URDF effort limit: kp = effort / `saturation_error` (the actuator reaches
  its limit at 0.1 rad or 0.1 m of error), kd = kp * `damping_time`.
- Gravity is off for the mannequin by default: a standing person balances actively, which PD joints
  without a balance controller cannot; with gravity the PD joints sag by effort-limited amounts.
- The mannequin ignores the cell (floor, table, engine block): its posture is prescribed, and a
  foot on the floor or a thigh under the table would fight the actuators. Contacts with the robot
  stay. `hand_supports` names cell bodies that the hands do touch (rigid hydroelastic, like the
  robot): a hand resting on the engine block can be clamped there by the robot's tool. The hands
  then get skin's friction (`body_compliance.HAND_SUPPORT_FRICTION`, against the robot too): a
  frictionless hand squeezes out sideways from under the tool instead of being pinned.
- The plant uses SAP (implicit PD actuators need it); call before `Finalize()`.
- `stature` scales the mannequin (`mannequin_scaling`: lengths x s, masses x s^3); the effort
  limits, hence the gains, stay the URDF's (the worker's strength is `effort_scale`).

This module may use Drake but builds no Diagrams.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
from pydrake.geometry import GeometryId, Role, RoleAssign
from pydrake.multibody.plant import (
    ContactModel,
    DiscreteContactApproximation,
    MultibodyPlant,
)
from pydrake.multibody.tree import ModelInstanceIndex, PdControllerGains

from hrsf_drake import body_compliance, iso15066, mannequin, model_paths
from hrsf_drake.mannequin_scaling import REFERENCE_STATURE
from hrsf_drake.contact_experiment import exclude_collisions, instance_bodies
from hrsf_drake.body_regions import BodyRegion

# The bodies that may touch the cell's `hand_supports`.
HANDS = ("hand_left", "hand_right")
DEFAULT_SATURATION_ERROR = 0.1  # rad (revolute) or m (prismatic) of error at the effort limit
DEFAULT_DAMPING_TIME = 0.05  # s, kd = kp * damping_time


@functools.cache
def mannequin_effort_limits() -> dict[str, float]:
    """The effort limit (N m or N) of every mannequin joint, as the mannequin URDF gives it."""
    root = ET.parse(model_paths.resolve_url(model_paths.MANNEQUIN_URL)).getroot()
    limits = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            limits[joint.get("name")] = float(limit.get("effort"))
    return limits


@dataclasses.dataclass(frozen=True)
class PhysicalMannequin:
    instance: ModelInstanceIndex
    # The actuated joints in the order of the desired-state port (JointActuatorIndex order).
    joint_names: tuple[str, ...]
    geometry_regions: dict[GeometryId, BodyRegion]
    compliance: dict[GeometryId, body_compliance.RegionCompliance]
    robot_geometries: tuple[GeometryId, ...]  # the robot geometries made rigid hydroelastic

    def desired_state(self, plant: MultibodyPlant, q_instance, v_instance=None) -> np.ndarray:
        """The desired-state port value [q_d, v_d] for the instance's positions `q_instance`
        (as `mannequin.pose_vector` gives them) and velocities (default 0)."""
        q_instance = np.asarray(q_instance, dtype=float)
        v_instance = (np.zeros(plant.num_velocities(self.instance)) if v_instance is None
                      else np.asarray(v_instance, dtype=float))
        q_full = np.zeros(plant.num_positions())
        v_full = np.zeros(plant.num_velocities())
        plant.SetPositionsInArray(self.instance, q_instance, q_full)
        plant.SetVelocitiesInArray(self.instance, v_instance, v_full)
        qd, vd = [], []
        for name in self.joint_names:
            joint = plant.GetJointByName(name, self.instance)
            qd.append(q_full[joint.position_start()])
            vd.append(v_full[joint.velocity_start()])
        return np.concatenate([qd, vd])


def _proximity_geometries(plant: MultibodyPlant, inspector, bodies) -> list[GeometryId]:
    return [g for body in bodies for g in inspector.GetGeometries(
        plant.GetBodyFrameIdOrThrow(body.index()), Role.kProximity)]


def add_physical_mannequin(plant: MultibodyPlant, scene_graph, *,
                           robot_instance: ModelInstanceIndex | None = None,
                           cell_instance: ModelInstanceIndex | None = None,
                           model_name: str = mannequin.MODEL_NAME,
                           saturation_error: float = DEFAULT_SATURATION_ERROR,
                           damping_time: float = DEFAULT_DAMPING_TIME,
                           gravity: bool = False,
                           effort_scale: float = 1.0,
                           hand_supports: Sequence[str] = (),
                           contact_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA,
                           resolution_hint: float = body_compliance.COMPLIANT_RESOLUTION_HINT,
                           stature: float = REFERENCE_STATURE) -> PhysicalMannequin:
    """Adds the compliant, PD-actuated mannequin to the robot's discrete `plant` (not finalized).

    Args:
        plant: the robot's discrete MultibodyPlant, registered with `scene_graph`.
        robot_instance: the robot; its geometries become rigid hydroelastic
            (`body_compliance.set_robot_contact_properties`) so that it meets the regions with a
            pressure field. None leaves the robot's geometries as they are.
        cell_instance: the cell; collisions between it and the mannequin are filtered out, but
            for those of the hands with the cell bodies named in `hand_supports`.
        saturation_error, damping_time: the PD gains (module docstring).
        gravity: whether gravity acts on the mannequin.
        effort_scale: the actuators' effort limits as a fraction of the URDF's (a worker who yields
            to a contact instead of pushing through it with full strength).
        contact_area_cm2: the indenter area for which each region's k holds.
        resolution_hint: the tessellation of the compliant meshes (m); coarser builds faster.
        stature: the worker's body height (m, in [1.50, 1.95]).
    """
    if plant.is_finalized():
        raise RuntimeError("add_physical_mannequin() must be called before plant.Finalize()")
    if not plant.time_step() > 0:
        raise ValueError("the physical mannequin needs a discrete plant (PD actuators in SAP)")
    for name, value in (("saturation_error", saturation_error), ("damping_time", damping_time),
                        ("effort_scale", effort_scale)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value}")
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    if plant.get_contact_model() is ContactModel.kPoint:
        plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
    instance = mannequin.add_mannequin(plant, scene_graph, model_name=model_name, stature=stature)
    compliance = body_compliance.set_region_compliance(
        plant, scene_graph, instance, contact_area_cm2=contact_area_cm2,
        resolution_hint=resolution_hint)
    efforts = mannequin_effort_limits()
    joint_names = []
    for joint_index in plant.GetJointIndices(instance):
        joint = plant.get_joint(joint_index)
        if joint.num_velocities() != 1:
            continue
        effort = efforts.get(joint.name())
        if effort is None:
            raise ValueError(f"the mannequin URDF gives no effort limit for joint {joint.name()!r}")
        effort *= effort_scale
        actuator = plant.AddJointActuator(f"{joint.name()}_actuator", joint, effort)
        kp = effort / saturation_error
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kp * damping_time))
        joint_names.append(joint.name())
    if not gravity:
        plant.set_gravity_enabled(instance, False)
    robot_geometries: list[GeometryId] = []
    if robot_instance is not None:
        robot_geometries = body_compliance.set_robot_contact_properties(
            plant, scene_graph, robot_instance)
    inspector = scene_graph.model_inspector()
    if hand_supports and cell_instance is None:
        raise ValueError("hand_supports needs the cell_instance they belong to")
    if cell_instance is not None:
        cell_bodies = instance_bodies(plant, cell_instance)
        names = {body.name(): body for body in cell_bodies}
        unknown = sorted(set(hand_supports) - set(names))
        if unknown:
            raise ValueError(f"hand_supports: no cell body named {unknown}; the cell's bodies are "
                             f"{sorted(names)}")
        supports = [names[name] for name in hand_supports]
        for geometry_id in _proximity_geometries(plant, inspector, supports):
            scene_graph.AssignRole(plant.get_source_id(), geometry_id,
                                   body_compliance.robot_proximity_properties(
                                       inspector.GetShape(geometry_id)),
                                   RoleAssign.kReplace)
        hands = [plant.GetBodyByName(name, instance) for name in HANDS]
        if supports:
            # Skin grips what the hand rests on (body_compliance.HAND_SUPPORT_FRICTION).
            for geometry_id in _proximity_geometries(plant, inspector, hands):
                scene_graph.AssignRole(plant.get_source_id(), geometry_id,
                                       body_compliance.human_proximity_properties(
                                           compliance[geometry_id],
                                           friction=body_compliance.HAND_SUPPORT_FRICTION),
                                       RoleAssign.kReplace)
        others = [b for b in instance_bodies(plant, instance) if b.name() not in HANDS]
        exclude_collisions(plant, scene_graph, others, cell_bodies)
        exclude_collisions(plant, scene_graph, hands,
                           [b for b in cell_bodies if b.name() not in hand_supports])
    regions = mannequin.region_geometries(plant, inspector, instance, Role.kProximity)
    return PhysicalMannequin(instance=instance, joint_names=tuple(joint_names),
                             geometry_regions=regions, compliance=compliance,
                             robot_geometries=tuple(robot_geometries))
