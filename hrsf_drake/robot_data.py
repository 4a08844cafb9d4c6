"""Robot data that the standards maths needs, read from the authored model files.

The masses live in `models/iiwa7/iiwa7.urdf` and nowhere else: this module reads them with the
standard library's XML parser (no Drake), so that the ISO core and its command line can use them.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import functools
import xml.etree.ElementTree as ET
from pathlib import Path

from hrsf_drake import model_paths

# The links that move (link 0 is the fixed base) and the tool that is the payload.
IIWA_MOVING_LINKS = tuple(f"iiwa_link_{i}" for i in range(1, 8))
IIWA_TOOL_LINK = "tool"
IIWA_JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))

# Joint acceleration limits (rad/s^2). KUKA publishes none; these are Drake's estimate for the
# iiwa 7 (scaled from the iiwa 14 values of a Chalmers MSc thesis, Larsen 2019), reference table 4.2.
IIWA7_ACCELERATION_LIMITS = (8.65, 5.44, 5.69, 11.01, 11.78, 13.76, 13.17)


@dataclasses.dataclass(frozen=True)
class UrdfJoint:
    name: str
    lower: float
    upper: float
    velocity: float
    effort: float


def _link_masses(path: Path) -> dict[str, float]:
    root = ET.parse(path).getroot()
    masses = {}
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            masses[link.get("name")] = float(mass.get("value"))
    return masses


@functools.cache
def iiwa_link_masses() -> dict[str, float]:
    """Mass (kg) of every link of the authored iiwa, the tool included."""
    return _link_masses(model_paths.resolve_url(model_paths.IIWA_URL))


@functools.cache
def iiwa_joints() -> tuple[UrdfJoint, ...]:
    """The seven revolute joints with their limits, as written in the URDF."""
    root = ET.parse(model_paths.resolve_url(model_paths.IIWA_URL)).getroot()
    joints = []
    for name in IIWA_JOINTS:
        joint = root.find(f"joint[@name='{name}']")
        if joint is None:
            raise ValueError(f"{model_paths.IIWA_URL} has no joint {name!r}")
        limit = joint.find("limit")
        joints.append(UrdfJoint(name, float(limit.get("lower")), float(limit.get("upper")),
                                float(limit.get("velocity")), float(limit.get("effort"))))
    return tuple(joints)


def iiwa_moving_mass() -> float:
    """M: the total mass of the iiwa's moving links 1 to 7 (kg), without the tool."""
    masses = iiwa_link_masses()
    missing = [name for name in IIWA_MOVING_LINKS if name not in masses]
    if missing:
        raise ValueError(f"{model_paths.IIWA_URL} has no inertial mass for links {missing}")
    return sum(masses[name] for name in IIWA_MOVING_LINKS)


def iiwa_payload() -> float:
    """m_L: the screwdriver's mass (kg)."""
    return iiwa_link_masses()[IIWA_TOOL_LINK]

