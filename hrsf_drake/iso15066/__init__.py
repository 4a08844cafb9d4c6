"""ISO/TS 15066:2016 Annex A: biomechanical limits and power-and-force-limiting (PFL) speeds.

This module is the one place in the project that holds the numbers of ISO/TS 15066 Tables A.2 and A.3
and the PFL formulas of clause A.3 / A.4 (numbered as in the ISO 10218-2:2025 calculator). The
transcription and its sources are in `shared/reference/reference_numbers.md`, sections 1 and 2; the
source tags in the comments below (S-A, S-B, ...) are that file's.

Units: force F in N, pressure p in N/cm^2, contact area A in cm^2 (so p*A is in N), effective spring
constant k in N/mm (converted to N/m inside the formulas), masses in kg, speeds in m/s, energy in J.

Run `python -m hrsf_drake.iso15066` for the table of regions with their allowed speeds for an
authored robot (`--robot`, default the iiwa; `--json` for machine-readable output); the command line
lives in `iso15066/cli.py` (`__main__.py` runs it).

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import enum
import math

from hrsf_drake import robot_data
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.robots import IIWA7, RobotSpec

R = BodyRegion


@dataclasses.dataclass(frozen=True)
class BodyArea:
    """One of the 29 specific body areas of Table A.2."""

    number: int
    region: BodyRegion
    name: str
    pressure_qs: float  # maximum permissible quasi-static pressure, N/cm^2


# ISO/TS 15066:2016 Table A.2, quasi-static pressure per specific body area (N/cm^2).
# Sources: S-A (region-level transcription), S-B (licensed copy: footnotes, dominant (D) and
# non-dominant (ND) hand values), S-C (six areas). Rows 18, 20, 23, 25 rest on S-B only; the forefinger
# end joint is D = 280, ND = 220 (reference note N2).
TABLE_A2_AREAS: tuple[BodyArea, ...] = (
    BodyArea(1, R.SKULL_FOREHEAD, "Middle of forehead", 130),
    BodyArea(2, R.SKULL_FOREHEAD, "Temple", 110),
    BodyArea(3, R.FACE, "Masticatory muscle", 110),
    BodyArea(4, R.NECK, "Neck muscle", 140),
    BodyArea(5, R.NECK, "Seventh neck muscle", 210),
    BodyArea(6, R.BACK_SHOULDERS, "Shoulder joint", 160),
    BodyArea(7, R.BACK_SHOULDERS, "Fifth lumbar vertebra", 210),
    BodyArea(8, R.CHEST, "Sternum", 120),
    BodyArea(9, R.CHEST, "Pectoral muscle", 170),
    BodyArea(10, R.ABDOMEN, "Abdominal muscle", 140),
    BodyArea(11, R.PELVIS, "Pelvic bone", 210),
    BodyArea(12, R.UPPER_ARMS, "Deltoid muscle", 190),
    BodyArea(13, R.UPPER_ARMS, "Humerus", 220),
    BodyArea(14, R.LOWER_ARMS, "Radial bone", 190),
    BodyArea(15, R.LOWER_ARMS, "Forearm muscle", 180),
    BodyArea(16, R.LOWER_ARMS, "Arm nerve", 180),
    BodyArea(17, R.HANDS, "Forefinger pad D", 300),
    BodyArea(18, R.HANDS, "Forefinger pad ND", 270),
    BodyArea(19, R.HANDS, "Forefinger end joint D", 280),
    BodyArea(20, R.HANDS, "Forefinger end joint ND", 220),
    BodyArea(21, R.HANDS, "Thenar eminence", 200),
    BodyArea(22, R.HANDS, "Palm D", 260),
    BodyArea(23, R.HANDS, "Palm ND", 260),
    BodyArea(24, R.HANDS, "Back of the hand D", 200),
    BodyArea(25, R.HANDS, "Back of the hand ND", 190),
    BodyArea(26, R.THIGHS, "Thigh muscle", 250),
    BodyArea(27, R.THIGHS, "Kneecap", 220),
    BodyArea(28, R.LOWER_LEGS, "Middle of shin", 220),
    BodyArea(29, R.LOWER_LEGS, "Calf muscle", 210),
)

# ISO/TS 15066:2016 Table A.2, maximum permissible quasi-static force per body region (N).
# Sources: S-A, S-B, S-C; the force is given per region, the pressure per area.
TABLE_A2_FORCE_QS: dict[BodyRegion, float] = {
    R.SKULL_FOREHEAD: 130,
    R.FACE: 65,
    R.NECK: 150,
    R.BACK_SHOULDERS: 210,
    R.CHEST: 140,
    R.ABDOMEN: 110,
    R.PELVIS: 180,
    R.UPPER_ARMS: 150,
    R.LOWER_ARMS: 160,
    R.HANDS: 140,
    R.THIGHS: 220,
    R.LOWER_LEGS: 130,
}

# ISO/TS 15066:2016 Table A.2 footnotes c/d: transient limits are the quasi-static values times 2
# (S-B; S-H reads it as "at least 2x").
TRANSIENT_MULTIPLIER = 2.0

# Clause A.3.2: transient contact with the skull, forehead and face is not permissible (S-B, note N1).
TRANSIENT_NOT_PERMITTED = frozenset({R.SKULL_FOREHEAD, R.FACE})
# The neck keeps only its quasi-static limits: the ISO 10218-2:2025 calculator (S-H) gives it no
# transient value, so this project treats transient neck contact with the quasi-static limits
# (conservative reading of reference note N1).
QUASI_STATIC_ONLY = frozenset({R.NECK})


@dataclasses.dataclass(frozen=True)
class BodyModel:
    """ISO/TS 15066:2016 Table A.3: effective spring constant and effective mass of a region."""

    spring_constant: float  # k, N/mm
    effective_mass: float  # m_H, kg (for a 75 kg adult)


# ISO/TS 15066:2016 Table A.3 (sources S-A, S-B, S-D, S-F; verified in at least two).
TABLE_A3: dict[BodyRegion, BodyModel] = {
    R.SKULL_FOREHEAD: BodyModel(150, 4.4),
    R.FACE: BodyModel(75, 4.4),
    R.NECK: BodyModel(50, 1.2),
    R.BACK_SHOULDERS: BodyModel(35, 40),
    R.CHEST: BodyModel(25, 40),
    R.ABDOMEN: BodyModel(10, 40),
    R.PELVIS: BodyModel(25, 40),
    R.UPPER_ARMS: BodyModel(30, 3),
    R.LOWER_ARMS: BodyModel(40, 2),
    R.HANDS: BodyModel(75, 0.6),
    R.THIGHS: BodyModel(50, 75),
    R.LOWER_LEGS: BodyModel(60, 75),
}


class Contact(enum.Enum):
    """The two contact situations of ISO/TS 15066 clause 5.5.5."""

    QUASI_STATIC = "quasi_static"  # clamping or crushing
    TRANSIENT = "transient"  # free impact, the body part can recoil


def areas_of(region: BodyRegion) -> tuple[BodyArea, ...]:
    return tuple(area for area in TABLE_A2_AREAS if area.region is region)


def body_area(number: int) -> BodyArea:
    for area in TABLE_A2_AREAS:
        if area.number == number:
            return area
    raise ValueError(f"Table A.2 has body areas 1 to {len(TABLE_A2_AREAS)}, not {number}")


def transient_factor(region: BodyRegion) -> float:
    """The factor from quasi-static to transient limits; 1 where only quasi-static limits apply."""
    if region in TRANSIENT_NOT_PERMITTED or region in QUASI_STATIC_ONLY:
        return 1.0
    return TRANSIENT_MULTIPLIER


def force_limit(region: BodyRegion, contact: Contact) -> float:
    """The maximum permissible force (N) of a region for a contact type.

    For a region where transient contact is not permitted (skull, face), the transient value returned
    is the quasi-static one; `transient_permitted` tells the caller that such contact must be avoided.
    """
    force = TABLE_A2_FORCE_QS[region]
    return force * (transient_factor(region) if contact is Contact.TRANSIENT else 1.0)


def pressure_limit(region: BodyRegion, contact: Contact, area_number: int | None = None) -> float:
    """The maximum permissible pressure (N/cm^2): of one area, or the smallest over the region."""
    if area_number is None:
        pressure = min(area.pressure_qs for area in areas_of(region))
    else:
        area = body_area(area_number)
        if area.region is not region:
            raise ValueError(f"body area {area_number} ({area.name}) is in {area.region.value}, "
                             f"not {region.value}")
        pressure = area.pressure_qs
    return pressure * (transient_factor(region) if contact is Contact.TRANSIENT else 1.0)


def transient_permitted(region: BodyRegion) -> bool:
    return region not in TRANSIENT_NOT_PERMITTED


# --- PFL formulas (ISO/TS 15066 Annex A, numbered as in the ISO 10218-2:2025 calculator, S-H) ---

def _k_si(spring_constant_n_per_mm: float) -> float:
    if not spring_constant_n_per_mm > 0:
        raise ValueError(f"spring constant must be > 0 N/mm, got {spring_constant_n_per_mm}")
    return spring_constant_n_per_mm * 1000.0


def transferred_energy(force: float, spring_constant: float) -> float:
    """E = F^2 / (2k) in J (Annex A, A.1), with F in N and k in N/mm."""
    return force ** 2 / (2.0 * _k_si(spring_constant))


def transferred_energy_from_pressure(pressure: float, area: float, spring_constant: float) -> float:
    """E = (p A)^2 / (2k) in J (Annex A, A.2), with p in N/cm^2, A in cm^2, k in N/mm."""
    return transferred_energy(pressure * area, spring_constant)


def reduced_mass(human_mass: float, robot_mass: float) -> float:
    """mu = (1/m_H + 1/m_R)^-1 in kg (Annex A, A.3)."""
    if not (human_mass > 0 and robot_mass > 0):
        raise ValueError(f"masses must be > 0 kg, got m_H={human_mass}, m_R={robot_mass}")
    return 1.0 / (1.0 / human_mass + 1.0 / robot_mass)


def robot_effective_mass(moving_mass: float, payload: float) -> float:
    """m_R = M/2 + m_L in kg (Annex A, A.4): M the total mass of the robot's moving parts, m_L the
    effective payload (tool and workpiece)."""
    if not moving_mass > 0:
        raise ValueError(f"robot moving mass M must be > 0 kg, got {moving_mass}")
    if payload < 0:
        raise ValueError(f"payload m_L must be >= 0 kg, got {payload}")
    return moving_mass / 2.0 + payload


def impact_duration(region: BodyRegion, robot_mass: float) -> float:
    """How long a free (transient) impact of the robot on `region` lasts (s) in Annex A's model
    (A.3: the region a linear spring k between the reduced mass mu and a rigid robot): half a
    period, pi sqrt(mu / k), its peak at a quarter. A contact that lasts longer is held."""
    body = TABLE_A3[region]
    mu = reduced_mass(body.effective_mass, robot_mass)
    return math.pi * math.sqrt(mu / _k_si(body.spring_constant))


def max_speed_for_force(force: float, mu: float, spring_constant: float) -> float:
    """v_rel,max = F / sqrt(mu k) in m/s (Annex A, A.5), with k in N/mm."""
    return force / math.sqrt(mu * _k_si(spring_constant))


def max_speed_for_pressure(pressure: float, area: float, mu: float, spring_constant: float) -> float:
    """v_rel,max = p A / sqrt(mu k) in m/s (Annex A, A.6), p in N/cm^2, A in cm^2, k in N/mm."""
    return max_speed_for_force(pressure * area, mu, spring_constant)


def peak_force_at_speed(speed: float, mu: float, spring_constant: float) -> float:
    """The inverse of A.5: the peak force F = v sqrt(mu k) (N) of a linear-spring contact."""
    return speed * math.sqrt(mu * _k_si(spring_constant))


# The contact area (cm^2) for which Table A.3's effective spring constants are calibrated, "about 1 cm^2"
# (S-H; Table A.2's pressures were measured with a 1.4 x 1.4 cm probe). A larger area is
# non-conservative in the formulas below.
REFERENCE_CONTACT_AREA = 1.0


@dataclasses.dataclass(frozen=True)
class PflRobot:
    """The robot data that PFL needs: M, m_L and the contact area A of the part that can hit."""

    moving_mass: float  # M, kg
    payload: float  # m_L, kg
    contact_area: float = REFERENCE_CONTACT_AREA  # A, cm^2

    def __post_init__(self):
        robot_effective_mass(self.moving_mass, self.payload)  # validates M and m_L
        if not self.contact_area > 0:
            raise ValueError(f"contact_area must be > 0 cm^2, got {self.contact_area}")

    @property
    def effective_mass(self) -> float:
        return robot_effective_mass(self.moving_mass, self.payload)


def pfl_robot(robot: RobotSpec, contact_area: float = REFERENCE_CONTACT_AREA) -> PflRobot:
    """An authored robot with its tool, as PFL sees it (m_R = M/2 + m_L, masses from its URDF)."""
    return PflRobot(moving_mass=robot_data.moving_mass(robot), payload=robot_data.payload(robot),
                    contact_area=contact_area)


def iiwa_pfl_robot(contact_area: float = REFERENCE_CONTACT_AREA) -> PflRobot:
    """The authored iiwa with its screwdriver, as PFL sees it (m_R = M/2 + m_L)."""
    return pfl_robot(IIWA7, contact_area)


@dataclasses.dataclass(frozen=True)
class SpeedLimit:
    """The largest relative speed at which a contact with a region stays within Table A.2."""

    region: BodyRegion
    contact: Contact
    speed: float  # m/s, the smaller of the two below
    binding: str  # "force" or "pressure": the limit that gives `speed`
    speed_for_force: float  # m/s
    speed_for_pressure: float  # m/s
    force: float  # N, the force limit used
    pressure: float  # N/cm^2, the pressure limit used
    reduced_mass: float  # kg
    permitted: bool  # False for transient contact with skull or face (then the QS limits are used)


def allowed_speed(robot: PflRobot, region: BodyRegion, contact: Contact,
                  area_number: int | None = None) -> SpeedLimit:
    """The allowed relative speed of `robot` against `region` for one contact type.

    The pressure limit is the smallest of the region's areas unless `area_number` picks one.
    """
    body = TABLE_A3[region]
    mu = reduced_mass(body.effective_mass, robot.effective_mass)
    force = force_limit(region, contact)
    pressure = pressure_limit(region, contact, area_number)
    v_force = max_speed_for_force(force, mu, body.spring_constant)
    v_pressure = max_speed_for_pressure(pressure, robot.contact_area, mu, body.spring_constant)
    binding = "force" if v_force <= v_pressure else "pressure"
    return SpeedLimit(
        region=region, contact=contact, speed=min(v_force, v_pressure), binding=binding,
        speed_for_force=v_force, speed_for_pressure=v_pressure, force=force, pressure=pressure,
        reduced_mass=mu,
        permitted=contact is Contact.QUASI_STATIC or transient_permitted(region))


def allowed_speeds(robot: PflRobot, region: BodyRegion) -> dict[Contact, SpeedLimit]:
    """The allowed quasi-static and transient speeds of `robot` against `region`."""
    return {contact: allowed_speed(robot, region, contact) for contact in Contact}

