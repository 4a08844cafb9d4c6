"""The robots the cell can hold: one registry entry per robot, the hardware as configuration.

A scenario names its robot (`robot.model`); everything that depends on which arm stands in the
cell (the model file, the frame welded to the cell's `robot_base`, the links whose masses PFL
counts, the joints, the acceleration limits that time the path, the home pose) is read from its
entry here. Joint counts come from the plant (`plant.num_positions(instance)`); the lists here
name the joints and links so that the plain-Python readers (`robot_data`) find them in the URDF.

Every model follows two conventions of this project: the screwdriver is the link `tool` (the
payload m_L) and the tool-centre point is the frame `tcp`, z pointing out of the tool.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses

from hrsf_drake import model_paths


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """One robot of the registry (named `RobotSpec`, not RobotModel: `cell_model.RobotModel` is the
    finalized plant of a robot in its cell)."""

    name: str
    url: str  # package://hrsf_models/... of its URDF
    base_frame: str  # welded to the cell's `robot_base` frame
    moving_links: tuple[str, ...]  # the links whose masses sum to M (not the base, not the tool)
    tool_link: str  # the payload m_L
    joints: tuple[str, ...]  # the actuated joints, in the plant's order
    acceleration_limits: tuple[float, ...]  # rad/s^2, one per joint
    acceleration_source: str  # where the acceleration limits come from
    home: tuple[float, ...]  # rad, the default home pose of the screwing path

    def __post_init__(self):
        for field in ("acceleration_limits", "home"):
            if len(getattr(self, field)) != len(self.joints):
                raise ValueError(f"robot {self.name!r}: {field} has {len(getattr(self, field))} "
                                 f"values for {len(self.joints)} joints")
        if not all(a > 0 for a in self.acceleration_limits):
            raise ValueError(f"robot {self.name!r}: acceleration limits must be > 0")


IIWA7 = RobotSpec(
    name="iiwa7",
    url=model_paths.IIWA_URL,
    base_frame="iiwa_link_0",
    moving_links=tuple(f"iiwa_link_{i}" for i in range(1, 8)),
    tool_link="tool",
    joints=tuple(f"iiwa_joint_{i}" for i in range(1, 8)),
    acceleration_limits=(8.65, 5.44, 5.69, 11.01, 11.78, 13.76, 13.17),
    acceleration_source=(
        "KUKA publishes none; Drake's estimate for the iiwa 7 (scaled from the iiwa 14 values of a "
        "Chalmers MSc thesis, Larsen 2019), reference table 4.2"),
    home=(-0.8, 0.3, 0.0, -1.4, 0.0, 1.4, 0.0),
)

UR5E = RobotSpec(
    name="ur5e",
    url=model_paths.UR5E_URL,
    base_frame="ur5e_base_link",
    moving_links=("ur5e_shoulder_link", "ur5e_upper_arm_link", "ur5e_forearm_link",
                  "ur5e_wrist_1_link", "ur5e_wrist_2_link", "ur5e_wrist_3_link"),
    tool_link="tool",
    joints=("ur5e_shoulder_pan_joint", "ur5e_shoulder_lift_joint", "ur5e_elbow_joint",
            "ur5e_wrist_1_joint", "ur5e_wrist_2_joint", "ur5e_wrist_3_joint"),
    acceleration_limits=(1.4,) * 6,
    acceleration_source=(
        "Universal Robots publishes no joint acceleration limits; 1.4 rad/s^2, the default joint "
        "acceleration of URScript's movej (URScript manual), a conservative choice (PolyScope "
        "allows more)"),
    # Beside the engine block with the tool pointing down: the TCP where the iiwa's home puts it,
    # (0.368, -0.379, 1.135) m, by inverse kinematics from UR's elbow-up pose turned to the block.
    home=(2.086, -1.517, 1.369, -1.425, -1.571, 0.0),
)

ROBOTS: dict[str, RobotSpec] = {spec.name: spec for spec in (IIWA7, UR5E)}


def robot_spec(name: str) -> RobotSpec:
    """The registry's entry for `name`; a ValueError naming it and the known robots otherwise."""
    try:
        return ROBOTS[name]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}; known robots: {sorted(ROBOTS)}") from None
