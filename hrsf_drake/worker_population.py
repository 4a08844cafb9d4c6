"""Worker populations: who walks into the cell in a campaign, drawn from each episode's seed.

A population (a named entry of `sims/populations.yaml`) is a list of members. A member is either
the scripted three-phase worker (`human_motion.py`) with its own ranges: body height (`stature`,
binned so that a campaign builds one Diagram per bin), walking speed, sitting, and any other field
of `HumanConfig` in `scenario_text` (start, spots, timing; the postures are drawn by the script), or a
named adversarial worker of the workers file (`worker`; `adversaries: all` adds every one as a member
of its own name). A population is drawn `weighted` (one member per seed, by weight) or `each` (every
member for every seed). `draw_member` turns a member and a seed into a `WorkerDraw`: the drawn
values and the scenario override that fixes them, so that an episode reruns alone with
`sims/screwing.py --scenario_text '<override>' [--worker NAME] --seed SEED`.

Plain Python and numpy: no Drake. (No `from __future__ import annotations`: Drake's YAML loader needs
real types.)
"""

import dataclasses
import math
import typing
from pathlib import Path

import numpy as np
import yaml

from hrsf_drake.adversary import DEFAULT_WORKERS_FILE, worker_names
from hrsf_drake.config_loading import ConfigError, load_typed, require

DEFAULT_POPULATIONS_FILE = Path(__file__).resolve().parents[1] / "sims" / "populations.yaml"
# The body heights a mannequin can be scaled to (m).
STATURE_RANGE = (1.50, 1.95)
DRAWS = ("weighted", "each")
# The population's draws use their own stream of the seed (the worker's script uses the seed itself).
_STREAM = 0x5EED
SCRIPTED = "scripted"


@dataclasses.dataclass
class PopulationMember:
    """One kind of worker; ranges [min, max] are drawn uniformly from the episode's seed."""

    name: str = ""
    # The relative frequency of this member in a `weighted` population.
    weight: float = 1.0
    # A named adversarial worker of the workers file instead of the scripted worker.
    worker: typing.Optional[str] = None
    # Every worker of the workers file as a member of its own name ("all"), with this member's
    # other fields; or "" for none.
    adversaries: str = ""
    # The base scenario of this member's episodes (None: the campaign's).
    scenario_name: typing.Optional[str] = None
    # Body height (m), drawn and binned to the population's `stature_bin`; None: the scenario's.
    stature: typing.Optional[list[float]] = None
    # The scripted worker's walking speed (m/s), drawn; None: the scenario's own range.
    walking_speed: typing.Optional[list[float]] = None
    # The probability that the scripted worker sits at the block, drawn; None: the scenario's.
    sitting_probability: typing.Optional[float] = None
    # More overrides of the scripted worker, as YAML (e.g. "{human: {work_spot: [1.5, 0.0]}}").
    scenario_text: str = ""
    # The episode's simulated time (s); None: the scenario's max_time (an adversarial worker's
    # own duration caps it too).
    duration: typing.Optional[float] = None

    @property
    def scripted(self) -> bool:
        return self.worker is None

    def validate(self):
        require(bool(self.name) != bool(self.adversaries), "name",
                "a member needs a name, or `adversaries: all` (named after the workers), not both")
        require(self.adversaries in ("", "all"), "adversaries",
                f"must be 'all' or empty, got {self.adversaries!r}")
        require(math.isfinite(self.weight) and self.weight > 0, "weight",
                f"must be > 0, got {self.weight}")
        if self.stature is not None:
            low, high = STATURE_RANGE
            require(len(self.stature) == 2 and low <= self.stature[0] <= self.stature[1] <= high,
                    "stature", f"needs {low} <= min <= max <= {high} m, got {self.stature}")
        if self.walking_speed is not None:
            require(len(self.walking_speed) == 2 and 0.1 <= self.walking_speed[0]
                    <= self.walking_speed[1] <= 2.5, "walking_speed",
                    f"needs 0.1 <= min <= max <= 2.5 m/s, got {self.walking_speed}")
        require(self.sitting_probability is None or 0 <= self.sitting_probability <= 1,
                "sitting_probability", f"must be in [0, 1], got {self.sitting_probability}")
        adversarial = self.worker is not None or bool(self.adversaries)
        for name in ("walking_speed", "sitting_probability"):
            require(not (adversarial and getattr(self, name) is not None), name,
                    "is for the scripted worker, not an adversarial one")
        require(not (adversarial and self.scenario_text), "scenario_text",
                "is for the scripted worker, not an adversarial one")
        require(self.duration is None or 0 < self.duration <= 600, "duration",
                f"must be in (0, 600] s, got {self.duration}")
        if self.scenario_text:
            try:
                data = yaml.safe_load(self.scenario_text)
            except yaml.YAMLError as e:
                raise ConfigError(f"scenario_text: invalid YAML: {e}") from None
            require(isinstance(data, dict), "scenario_text",
                    f"needs a mapping of scenario fields, got {self.scenario_text!r}")


@dataclasses.dataclass
class Population:
    members: list[PopulationMember] = dataclasses.field(default_factory=list)
    # "weighted": one member per seed, by weight; "each": every member for every seed.
    draw: str = "weighted"
    # Width (m) of the stature bins: a campaign builds one Diagram per bin.
    stature_bin: float = 0.05
    # The workers file of the adversarial members (relative to the population file).
    workers_file: str = ""

    def validate(self):
        require(len(self.members) >= 1, "members", "needs at least one member")
        require(self.draw in DRAWS, "draw", f"must be one of {DRAWS}, got {self.draw!r}")
        require(0.005 <= self.stature_bin <= 0.45, "stature_bin",
                f"must be in [0.005, 0.45] m, got {self.stature_bin}")


@dataclasses.dataclass(frozen=True)
class WorkerDraw:
    """What a member became for one seed: the drawn values and the scenario override fixing them."""

    member: str
    worker: str  # an adversarial worker's name, or SCRIPTED
    scenario_name: typing.Optional[str]
    stature: typing.Optional[float]
    walking_speed: typing.Optional[float]
    sitting: typing.Optional[bool]
    overrides: dict  # a scenario override (nested mapping), to layer as --scenario_text

    @property
    def adversary(self) -> typing.Optional[str]:
        return None if self.worker == SCRIPTED else self.worker


def load_population(name: str, filename: str | Path = DEFAULT_POPULATIONS_FILE) -> Population:
    """The named population of a populations file, its `adversaries: all` members expanded (errors
    name the file, the population and the field)."""
    population = load_typed(Population, filename=filename, child_name=name)
    workers_file = workers_file_of(population, filename)
    members = []
    for i, member in enumerate(population.members):
        if member.adversaries:
            members += [dataclasses.replace(member, name=w, worker=w, adversaries="")
                        for w in worker_names(workers_file)]
            continue
        if member.worker is not None and member.worker not in worker_names(workers_file):
            raise ConfigError(f"{filename} [{name}]: members[{i}].worker: no worker named "
                              f"{member.worker!r} in {workers_file}")
        members.append(member)
    names = [m.name for m in members]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ConfigError(f"{filename} [{name}]: members: the names {duplicates} repeat")
    return dataclasses.replace(population, members=members)


def workers_file_of(population: Population, filename: str | Path) -> Path:
    """The population's workers file: its `workers_file` relative to the populations file, else
    the default library."""
    if not population.workers_file:
        return DEFAULT_WORKERS_FILE
    return Path(filename).resolve().parent / population.workers_file


def bin_stature(stature: float, width: float) -> float:
    """The stature's bin (the nearest multiple of `width`, m), within STATURE_RANGE."""
    value = round(stature / width) * width
    return round(min(max(value, STATURE_RANGE[0]), STATURE_RANGE[1]), 4)


def merge_overrides(base: dict, top: dict) -> dict:
    """`top` layered on `base` (nested mappings merged, other values replaced)."""
    result = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(result.get(key), dict):
            result[key] = merge_overrides(result[key], value)
        else:
            result[key] = value
    return result




def draw_member(member: PopulationMember, seed: int, *, stature_bin: float) -> WorkerDraw:
    """The member for `seed`: its stature (binned), walking speed and sitting drawn, and the
    override that fixes them (with its scenario_text and its duration as simulation.max_time)."""
    rng = np.random.default_rng([seed, _STREAM, 1])
    overrides: dict = yaml.safe_load(member.scenario_text) if member.scenario_text else {}
    human: dict = {}
    stature = walking = sitting = None
    if member.stature is not None:
        stature = bin_stature(float(rng.uniform(*member.stature)), stature_bin)
        human["stature"] = stature
    if member.walking_speed is not None:
        walking = round(float(rng.uniform(*member.walking_speed)), 4)
        human["walking_speed"] = [walking, walking]
    if member.sitting_probability is not None:
        sitting = bool(rng.random() < member.sitting_probability)
        human["sitting_probability"] = 1.0 if sitting else 0.0
    if human:
        overrides = merge_overrides(overrides, {"human": human})
    if member.duration is not None:
        overrides = merge_overrides(overrides, {"simulation": {"max_time": member.duration}})
    return WorkerDraw(member=member.name, worker=member.worker or SCRIPTED,
                      scenario_name=member.scenario_name, stature=stature, walking_speed=walking,
                      sitting=sitting, overrides=overrides)


def draw_population(population: Population, seed: int) -> list[WorkerDraw]:
    """The episode(s) of `seed`: one member chosen by weight (`weighted`), or every member
    (`each`), each drawn from the seed."""
    members = population.members
    if population.draw == "weighted":
        weights = np.array([m.weight for m in members], dtype=float)
        rng = np.random.default_rng([seed, _STREAM, 0])
        members = [members[int(rng.choice(len(members), p=weights / weights.sum()))]]
    return [draw_member(m, seed, stature_bin=population.stature_bin) for m in members]


def flow_yaml(data: dict) -> str:
    """A mapping as one line of YAML flow style, keys sorted (floats round-trip exactly)."""
    if not data:
        return ""
    return yaml.safe_dump(data, default_flow_style=True, sort_keys=True, width=math.inf).strip()
