#!/usr/bin/env python3
"""Writes `ur5e.urdf`, the Universal Robots UR5e with the project's screwdriver, from the tables below.

Run `python models/ur5e/make_ur5e.py` after changing a number; `--check` exits 1 when the committed
URDF differs from what this script writes (a test does the same check). Standard library only,
deterministic output. The sources are in `README.md` beside this file.

Frames. The published kinematics are standard Denavit-Hartenberg parameters: DH frame F_i is
F_{i-1} Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), F_0 the base. A URDF joint rotates its child *after*
its fixed origin, so the link frame L_i of link i is F_{i-1} Rz(theta_i): on joint i's axis (its z),
and joint i's origin in L_{i-1} is Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) (identity for joint 1).
DH frame F_i is then L_i Tz(d_i) Tx(a_i) Rx(alpha_i); UR publishes each link's centre of mass in F_i,
and this script converts it into L_i. F_6 is the tool flange (`ur5e_flange`); the screwdriver is
mounted on it exactly as on the iiwa (link `tool`, 1.0 kg, TCP frame `tcp` 0.21 m out of the flange).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from hrsf_drake.models.generated_file import generator_main

URDF_PATH = Path(__file__).resolve().parent / "ur5e.urdf"

PI = math.pi
# Universal Robots, "DH parameters for calculations of kinematics and dynamics" (UR5e row):
# (d_i m, a_i m, alpha_i rad) for joints 1..6, link masses (kg) and centres of mass in F_i (m).
DH = [(0.1625, 0.0, PI / 2), (0.0, -0.425, 0.0), (0.0, -0.3922, 0.0),
      (0.1333, 0.0, PI / 2), (0.0997, 0.0, -PI / 2), (0.0996, 0.0, 0.0)]
MASSES = [3.761, 8.058, 2.846, 1.37, 1.3, 0.365]
COMS = [(0.0, -0.02561, 0.00193), (0.2125, 0.0, 0.11336), (0.15, 0.0, 0.0265),
        (0.0, -0.0018, 0.01634), (0.0, 0.0018, 0.01634), (0.0, 0.0, -0.001159)]
LINKS = ["ur5e_shoulder_link", "ur5e_upper_arm_link", "ur5e_forearm_link",
         "ur5e_wrist_1_link", "ur5e_wrist_2_link", "ur5e_wrist_3_link"]
JOINTS = ["ur5e_shoulder_pan_joint", "ur5e_shoulder_lift_joint", "ur5e_elbow_joint",
          "ur5e_wrist_1_joint", "ur5e_wrist_2_joint", "ur5e_wrist_3_joint"]
# UR5e technical specifications: working range +-360 deg and 180 deg/s in every joint. Joint
# torques 150 N m (base, shoulder, elbow) and 28 N m (the three wrists): UR's "Max. joint torques"
# article, as Universal Robots' ROS description quotes it (ur_description, ur5e joint_limits.yaml).
POSITION_LIMIT = 2 * PI
VELOCITY_LIMIT = PI
EFFORTS = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]

# Approximate primitive geometry per link, in its link frame L_i (not UR's CAD):
# (name, shape, size, xyz, rpy); cylinder size (radius, length), capsule (radius, length).
# The upper arm's and forearm's tubes lie along the link at the axial offset of the published
# centre of mass; the base is the technical specifications' 149 mm footprint.
Z_UPPER, Z_FORE = COMS[1][2], COMS[2][2]
GEOMETRY = {
    "ur5e_base_link": [("base", "cylinder", (0.0745, 0.09), (0, 0, 0.045), (0, 0, 0))],
    "ur5e_shoulder_link": [
        ("column", "cylinder", (0.06, 0.1325), (0, 0, 0.15625), (0, 0, 0)),
        ("shoulder_joint", "cylinder", (0.06, 0.14), (0, -0.07, 0.1625), (PI / 2, 0, 0))],
    "ur5e_upper_arm_link": [
        ("tube", "capsule", (0.054, 0.425), (-0.2125, 0, Z_UPPER), (0, PI / 2, 0))],
    "ur5e_forearm_link": [
        ("elbow_joint", "cylinder", (0.05, 0.11), (0, 0, 0.07), (0, 0, 0)),
        ("tube", "capsule", (0.04, 0.3922), (-0.1961, 0, Z_FORE), (0, PI / 2, 0))],
    "ur5e_wrist_1_link": [("housing", "cylinder", (0.045, 0.1333), (0, 0, 0.06665), (0, 0, 0))],
    "ur5e_wrist_2_link": [("housing", "cylinder", (0.045, 0.1447), (0, 0, 0.02735), (0, 0, 0))],
    "ur5e_wrist_3_link": [("housing", "cylinder", (0.045, 0.1446), (0, 0, 0.0273), (0, 0, 0))],
}
# Inertia of each moving link: a solid cylinder (radius, length, axis in L_i) of the link's mass
# about its centre of mass; approximate (UR's DH page gives masses and centres of mass only).
INERTIA_SHAPES = [(0.06, 0.1625, "z"), (0.054, 0.425, "x"), (0.04, 0.3922, "x"),
                  (0.045, 0.12, "z"), (0.045, 0.12, "z"), (0.045, 0.05, "z")]
TOOL_MASS = 1.0


def _fmt(x: float) -> str:
    text = f"{x:.9f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _vec(v) -> str:
    return " ".join(_fmt(x) for x in v)


def _rx(alpha: float, p):
    c, s = math.cos(alpha), math.sin(alpha)
    return (p[0], c * p[1] - s * p[2], s * p[1] + c * p[2])


def com_in_link(i: int) -> tuple[float, float, float]:
    """Link i's centre of mass in its link frame L_i: Tz(d_i) Tx(a_i) Rx(alpha_i) applied to the
    published centre of mass in F_i."""
    d, a, alpha = DH[i]
    p = _rx(alpha, COMS[i])
    return (p[0] + a, p[1], p[2] + d)


def cylinder_inertia(mass: float, radius: float, length: float, axis: str) -> dict[str, float]:
    along = mass * radius ** 2 / 2
    across = mass * (3 * radius ** 2 + length ** 2) / 12
    return {f"i{k}{k}": along if k == axis else across for k in "xyz"}


def _geometry_xml(link: str, material: str) -> list[str]:
    out = []
    for name, shape, size, xyz, rpy in GEOMETRY[link]:
        geometry = f'<{shape} radius="{_fmt(size[0])}" length="{_fmt(size[1])}"/>'
        for tag in ("visual", "collision"):
            out += [f'    <{tag} name="{link}_{name}">',
                    f'      <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
                    f"      <geometry>{geometry}</geometry>"]
            if tag == "visual":
                out.append(f'      <material name="{material}"/>')
            out.append(f"    </{tag}>")
    return out


HEADER = """<?xml version="1.0"?>
<!--
  Universal Robots UR5e with an electric screwdriver, generated by make_ur5e.py (do not edit by hand)
  from published data (sources: README.md beside this file):
  - kinematics: UR's DH parameters d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333,
    d5 = 0.0997, d6 = 0.0996 m, alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]. Link frame i sits on joint i's
    axis (DH frame i-1 turned by theta_i); the flange `ur5e_flange` is DH frame 6. At q = 0 the arm
    is stretched out horizontally along -x of the base.
  - link masses and centres of mass: UR's "DH parameters for calculations of kinematics and
    dynamics" page (centres of mass converted from the DH frames into the link frames).
  - limits: +-2 pi rad and pi rad/s in every joint (UR5e technical specifications; payload 5 kg,
    reach 850 mm), torques 150/150/150/28/28/28 N m (UR's "Max. joint torques" article).
  - approximate: inertias of solid cylinders of the link's mass, collision and visual geometry of
    primitives (UR's page gives neither); the base link carries no mass (it is welded).

  Total moving mass (links 1-6): M = {M} kg. Payload (the screwdriver, link "tool"): m_L = {m_L} kg.
  ISO/TS 15066 A.4: m_R = M/2 + m_L = {m_R} kg. hrsf_drake.robot_data reads these masses from this
  file; tests check that Drake's plant agrees.
-->
<robot name="ur5e" xmlns:drake="http://drake.mit.edu">
  <material name="ur_blue"><color rgba="0.35 0.60 0.82 1"/></material>
  <material name="ur_grey"><color rgba="0.78 0.78 0.80 1"/></material>
  <material name="tool_black"><color rgba="0.12 0.12 0.13 1"/></material>
  <material name="tool_steel"><color rgba="0.65 0.66 0.70 1"/></material>
"""

TOOL = """
  <!-- Screwdriver: the iiwa's (models/iiwa7/iiwa7.urdf), a 1.0 kg electric screwdriver on the
       flange, motor housing 0.07 m diameter and 0.16 m long, a 0.05 m bit; the tool centre point
       (TCP) is the bit's tip, 0.21 m from the flange, with z pointing out of the tool. -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00244" ixy="0" ixz="0" iyy="0.00244" iyz="0" izz="0.00061"/>
    </inertial>
    <visual name="tool_body">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.16"/></geometry>
      <material name="tool_black"/>
    </visual>
    <collision name="tool_body">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.16"/></geometry>
    </collision>
    <visual name="tool_bit">
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
      <material name="tool_steel"/>
    </visual>
    <collision name="tool_bit">
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="ur5e_wrist_3_link"/>
    <child link="tool"/>
    <origin xyz="0 0 {d6}" rpy="0 0 0"/>
  </joint>
  <frame name="tcp" link="tool" xyz="0 0 0.21" rpy="0 0 0"/>
"""


def make_urdf() -> str:
    M = sum(MASSES)
    out = [HEADER.replace("{M}", _fmt(M)).replace("{m_L}", _fmt(TOOL_MASS))
           .replace("{m_R}", _fmt(M / 2 + TOOL_MASS)).rstrip("\n")]
    out += ["", '  <link name="ur5e_base_link">'] + _geometry_xml("ur5e_base_link", "ur_grey")
    out.append("  </link>")
    for i, (link, joint) in enumerate(zip(LINKS, JOINTS)):
        inertia = cylinder_inertia(MASSES[i], *INERTIA_SHAPES[i])
        out += ["", f'  <link name="{link}">', "    <inertial>",
                f'      <origin xyz="{_vec(com_in_link(i))}" rpy="0 0 0"/>',
                f'      <mass value="{_fmt(MASSES[i])}"/>',
                f'      <inertia ixx="{inertia["ixx"]:.6g}" ixy="0" ixz="0" '
                f'iyy="{inertia["iyy"]:.6g}" iyz="0" izz="{inertia["izz"]:.6g}"/>',
                "    </inertial>"]
        out += _geometry_xml(link, "ur_blue" if i in (1, 2) else "ur_grey")
        out.append("  </link>")
        d, a, alpha = DH[i - 1] if i > 0 else (0.0, 0.0, 0.0)
        out += [f'  <joint name="{joint}" type="revolute">',
                f'    <parent link="{"ur5e_base_link" if i == 0 else LINKS[i - 1]}"/>',
                f'    <child link="{link}"/>',
                f'    <origin xyz="{_vec((a, 0.0, d))}" rpy="{_vec((alpha, 0.0, 0.0))}"/>',
                '    <axis xyz="0 0 1"/>',
                f'    <limit lower="{_fmt(-POSITION_LIMIT)}" upper="{_fmt(POSITION_LIMIT)}" '
                f'effort="{_fmt(EFFORTS[i])}" velocity="{_fmt(VELOCITY_LIMIT)}"/>',
                "  </joint>"]
    d6 = DH[5][0]
    out += ["", "  <!-- The tool flange: DH frame 6. -->",
            f'  <frame name="ur5e_flange" link="ur5e_wrist_3_link" xyz="0 0 {_fmt(d6)}" rpy="0 0 0"/>']
    out.append(TOOL.replace("{d6}", _fmt(d6)).rstrip("\n"))
    out += ["", "  <!-- The arm's links and tool never touch each other on the studied paths; modelling",
            "       self-contact would only add stiff, spurious contacts between the primitives. -->",
            '  <drake:collision_filter_group name="ur5e_self">']
    out += [f'    <drake:member link="{link}"/>' for link in ["ur5e_base_link", *LINKS, "tool"]]
    out += ['    <drake:ignored_collision_filter_group name="ur5e_self"/>',
            "  </drake:collision_filter_group>", ""]
    for i, joint in enumerate(JOINTS, start=1):
        out += [f'  <transmission type="SimpleTransmission" name="ur5e_tran_{i}">',
                f'    <robotNamespace>/ur5e</robotNamespace><joint name="{joint}"/>',
                f'    <actuator name="ur5e_motor_{i}"><mechanicalReduction>1</mechanicalReduction>'
                "</actuator>",
                "  </transmission>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    return generator_main(argv, description=__doc__.splitlines()[0], output=URDF_PATH,
                          make_text=make_urdf, generator=Path(__file__).name)

if __name__ == "__main__":
    sys.exit(main())
