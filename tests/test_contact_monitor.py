"""ContactMonitor (systems/contact_monitor.py) with fixed contact results."""

import copy

import numpy as np
import pytest
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph, ContactModel, ContactResults)
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from hrsf_drake import body_compliance, contact_experiment as cx, iso15066
from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.iso15066 import Contact
from hrsf_drake.systems.contact_monitor import REGIONS, ContactMonitor

CHEST = REGIONS.index(R.CHEST)


class StaticScene:
    """A continuous plant (forces straight from the contact model) with the chest specimen, its
    surface at z = 0, and a 1 cm^2 probe whose depth can be set."""

    def __init__(self, contact_model=ContactModel.kHydroelasticWithFallback):
        builder = DiagramBuilder()
        self.plant, self.scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        self.plant.set_contact_model(contact_model)
        self.specimen = cx.add_specimen(self.plant, R.CHEST, Contact.QUASI_STATIC,
                                        p_WC=[0, 0, 0], u_W=[0, 0, -1])
        instance = self.plant.AddModelInstance("probe")
        probe = self.plant.AddRigidBody("probe", instance,
                                        SpatialInertia.SolidBoxWithMass(1.0, 0.01, 0.01, 0.02))
        shape = Box(0.01, 0.01, 0.02)
        self.probe_id = self.plant.RegisterCollisionGeometry(
            probe, RigidTransform([0, 0, 0.01]), shape, "probe",
            body_compliance.robot_proximity_properties(shape))
        self.joint = self.plant.AddJoint(PrismaticJoint(
            "z", self.plant.world_frame(), probe.body_frame(), [0, 0, 1]))
        self.plant.Finalize()
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)

    def results_at(self, depth: float) -> ContactResults:
        """A copy (Eval returns the plant's cache entry, which the next depth overwrites)."""
        self.joint.set_translation(self.plant_context, -depth)
        return copy.deepcopy(self.plant.get_contact_results_output_port().Eval(self.plant_context))


@pytest.fixture(scope="module")
def scene():
    return StaticScene()


def _monitor(scene, **kwargs):
    monitor = ContactMonitor({scene.specimen.geometry_id: R.CHEST}, 0.001, **kwargs)
    return monitor, monitor.CreateDefaultContext()


def _eval(monitor, context, name):
    return monitor.GetOutputPort(name).Eval(context)


def test_no_contact_reads_zero_and_no_peak_time(scene):
    monitor, context = _monitor(scene)
    monitor.get_input_port().FixValue(context, ContactResults())
    for name in ("contact_force", "contact_pressure", "peak_force", "peak_pressure"):
        value = _eval(monitor, context, name)
        assert value.shape == (len(REGIONS),)
        np.testing.assert_array_equal(value, 0.0)
    assert np.all(np.isnan(_eval(monitor, context, "peak_force_time")))


def test_force_and_pressure_of_a_flat_contact(scene):
    monitor, context = _monitor(scene)
    k = iso15066.TABLE_A3[R.CHEST].spring_constant * 1000.0
    monitor.get_input_port().FixValue(context, scene.results_at(0.002))
    force = _eval(monitor, context, "contact_force")
    pressure = _eval(monitor, context, "contact_pressure")
    assert force[CHEST] == pytest.approx(k * 0.002, rel=0.01)
    # 1 cm^2 flat face on a flat box: p = F / A.
    assert pressure[CHEST] == pytest.approx(force[CHEST] / 1.0, rel=0.01)
    others = [i for i in range(len(REGIONS)) if i != CHEST]
    np.testing.assert_array_equal(force[others], 0.0)


def test_peaks_hold_with_their_time(scene):
    monitor, context = _monitor(scene)
    deep, shallow = scene.results_at(0.003), scene.results_at(0.001)
    port = monitor.get_input_port()
    port.FixValue(context, deep)
    context.SetTime(0.25)
    context.SetDiscreteState(monitor.EvalUniquePeriodicDiscreteUpdate(context).value())
    peak = _eval(monitor, context, "peak_force")[CHEST]
    assert peak == pytest.approx(_eval(monitor, context, "contact_force")[CHEST])
    assert _eval(monitor, context, "peak_force_time")[CHEST] == 0.25
    assert _eval(monitor, context, "peak_pressure_time")[CHEST] == 0.25
    # A smaller contact later: the current value drops, the peak and its time stay.
    port.FixValue(context, shallow)
    context.SetTime(0.5)
    context.SetDiscreteState(monitor.EvalUniquePeriodicDiscreteUpdate(context).value())
    assert _eval(monitor, context, "contact_force")[CHEST] == pytest.approx(peak / 3, rel=0.02)
    assert _eval(monitor, context, "peak_force")[CHEST] == peak
    assert _eval(monitor, context, "peak_force_time")[CHEST] == 0.25
    # Two contexts do not share peaks (state lives in the context).
    fresh = monitor.CreateDefaultContext()
    monitor.get_input_port().FixValue(fresh, shallow)
    assert _eval(monitor, fresh, "peak_force")[CHEST] == 0.0


def test_partners_select_which_contacts_count(scene):
    results = scene.results_at(0.002)
    monitor, context = _monitor(scene, partners=[scene.specimen.geometry_id])
    monitor.get_input_port().FixValue(context, results)
    assert _eval(monitor, context, "contact_force")[CHEST] == 0.0
    monitor, context = _monitor(scene, partners=[scene.probe_id])
    monitor.get_input_port().FixValue(context, results)
    assert _eval(monitor, context, "contact_force")[CHEST] > 0.0


def test_point_contact_gives_force_but_no_pressure():
    point = StaticScene(ContactModel.kPoint)
    monitor, context = _monitor(point)
    monitor.get_input_port().FixValue(context, point.results_at(0.002))
    k = iso15066.TABLE_A3[R.CHEST].spring_constant * 1000.0
    assert _eval(monitor, context, "contact_force")[CHEST] == pytest.approx(k * 0.002, rel=0.01)
    assert _eval(monitor, context, "contact_pressure")[CHEST] == 0.0


def test_bad_arguments():
    with pytest.raises(ValueError, match="period"):
        ContactMonitor({}, 0.0)
    with pytest.raises(ValueError, match="empty"):
        ContactMonitor({}, 0.001)
