"""The scenario schema of the screwing study: everything a run needs, with defaults.

A scenario is a dataclass tree (no `from __future__ import annotations` here: Drake's YAML loader
needs real types) loaded from YAML with Drake's typed loader (`config_loading.load_typed`),
layered as in Drake's hardware_sim: a scenario file, one named scenario in it, then an inline YAML
override. A misspelt key, a wrong type or an out-of-range value gives an error naming the field.
"""


import dataclasses
import math
import typing
from pathlib import Path

from hrsf_drake.adversary import AdversaryConfig
from hrsf_drake.cell_config import CellConfig
from hrsf_drake.collision_stop import CollisionReactionConfig
from hrsf_drake.judge import MAX_PERIOD as JUDGE_MAX_PERIOD
from hrsf_drake.mannequin_scaling import MAX_STATURE, MIN_STATURE, REFERENCE_STATURE
from hrsf_drake.robots import ROBOTS, RobotSpec, robot_spec
from hrsf_drake.sensor_config import PerceptionConfig, ScannerConfig  # noqa: F401 (schema)
from hrsf_drake.worker_reaction import DEFAULT_REACTION_DELAY, DEFAULT_WITHDRAW_TIME
from hrsf_drake.config_loading import load_typed, require


from hrsf_drake.config_loading import finite_positive as _finite_positive


@dataclasses.dataclass
class RobotConfig:
    """The robot (an entry of the registry in robots.py) and its joint-space controller."""

    # The robot in the cell: a name of `robots.ROBOTS`.
    model: str = "iiwa7"
    # MultibodyPlant discrete time step (s).
    time_step: float = 0.001
    # InverseDynamicsController gains, the same for every joint.
    kp: float = 400.0
    ki: float = 0.0
    kd: float = 40.0
    # The nominal path's timing uses these fractions of the joint velocity and acceleration limits.
    joint_speed_fraction: float = 0.8
    joint_acceleration_fraction: float = 0.8

    @property
    def spec(self) -> RobotSpec:
        """The registry's entry of `model`."""
        return robot_spec(self.model)

    def validate(self):
        require(self.model in ROBOTS, "model",
                f"unknown robot {self.model!r}; known robots: {sorted(ROBOTS)}")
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
    # None: the robot's own home pose (`robots.RobotSpec.home`).
    home: typing.Optional[list[float]] = None
    # Names of the screw frames of the cell model, in the order they are tightened.
    screws: list[str] = dataclasses.field(
        default_factory=lambda: ["screw_1", "screw_2", "screw_3"])
    # Height (m) of the approach point above each screw, along the screw frame's z.
    approach_height: float = 0.10
    # Time (s) spent tightening each screw.
    dwell: float = 4.0

    def validate(self):
        require(self.home is None or all(math.isfinite(q) for q in self.home), "home",
                "joint positions must be finite")
        require(len(self.screws) >= 1, "screws", "needs at least one screw frame")
        require(_finite_positive(self.approach_height) and self.approach_height <= 0.5,
                "approach_height", f"must be in (0, 0.5] m, got {self.approach_height}")
        require(math.isfinite(self.dwell) and self.dwell >= 0, "dwell",
                f"must be >= 0 s, got {self.dwell}")


def _check_range(field: str, value: list[float], low: float, high: float, unit: str) -> None:
    require(len(value) == 2, field, f"needs [min, max], got {value}")
    require(all(math.isfinite(v) for v in value) and low <= value[0] <= value[1] <= high, field,
            f"needs {low} <= min <= max <= {high} {unit}, got {value}")


def _check_point(field: str, value: list[float]) -> None:
    require(len(value) == 2 and all(math.isfinite(v) for v in value), field,
            f"needs a finite [x, y] in m, got {value}")


@dataclasses.dataclass
class HumanConfig:
    """The worker's scripted motion through the paper's three phases (see human_motion.py).

    Ranges [min, max] are drawn uniformly per run from the run's seed; jitters are the half-width
    (m) of a uniform square around a nominal point.
    """

    # False: no worker in the cell (the human-absent reference; hrsf_drake/human_motion.py parks
    # the Diagram's worker at ABSENT_SPOT, out of every sensor and S_p, for the whole run).
    enabled: bool = True
    # The worker's body height (m, in [1.50, 1.95]): the 1.75 m mannequin scaled uniformly
    # (lengths x s, masses x s^3, s = stature / 1.75; hrsf_drake/mannequin_scaling.py), for every
    # worker of the run, kinematic or physical, seen by the sensors and the judge alike.
    stature: float = REFERENCE_STATURE
    # False: a kinematic worker (seen, never touched). True: the compliant, PD-driven mannequin in
    # the robot's plant (hrsf_drake/physical_mannequin.py), so that contacts are simulated and their
    # forces and pressures measured (slower).
    physical: bool = False
    # The physical worker's joint strength, as a fraction of the mannequin's effort limits: a real
    # worker feels a contact and yields rather than pushing through with full strength (0.1: 100 N
    # per horizontal axis of the whole body; hrsf_drake/worker_reaction.py gives its source).
    physical_effort_scale: float = 0.1
    # The physical worker's reaction to a contact (hrsf_drake/worker_reaction.py): after this delay
    # (s; null: no reaction, the worker keeps following the script) the reaching stops and the
    # script runs backwards for `physical_withdraw_time` s, then the worker holds still.
    physical_reaction_delay: typing.Optional[float] = DEFAULT_REACTION_DELAY
    physical_withdraw_time: float = DEFAULT_WITHDRAW_TIME
    # The cell bodies (models/cell/cell.urdf link names) that the physical worker's hands touch and
    # can be clamped against by the robot (e.g. [engine_block]); the rest of the mannequin, and
    # the hands elsewhere, pass through the cell (hrsf_drake/physical_mannequin.py).
    physical_hand_supports: list[str] = dataclasses.field(default_factory=list)
    # Coexistence: the worker starts far from the robot and walks to the engine block.
    start: list[float] = dataclasses.field(default_factory=lambda: [5.0, -0.6])
    start_jitter: float = 0.4
    start_delay: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0])
    walking_speed: list[float] = dataclasses.field(default_factory=lambda: [0.9, 1.4])
    # Collaboration: at the engine block's far side, facing the robot, reaching and bending.
    work_spot: list[float] = dataclasses.field(default_factory=lambda: [1.30, 0.05])
    work_jitter: float = 0.06
    collaboration_time: list[float] = dataclasses.field(default_factory=lambda: [11.0, 14.0])
    # Probability that the worker sits (on a stool) rather than stands at the block.
    sitting_probability: float = 0.0
    # Cooperation: the worker walks elsewhere in the shared workspace and works there.
    cooperation_spot: list[float] = dataclasses.field(default_factory=lambda: [2.45, 1.2])
    cooperation_jitter: float = 0.08
    # Sample period (s) of the scripted joint trajectory.
    sample_period: float = 0.02
    # An adversarial worker instead of the three-phase script (hrsf_drake/adversary.py; the named
    # ones in sims/workers.yaml, `sims/screwing.py --worker NAME`).
    adversary: typing.Optional[AdversaryConfig] = None

    def validate(self):
        require(self.enabled or self.adversary is None, "enabled",
                "false (no worker) cannot have an adversary (human.adversary)")
        require(math.isfinite(self.stature) and MIN_STATURE <= self.stature <= MAX_STATURE,
                "stature", f"must be in [{MIN_STATURE}, {MAX_STATURE}] m, got {self.stature}")
        require(not (self.physical and self.adversary is not None and (
            self.adversary.closed_loop or self.adversary.worker_count > 1)), "adversary",
            "a physical worker takes one open-loop adversary only")
        for name in ("start", "work_spot", "cooperation_spot"):
            _check_point(name, getattr(self, name))
        for name in ("start_jitter", "work_jitter", "cooperation_jitter"):
            value = getattr(self, name)
            require(math.isfinite(value) and 0 <= value <= 2, name,
                    f"must be in [0, 2] m, got {value}")
        _check_range("start_delay", self.start_delay, 0, 60, "s")
        _check_range("walking_speed", self.walking_speed, 0.1, 2.5, "m/s")
        _check_range("collaboration_time", self.collaboration_time, 0, 600, "s")
        require(0 < self.physical_effort_scale <= 1, "physical_effort_scale",
                f"must be in (0, 1], got {self.physical_effort_scale}")
        require(self.physical_reaction_delay is None or (
            math.isfinite(self.physical_reaction_delay) and 0 <= self.physical_reaction_delay <= 5),
            "physical_reaction_delay",
            f"must be null or in [0, 5] s, got {self.physical_reaction_delay}")
        require(self.physical or not self.physical_hand_supports, "physical_hand_supports",
                "needs human.physical: true (a kinematic worker touches nothing)")
        require(math.isfinite(self.physical_withdraw_time) and
                0 <= self.physical_withdraw_time <= 10, "physical_withdraw_time",
                f"must be in [0, 10] s, got {self.physical_withdraw_time}")
        require(0 <= self.sitting_probability <= 1, "sitting_probability",
                f"must be in [0, 1], got {self.sitting_probability}")
        require(0.005 <= self.sample_period <= 0.1, "sample_period",
                f"must be in [0.005, 0.1] s, got {self.sample_period}")


@dataclasses.dataclass
class TimeScalerConfig:
    """The speed override on the planned path (systems/trajectory_time_scaler.py)."""

    # Update period (s) of the path parameter s (the controller's reference is held in between).
    period: float = 0.002
    # Bound on |s_ddot| (1/s^2): from full speed to standstill takes 1/a seconds.
    max_path_acceleration: float = 5.0
    # Grid step (s of path) of the precomputed speed table g(s).
    speed_table_step: float = 0.002

    def validate(self):
        require(0 < self.period <= 0.01, "period", f"must be in (0, 0.01] s, got {self.period}")
        require(_finite_positive(self.max_path_acceleration) and self.max_path_acceleration <= 100,
                "max_path_acceleration", f"must be in (0, 100] 1/s^2, got "
                f"{self.max_path_acceleration}")
        require(0 < self.speed_table_step <= 0.05, "speed_table_step",
                f"must be in (0, 0.05], got {self.speed_table_step}")


@dataclasses.dataclass
class SafetyConfig:
    """Speed and separation monitoring and the speed limiter."""

    # The robot's full Cartesian speed (m/s) with nobody inside S_p (ISO/TS 15066 example: 1.6).
    full_speed: float = 1.6
    # z_dot_max per body region: "paper", "iso", or a preset .json file (hrsf_drake/speed_presets).
    speed_preset: str = "paper"
    # Period (s) of the safety logic: the safety PLC samples the limiter at this cycle.
    control_period: float = 0.004
    # t_Adj (s): the safety PLC's and robot controller's delay from the cap to the robot.
    plc_delay: float = 0.05
    # T_r (s): latency of the measured robot state (the paper measured 3 ms over FRI).
    robot_state_latency: float = 0.003
    # Z_r per axis (m): the paper's forward-kinematics error against the manufacturer's model.
    robot_uncertainty: list[float] = dataclasses.field(
        default_factory=lambda: [0.008, 0.007, 0.011])
    # T_s (s) in S_p. None: derived per region, the time scaler's longest braking time down to
    # the region's z_dot_max, with S_s its largest braking distance (hrsf_drake/ssm_bounds.py); a
    # value: a declared stopping time for every region, S_s = v_r T_s / 2 (0: the paper's
    # assumption that the robot's reaction is instantaneous).
    stopping_time: typing.Optional[float] = None
    # C (m) for the RGB-D methods. None: ISO 13855 from the camera's detection capability at the
    # farthest range that matters (hrsf_drake/diagrams/ssm_terms.py); a value: configured (the
    # paper neglects it, 0).
    intrusion_distance: typing.Optional[float] = None
    # "cuboid" (the paper's hull P_q^R) or "capsules" (per-link, tighter).
    hull: str = "cuboid"
    hull_margin: float = 0.0
    # S_r and S_s from the robot's travel towards each body point (ISO/TS 15066's directed speed;
    # hrsf_drake/directed_reach.py), bounded from its path, instead of its largest point speed in
    # every direction. The cuboid hull only.
    directed_speeds: bool = False
    # With a physical worker: the robot's own collision stop on external joint torque (N m), as
    # the paper configured its iiwa (20 Nm in any joint); the robot then reacts as
    # `collision_reaction` says (hrsf_drake/collision_stop.py: rigid hold, compliant hold, retract).
    collision_torque_limit: float = 20.0
    collision_reaction: CollisionReactionConfig = dataclasses.field(
        default_factory=CollisionReactionConfig)
    # The presence tracker's exit margin (m): a tracked person who disappears within it of the
    # monitored area's edge counts as gone (negative: only one seen beyond the edge). None: v_h
    # times the time between processed frames minus Z_d (hrsf_drake.presence.default_exit_margin).
    presence_exit_margin: typing.Optional[float] = None

    def validate(self):
        require(_finite_positive(self.full_speed) and self.full_speed <= 1.6, "full_speed",
                f"must be in (0, 1.6] m/s, got {self.full_speed}")
        require(0 < self.control_period <= 0.05, "control_period",
                f"must be in (0, 0.05] s, got {self.control_period}")
        for name in ("plc_delay", "robot_state_latency", "intrusion_distance", "hull_margin"):
            value = getattr(self, name)
            require((value is None and name == "intrusion_distance")
                    or (value is not None and math.isfinite(value) and 0 <= value <= 5), name,
                    f"must be in [0, 5]{' or null (derived)' if name == 'intrusion_distance' else ''}"
                    f", got {value}")
        require(self.stopping_time is None or (math.isfinite(self.stopping_time)
                                               and 0 <= self.stopping_time <= 5), "stopping_time",
                f"must be null (derived) or in [0, 5] s, got {self.stopping_time}")
        require(len(self.robot_uncertainty) == 3 and all(
            math.isfinite(v) and v >= 0 for v in self.robot_uncertainty), "robot_uncertainty",
            f"needs 3 values >= 0 m, got {self.robot_uncertainty}")
        require(_finite_positive(self.collision_torque_limit), "collision_torque_limit",
                f"must be > 0 N m, got {self.collision_torque_limit}")
        require(self.presence_exit_margin is None or (
            math.isfinite(self.presence_exit_margin) and -5 <= self.presence_exit_margin <= 5),
            "presence_exit_margin",
            f"must be null (derived) or in [-5, 5] m, got {self.presence_exit_margin}")
        require(self.hull in ("cuboid", "capsules"), "hull",
                f"must be 'cuboid' or 'capsules', got {self.hull!r}")
        require(not self.directed_speeds or self.hull == "cuboid", "directed_speeds",
                "needs the cuboid hull (safety.hull: cuboid)")
        from hrsf_drake.speed_presets import PRESET_NAMES
        require(self.speed_preset in PRESET_NAMES or self.speed_preset.endswith(".json"),
                "speed_preset", f"must be one of {PRESET_NAMES} or a .json file, got "
                f"{self.speed_preset!r}")


@dataclasses.dataclass
class MonitorConfig:
    """The ground-truth SafetyMonitor beside the loop (systems/safety_monitor.py)."""

    # Sample period (s): a hand at 2 m/s moves 4 cm between samples.
    period: float = 0.02
    # A speed above z_dot_max by more than this fraction counts (tracking ripple is not a fault).
    speed_tolerance: float = 0.05
    # Only robot-human pairs closer than this (m) are measured exactly (others are far anyway).
    pair_distance: float = 3.0

    def validate(self):
        require(0 < self.period <= 0.1, "period", f"must be in (0, 0.1] s, got {self.period}")
        require(0 <= self.speed_tolerance <= 0.5, "speed_tolerance",
                f"must be in [0, 0.5], got {self.speed_tolerance}")
        require(_finite_positive(self.pair_distance), "pair_distance",
                f"must be > 0 m, got {self.pair_distance}")


@dataclasses.dataclass
class JudgeConfig:
    """The approach-independent judge (systems/judge_recorder.py, hrsf_drake/judge.py)."""

    # Sample period (s) of the recorder and its log: at most 5 ms (the clarifications).
    period: float = JUDGE_MAX_PERIOD
    # Rule A judges a sample only while the region closes at >= gate * v_h (see hrsf_drake/judge.py).
    gate: float = 0.9
    # A speed above z_dot_max by at most this fraction is within the limit.
    speed_tolerance: float = 0.05

    def validate(self):
        require(0 < self.period <= JUDGE_MAX_PERIOD, "period",
                f"must be in (0, {JUDGE_MAX_PERIOD}] s, got {self.period}")
        require(0 < self.gate <= 1, "gate", f"must be in (0, 1], got {self.gate}")
        require(0 <= self.speed_tolerance <= 0.5, "speed_tolerance",
                f"must be in [0, 0.5], got {self.speed_tolerance}")


@dataclasses.dataclass
class SimulationConfig:
    # Extra simulated time (s) after the path's end, so that the robot settles at home.
    settle_time: float = 0.5
    # A run that has not finished its cycle by this simulated time (s) is stopped and reported.
    max_time: float = 240.0
    # Period (s) of the logs written per run.
    log_period: float = 0.02
    # Wall-clock target: 0 runs as fast as possible.
    target_realtime_rate: float = 0.0

    def validate(self):
        require(math.isfinite(self.settle_time) and self.settle_time >= 0, "settle_time",
                f"must be >= 0 s, got {self.settle_time}")
        require(math.isfinite(self.target_realtime_rate) and self.target_realtime_rate >= 0,
                "target_realtime_rate", f"must be >= 0, got {self.target_realtime_rate}")
        require(_finite_positive(self.max_time), "max_time", f"must be > 0 s, got {self.max_time}")
        require(0 < self.log_period <= 1, "log_period",
                f"must be in (0, 1] s, got {self.log_period}")


@dataclasses.dataclass
class Scenario:
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    path: PathConfig = dataclasses.field(default_factory=PathConfig)
    human: HumanConfig = dataclasses.field(default_factory=HumanConfig)
    time_scaler: TimeScalerConfig = dataclasses.field(default_factory=TimeScalerConfig)
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)
    perception: PerceptionConfig = dataclasses.field(default_factory=PerceptionConfig)
    scanner: ScannerConfig = dataclasses.field(default_factory=ScannerConfig)
    monitor: MonitorConfig = dataclasses.field(default_factory=MonitorConfig)
    judge: JudgeConfig = dataclasses.field(default_factory=JudgeConfig)
    simulation: SimulationConfig = dataclasses.field(default_factory=SimulationConfig)
    # The cell's guards (fences, walls, light curtains) and its coverage check (cell_config.py).
    cell: CellConfig = dataclasses.field(default_factory=CellConfig)

    def validate(self):
        joints = len(self.robot.spec.joints)
        require(self.path.home is None or len(self.path.home) == joints, "path.home",
                f"needs {joints} joint positions for robot {self.robot.model!r}, got "
                f"{len(self.path.home or [])}")


def load_scenario(*, filename: str | Path | None = None, scenario_name: str | None = None,
                  scenario_text: str | None = None) -> Scenario:
    """The scenario from a file (optionally one named scenario in it) with `scenario_text` on top."""
    return load_typed(Scenario, filename=filename, child_name=scenario_name, text=scenario_text)
