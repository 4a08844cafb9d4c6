"""The contact-force study: its configuration, and the judgement of measured peaks against Table A.2.

`sims/contact_forces.py` simulates the paper's two contact experiments (`contact_experiment`) for
every body region at a sweep of Cartesian speeds (the Simulator loop:
`diagrams/contact_study_runs.py`; the tables, plot and check report: `contact_study_report`); this
module holds what that study needs besides the simulation and the report: the typed
configuration (loaded from YAML with `config_loading.load_typed`, errors name the field), the
limits a contact is judged against, the largest speed that stays inside them, and the simulated
speed-cap preset (`speed_presets.SIMULATED_PRESET_PATH`).

Which limits. The paper judged both experiments against the *quasi-static* limits of Table A.2 ("the
HRSF deals with quasi-static situations ... the more conservative quasi-static limits"), and so does
`limits: quasi_static` (the default). `limits: iso` judges a transient contact against the
transient limits (2x; `iso15066.force_limit` and `pressure_limit`) and the clamping against the
quasi-static ones. The pressure limit of a region is the smallest of its areas'.

Plain Python (no Drake beyond the YAML loader).
"""

import dataclasses
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from hrsf_drake import iso15066
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.collision_stop import CollisionStopConfig
from hrsf_drake.config_loading import ConfigError, load_typed, require
from hrsf_drake.iso15066 import Contact
from hrsf_drake.scenario import RobotConfig
from hrsf_drake.speed_presets import SpeedPreset

LIMIT_CRITERIA = ("quasi_static", "iso")
# The fastest commanded speed (m/s): the experiments' lines are planned long enough for it.
MAX_SPEED = 0.6
EXPERIMENTS = tuple(c.value for c in Contact)  # ("quasi_static", "transient")


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def _unit_vector(values: Sequence[float], field: str) -> np.ndarray:
    require(len(values) == 3 and all(_finite(v) for v in values), field,
            f"needs 3 finite numbers, got {list(values)}")
    v = np.asarray(values, dtype=float)
    require(np.linalg.norm(v) > 1e-9, field, "must not be the zero vector")
    return v / np.linalg.norm(v)


@dataclasses.dataclass
class TransientConfig:
    """The transient experiment: the tool moves towards the operator into a free region."""

    # Where the tool's face meets the region's surface (m, world frame).
    contact_point: list[float] = dataclasses.field(default_factory=lambda: [0.85, -0.30, 1.15])
    # The tool's motion (world frame), towards the operator's side of the cell (+x).
    direction: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 0.0])
    # Joint positions (rad) that seed the inverse kinematics of the line.
    ik_guess: list[float] = dataclasses.field(
        default_factory=lambda: [-0.98, 0.96, 0.72, -1.46, 2.29, 0.59, 0.0])

    def validate(self):
        require(len(self.contact_point) == 3 and all(_finite(v) for v in self.contact_point),
                "contact_point", f"needs 3 finite numbers, got {self.contact_point}")
        _unit_vector(self.direction, "direction")
        require(len(self.ik_guess) == 7 and all(_finite(v) for v in self.ik_guess), "ik_guess",
                f"needs 7 finite joint positions, got {self.ik_guess}")


@dataclasses.dataclass
class ClampingConfig:
    """The quasi-static experiment: a vertical move clamps the region against the table top."""

    # Where on the table top (x, y in m, world frame) the region lies under the tool.
    table_point: list[float] = dataclasses.field(default_factory=lambda: [0.55, -0.25])
    ik_guess: list[float] = dataclasses.field(
        default_factory=lambda: [-0.98, 0.80, 0.97, -1.31, -0.65, 1.36, 0.0])

    def validate(self):
        require(len(self.table_point) == 2 and all(_finite(v) for v in self.table_point),
                "table_point", f"needs 2 finite numbers (x, y), got {self.table_point}")
        require(len(self.ik_guess) == 7 and all(_finite(v) for v in self.ik_guess), "ik_guess",
                f"needs 7 finite joint positions, got {self.ik_guess}")


@dataclasses.dataclass
class ContactStudyConfig:
    """Everything a run of `sims/contact_forces.py` needs, with the defaults of the full study."""

    # Commanded Cartesian TCP speeds (mm/s) of the sweep.
    speeds_mm_s: list[float] = dataclasses.field(
        default_factory=lambda: [25.0, 50.0, 75.0, 100.0, 125.0, 150.0, 200.0, 250.0, 300.0,
                                 400.0, 500.0])
    # Runs per speed: the first at the nominal contact point, the others perturbed (see below).
    repeats: int = 3
    # Body regions (BodyRegion values); empty: all twelve.
    regions: list[str] = dataclasses.field(default_factory=list)
    # Experiments: "transient" and/or "quasi_static".
    experiments: list[str] = dataclasses.field(
        default_factory=lambda: ["transient", "quasi_static"])
    # Repeats after the first move the contact point sideways by up to this much (m, uniform in a
    # disc) and start the approach at a random phase of the safety controller's cycle.
    lateral_jitter: float = 0.002
    seed: int = 0
    # Skip the speeds above the first one at which a run of a region and experiment failed (the
    # preset, `largest_passing_speed`, is the same; the tables lack the runs above).
    stop_at_first_failure: bool = False
    # The robot's collision stop: threshold, detection filter, reaction latency and braking
    # (`hrsf_drake.collision_stop`, each value with its source). `{collision_stop:
    # {filter_time_constant: 0, detection_latency: 0, stop_deceleration: 0}}` is the idealized stop
    # of the earlier study.
    collision_stop: CollisionStopConfig = dataclasses.field(default_factory=CollisionStopConfig)
    # The safety controller's cycle (s): how often the external torques are sampled.
    safety_period: float = 0.001
    # The contact probe's face (cm^2); Table A.3's k holds for about 1 cm^2.
    probe_area_cm2: float = iso15066.REFERENCE_CONTACT_AREA
    # The approach: accelerate at this rate (m/s^2), cruise this long (s) at the commanded speed
    # before the contact, command this far (m) beyond the contact point (a clamping move is
    # programmed through the region, so the robot pushes on until its stop trips).
    approach_acceleration: float = 2.0
    cruise_time: float = 0.05
    overtravel: float = 0.10
    # A run ends this long (s) after the stop trips, after the commanded move ends, or after a
    # transient contact is over; and at the latest this long (s) after the nominal contact.
    settle_time: float = 0.15
    max_contact_time: float = 6.0
    # Time step: the largest (s), and at least this many steps per contact half period
    # pi sqrt(mu / k). DRAKE_NOTES asks for 50; the study takes 100 because the torque stop is a
    # threshold sampled every safety period, and a coarser step (whose contact forces lead by up
    # to one step) trips it a sample earlier in some runs, 5-9 % low at 0.5 ms.
    max_time_step: float = 0.00025
    steps_per_contact: float = 100.0
    # "quasi_static" (the paper) or "iso"; see the module docstring.
    limits: str = "quasi_static"
    # The iiwa's joint controller (its time_step is set by the rule above). The study's default is
    # a stiff position controller, critically damped at about 10 Hz (kp = 4000 s^-2, kd = 2 sqrt(kp);
    # about 18 kN/m at the TCP with the plant's reflected mass), as the paper's iiwa ran in position
    # control. The screwing study's softer tracking gains (kp = 400) let the tool lag 20 mm behind
    # its reference in a slow clamp and slide off a rounded, frictionless region before the torque
    # stop trips.
    robot: RobotConfig = dataclasses.field(
        default_factory=lambda: RobotConfig(kp=4000.0, kd=126.5))
    transient: TransientConfig = dataclasses.field(default_factory=TransientConfig)
    quasi_static: ClampingConfig = dataclasses.field(default_factory=ClampingConfig)

    def validate(self):
        require(len(self.speeds_mm_s) >= 1, "speeds_mm_s", "needs at least one speed")
        require(all(_finite(v) and v > 0 for v in self.speeds_mm_s), "speeds_mm_s",
                f"speeds must be > 0 mm/s, got {self.speeds_mm_s}")
        require(len(set(self.speeds_mm_s)) == len(self.speeds_mm_s), "speeds_mm_s",
                f"speeds must be distinct, got {self.speeds_mm_s}")
        require(isinstance(self.repeats, int) and 1 <= self.repeats <= 100, "repeats",
                f"must be in [1, 100], got {self.repeats}")
        for name in self.regions:
            try:
                BodyRegion.parse(name)
            except ValueError as e:
                raise ConfigError(f"regions: {e}") from None
        require(len(self.experiments) >= 1, "experiments", "needs at least one experiment")
        for name in self.experiments:
            require(name in EXPERIMENTS, "experiments",
                    f"unknown experiment {name!r}; expected one of {list(EXPERIMENTS)}")
        require(_finite(self.lateral_jitter) and 0 <= self.lateral_jitter <= 0.02,
                "lateral_jitter", f"must be in [0, 0.02] m, got {self.lateral_jitter}")
        for name, lo, hi in (("safety_period", 0, 0.1),
                             ("probe_area_cm2", 0, 100), ("approach_acceleration", 0, 50),
                             ("overtravel", 0, 0.2), ("max_time_step", 0, 0.005),
                             ("steps_per_contact", 0, 10000), ("settle_time", 0, 10),
                             ("max_contact_time", 0, 60)):
            value = getattr(self, name)
            require(_finite(value) and lo < value <= hi, name,
                    f"must be in ({lo}, {hi}], got {value}")
        for name, hi in (("cruise_time", 5),):
            value = getattr(self, name)
            require(_finite(value) and 0 <= value <= hi, name,
                    f"must be in [0, {hi}], got {value}")
        require(max(self.speeds_mm_s) <= MAX_SPEED * 1000, "speeds_mm_s",
                f"speeds must be at most {MAX_SPEED * 1000:g} mm/s (the planned line's length)")
        require(self.limits in LIMIT_CRITERIA, "limits",
                f"must be one of {list(LIMIT_CRITERIA)}, got {self.limits!r}")

    # Views in the project's types.
    def region_list(self) -> list[BodyRegion]:
        chosen = {BodyRegion.parse(name) for name in self.regions}
        return [r for r in BodyRegion if not chosen or r in chosen]

    def contact_list(self) -> list[Contact]:
        return [c for c in (Contact.TRANSIENT, Contact.QUASI_STATIC) if c.value in self.experiments]

    def speeds(self) -> list[float]:
        """The sweep's speeds in m/s, ascending."""
        return sorted(v / 1000.0 for v in self.speeds_mm_s)


def load_contact_study(*, filename: str | Path | None = None, scenario_name: str | None = None,
                       scenario_text: str | None = None) -> ContactStudyConfig:
    """The study configuration from a YAML file (optionally one named entry) and/or inline YAML."""
    return load_typed(ContactStudyConfig, filename=filename, child_name=scenario_name,
                      text=scenario_text)


# --- limits and verdicts ---

@dataclasses.dataclass(frozen=True)
class Limits:
    force: float  # N
    pressure: float  # N/cm^2


def limits_for(region: BodyRegion, contact: Contact, criterion: str = "quasi_static") -> Limits:
    """The Table A.2 limits a contact of `region` in experiment `contact` is judged against."""
    if criterion not in LIMIT_CRITERIA:
        raise ValueError(f"criterion must be one of {LIMIT_CRITERIA}, got {criterion!r}")
    judged_as = Contact.QUASI_STATIC if criterion == "quasi_static" else contact
    return Limits(force=iso15066.force_limit(region, judged_as),
                  pressure=iso15066.pressure_limit(region, judged_as))


@dataclasses.dataclass(frozen=True)
class RunOutcome:
    """What one simulated contact measured."""

    region: BodyRegion
    contact: Contact
    speed: float  # commanded TCP speed, m/s
    repeat: int
    peak_force: float  # N
    peak_force_time: float  # s (NaN: no contact)
    peak_pressure: float  # N/cm^2
    peak_pressure_time: float  # s
    pressure_measured: bool  # the contact was hydroelastic
    stopped: bool  # the torque stop triggered
    stop_time: float  # s (NaN: no stop)
    peak_torque: float  # N m, the largest external joint torque sampled
    contact_time: float  # s, the nominal moment of contact
    approach_speed: float  # m/s, the TCP's actual speed along the line just before the contact
    time_step: float  # s
    reflected_mass: float  # kg, the robot's, along the motion at the contact pose
    lateral_offset: float  # m, of the contact point from the nominal
    wall_time: float  # s

    def to_json(self) -> dict:
        data = dataclasses.asdict(self)
        data["region"] = self.region.value
        data["contact"] = self.contact.value
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in data.items()}

    @classmethod
    def from_json(cls, data: dict) -> "RunOutcome":
        fields = {k: (math.nan if v is None else v) for k, v in data.items()}
        fields["region"] = BodyRegion.parse(data["region"])
        fields["contact"] = Contact(data["contact"])
        return cls(**fields)

    @property
    def key(self) -> tuple:
        """The run's identity in a sweep."""
        return run_key(self.region, self.contact, self.speed, self.repeat)


def run_key(region: BodyRegion, contact: Contact, speed: float, repeat: int) -> tuple:
    return (region.value, contact.value, round(speed * 1e6), int(repeat))


@dataclasses.dataclass(frozen=True)
class Verdict:
    passed: bool
    force_ratio: float  # peak force / force limit
    pressure_ratio: float  # peak pressure / pressure limit
    limits: Limits


def judge(outcome: RunOutcome, criterion: str = "quasi_static") -> Verdict:
    """PASS when the peak force and the peak pressure are within the region's Table A.2 limits.

    A contact whose pressure was not measured (no hydroelastic contact although there was a force)
    fails: a missing measurement must not pass.
    """
    limits = limits_for(outcome.region, outcome.contact, criterion)
    force_ratio = outcome.peak_force / limits.force
    pressure_ratio = outcome.peak_pressure / limits.pressure
    measured = outcome.pressure_measured or outcome.peak_force == 0.0
    passed = bool(force_ratio <= 1.0 and pressure_ratio <= 1.0 and measured)
    return Verdict(passed=passed, force_ratio=force_ratio, pressure_ratio=pressure_ratio,
                   limits=limits)


def largest_passing_speed(outcomes: Iterable[RunOutcome], criterion: str = "quasi_static"
                          ) -> float | None:
    """The largest swept speed up to which every run (every repeat, every lower speed) passed;
    None if the lowest speed fails already."""
    by_speed: dict[float, bool] = {}
    for outcome in outcomes:
        by_speed[outcome.speed] = by_speed.get(outcome.speed, True) and judge(outcome,
                                                                               criterion).passed
    allowed = None
    for speed in sorted(by_speed):
        if not by_speed[speed]:
            break
        allowed = speed
    return allowed


def crossing_speed(speeds: Sequence[float], ratios: Sequence[float]) -> float | None:
    """Where the limit ratio (peak / limit, worst repeat per speed) first reaches 1, linearly
    interpolated between the swept speeds (None if it never does; the lowest speed if it already
    fails there). For the report only; the preset uses `largest_passing_speed`."""
    pairs = sorted(zip(speeds, ratios))
    for i, (v, r) in enumerate(pairs):
        if r > 1.0:
            if i == 0:
                return v
            v0, r0 = pairs[i - 1]
            return v0 + (1.0 - r0) * (v - v0) / (r - r0)
    return None


def simulated_preset(allowed: dict[BodyRegion, float], *, source: str) -> SpeedPreset:
    """The `simulated` speed-cap preset from the largest passing speed of every region."""
    return SpeedPreset(name="simulated", speeds=dict(allowed), source=source)


def run_seed(seed: int, region: BodyRegion, contact: Contact, speed: float, repeat: int
             ) -> list[int]:
    """The seed of one run, from the study seed and the run's identity (so that a run is the same
    in the sweep and in a check at that speed)."""
    return [int(seed), list(BodyRegion).index(region), list(Contact).index(contact),
            int(round(speed * 1e6)), int(repeat)]


def run_perturbation(config: ContactStudyConfig, region: BodyRegion, contact: Contact,
                     speed: float, repeat: int) -> tuple[np.ndarray, float]:
    """(lateral offset as 2 numbers in the plane normal to the motion, m; start phase in [0, 1)) of
    a run. Repeat 0 is the nominal run: no offset, phase 0."""
    if repeat == 0:
        return np.zeros(2), 0.0
    rng = np.random.default_rng(run_seed(config.seed, region, contact, speed, repeat))
    radius = config.lateral_jitter * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return radius * np.array([math.cos(angle), math.sin(angle)]), float(rng.uniform())


def contact_reduced_mass(region: BodyRegion, contact: Contact, robot_mass: float) -> float:
    """The mass (kg) that sets a contact's duration: the reduced mass of the robot's reflected mass
    and the region's m_H for a transient contact, the robot's alone against a backed region."""
    if contact is Contact.QUASI_STATIC:
        return robot_mass
    return iso15066.reduced_mass(iso15066.TABLE_A3[region].effective_mass, robot_mass)


def iso_speed_for_mass(config: ContactStudyConfig, region: BodyRegion, contact: Contact,
                       robot_mass: float) -> float:
    """The ISO/TS 15066 formula speed (m/s), v = min(F, pA) / sqrt(mu k), of a contact judged
    against `config.limits`, with the robot's reflected mass `robot_mass` (kg) at the contact pose
    (transient: reduced with the region's m_H) instead of M/2 + m_L."""
    limits = limits_for(region, contact, config.limits)
    body = iso15066.TABLE_A3[region]
    mu = contact_reduced_mass(region, contact, robot_mass)
    return min(iso15066.max_speed_for_force(limits.force, mu, body.spring_constant),
               iso15066.max_speed_for_pressure(limits.pressure, config.probe_area_cm2, mu,
                                               body.spring_constant))


def time_step_for(config: ContactStudyConfig, region: BodyRegion, contact: Contact,
                  robot_mass: float) -> float:
    """The plant time step (s) of a run: at most `max_time_step`, at least `steps_per_contact`
    steps per contact half period pi sqrt(mu / k), and a whole fraction of `safety_period` so that
    the safety controller samples on plant steps."""
    k = iso15066.TABLE_A3[region].spring_constant * 1000.0
    mu = contact_reduced_mass(region, contact, robot_mass)
    h = min(config.max_time_step, math.pi * math.sqrt(mu / k) / config.steps_per_contact)
    return config.safety_period / math.ceil(config.safety_period / h - 1e-9)
