"""The command line of the ISO/TS 15066 core (`python -m hrsf_drake.iso15066`): the body regions
with their limits and the allowed PFL speeds for a robot of the registry (`robots.py`), its masses
read from its authored URDF.

    python -m hrsf_drake.iso15066                   # the authored iiwa 7 with its screwdriver
    python -m hrsf_drake.iso15066 --robot ur5e      # the authored UR5e with its screwdriver
    python -m hrsf_drake.iso15066 --json --payload 0

Plain Python: no Drake.
"""

from __future__ import annotations

import argparse
import json
import sys

from hrsf_drake import robot_data
from hrsf_drake.iso15066 import (
    REFERENCE_CONTACT_AREA, TABLE_A3, TRANSIENT_MULTIPLIER, BodyRegion, Contact, PflRobot,
    allowed_speeds, areas_of, force_limit, pressure_limit, transient_factor, transient_permitted)
from hrsf_drake.robots import IIWA7, ROBOTS, robot_spec


def region_table(robot: PflRobot) -> list[dict]:
    """Every region with its areas, limits, Table A.3 values and allowed speeds, as plain data."""
    rows = []
    for region in BodyRegion:
        speeds = allowed_speeds(robot, region)
        rows.append({
            "region": region.value,
            "title": region.title,
            "label": region.label,
            "areas": [
                {"number": a.number, "name": a.name, "pressure_qs_n_per_cm2": a.pressure_qs,
                 "pressure_transient_n_per_cm2": a.pressure_qs * transient_factor(region)}
                for a in areas_of(region)],
            "force_qs_n": force_limit(region, Contact.QUASI_STATIC),
            "force_transient_n": force_limit(region, Contact.TRANSIENT),
            "pressure_qs_min_n_per_cm2": pressure_limit(region, Contact.QUASI_STATIC),
            "transient_permitted": transient_permitted(region),
            "spring_constant_n_per_mm": TABLE_A3[region].spring_constant,
            "effective_mass_kg": TABLE_A3[region].effective_mass,
            "reduced_mass_kg": speeds[Contact.QUASI_STATIC].reduced_mass,
            "speeds": {
                contact.value: {
                    "speed_m_per_s": s.speed, "binding": s.binding,
                    "speed_for_force_m_per_s": s.speed_for_force,
                    "speed_for_pressure_m_per_s": s.speed_for_pressure,
                    "permitted": s.permitted}
                for contact, s in speeds.items()},
        })
    return rows


def format_region_table(robot: PflRobot) -> str:
    lines = [
        f"ISO/TS 15066 PFL speeds for M = {robot.moving_mass:.3f} kg, m_L = {robot.payload:.3f} kg "
        f"(m_R = M/2 + m_L = {robot.effective_mass:.3f} kg), contact area A = "
        f"{robot.contact_area:g} cm^2",
        "",
        f"{'region':<16}{'areas':>6}{'F_QS':>7}{'p_QS':>7}{'k':>6}{'m_H':>6}{'mu':>7}"
        f"{'v_QS m/s':>10} {'(binds)':<10}{'v_T m/s':>9} {'(binds)':<10}",
        f"{'':<16}{'':>6}{'N':>7}{'N/cm2':>7}{'N/mm':>6}{'kg':>6}{'kg':>7}",
    ]
    for row in region_table(robot):
        qs = row["speeds"][Contact.QUASI_STATIC.value]
        tr = row["speeds"][Contact.TRANSIENT.value]
        transient = (f"{tr['speed_m_per_s']:>9.3f} ({tr['binding']})" if tr["permitted"]
                     else f"{'n/a':>9} (not permitted)")
        lines.append(
            f"{row['region']:<16}{len(row['areas']):>6}{row['force_qs_n']:>7.0f}"
            f"{row['pressure_qs_min_n_per_cm2']:>7.0f}{row['spring_constant_n_per_mm']:>6.0f}"
            f"{row['effective_mass_kg']:>6.1f}{row['reduced_mass_kg']:>7.3f}"
            f"{qs['speed_m_per_s']:>10.3f} ({qs['binding']:<8}){transient}")
    lines += [
        "",
        "p_QS is the smallest quasi-static pressure of the region's areas; v = min(F, pA)/sqrt(mu k).",
        "Transient limits are 2x the quasi-static ones; the neck keeps its quasi-static limits, and",
        "transient contact with the skull, forehead and face is not permitted (clause A.3.2).",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m hrsf_drake.iso15066",
        description="ISO/TS 15066 body regions with the allowed PFL speeds for a robot.")
    parser.add_argument("--robot", choices=sorted(ROBOTS), default=IIWA7.name,
                        help="the authored robot whose URDF gives M and m_L (default %(default)s)")
    parser.add_argument("--moving_mass", "--moving-mass", type=float, default=None,
                        help="M, total mass of the robot's moving parts in kg (default: the "
                             "robot's moving links)")
    parser.add_argument("--payload", type=float, default=None,
                        help="m_L, effective payload in kg (default: the robot's screwdriver)")
    parser.add_argument("--contact_area", "--contact-area", type=float,
                        default=REFERENCE_CONTACT_AREA,
                        help="A, contact area in cm^2 (default %(default)g)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    spec = robot_spec(args.robot)
    moving_mass = robot_data.moving_mass(spec) if args.moving_mass is None else args.moving_mass
    payload = robot_data.payload(spec) if args.payload is None else args.payload
    try:
        robot = PflRobot(moving_mass, payload, args.contact_area)
    except ValueError as e:
        parser.error(str(e))
    if args.json:
        json.dump({"robot": {"moving_mass_kg": robot.moving_mass, "payload_kg": robot.payload,
                             "effective_mass_kg": robot.effective_mass,
                             "contact_area_cm2": robot.contact_area},
                   "transient_multiplier": TRANSIENT_MULTIPLIER,
                   "regions": region_table(robot)}, sys.stdout, indent=2)
        print()
    else:
        print(format_region_table(robot))
    return 0


if __name__ == "__main__":
    sys.exit(main())
