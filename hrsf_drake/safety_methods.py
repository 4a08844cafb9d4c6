"""The kinds of safety approach the screwing study compares (the registry of approaches, with their
names and builders, is `diagrams/approaches.py`):

- `<method>` (`body_recognition`, `body_segmentation`, `pose_estimation`,
  `body_part_segmentation`): the HRSF with the project's trained network in the loop, on the images
  of the simulated RGB-D camera, its Z_d and t_Lat-Max from the measured presets;
- `oracle_<method>`: the HRSF with ground-truth perception standing in for one of the paper's four
  methods (its latency and error from a MethodPreset);
- `laser_scanner`: a 2D safety laser scanner with an ISO 13855 protective field, not body-part aware;
- `no_safety`: no additional safety system, so always the most restrictive speed;
- `safety_off`: the safety logic switched off, the robot always at full speed (not a safety approach:
  for contact studies, and to show what the safety monitor counts);
- `human_absent`: the same Diagram without a worker in the cell, at full speed: the physical limit
  every approach's cycle time is compared with.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import enum

from hrsf_drake.perception.methods import Method


class SafetyKind(enum.Enum):
    MODEL = "model"
    ORACLE = "oracle"
    SCANNER = "laser_scanner"
    NONE = "no_safety"
    OFF = "safety_off"
    ABSENT = "human_absent"


@dataclasses.dataclass(frozen=True)
class SafetyMethod:
    """One safety approach by name: its kind (the registry's key, `diagrams/approaches.py`), the
    perception method it stands for (HRSF approaches) and its title in tables."""

    name: str
    kind: SafetyKind | str
    perception: Method | None = None
    title: str = ""


ORACLE_PREFIX = "oracle_"
