"""Small test rigs for the compliant regions: a specimen and a flat probe on a prismatic joint.

Not a test module (no test_ prefix): tests import it as `from contact_rigs import ...`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    ContactModel,
    DiscreteContactApproximation,
)
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from hrsf_drake import body_compliance, contact_experiment as cx, iso15066
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.iso15066 import Contact
from hrsf_drake.systems.contact_monitor import REGIONS, ContactMonitor

PROBE_LENGTH = 0.02


@dataclasses.dataclass
class RigResult:
    times: np.ndarray
    depth: np.ndarray  # m, the probe face's depth below the specimen's undeformed surface
    force: np.ndarray  # N, the ContactMonitor's force on the region
    pressure: np.ndarray  # N/cm^2
    peak_force: float
    peak_pressure: float
    specimen: cx.Specimen


def run_rig(region: BodyRegion, specimen_contact: Contact, *, time_step: float, duration: float,
            probe_mass: float = 1.0, probe_speed: float = 0.0, force_ramp: float | None = None,
            contact_model: ContactModel = ContactModel.kHydroelasticWithFallback,
            properties_hook=None) -> RigResult:
    """A probe of 1 cm^2 above a region's specimen (surface at z = 0, facing up), on a vertical
    prismatic joint. Either it starts 1 mm above the surface moving down at `probe_speed` (an
    impact), or it starts touching and an actuator pushes it down with a force ramping from 0 to
    `force_ramp` N over `duration` (a quasi-static press, with critical joint damping)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    plant.set_contact_model(contact_model)
    specimen = cx.add_specimen(plant, region, specimen_contact, p_WC=[0.0, 0.0, 0.0],
                               u_W=[0.0, 0.0, -1.0])
    side = cx.probe_side(iso15066.REFERENCE_CONTACT_AREA)
    probe_instance = plant.AddModelInstance("probe")
    probe = plant.AddRigidBody("probe", probe_instance, SpatialInertia(
        probe_mass, np.zeros(3), UnitInertia.SolidBox(side, side, PROBE_LENGTH)))
    shape = Box(side, side, PROBE_LENGTH)
    properties = body_compliance.robot_proximity_properties(shape)
    if properties_hook:
        properties_hook(properties, specimen)
    plant.RegisterCollisionGeometry(probe, RigidTransform([0, 0, PROBE_LENGTH / 2]), shape,
                                    "probe", properties)
    k = iso15066.TABLE_A3[region].spring_constant * 1000.0
    damping = 2.0 * math.sqrt(k * probe_mass) if force_ramp is not None else 0.0
    joint = plant.AddJoint(PrismaticJoint("probe_z", plant.world_frame(), probe.body_frame(),
                                          [0, 0, 1], damping=damping))
    plant.set_gravity_enabled(probe.model_instance(), False)
    if force_ramp is not None:
        plant.AddJointActuator("probe_z", joint)
    plant.Finalize()
    if force_ramp is not None:
        ramp = builder.AddSystem(TrajectorySource(
            PiecewisePolynomial.FirstOrderHold([0.0, duration], [[0.0, -force_ramp]])))
        builder.Connect(ramp.get_output_port(), plant.get_actuation_input_port(
            probe.model_instance()))
    monitor = builder.AddSystem(ContactMonitor({specimen.geometry_id: region}, time_step))
    builder.Connect(plant.get_contact_results_output_port(), monitor.get_input_port())
    force_log = LogVectorOutput(monitor.GetOutputPort("contact_force"), builder, time_step)
    pressure_log = LogVectorOutput(monitor.GetOutputPort("contact_pressure"), builder, time_step)
    state_log = LogVectorOutput(plant.get_state_output_port(probe.model_instance()), builder,
                                time_step)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    cx.set_specimen_offset(plant, plant_context, specimen, [0.0, 0.0])
    if force_ramp is None:
        joint.set_translation(plant_context, 0.001)
        joint.set_translation_rate(plant_context, -probe_speed)
    simulator.AdvanceTo(duration)
    i = REGIONS.index(region)
    monitor_context = monitor.GetMyContextFromRoot(context)
    return RigResult(
        times=force_log.FindLog(context).sample_times(),
        depth=-state_log.FindLog(context).data()[0],
        force=force_log.FindLog(context).data()[i],
        pressure=pressure_log.FindLog(context).data()[i],
        peak_force=float(monitor.GetOutputPort("peak_force").Eval(monitor_context)[i]),
        peak_pressure=float(monitor.GetOutputPort("peak_pressure").Eval(monitor_context)[i]),
        specimen=specimen)
