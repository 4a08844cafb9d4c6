"""ISO/TS 15066 Tables A.2, A.3 and the PFL formulas against shared/reference/reference_numbers.md.

The expected values below are transcribed from the reference file independently of the core, so that
a wrong number in either place fails a test.
"""

import io
import json
import math
from contextlib import redirect_stdout

import pytest
from hypothesis import given, strategies as st

from hrsf_drake import iso15066 as iso
from hrsf_drake.iso15066 import cli as iso15066_cli
from hrsf_drake.body_regions import BodyRegion as R

# reference_numbers.md section 1: (area number, region, p_QS N/cm^2)
REFERENCE_AREAS = [
    (1, R.SKULL_FOREHEAD, 130), (2, R.SKULL_FOREHEAD, 110), (3, R.FACE, 110),
    (4, R.NECK, 140), (5, R.NECK, 210), (6, R.BACK_SHOULDERS, 160), (7, R.BACK_SHOULDERS, 210),
    (8, R.CHEST, 120), (9, R.CHEST, 170), (10, R.ABDOMEN, 140), (11, R.PELVIS, 210),
    (12, R.UPPER_ARMS, 190), (13, R.UPPER_ARMS, 220), (14, R.LOWER_ARMS, 190),
    (15, R.LOWER_ARMS, 180), (16, R.LOWER_ARMS, 180), (17, R.HANDS, 300), (18, R.HANDS, 270),
    (19, R.HANDS, 280), (20, R.HANDS, 220), (21, R.HANDS, 200), (22, R.HANDS, 260),
    (23, R.HANDS, 260), (24, R.HANDS, 200), (25, R.HANDS, 190), (26, R.THIGHS, 250),
    (27, R.THIGHS, 220), (28, R.LOWER_LEGS, 220), (29, R.LOWER_LEGS, 210),
]
# section 1: F_QS per region (N); section 2: k (N/mm), m_H (kg); note N3: min pressure per region.
REFERENCE_REGIONS = {
    R.SKULL_FOREHEAD: (130, 150, 4.4, 110), R.FACE: (65, 75, 4.4, 110),
    R.NECK: (150, 50, 1.2, 140), R.BACK_SHOULDERS: (210, 35, 40, 160),
    R.CHEST: (140, 25, 40, 120), R.ABDOMEN: (110, 10, 40, 140), R.PELVIS: (180, 25, 40, 210),
    R.UPPER_ARMS: (150, 30, 3, 190), R.LOWER_ARMS: (160, 40, 2, 180), R.HANDS: (140, 75, 0.6, 190),
    R.THIGHS: (220, 50, 75, 220), R.LOWER_LEGS: (130, 60, 75, 210),
}
# section 2, table "D: energy and speed limits": E_T (J), v_F,T iiwa7 m_L=0, v_F,T iiwa7 m_L=1,
# v_P,T (A = 1 cm^2) iiwa7 m_L=0, v_F,T iiwa14 m_L=0, v_F,QS iiwa7 (m/s). Transient uses 2 F_QS,
# except skull and face which use F_QS (they have no transient value).
REFERENCE_SPEEDS = {
    R.SKULL_FOREHEAD: (0.056, 0.201, 0.197, 0.170, 0.185, 0.201),
    R.FACE: (0.028, 0.142, 0.139, 0.241, 0.131, 0.142),
    R.NECK: (0.900, 1.318, 1.307, 1.230, 1.281, 0.659),
    R.BACK_SHOULDERS: (2.520, 0.888, 0.843, 0.676, 0.721, 0.444),
    R.CHEST: (1.568, 0.700, 0.665, 0.600, 0.569, 0.350),
    R.ABDOMEN: (2.420, 0.870, 0.826, 1.107, 0.706, 0.435),
    R.PELVIS: (2.592, 0.900, 0.855, 1.050, 0.731, 0.450),
    R.UPPER_ARMS: (1.500, 1.181, 1.161, 1.496, 1.111, 0.590),
    R.LOWER_ARMS: (1.280, 1.271, 1.256, 1.430, 1.217, 0.636),
    R.HANDS: (0.523, 1.371, 1.365, 1.861, 1.351, 0.685),
    R.THIGHS: (1.936, 0.749, 0.708, 0.749, 0.595, 0.374),
    R.LOWER_LEGS: (0.563, 0.404, 0.382, 0.652, 0.321, 0.202),
}
IIWA7_M = 15.22  # Drake link masses 1-7 (reference 4.3)
IIWA14_M = 25.61


def test_table_a2_has_all_29_areas_in_12_regions():
    assert len(iso.TABLE_A2_AREAS) == 29
    assert [(a.number, a.region, a.pressure_qs) for a in iso.TABLE_A2_AREAS] == REFERENCE_AREAS
    assert {a.region for a in iso.TABLE_A2_AREAS} == set(R)
    assert len(R) == 12


@pytest.mark.parametrize("region", list(R))
def test_region_limits_and_table_a3(region):
    force, k, m_h, p_min = REFERENCE_REGIONS[region]
    assert iso.force_limit(region, iso.Contact.QUASI_STATIC) == force
    assert iso.TABLE_A3[region].spring_constant == k
    assert iso.TABLE_A3[region].effective_mass == m_h
    assert iso.pressure_limit(region, iso.Contact.QUASI_STATIC) == p_min


def test_transient_rules():
    assert iso.TRANSIENT_MULTIPLIER == 2
    assert iso.TRANSIENT_NOT_PERMITTED == {R.SKULL_FOREHEAD, R.FACE}
    for region in R:
        qs = iso.force_limit(region, iso.Contact.QUASI_STATIC)
        transient = iso.force_limit(region, iso.Contact.TRANSIENT)
        if region in (R.SKULL_FOREHEAD, R.FACE, R.NECK):
            assert transient == qs
        else:
            assert transient == 2 * qs
            assert (iso.pressure_limit(region, iso.Contact.TRANSIENT)
                    == 2 * iso.pressure_limit(region, iso.Contact.QUASI_STATIC))
    assert not iso.transient_permitted(R.FACE)
    assert iso.transient_permitted(R.NECK)


def test_pressure_of_one_area_and_of_the_wrong_region():
    assert iso.pressure_limit(R.HANDS, iso.Contact.QUASI_STATIC, area_number=17) == 300
    assert iso.pressure_limit(R.HANDS, iso.Contact.TRANSIENT, area_number=17) == 600
    with pytest.raises(ValueError, match="area 8"):
        iso.pressure_limit(R.HANDS, iso.Contact.QUASI_STATIC, area_number=8)
    with pytest.raises(ValueError, match="1 to 29"):
        iso.body_area(30)


def _reference_transient_force(region):
    force = iso.TABLE_A2_FORCE_QS[region]
    return force if region in (R.SKULL_FOREHEAD, R.FACE) else 2 * force


def _reference_transient_pressure(region):
    p = REFERENCE_REGIONS[region][3]
    return p if region in (R.SKULL_FOREHEAD, R.FACE) else 2 * p


@pytest.mark.parametrize("region", list(R))
def test_pfl_formulas_reproduce_the_reference_speed_table(region):
    e_t, v7, v7_load, vp7, v14, vqs7 = REFERENCE_SPEEDS[region]
    body = iso.TABLE_A3[region]
    k, m_h = body.spring_constant, body.effective_mass
    f_t = _reference_transient_force(region)
    assert iso.transferred_energy(f_t, k) == pytest.approx(e_t, abs=6e-4)

    def v_force(moving_mass, payload, force):
        mu = iso.reduced_mass(m_h, iso.robot_effective_mass(moving_mass, payload))
        return iso.max_speed_for_force(force, mu, k)

    assert v_force(IIWA7_M, 0, f_t) == pytest.approx(v7, abs=1.5e-3)
    assert v_force(IIWA7_M, 1, f_t) == pytest.approx(v7_load, abs=1.5e-3)
    assert v_force(IIWA14_M, 0, f_t) == pytest.approx(v14, abs=1.5e-3)
    assert v_force(IIWA7_M, 0, iso.TABLE_A2_FORCE_QS[region]) == pytest.approx(vqs7, abs=1.5e-3)
    mu7 = iso.reduced_mass(m_h, iso.robot_effective_mass(IIWA7_M, 0))
    p_t = _reference_transient_pressure(region)
    assert iso.max_speed_for_pressure(p_t, 1.0, mu7, k) == pytest.approx(vp7, abs=1.5e-3)


def test_formula_basics():
    assert iso.robot_effective_mass(15.0, 1.0) == 8.5
    assert iso.reduced_mass(1.0, 1.0) == 0.5
    # E = F^2/2k with k in N/mm: 100 N on 10 N/mm = 10 000 N/m gives 0.5 J.
    assert iso.transferred_energy(100, 10) == pytest.approx(0.5)
    assert iso.transferred_energy_from_pressure(50, 2.0, 10) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        iso.reduced_mass(0, 1)
    with pytest.raises(ValueError):
        iso.robot_effective_mass(10, -1)
    with pytest.raises(ValueError):
        iso.transferred_energy(10, 0)


@given(force=st.floats(1, 1000), k=st.floats(1, 200), m_h=st.floats(0.1, 100),
       m_r=st.floats(0.1, 100))
def test_energy_balance_at_the_force_limited_speed(force, k, m_h, m_r):
    """At v = F/sqrt(mu k) the kinetic energy 1/2 mu v^2 equals the spring energy F^2/(2k)."""
    mu = iso.reduced_mass(m_h, m_r)
    v = iso.max_speed_for_force(force, mu, k)
    assert 0.5 * mu * v * v == pytest.approx(iso.transferred_energy(force, k), rel=1e-9)
    assert iso.peak_force_at_speed(v, mu, k) == pytest.approx(force, rel=1e-9)


def test_allowed_speed_picks_the_binding_limit():
    robot = iso.PflRobot(moving_mass=IIWA7_M, payload=1.0, contact_area=1.0)
    for region in R:
        for contact in iso.Contact:
            limit = iso.allowed_speed(robot, region, contact)
            assert limit.speed == min(limit.speed_for_force, limit.speed_for_pressure)
            expected = "force" if limit.speed_for_force <= limit.speed_for_pressure else "pressure"
            assert limit.binding == expected
    # Skull: 110 N/cm^2 x 1 cm^2 = 110 N < 130 N, so the pressure binds.
    skull = iso.allowed_speed(robot, R.SKULL_FOREHEAD, iso.Contact.QUASI_STATIC)
    assert skull.binding == "pressure"
    mu = iso.reduced_mass(4.4, IIWA7_M / 2 + 1.0)
    assert skull.speed == pytest.approx(110 / math.sqrt(mu * 150e3))
    # A larger contact area makes the force bind.
    big = iso.PflRobot(moving_mass=IIWA7_M, payload=1.0, contact_area=5.0)
    assert iso.allowed_speed(big, R.SKULL_FOREHEAD, iso.Contact.QUASI_STATIC).binding == "force"
    transient_face = iso.allowed_speed(robot, R.FACE, iso.Contact.TRANSIENT)
    assert not transient_face.permitted
    with pytest.raises(ValueError, match="contact_area"):
        iso.PflRobot(moving_mass=10, payload=0, contact_area=0)


def _run_cli(*args):
    out = io.StringIO()
    with redirect_stdout(out):
        assert iso15066_cli.main(list(args)) == 0
    return out.getvalue()


def test_command_line_table_and_json():
    text = _run_cli()
    for region in R:
        assert region.value in text
    assert "m_R = M/2 + m_L = 8.612 kg" in text
    data = json.loads(_run_cli("--json", "--payload", "0"))
    assert data["robot"]["payload_kg"] == 0
    assert len(data["regions"]) == 12
    assert sum(len(r["areas"]) for r in data["regions"]) == 29
    chest = next(r for r in data["regions"] if r["region"] == "chest")
    assert chest["spring_constant_n_per_mm"] == 25 and chest["effective_mass_kg"] == 40
    qs = chest["speeds"]["quasi_static"]
    mu = iso.reduced_mass(40, data["robot"]["moving_mass_kg"] / 2)
    assert qs["speed_m_per_s"] == pytest.approx(min(140, 120) / math.sqrt(mu * 25e3))
    assert qs["binding"] == "pressure"
