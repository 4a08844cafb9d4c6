"""Campaign specs (`sims/campaigns.yaml`) and the grid of episodes they make.

A campaign is a grid: approach x scenario variant x worker drawn from a population x seed. Variants
are scenario overrides (YAML texts), multiplied by the sweeps (`field=v1,v2,...`, any scenario field
in dotted form: each value makes one override, and several sweeps make their product). Populations
(`hrsf_drake/worker_population.py`) give each seed its worker(s). Every episode (`CampaignEpisode`)
carries the full scenario override that reproduces it, and the part of it that shapes the Diagram
(the variant, the stature bin, the time cap): episodes that share that part share one Diagram.

Plain Python: no Drake. (No `from __future__ import annotations`: Drake's YAML loader needs real
types.)
"""

import dataclasses
import itertools
import json
import math
import shlex
import typing
from pathlib import Path

import yaml

from hrsf_drake.config_loading import ConfigError, load_typed, require
from hrsf_drake.worker_population import (
    SCRIPTED, flow_yaml, load_population, merge_overrides, workers_file_of, draw_population)

# The worker's values drawn per episode: they change the run, not the Diagram.
PER_RUN_HUMAN_FIELDS = ("walking_speed", "sitting_probability")
REPO = Path(__file__).resolve().parents[1]


@dataclasses.dataclass
class PopulationRun:
    """Seeds `first_seed`, `first_seed + 1`, ... of a population."""

    population: str = ""
    seeds: int = 1
    first_seed: int = 0
    # The base scenario of these episodes (a member's own scenario_name wins); None: the campaign's.
    scenario_name: typing.Optional[str] = None

    def validate(self):
        require(bool(self.population), "population", "needs the name of a population")
        require(1 <= self.seeds <= 100000, "seeds", f"must be in [1, 100000], got {self.seeds}")
        require(self.first_seed >= 0, "first_seed", f"must be >= 0, got {self.first_seed}")


@dataclasses.dataclass
class CampaignSpec:
    """One named campaign; file names are relative to the campaigns file."""

    approaches: list[str] = dataclasses.field(default_factory=list)
    populations: list[PopulationRun] = dataclasses.field(default_factory=list)
    scenario_file: str = "scenarios.yaml"
    scenario_name: str = "default"
    populations_file: str = "populations.yaml"
    # Scenario overrides (YAML mappings as text), one axis of the grid ("" : the base scenario).
    variants: list[str] = dataclasses.field(default_factory=lambda: [""])
    # Sweeps "field=v1,v2,..." (the --sweep syntax), multiplied with the variants.
    sweeps: list[str] = dataclasses.field(default_factory=list)
    # A cap (s) on every episode's simulated time; None: the members' and scenarios' own.
    max_time: typing.Optional[float] = None
    # Episodes (seeds of one Diagram) per task sent to a worker process.
    episodes_per_task: int = 4
    # A worker process is replaced after this many tasks (pydrake never frees a Diagram).
    max_tasks_per_worker: int = 6

    def validate(self):
        require(len(self.approaches) >= 1, "approaches", "needs at least one approach")
        require(len(self.populations) >= 1, "populations", "needs at least one population run")
        require(len(self.variants) >= 1, "variants", "needs at least one variant ('' for none)")
        require(self.max_time is None or 0 < self.max_time <= 600, "max_time",
                f"must be null or in (0, 600] s, got {self.max_time}")
        require(1 <= self.episodes_per_task <= 100, "episodes_per_task",
                f"must be in [1, 100], got {self.episodes_per_task}")
        require(0 <= self.max_tasks_per_worker <= 10000, "max_tasks_per_worker",
                f"must be in [0, 10000] (0: never replaced), got {self.max_tasks_per_worker}")
        for i, text in enumerate(self.variants):
            variant_overrides(text, f"variants[{i}]")
        for i, sweep in enumerate(self.sweeps):
            parse_sweep(sweep, f"sweeps[{i}]")


@dataclasses.dataclass(frozen=True)
class CampaignEpisode:
    """One episode, picklable: enough to run it in a worker process and to rerun it alone."""

    approach: str
    seed: int
    member: str
    worker: str  # an adversarial worker's name, or "scripted"
    scenario_file: str
    scenario_name: str
    workers_file: str
    diagram_text: str  # the override that shapes the Diagram (variant, stature bin, time cap)
    scenario_text: str  # the episode's whole override: diagram_text and the values drawn per run
    variant: str  # the variant's own override ("" for none)
    sweep: str  # the swept fields' values as JSON ({} for none)
    stature: typing.Optional[float] = None
    walking_speed: typing.Optional[float] = None
    sitting: typing.Optional[bool] = None

    @property
    def key(self) -> str:
        return "|".join((self.approach, self.scenario_name, self.variant, self.member,
                         str(self.seed)))

    @property
    def diagram_key(self) -> tuple:
        """Episodes with the same diagram_key run in one Diagram."""
        return (self.approach, self.scenario_file, self.scenario_name, self.workers_file,
                self.worker, self.diagram_text)

    def rerun_command(self, out: str = "out/rerun") -> str:
        """The `sims/screwing.py` command that reruns this episode alone."""
        words = ["python", "sims/screwing.py", "--scenario_file", _shown(self.scenario_file),
                 "--scenario_name", self.scenario_name]
        if self.scenario_text:
            words += ["--scenario_text", self.scenario_text]
        if self.worker != SCRIPTED:
            words += ["--worker", self.worker, "--workers_file", _shown(self.workers_file)]
        words += ["--methods", self.approach, "--seed", str(self.seed), "--repetitions", "1",
                  "--out", f"{out}/{self.approach}_{self.member}_seed{self.seed}"]
        return shlex.join(words)


def _shown(path: str) -> str:
    """A path as a command shows it: relative to the repository where it lies inside it."""
    try:
        return str(Path(path).resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def variant_overrides(text: str, where: str = "variant") -> dict:
    """A variant's override as a mapping (ConfigError naming `where` if it is not one)."""
    if not text:
        return {}
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"{where}: invalid YAML: {e}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: needs a mapping of scenario fields, got {text!r}")
    return data


def parse_sweep(text: str, where: str = "--sweep") -> tuple[str, list]:
    """"field=v1,v2,..." -> (dotted field, values); a value may be a YAML list ("a=[1,2],[3,4]")."""
    field, sep, values = text.partition("=")
    field = field.strip()
    if not sep or not field or not values.strip():
        raise ConfigError(f"{where}: needs FIELD=V1,V2,..., got {text!r}")
    if not all(part.isidentifier() for part in field.split(".")):
        raise ConfigError(f"{where}: {field!r} is not a dotted scenario field")
    try:
        parsed = yaml.safe_load(f"[{values}]")
    except yaml.YAMLError as e:
        raise ConfigError(f"{where}: the values {values!r} are not YAML: {e}") from None
    return field, parsed


def _nested(field: str, value) -> dict:
    result: typing.Any = value
    for part in reversed(field.split(".")):
        result = {part: result}
    return result


def sweep_variants(sweeps: list[str]) -> list[tuple[dict, dict]]:
    """The product of the sweeps: per combination, (its override, {field: value})."""
    if not sweeps:
        return [({}, {})]
    parsed = [parse_sweep(s) for s in sweeps]
    result = []
    for combination in itertools.product(*(values for _, values in parsed)):
        override: dict = {}
        for (field, _), value in zip(parsed, combination):
            override = merge_overrides(override, _nested(field, value))
        result.append((override, {field: value for (field, _), value in zip(parsed, combination)}))
    return result


def load_campaign(filename: str | Path, name: str) -> CampaignSpec:
    """The named campaign of a campaigns file (errors name the file, the campaign and the field)."""
    return load_typed(CampaignSpec, filename=filename, child_name=name)


def plan_episodes(spec: CampaignSpec, spec_file: str | Path, *, extra_sweeps=(),
                  seeds: int | None = None, max_time: float | None = None,
                  members: int | None = None) -> list[CampaignEpisode]:
    """Every episode of the campaign. `extra_sweeps` are added to the spec's; `seeds`, `max_time`
    and `members` (the first members of an `each` population) cap the spec's (for --quick)."""
    base = Path(spec_file).resolve().parent
    scenario_file = str(base / spec.scenario_file)
    populations_file = base / spec.populations_file
    cap = min(x for x in (spec.max_time, max_time, math.inf) if x is not None)
    variants = []
    for text in spec.variants:
        for override, swept in sweep_variants(list(spec.sweeps) + list(extra_sweeps)):
            merged = merge_overrides(variant_overrides(text), override)
            variants.append((flow_yaml(merged), merged, json.dumps(swept, sort_keys=True)))
    episodes = []
    for run in spec.populations:
        population = load_population(run.population, populations_file)
        if members is not None and population.draw == "each":
            population = dataclasses.replace(population, members=population.members[:members])
        workers_file = str(workers_file_of(population, populations_file))
        for seed in range(run.first_seed, run.first_seed + min(run.seeds, seeds or run.seeds)):
            for draw in draw_population(population, seed):
                scenario_name = draw.scenario_name or run.scenario_name or spec.scenario_name
                drawn = draw.overrides
                per_diagram = _without_per_run(drawn)
                for variant_text, variant, swept in variants:
                    whole = _capped(merge_overrides(drawn, variant), cap)
                    shaping = _capped(merge_overrides(per_diagram, variant), cap)
                    for approach in spec.approaches:
                        episodes.append(CampaignEpisode(
                            approach=approach, seed=seed, member=draw.member, worker=draw.worker,
                            scenario_file=scenario_file, scenario_name=scenario_name,
                            workers_file=workers_file, diagram_text=flow_yaml(shaping),
                            scenario_text=flow_yaml(whole), variant=variant_text, sweep=swept,
                            stature=draw.stature, walking_speed=draw.walking_speed,
                            sitting=draw.sitting))
    keys = [e.key for e in episodes]
    if len(set(keys)) != len(keys):
        raise ConfigError("the campaign repeats episodes (the same approach, scenario, variant, "
                          "member and seed): check its populations and seeds")
    return episodes


def _capped(overrides: dict, cap: float) -> dict:
    """The override with simulation.max_time at most `cap` (s)."""
    if not math.isfinite(cap):
        return overrides
    own = overrides.get("simulation", {}).get("max_time", math.inf)
    return merge_overrides(overrides, {"simulation": {"max_time": min(own, cap)}})


def _without_per_run(overrides: dict) -> dict:
    human = {k: v for k, v in overrides.get("human", {}).items() if k not in PER_RUN_HUMAN_FIELDS}
    result = {k: v for k, v in overrides.items() if k != "human"}
    return {**result, "human": human} if human else result


def group_tasks(episodes: list[CampaignEpisode], per_task: int) -> list[tuple[CampaignEpisode, ...]]:
    """Episodes of one Diagram in chunks of at most `per_task`, ordered so that every Diagram's
    first chunk comes before any second one (partial results cover the whole grid)."""
    groups: dict[tuple, list[CampaignEpisode]] = {}
    for episode in episodes:
        groups.setdefault(episode.diagram_key, []).append(episode)
    chunks = [[tuple(g[i:i + per_task]) for i in range(0, len(g), per_task)]
              for g in groups.values()]
    return [c for layer in itertools.zip_longest(*chunks) for c in layer if c is not None]
