"""Robot data that the standards maths needs, read from the authored model files.

The masses live in each robot's URDF (`robots.RobotSpec.url`) and nowhere else: this module reads
them with the standard library's XML parser (no Drake), so that the ISO core and its command line
can use them.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import functools
import xml.etree.ElementTree as ET

from hrsf_drake import model_paths
from hrsf_drake.robots import RobotSpec


@dataclasses.dataclass(frozen=True)
class UrdfJoint:
    name: str
    lower: float
    upper: float
    velocity: float
    effort: float


@functools.cache
def link_masses(robot: RobotSpec) -> dict[str, float]:
    """Mass (kg) of every link of `robot`'s URDF, the tool included."""
    root = ET.parse(model_paths.resolve_url(robot.url)).getroot()
    masses = {}
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            masses[link.get("name")] = float(mass.get("value"))
    return masses


@functools.cache
def joints(robot: RobotSpec) -> tuple[UrdfJoint, ...]:
    """`robot`'s actuated joints with their limits, as written in its URDF."""
    root = ET.parse(model_paths.resolve_url(robot.url)).getroot()
    result = []
    for name in robot.joints:
        joint = root.find(f"joint[@name='{name}']")
        if joint is None:
            raise ValueError(f"{robot.url} has no joint {name!r}")
        limit = joint.find("limit")
        result.append(UrdfJoint(name, float(limit.get("lower")), float(limit.get("upper")),
                                float(limit.get("velocity")), float(limit.get("effort"))))
    return tuple(result)


def moving_mass(robot: RobotSpec) -> float:
    """M: the total mass of `robot`'s moving links (kg), without the tool."""
    masses = link_masses(robot)
    missing = [name for name in robot.moving_links if name not in masses]
    if missing:
        raise ValueError(f"{robot.url} has no inertial mass for links {missing}")
    return sum(masses[name] for name in robot.moving_links)


def payload(robot: RobotSpec) -> float:
    """m_L: the mass of `robot`'s tool (kg)."""
    masses = link_masses(robot)
    if robot.tool_link not in masses:
        raise ValueError(f"{robot.url} has no inertial mass for the tool link {robot.tool_link!r}")
    return masses[robot.tool_link]
