"""Who caused a contact: the ContactMonitor's attribution on two free spheres (a "robot" and a
"person"), one moving into the other still one, and the contact classes' rule."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.geometry import ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction, ContactModel
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake import iso15066
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_classes import ContactEvent, judge_contact
from hrsf_drake.systems.contact_monitor import ContactAttribution, ContactMonitor

SPEED = 0.2  # m/s of the moving sphere


def _hit(robot_speed: float, worker_speed: float, *, stopped: bool = False):
    """The robot sphere at x = 0 and the person's at x = 0.25 m (radius 0.1 m each), no gravity;
    the robot moves at +robot_speed, the person at -worker_speed. Returns the recorded events."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    plant.set_contact_model(ContactModel.kPoint)
    plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    properties = ProximityProperties()
    properties.AddProperty("material", "coulomb_friction", CoulombFriction(0.0, 0.0))
    properties.AddProperty("material", "point_contact_stiffness", 2.0e4)
    bodies, geometries = {}, {}
    for name in ("robot", "person"):
        body = plant.AddRigidBody(name, SpatialInertia(2.0, np.zeros(3),
                                                       UnitInertia.SolidSphere(0.1)))
        geometries[name] = plant.RegisterCollisionGeometry(body, RigidTransform(), Sphere(0.1),
                                                           name, properties)
        bodies[name] = body
    plant.Finalize()
    monitor = builder.AddSystem(ContactMonitor(
        {geometries["person"]: BodyRegion.HANDS}, plant.time_step(),
        partners=[geometries["robot"]],
        attribution=ContactAttribution(
            bodies={g: int(bodies[n].index()) for n, g in geometries.items()})))
    builder.Connect(plant.get_contact_results_output_port(),
                    monitor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), monitor.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    monitor.GetInputPort("body_spatial_velocities"))
    builder.Connect(scene_graph.get_query_output_port(), monitor.GetInputPort("query_object"))
    stop = builder.AddSystem(ConstantVectorSource([1.0 if stopped else 0.0]))
    builder.Connect(stop.get_output_port(), monitor.GetInputPort("stop"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for name, x, v in (("robot", 0.0, robot_speed), ("person", 0.25, -worker_speed)):
        plant.SetFreeBodyPose(plant_context, bodies[name], RigidTransform([x, 0, 0.5]))
        plant.SetFreeBodySpatialVelocity(plant_context, bodies[name],
                                         SpatialVelocity(np.zeros(3), np.array([v, 0, 0])))
    simulator.AdvanceTo(0.6)
    return monitor.events(monitor.GetMyContextFromRoot(context))


def test_a_moving_robot_hitting_a_still_worker_is_the_robots_contact():
    (event,) = _hit(SPEED, 0.0)
    assert event.region is BodyRegion.HANDS
    assert event.robot_speed == pytest.approx(SPEED, abs=0.02)
    assert abs(event.worker_speed) < 0.02
    assert event.contact_class == "robot_moving" and event.robot_began
    assert math.isfinite(event.end_time) and event.peak_force > 0


def test_a_moving_worker_hitting_a_still_robot_is_the_workers_contact():
    (event,) = _hit(0.0, SPEED)
    assert event.worker_speed == pytest.approx(SPEED, abs=0.02)
    assert abs(event.robot_speed) < 0.02
    assert event.contact_class == "worker_moving" and not event.robot_began
    verdict = judge_contact(event, 0.05, speed_tolerance=0.0, end_time=1.0)
    assert verdict.worker_caused and not verdict.violation


def test_a_worker_walking_into_a_stopped_robot_is_not_its_hold():
    (event,) = _hit(0.0, SPEED, stopped=True)
    assert event.stopped_at_onset and not event.robot_began
    assert event.contact_class == "worker_moving"  # began against a stopped robot


def _event(**kwargs):
    base = dict(region=BodyRegion.CHEST, onset_time=1.0, robot_speed=0.1, worker_speed=0.0,
                stopped_at_onset=False, end_time=1.1)
    base.update(kwargs)
    return ContactEvent(**base)


def test_the_rule_counts_the_robots_speed_peak_and_hold():
    qs = iso15066.force_limit(BodyRegion.CHEST, iso15066.Contact.QUASI_STATIC)
    transient = iso15066.force_limit(BodyRegion.CHEST, iso15066.Contact.TRANSIENT)
    judge = lambda e, z=0.5: judge_contact(e, z, speed_tolerance=0.0, end_time=2.0)  # noqa: E731
    assert judge(_event(peak_force=0.5 * (qs + transient))).violation is False  # transient limit
    assert judge(_event(peak_force=1.01 * transient)).reasons == ("robot_peak",)
    assert judge(_event(peak_force=0.5 * (qs + transient), end_time=1.6)).violation  # > 0.5 s
    assert judge(_event(peak_force=10.0), z=0.05).reasons == ("robot_speed",)
    # The hold: the robot's part of it (it pushed into the person, or the region was pinned).
    held = _event(robot_speed=0.0, worker_speed=0.3, stop_time=1.01,
                  hold_peak_force=1.01 * qs, hold_push_peak_force=1.01 * qs,
                  peak_force=1.01 * qs)
    assert held.contact_class == "clamped_after_stop" and judge(held).reasons == ("hold_peak",)
    # The same load on a free region against a robot that held still or yielded: the worker's.
    leaning = dataclasses.replace(held, hold_push_peak_force=0.0)
    assert leaning.contact_class == "worker_moving"
    assert judge(leaning).worker_caused and not judge(leaning).violation
    # Pinned against the cell, the whole hold is the robot's, and its duration is reported.
    pinned = dataclasses.replace(leaning, clamped_cell=True, end_time=math.nan)
    assert judge(pinned).reasons == ("hold_peak",) and judge(pinned).pinned_after_stop == \
        pytest.approx(2.0 - 1.01) and judge(pinned).unreleased
    released = dataclasses.replace(pinned, hold_peak_force=0.5 * qs, end_time=1.2)
    assert not judge(released).violation and not judge(released).unreleased
    assert judge(released).pinned_after_stop == pytest.approx(1.2 - 1.01)
    pushed = _event(robot_speed=0.0, worker_speed=0.3, stopped_at_onset=True,
                    hold_peak_force=1.01 * qs, peak_force=1.01 * qs)
    assert judge(pushed).worker_caused and not judge(pushed).violation
    skull = _event(region=BodyRegion.SKULL_FOREHEAD, peak_force=1.0)
    assert judge(skull).skull and not judge(skull).violation
