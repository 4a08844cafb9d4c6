#!/usr/bin/env python3
"""Writes `mannequin.urdf`, the HRSF-Drake worker mannequin, from the table of dimensions below.

Run `python models/mannequin/make_mannequin.py` after changing a number; `--check` exits 1 when the
committed URDF differs from what this script writes (a test does the same check). Standard library
only, deterministic output.

The mannequin is a 50th-percentile adult male of stature 1.75 m and mass 75 kg, built from one
primitive shape per body part. Each part's visual and collision geometry are named by the part names
of `hrsf_drake.body_regions.MANNEQUIN_PARTS`; the keypoint frames are `kp_<keypoint>` for every
key of `hrsf_drake.body_regions.KEYPOINTS`.

Sources of the numbers:
  [W]   D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., Wiley 2009,
        Fig. 4.1 (after Drillis & Contini 1966): heights and lengths as fractions of stature H:
        shoulder 0.818 H (1.43 m), chin 0.870 H, vertex to chin 0.130 H, hip 0.530 H (0.93 m),
        knee 0.285 H (0.50 m), ankle 0.039 H (0.07 m), upper arm 0.186 H, forearm 0.146 H,
        hand 0.108 H (0.19 m), foot length 0.152 H, foot breadth 0.055 H, chest breadth 0.174 H
        (0.30 m), hip breadth 0.191 H (0.33 m).
  [dL]  P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
        J. Biomechanics 29(9):1223-1230, 1996, Table 4 (males): segment masses in % of body mass:
        head (with neck) 6.94, trunk 43.46 = upper trunk 15.96 + middle trunk 16.33 + lower trunk
        11.17, upper arm 2.71, forearm 1.62, hand 0.61, thigh 14.16, shank 4.33, foot 1.37.
  [A2]  C. C. Gordon et al., 2012 Anthropometric Survey of U.S. Army Personnel (ANSUR II),
        NATICK/TR-15/007, 2014; male means, rounded and approximate: stature 1.75, biacromial
        breadth 0.39-0.40, bideltoid breadth 0.50, head length 0.20, head breadth 0.155, neck
        circumference 0.38-0.39, chest depth 0.24-0.25, waist depth 0.22, crotch height 0.84,
        foot length 0.27 m.
  [ROM] American Academy of Orthopaedic Surgeons, Joint Motion: Method of Measuring and Recording,
        1965, and J. M. Soucie et al., Haemophilia 17(3):500-507, 2011: normal ranges of motion.

Simplifications: one primitive per part, a rigid foot (no ankle joint), a rigid hand, no forearm
pronation. Breadths are a little below the survey means where the arms hanging at the sides would
otherwise pass through the torso or pelvis. Masses are de Leva's; each segment's mass is spread
over its parts in proportion to their volume (uniform density within a segment), and the inertia of
each link is that of its solid primitives (parallel-axis theorem), so it is positive definite.

Frames: every link frame is parallel to the base frame in the all-zero configuration, and every
joint origin has rpy = 0. Positions in the tables below are in the base frame B of the standing
mannequin (x forward, y to the mannequin's left, z up, soles at z = 0), and are converted into link
frames here.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from hrsf_drake.models.generated_file import generator_main

URDF_PATH = Path(__file__).with_name("mannequin.urdf")

MODEL_NAME = "mannequin"
STATURE = 1.75  # m, 50th-percentile adult male [A2]
BODY_MASS = 75.0  # kg

# ---------------------------------------------------------------------------------------------
# Segment masses, % of body mass, de Leva (1996) Table 4, males [dL].
SEGMENT_MASS_PERCENT = {
    "head": 6.94,  # head and neck, vertex to C7: spread over skull, face and neck
    "upper_trunk": 15.96,  # suprasternale to xiphoid: chest, upper_back, shoulders
    "middle_trunk": 16.33,  # xiphoid to omphalion: abdomen, lower_back
    "lower_trunk": 11.17,  # omphalion to hip joint centres: pelvis
    "upper_arm": 2.71,
    "forearm": 1.62,
    "hand": 0.61,
    "thigh": 14.16,
    "shank": 4.33,
    "foot": 1.37,
}
# Bodies that exist only to chain the axes of a multi-DOF joint.
TINY_MASS = 1e-3  # kg
TINY_INERTIA = 1e-6  # kg m^2 (a 1 g ball of radius 5 cm)

# ---------------------------------------------------------------------------------------------
# Heights above the floor and lateral offsets, metres, in the standing pose [W], [A2].
Z_VERTEX = 1.750  # top of the head, = STATURE
Z_HEAD_CENTRE = 1.635  # centre of the skull ellipsoid (vertex - skull half height)
Z_HEAD_NECK = 1.580  # neck_yaw axis, near the atlanto-occipital joint
Z_NECK_BASE = 1.470  # neck_pitch axis and kp_neck: base of the neck (C7/T1), top of the torso
Z_SHOULDER = 1.430  # glenohumeral joint centre, 0.818 H [W]
Z_ELBOW = 1.130  # shoulder - upper arm 0.30 (0.186 H = 0.326 acromion-elbow [W])
Z_WRIST = 0.870  # elbow - forearm 0.26 (0.146 H = 0.256 [W])
Z_FINGERTIP = 0.680  # wrist - hand 0.19 (0.108 H = 0.189 [W])
Z_CHEST_BOTTOM = 1.260  # upper/middle trunk boundary (about the xiphoid)
Z_LUMBAR = 1.050  # lumbar joint, about the omphalion (navel), middle/lower trunk boundary
Z_HIP = 0.920  # hip joint centre; greater trochanter 0.530 H = 0.928 [W]
Z_KNEE = 0.500  # knee joint centre, 0.285 H = 0.499 [W]
Z_ANKLE = 0.080  # ankle joint centre, 0.039 H = 0.068 [W] (lateral malleolus ~0.07-0.08)
Y_SHOULDER = 0.195  # half the biacromial breadth 0.39 m [A2]
Y_HIP = 0.090  # half the distance between the hip joint centres (0.18 m)

# Shape sizes, metres [A2].
SKULL_SEMI_AXES = (0.100, 0.078, 0.115)  # head length 0.20, breadth 0.156, vertex-chin 0.23
FACE_SEMI_AXES = (0.055, 0.062, 0.075)  # brow (1.665) to chin (1.515), 0.124 wide
FACE_CENTRE_X = 0.055  # the face protrudes 1.8 cm in front of the skull at nose height
Z_FACE_CENTRE = 1.590
NECK_RADIUS = 0.060  # circumference 0.38 m
NECK_Z_RANGE = (1.450, 1.600)  # cylinder; its ends are buried in torso and skull
UPPER_TORSO_SIZE = (0.240, 0.300, Z_NECK_BASE - Z_CHEST_BOTTOM)  # depth, breadth, height
MID_TORSO_SIZE = (0.220, 0.290, Z_CHEST_BOTTOM - Z_LUMBAR)
PELVIS_SEMI_AXES = (0.110, 0.160, 0.110)  # hip breadth 0.32 m, crotch at 0.84 m
Z_PELVIS_CENTRE = 0.950
SHOULDER_RADIUS = 0.055  # bideltoid breadth 2 (0.195 + 0.055) = 0.50 m
UPPER_ARM_RADIUS = 0.045  # arm circumference 0.28-0.32 m
UPPER_ARM_Z_RANGE = (1.150, Z_SHOULDER)  # capsule axis; the caps reach 1.105 and 1.475
FOREARM_RADIUS = 0.036
FOREARM_Z_RANGE = (0.900, Z_ELBOW)
HAND_SEMI_AXES = (0.045, 0.020, (Z_WRIST - Z_FINGERTIP) / 2)  # breadth 0.09, length 0.19
THIGH_RADIUS = 0.070  # the seat is at Z_KNEE - THIGH_RADIUS = 0.43 m when sitting
THIGH_Z_RANGE = (0.530, Z_HIP)
SHANK_RADIUS = 0.050  # calf circumference 0.38 m at most
SHANK_Z_RANGE = (0.130, 0.470)
FOOT_SIZE = (0.265, 0.100, Z_ANKLE)  # length 0.152 H, breadth 0.10, sole at z = 0
FOOT_HEEL_X = -0.055  # the heel is 5.5 cm behind the ankle joint centre

# Colours (RGBA); randomised at render time.
SKIN = (0.87, 0.70, 0.58, 1.0)
HAIR = (0.30, 0.22, 0.15, 1.0)
SHIRT = (0.20, 0.32, 0.58, 1.0)
SLEEVE = (0.24, 0.37, 0.64, 1.0)
TROUSERS = (0.22, 0.23, 0.27, 1.0)
SHOES = (0.10, 0.09, 0.08, 1.0)

# ---------------------------------------------------------------------------------------------
# Links: name -> (origin in the standing base frame B, parent link, parent joint name).
# Joints: name -> (type, axis in the parent's (= child's) frame, lower, upper, velocity, effort).
# Signs (see README.md): positive flexion raises a limb forward, positive elbow/knee flexes,
# positive lumbar_pitch bends forward, positive neck_pitch looks down, positive abduction moves a
# limb away from the midline on both sides, positive shoulder rotation is internal rotation,
# positive wrist flexes the palm towards the body (palms face the thighs in the zero pose),
# positive lumbar_roll tilts the torso to its right, positive yaw turns left.
# Limits: [ROM]; base limits from the cell size; velocity limits about twice brisk human motion.
DEG = math.pi / 180.0


def _build_tables():
    links = {}  # name -> (p_BLo, parent, joint)
    joints = {}  # name -> (type, axis, lower, upper, velocity, effort)

    def add(link, p, parent, joint, jtype, axis, lower, upper, velocity, effort):
        links[link] = (p, parent, joint)
        joints[joint] = (jtype, axis, lower, upper, velocity, effort)

    origin = (0.0, 0.0, 0.0)
    add("base_x_link", origin, "world", "base_x", "prismatic", (1, 0, 0), -10.0, 10.0, 3.0, 1000.0)
    add("base_y_link", origin, "base_x_link", "base_y", "prismatic", (0, 1, 0), -10.0, 10.0, 3.0,
        1000.0)
    add("base", origin, "base_y_link", "base_yaw", "revolute", (0, 0, 1), -2 * math.pi, 2 * math.pi,
        6.0, 500.0)
    add("pelvis", (0.0, 0.0, Z_HIP), "base", "pelvis_height", "prismatic", (0, 0, 1), -0.60, 0.05,
        1.5, 1000.0)
    p_lumbar = (0.0, 0.0, Z_LUMBAR)
    add("lumbar_pitch_link", p_lumbar, "pelvis", "lumbar_pitch", "revolute", (0, 1, 0), -30 * DEG,
        70 * DEG, 3.0, 300.0)
    add("lumbar_roll_link", p_lumbar, "lumbar_pitch_link", "lumbar_roll", "revolute", (1, 0, 0),
        -35 * DEG, 35 * DEG, 3.0, 300.0)
    add("torso", p_lumbar, "lumbar_roll_link", "lumbar_yaw", "revolute", (0, 0, 1), -45 * DEG,
        45 * DEG, 3.0, 300.0)
    add("neck", (0.0, 0.0, Z_NECK_BASE), "torso", "neck_pitch", "revolute", (0, 1, 0), -60 * DEG,
        50 * DEG, 4.0, 60.0)
    add("head", (0.0, 0.0, Z_HEAD_NECK), "neck", "neck_yaw", "revolute", (0, 0, 1), -80 * DEG,
        80 * DEG, 5.0, 30.0)
    for side, s in (("left", 1.0), ("right", -1.0)):
        p_shoulder = (0.0, s * Y_SHOULDER, Z_SHOULDER)
        add(f"shoulder_{side}_flexion_link", p_shoulder, "torso", f"shoulder_{side}_flexion",
            "revolute", (0, -1, 0), -60 * DEG, 180 * DEG, 8.0, 120.0)
        add(f"shoulder_{side}_abduction_link", p_shoulder, f"shoulder_{side}_flexion_link",
            f"shoulder_{side}_abduction", "revolute", (s, 0, 0), -30 * DEG, 180 * DEG, 8.0, 120.0)
        add(f"upper_arm_{side}", p_shoulder, f"shoulder_{side}_abduction_link",
            f"shoulder_{side}_rotation", "revolute", (0, 0, -s), -90 * DEG, 70 * DEG, 8.0, 60.0)
        add(f"lower_arm_{side}", (0.0, s * Y_SHOULDER, Z_ELBOW), f"upper_arm_{side}",
            f"elbow_{side}", "revolute", (0, -1, 0), 0.0, 145 * DEG, 10.0, 80.0)
        add(f"hand_{side}", (0.0, s * Y_SHOULDER, Z_WRIST), f"lower_arm_{side}", f"wrist_{side}",
            "revolute", (-s, 0, 0), -70 * DEG, 80 * DEG, 12.0, 20.0)
        p_hip = (0.0, s * Y_HIP, Z_HIP)
        add(f"hip_{side}_flexion_link", p_hip, "pelvis", f"hip_{side}_flexion", "revolute",
            (0, -1, 0), -20 * DEG, 125 * DEG, 7.0, 250.0)
        add(f"thigh_{side}", p_hip, f"hip_{side}_flexion_link", f"hip_{side}_abduction",
            "revolute", (s, 0, 0), -30 * DEG, 45 * DEG, 5.0, 200.0)
        add(f"lower_leg_{side}", (0.0, s * Y_HIP, Z_KNEE), f"thigh_{side}", f"knee_{side}",
            "revolute", (0, 1, 0), 0.0, 140 * DEG, 10.0, 250.0)
    return links, joints


def _mid(lo_hi):
    return (lo_hi[0] + lo_hi[1]) / 2.0


def _len(lo_hi):
    return lo_hi[1] - lo_hi[0]


def _build_parts():
    """Part name -> (link, segment, shape, size, centre in B, rgba)."""
    parts = {
        "skull": ("head", "head", "ellipsoid", SKULL_SEMI_AXES, (0.0, 0.0, Z_HEAD_CENTRE), HAIR),
        "face": ("head", "head", "ellipsoid", FACE_SEMI_AXES, (FACE_CENTRE_X, 0.0, Z_FACE_CENTRE),
                 SKIN),
        "neck": ("neck", "head", "cylinder", (NECK_RADIUS, _len(NECK_Z_RANGE)),
                 (0.0, 0.0, _mid(NECK_Z_RANGE)), SKIN),
    }
    # The torso boxes are split at x = 0: the front halves are chest and abdomen, the rear halves
    # upper_back and lower_back.
    d, w, h = UPPER_TORSO_SIZE
    z = (Z_CHEST_BOTTOM + Z_NECK_BASE) / 2
    parts["chest"] = ("torso", "upper_trunk", "box", (d / 2, w, h), (d / 4, 0.0, z), SHIRT)
    parts["upper_back"] = ("torso", "upper_trunk", "box", (d / 2, w, h), (-d / 4, 0.0, z), SHIRT)
    d, w, h = MID_TORSO_SIZE
    z = (Z_LUMBAR + Z_CHEST_BOTTOM) / 2
    parts["abdomen"] = ("torso", "middle_trunk", "box", (d / 2, w, h), (d / 4, 0.0, z), SHIRT)
    parts["lower_back"] = ("torso", "middle_trunk", "box", (d / 2, w, h), (-d / 4, 0.0, z), SHIRT)
    parts["pelvis"] = ("pelvis", "lower_trunk", "ellipsoid", PELVIS_SEMI_AXES,
                       (0.0, 0.0, Z_PELVIS_CENTRE), TROUSERS)
    for side, s in (("left", 1.0), ("right", -1.0)):
        ys, yh = s * Y_SHOULDER, s * Y_HIP
        parts[f"shoulder_{side}"] = ("torso", "upper_trunk", "sphere", (SHOULDER_RADIUS,),
                                     (0.0, ys, Z_SHOULDER), SHIRT)
        parts[f"upper_arm_{side}"] = (f"upper_arm_{side}", f"upper_arm_{side}", "capsule",
                                      (UPPER_ARM_RADIUS, _len(UPPER_ARM_Z_RANGE)),
                                      (0.0, ys, _mid(UPPER_ARM_Z_RANGE)), SLEEVE)
        parts[f"lower_arm_{side}"] = (f"lower_arm_{side}", f"forearm_{side}", "capsule",
                                      (FOREARM_RADIUS, _len(FOREARM_Z_RANGE)),
                                      (0.0, ys, _mid(FOREARM_Z_RANGE)), SKIN)
        parts[f"hand_{side}"] = (f"hand_{side}", f"hand_{side}", "ellipsoid", HAND_SEMI_AXES,
                                 (0.0, ys, (Z_WRIST + Z_FINGERTIP) / 2), SKIN)
        parts[f"thigh_{side}"] = (f"thigh_{side}", f"thigh_{side}", "capsule",
                                  (THIGH_RADIUS, _len(THIGH_Z_RANGE)),
                                  (0.0, yh, _mid(THIGH_Z_RANGE)), TROUSERS)
        parts[f"lower_leg_{side}"] = (f"lower_leg_{side}", f"shank_{side}", "capsule",
                                      (SHANK_RADIUS, _len(SHANK_Z_RANGE)),
                                      (0.0, yh, _mid(SHANK_Z_RANGE)), TROUSERS)
        parts[f"foot_{side}"] = (f"lower_leg_{side}", f"foot_{side}", "box", FOOT_SIZE,
                                 (FOOT_HEEL_X + FOOT_SIZE[0] / 2, yh, FOOT_SIZE[2] / 2), SHOES)
    return parts


def _build_keypoints(parts):
    """Keypoint name -> (link, point in B)."""
    kp = {
        "head": ("head", (0.0, 0.0, Z_HEAD_CENTRE)),
        "neck": ("neck", (0.0, 0.0, Z_NECK_BASE)),
        "chest_center": ("torso", parts["chest"][4]),
        "pelvis_center": ("pelvis", parts["pelvis"][4]),
    }
    for side, s in (("left", 1.0), ("right", -1.0)):
        ys, yh = s * Y_SHOULDER, s * Y_HIP
        kp[f"shoulder_{side}"] = (f"upper_arm_{side}", (0.0, ys, Z_SHOULDER))
        kp[f"elbow_{side}"] = (f"lower_arm_{side}", (0.0, ys, Z_ELBOW))
        kp[f"wrist_{side}"] = (f"hand_{side}", (0.0, ys, Z_WRIST))
        kp[f"hand_{side}"] = (f"hand_{side}", parts[f"hand_{side}"][4])
        kp[f"hip_{side}"] = (f"thigh_{side}", (0.0, yh, Z_HIP))
        kp[f"knee_{side}"] = (f"lower_leg_{side}", (0.0, yh, Z_KNEE))
        kp[f"ankle_{side}"] = (f"lower_leg_{side}", (0.0, yh, Z_ANKLE))
    order = ["head", "neck", "chest_center", "pelvis_center"]
    for joint in ("shoulder", "elbow", "wrist", "hand", "hip", "knee", "ankle"):
        order += [f"{joint}_left", f"{joint}_right"]
    return {name: kp[name] for name in order}


# ---------------------------------------------------------------------------------------------
# Solid-body formulas: volume and the unit inertia (inertia / mass) about the centroid, in the
# shape's own frame (cylinder and capsule axes along z, as in Drake).
def shape_volume(shape, size):
    if shape == "box":
        a, b, c = size
        return a * b * c
    if shape == "sphere":
        (r,) = size
        return 4.0 / 3.0 * math.pi * r**3
    if shape == "ellipsoid":
        a, b, c = size
        return 4.0 / 3.0 * math.pi * a * b * c
    if shape == "cylinder":
        r, length = size
        return math.pi * r**2 * length
    if shape == "capsule":
        r, length = size
        return math.pi * r**2 * length + 4.0 / 3.0 * math.pi * r**3
    raise ValueError(f"unknown shape {shape!r}")


def unit_inertia(shape, size):
    """(Ixx, Iyy, Izz) / mass of a solid `shape` about its centroid."""
    if shape == "box":
        a, b, c = size
        return ((b * b + c * c) / 12, (a * a + c * c) / 12, (a * a + b * b) / 12)
    if shape == "sphere":
        (r,) = size
        i = 2.0 / 5.0 * r * r
        return (i, i, i)
    if shape == "ellipsoid":
        a, b, c = size
        return ((b * b + c * c) / 5, (a * a + c * c) / 5, (a * a + b * b) / 5)
    if shape == "cylinder":
        r, length = size
        i = (3 * r * r + length * length) / 12
        return (i, i, r * r / 2)
    if shape == "capsule":
        # The cylinder (length L) plus two hemispheres whose centroids lie 3r/8 beyond its ends.
        r, length = size
        v_cyl = math.pi * r * r * length
        v_hemi = 2.0 / 3.0 * math.pi * r**3
        v = v_cyl + 2 * v_hemi
        m_cyl, m_hemi = v_cyl / v, v_hemi / v
        i_axial = m_cyl * r * r / 2 + 2 * m_hemi * 2 * r * r / 5
        i_trans = (m_cyl * (length * length / 12 + r * r / 4)
                   + 2 * m_hemi * (2 * r * r / 5 + length * length / 4 + 3 * length * r / 8))
        return (i_trans, i_trans, i_axial)
    raise ValueError(f"unknown shape {shape!r}")


def segment_mass(segment):
    """The de Leva mass of `segment` ("upper_trunk", "thigh_left", ...), kg."""
    for suffix in ("_left", "_right"):
        if segment.endswith(suffix):
            segment = segment[: -len(suffix)]
    return BODY_MASS * SEGMENT_MASS_PERCENT[segment] / 100.0


def part_masses(parts):
    """Part name -> mass: each segment's de Leva mass spread by volume over its parts."""
    volume_of_segment = {}
    for link, segment, shape, size, _, _ in parts.values():
        volume_of_segment[segment] = (volume_of_segment.get(segment, 0.0)
                                      + shape_volume(shape, size))
    return {name: segment_mass(segment) * shape_volume(shape, size) / volume_of_segment[segment]
            for name, (link, segment, shape, size, _, _) in parts.items()}


def link_inertials(links, parts):
    """Link name -> (mass, p_LoLcm_L, inertia 3x3 about Lcm in L), from its parts."""
    masses = part_masses(parts)
    result = {}
    for link, (p_link, _, _) in links.items():
        members = [(name, p) for name, p in parts.items() if p[0] == link]
        if not members:
            i = TINY_INERTIA
            result[link] = (TINY_MASS, (0.0, 0.0, 0.0), ((i, 0, 0), (0, i, 0), (0, 0, i)))
            continue
        mass = sum(masses[name] for name, _ in members)
        centres = {name: _sub(p[4], p_link) for name, p in members}
        com = tuple(sum(masses[n] * centres[n][k] for n, _ in members) / mass for k in range(3))
        inertia = [[0.0] * 3 for _ in range(3)]
        for name, (_, _, shape, size, _, _) in members:
            m = masses[name]
            diag = unit_inertia(shape, size)
            d = _sub(centres[name], com)
            d2 = sum(x * x for x in d)
            for r in range(3):
                inertia[r][r] += m * diag[r]
                for c in range(3):
                    inertia[r][c] += m * ((d2 if r == c else 0.0) - d[r] * d[c])
        result[link] = (mass, com, tuple(tuple(row) for row in inertia))
    return result


def _sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


# ---------------------------------------------------------------------------------------------
# URDF text.
def _f(x):
    """A number as the shortest text that round-trips to 9 significant digits ("-0" -> "0")."""
    text = format(float(x), ".9g")
    return "0" if text in ("0", "-0") else text


def _v(values):
    return " ".join(_f(x) for x in values)


def _geometry(shape, size):
    if shape == "box":
        return f'<box size="{_v(size)}"/>'
    if shape == "sphere":
        return f'<sphere radius="{_f(size[0])}"/>'
    if shape == "ellipsoid":
        a, b, c = size
        return f'<drake:ellipsoid a="{_f(a)}" b="{_f(b)}" c="{_f(c)}"/>'
    if shape == "cylinder":
        return f'<cylinder radius="{_f(size[0])}" length="{_f(size[1])}"/>'
    if shape == "capsule":
        return f'<drake:capsule radius="{_f(size[0])}" length="{_f(size[1])}"/>'
    raise ValueError(f"unknown shape {shape!r}")


def make_urdf() -> str:
    """The text of mannequin.urdf."""
    links, joints = _build_tables()
    parts = _build_parts()
    keypoints = _build_keypoints(parts)
    inertials = link_inertials(links, parts)
    masses = part_masses(parts)
    total = sum(m for m, _, _ in inertials.values())
    top = max(p[4][2] + p[3][2] for p in parts.values() if p[2] == "ellipsoid")

    out = [
        '<?xml version="1.0"?>',
        "<!--",
        "  GENERATED by make_mannequin.py from its table of dimensions; do not edit by hand.",
        "  HRSF-Drake worker mannequin: 50th-percentile adult male, stature "
        f"{_f(STATURE)} m (model: {_f(top)} m), mass {_f(BODY_MASS)} kg "
        f"(model: {total:.3f} kg with the joint-chain bodies).",
        "  Segment masses: de Leva 1996; lengths: Winter 2009 / Drillis and Contini 1966;",
        "  breadths: ANSUR II 2012; joint ranges: AAOS 1965. See README.md for the conventions.",
        "  Base frame: x forward, y left, z up; all-zero configuration: standing, soles at z = 0.",
        "-->",
        f'<robot name="{MODEL_NAME}" xmlns:drake="http://drake.mit.edu">',
        '  <link name="world"/>',
    ]
    for link, (p_link, parent, joint) in links.items():
        mass, com, inertia = inertials[link]
        out.append("")
        out.append(f'  <link name="{link}">')
        out.append("    <inertial>")
        out.append(f'      <origin xyz="{_v(com)}" rpy="0 0 0"/>')
        out.append(f'      <mass value="{_f(mass)}"/>')
        out.append(
            f'      <inertia ixx="{_f(inertia[0][0])}" ixy="{_f(inertia[0][1])}" '
            f'ixz="{_f(inertia[0][2])}" iyy="{_f(inertia[1][1])}" iyz="{_f(inertia[1][2])}" '
            f'izz="{_f(inertia[2][2])}"/>')
        out.append("    </inertial>")
        for name, (plink, segment, shape, size, centre, rgba) in parts.items():
            if plink != link:
                continue
            xyz = _v(_sub(centre, p_link))
            out.append(f"    <!-- {name}: {segment} segment, {masses[name]:.4f} kg -->")
            for role in ("visual", "collision"):
                out.append(f'    <{role} name="{name}">')
                out.append(f'      <origin xyz="{xyz}" rpy="0 0 0"/>')
                out.append(f"      <geometry>{_geometry(shape, size)}</geometry>")
                if role == "visual":
                    out.append(f'      <material name="{name}_colour"><color rgba="{_v(rgba)}"/>'
                               "</material>")
                out.append(f"    </{role}>")
        out.append("  </link>")
        jtype, axis, lower, upper, velocity, effort = joints[joint]
        p_parent = (0.0, 0.0, 0.0) if parent == "world" else links[parent][0]
        out.append(f'  <joint name="{joint}" type="{jtype}">')
        out.append(f'    <parent link="{parent}"/>')
        out.append(f'    <child link="{link}"/>')
        out.append(f'    <origin xyz="{_v(_sub(p_link, p_parent))}" rpy="0 0 0"/>')
        out.append(f'    <axis xyz="{_v(axis)}"/>')
        out.append(f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" velocity="{_f(velocity)}" '
                   f'effort="{_f(effort)}"/>')
        out.append("  </joint>")

    out.append("")
    out.append("  <!-- Keypoints (hrsf_drake.body_regions.KEYPOINTS): joint centres, the")
    out.append("       centres of the head (skull), chest and pelvis volumes and of the hands,")
    out.append("       and the base of the neck. -->")
    for name, (link, p) in keypoints.items():
        xyz = _v(_sub(p, links[link][0]))
        out.append(f'  <frame name="kp_{name}" link="{link}" xyz="{xyz}" rpy="0 0 0"/>')

    out.append("")
    out.append("  <!-- No self-collision: every mannequin body ignores every other. -->")
    out.append('  <drake:collision_filter_group name="mannequin_bodies">')
    for link in links:
        if any(p[0] == link for p in parts.values()):
            out.append(f'    <drake:member link="{link}"/>')
    out.append('    <drake:ignored_collision_filter_group name="mannequin_bodies"/>')
    out.append("  </drake:collision_filter_group>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    return generator_main(argv, description=__doc__.splitlines()[0], output=URDF_PATH,
                          make_text=make_urdf, generator=Path(__file__).name)

if __name__ == "__main__":
    sys.exit(main())
