"""The safety approaches the screwing study compares, by name.

- `<method>` (`body_recognition`, `body_segmentation`, `pose_estimation`,
  `body_part_segmentation`): the HRSF with the project's trained network in the loop, on the images
  of the simulated RGB-D camera, its Z_d and t_Lat-Max from the measured presets;
- `oracle_<method>`: the HRSF with ground-truth perception standing in for one of the paper's four
  methods (its latency and error from a MethodPreset);
- `laser_scanner`: a 2D safety laser scanner with an ISO 13855 protective field, not body-part aware;
- `no_safety`: no additional safety system, so always the most restrictive speed;
- `safety_off`: the safety logic switched off, the robot always at full speed (not a safety approach:
  for contact studies, and to show what the safety monitor counts).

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


@dataclasses.dataclass(frozen=True)
class SafetyMethod:
    name: str
    kind: SafetyKind
    perception: Method | None = None

    @property
    def title(self) -> str:
        if self.kind is SafetyKind.ORACLE:
            return f"{self.perception.title} (oracle)"
        if self.kind is SafetyKind.MODEL:
            return f"{self.perception.title} (network)"
        return {SafetyKind.SCANNER: "Laser Scanner",
                SafetyKind.NONE: "No Additional Safety System",
                SafetyKind.OFF: "Safety Logic Off (full speed)"}[self.kind]


ORACLE_PREFIX = "oracle_"


DEFAULT_METHODS = tuple(f"{ORACLE_PREFIX}{m.value}" for m in Method) + (
    SafetyKind.SCANNER.value, SafetyKind.NONE.value)


# The trained networks in the loop (slower: every frame is rendered and inferred).
MODEL_METHODS = tuple(m.value for m in Method)


def all_method_names() -> tuple[str, ...]:
    return DEFAULT_METHODS + MODEL_METHODS + (SafetyKind.OFF.value,)


def parse_method(name: str) -> SafetyMethod:
    if name.startswith(ORACLE_PREFIX):
        try:
            return SafetyMethod(name, SafetyKind.ORACLE,
                                Method.parse(name.removeprefix(ORACLE_PREFIX)))
        except ValueError:
            pass
    if name in MODEL_METHODS:
        return SafetyMethod(name, SafetyKind.MODEL, Method.parse(name))
    for kind in (SafetyKind.SCANNER, SafetyKind.NONE, SafetyKind.OFF):
        if name == kind.value:
            return SafetyMethod(name, kind)
    raise ValueError(f"unknown safety method {name!r}; expected one of {list(all_method_names())}")
