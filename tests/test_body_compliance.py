"""Compliant body regions (hrsf_drake.body_compliance): the calibration to Table A.3's k, and the
ISO energy model of an impact (the peak force F = v sqrt(mu k) of a contact at speed v)."""


import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Role, SceneGraph, Sphere
from pydrake.multibody.plant import ContactModel, MultibodyPlant

from contact_rigs import run_rig
from hrsf_drake import body_compliance as bc, contact_experiment as cx, iso15066, mannequin
from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.iso15066 import Contact

FLAT_REGIONS = {R.BACK_SHOULDERS, R.CHEST, R.ABDOMEN}  # boxes


def _k(region):
    return iso15066.TABLE_A3[region].spring_constant * 1000.0


def test_pressure_field_depths_follow_drakes_fields():
    # Drake's extents: box d/H (H the smallest half size), ellipsoid 1 - |S^-1 x|, capsule and
    # sphere radial, cylinder d / min(R, L/2).
    assert bc.pressure_field_depth(Box(0.12, 0.30, 0.21)) == pytest.approx(0.06)
    assert bc.pressure_field_depth(Box(0.30, 0.04, 0.21), [1, 0, 0]) == pytest.approx(0.02)
    assert bc.pressure_field_depth(Ellipsoid(0.045, 0.02, 0.095)) == pytest.approx(0.02)
    assert bc.pressure_field_depth(Ellipsoid(0.045, 0.02, 0.095), [0, 0, 1]) == pytest.approx(0.095)
    assert bc.pressure_field_depth(Capsule(0.036, 0.23)) == pytest.approx(0.036)
    assert bc.pressure_field_depth(Cylinder(0.06, 0.15)) == pytest.approx(0.06)
    assert bc.pressure_field_depth(Cylinder(0.06, 0.08)) == pytest.approx(0.04)
    assert bc.pressure_field_depth(Sphere(0.05)) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="radial"):
        bc.pressure_field_depth(Capsule(0.03, 0.2), [0, 0, 1])
    np.testing.assert_array_equal(bc.contact_axis(Ellipsoid(0.1, 0.078, 0.115)), [0, 1, 0])
    np.testing.assert_array_equal(bc.contact_axis(Box(0.3, 0.2, 0.1)), [0, 0, 1])


@pytest.mark.parametrize("region", list(R))
def test_region_compliance_is_a_spring_of_table_a3(region):
    shape = cx.part_shape(cx.REPRESENTATIVE_PARTS[region])
    c = bc.region_compliance(region, shape)
    k = _k(region)
    assert c.spring_constant == k
    # Hydroelastic: k_eff = E A / h for the 1 cm^2 reference area.
    assert c.effective_stiffness(1e-4) == pytest.approx(k, rel=1e-12)
    assert c.hydroelastic_modulus == pytest.approx(k * c.field_depth / 1e-4)
    # Point contact: the human side in series with the stiff robot side gives k.
    k_series = 1.0 / (1.0 / c.point_stiffness + 1.0 / bc.ROBOT_POINT_STIFFNESS)
    assert k_series == pytest.approx(k, rel=1e-12)
    props = bc.human_proximity_properties(c)
    assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == c.hydroelastic_modulus
    assert props.GetProperty("material", "relaxation_time") == 0.0
    assert props.GetProperty("material", "hunt_crossley_dissipation") == 0.0


def test_mannequin_regions_get_their_own_compliance():
    plant = MultibodyPlant(0.001)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    instance = mannequin.add_mannequin(plant, scene_graph)
    by_geometry = bc.set_region_compliance(plant, scene_graph, instance, resolution_hint=0.02)
    inspector = scene_graph.model_inspector()
    regions = mannequin.region_geometries(plant, inspector, instance, Role.kProximity)
    assert set(by_geometry) == set(regions) and len(regions) == 22
    for geometry_id, compliance in by_geometry.items():
        assert compliance.region is regions[geometry_id]
        props = inspector.GetProximityProperties(geometry_id)
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == pytest.approx(
            compliance.hydroelastic_modulus)
        assert props.GetProperty("material", "relaxation_time") == 0.0
    plant.Finalize()
    with pytest.raises(RuntimeError, match="Finalize"):
        bc.set_region_compliance(plant, scene_graph, instance)


@pytest.mark.parametrize("region", list(R))
def test_region_pressed_quasi_statically_gives_k(region):
    """A 1 cm^2 flat probe pressed into the region's part by a slowly ramped force (SAP, 1 ms):
    dF/dx = k within 5 % over the loaded range. On the flat parts the secant F/x from the first
    touch is k too; on the rounded ones it is lower by the curvature under the probe's face (the
    face touches fully only after x0 = (1/R1 + 1/R2) w^2 / 24 or so), which the slope excludes."""
    f_max = iso15066.force_limit(region, Contact.TRANSIENT)
    result = run_rig(region, Contact.QUASI_STATIC, time_step=1e-3, duration=0.2,
                     force_ramp=f_max)
    k = _k(region)
    loaded = (result.force > 0.25 * f_max) & (result.force < 0.95 * f_max)
    assert loaded.sum() > 20
    slope = np.polyfit(result.depth[loaded], result.force[loaded], 1)[0]
    assert slope == pytest.approx(k, rel=0.05)
    f_qs = iso15066.force_limit(region, Contact.QUASI_STATIC)
    i = int(np.argmax(result.force >= 0.9 * min(f_qs, f_max)))
    secant = result.force[i] / result.depth[i]
    if region in FLAT_REGIONS:
        assert secant == pytest.approx(k, rel=0.05)
    else:
        assert 0.8 * k < secant <= 1.02 * k
    # A flat probe on a flat part: the peak pressure is the force over the probe's area.
    if region in FLAT_REGIONS:
        assert result.pressure[i] == pytest.approx(result.force[i] / 1.0, rel=0.05)


@pytest.mark.parametrize("region, contact", [
    (R.CHEST, Contact.QUASI_STATIC),  # a box, rigidly backed: mu = m
    (R.LOWER_ARMS, Contact.QUASI_STATIC),  # a capsule
    (R.HANDS, Contact.TRANSIENT),  # a light ellipsoid that recoils: mu = m m_H / (m + m_H)
])
def test_moving_mass_peak_force_follows_the_energy_model(region, contact):
    """A 5 kg mass coasting at 0.2 m/s into the region: F_peak = v sqrt(mu k) within 5 %."""
    mass, speed = 5.0, 0.2
    m_h = iso15066.TABLE_A3[region].effective_mass
    mu = mass if contact is Contact.QUASI_STATIC else iso15066.reduced_mass(m_h, mass)
    half_period = cx.contact_half_period(mu, _k(region))
    result = run_rig(region, contact, time_step=half_period / 100, duration=0.005 / speed
                     + 1.5 * half_period, probe_mass=mass, probe_speed=speed)
    expected = iso15066.peak_force_at_speed(speed, mu, iso15066.TABLE_A3[region].spring_constant)
    assert result.peak_force == pytest.approx(expected, rel=0.05)
    assert result.peak_pressure > 0.5 * result.peak_force  # N/cm^2 on 1 cm^2


def test_sap_default_relaxation_time_breaks_the_energy_model():
    """The reason for relaxation_time = 0: with SAP's default the same impact peaks far higher."""
    def default_relaxation(probe_properties, specimen):
        probe_properties.RemoveProperty("material", "relaxation_time")

    region, mass, speed = R.CHEST, 5.0, 0.2
    half_period = cx.contact_half_period(mass, _k(region))
    kwargs = dict(time_step=half_period / 100, duration=0.005 / speed + 1.5 * half_period,
                  probe_mass=mass, probe_speed=speed)
    expected = iso15066.peak_force_at_speed(speed, mass, iso15066.TABLE_A3[region].spring_constant)
    assert run_rig(region, Contact.QUASI_STATIC, **kwargs).peak_force == pytest.approx(
        expected, rel=0.05)
    lossy = run_rig(region, Contact.QUASI_STATIC, properties_hook=default_relaxation, **kwargs)
    assert lossy.peak_force > 1.3 * expected


def test_point_contact_fallback_is_k_in_series():
    region = R.CHEST
    f_max = 100.0
    result = run_rig(region, Contact.QUASI_STATIC, time_step=1e-3, duration=0.2, force_ramp=f_max,
                     contact_model=ContactModel.kPoint)
    loaded = result.force > 0.3 * f_max
    slope = np.polyfit(result.depth[loaded], result.force[loaded], 1)[0]
    assert slope == pytest.approx(_k(region), rel=0.02)
    # Point contacts carry no pressure.
    assert np.all(result.pressure == 0.0)
