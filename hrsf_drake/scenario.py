"""The scenario schema of the screwing study: everything a run needs, with defaults.

A scenario is a dataclass tree (no `from __future__ import annotations` here: Drake's YAML loader
needs real types) loaded from YAML with Drake's typed loader (`config_loading.load_typed`),
layered as in Drake's hardware_sim: a scenario file, one named scenario in it, then an inline YAML
override. A misspelt key, a wrong type or an out-of-range value gives an error naming the field.
"""


import dataclasses
import math
from pathlib import Path

from hrsf_drake.config_loading import load_typed, require


def _finite_positive(value: float) -> bool:
    return math.isfinite(value) and value > 0


@dataclasses.dataclass
class RobotConfig:
    """The iiwa plant and its joint-space controller."""

    # MultibodyPlant discrete time step (s).
    time_step: float = 0.001
    # InverseDynamicsController gains, the same for every joint.
    kp: float = 400.0
    ki: float = 0.0
    kd: float = 40.0
    # The nominal path's timing uses these fractions of the joint velocity and acceleration limits.
    joint_speed_fraction: float = 0.8
    joint_acceleration_fraction: float = 0.8

    def validate(self):
        require(_finite_positive(self.time_step) and self.time_step <= 0.01, "time_step",
                f"must be in (0, 0.01] s, got {self.time_step}")
        for name in ("kp", "kd"):
            require(_finite_positive(getattr(self, name)), name,
                    f"must be > 0, got {getattr(self, name)}")
        require(math.isfinite(self.ki) and self.ki >= 0, "ki", f"must be >= 0, got {self.ki}")
        for name in ("joint_speed_fraction", "joint_acceleration_fraction"):
            value = getattr(self, name)
            require(0 < value <= 1, name, f"must be in (0, 1], got {value}")


@dataclasses.dataclass
class PathConfig:
    """The screwing path: home, then above and onto each screw with a dwell, then home."""

    # Joint positions (rad) of the home pose, beside the engine block with the tool pointing down.
    home: list[float] = dataclasses.field(
        default_factory=lambda: [-1.2, 0.2, 0.0, -1.5, 0.0, 1.3, 0.0])
    # Names of the screw frames of the cell model, in the order they are tightened.
    screws: list[str] = dataclasses.field(
        default_factory=lambda: ["screw_1", "screw_2", "screw_3"])
    # Height (m) of the approach point above each screw, along the screw frame's z.
    approach_height: float = 0.10
    # Time (s) spent tightening each screw.
    dwell: float = 4.0

    def validate(self):
        require(len(self.home) == 7, "home", f"needs 7 joint positions, got {len(self.home)}")
        require(all(math.isfinite(q) for q in self.home), "home", "joint positions must be finite")
        require(len(self.screws) >= 1, "screws", "needs at least one screw frame")
        require(_finite_positive(self.approach_height) and self.approach_height <= 0.5,
                "approach_height", f"must be in (0, 0.5] m, got {self.approach_height}")
        require(math.isfinite(self.dwell) and self.dwell >= 0, "dwell",
                f"must be >= 0 s, got {self.dwell}")


@dataclasses.dataclass
class SimulationConfig:
    # Extra simulated time (s) after the path's end, so that the robot settles at home.
    settle_time: float = 0.5
    # Wall-clock target: 0 runs as fast as possible.
    target_realtime_rate: float = 0.0

    def validate(self):
        require(math.isfinite(self.settle_time) and self.settle_time >= 0, "settle_time",
                f"must be >= 0 s, got {self.settle_time}")
        require(math.isfinite(self.target_realtime_rate) and self.target_realtime_rate >= 0,
                "target_realtime_rate", f"must be >= 0, got {self.target_realtime_rate}")


@dataclasses.dataclass
class Scenario:
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    path: PathConfig = dataclasses.field(default_factory=PathConfig)
    simulation: SimulationConfig = dataclasses.field(default_factory=SimulationConfig)


def load_scenario(*, filename: str | Path | None = None, scenario_name: str | None = None,
                  scenario_text: str | None = None) -> Scenario:
    """The scenario from a file (optionally one named scenario in it) with `scenario_text` on top."""
    return load_typed(Scenario, filename=filename, child_name=scenario_name, text=scenario_text)
