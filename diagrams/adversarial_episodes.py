"""Adversarial episodes: one safety approach, one named worker, one mutation (or none), several seeds.

An episode is the screwing Diagram of the approach on a base scenario (by default the `default` one: the
whole screwing path, so that the robot is still working when the worker arrives), with a worker of the
adversarial library (`sims/workers.yaml`, `hrsf_drake.adversary`) and optionally one defect
(`hrsf_drake.mutations`), simulated to the worker's duration and judged by the approach-independent judge
(`hrsf_drake.judge`). `run_episodes` builds the Diagram once and gives every seed its own Context; it is
the unit of work that `sims/mutations.py` sends to its worker processes (a picklable `EpisodeTask` in,
plain dicts out).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

from hrsf_drake.adversary import DEFAULT_WORKERS_FILE, load_worker, with_worker
from hrsf_drake.body_slots import NUM_SLOTS, region_of_slot
from hrsf_drake.mutations import NO_MUTATION, mutation_by_name
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario
from hrsf_drake.ssm import TERM_NAMES
from hrsf_drake.diagrams.hrsf_screwing import (
    StudySetup, build_hrsf_screwing_diagram, method_preset, prepare_study)
from hrsf_drake.diagrams.screwing_runs import simulate_screwing

DEFAULT_BASE_SCENARIO = "default"
# The worker name of a task that keeps the scenario's own (scripted, three-phase) worker.
SCRIPTED = "scripted"


@dataclasses.dataclass(frozen=True)
class EpisodeTask:
    approach: str  # a safety approach's name (hrsf_drake.safety_methods)
    worker: str  # a member of the workers file
    mutation: str  # a name of hrsf_drake.mutations.MUTATIONS, or "none"
    seeds: tuple[int, ...]
    scenario_file: str
    scenario_name: str = DEFAULT_BASE_SCENARIO
    workers_file: str = str(DEFAULT_WORKERS_FILE)
    # The matrix's base scenario: an episode on another scenario is named after that scenario too.
    base_scenario: str = DEFAULT_BASE_SCENARIO

    @property
    def name(self) -> str:
        """The episode's worker as reports name it: the member, or `<scenario>:<member>` (or
        `<scenario>:scripted`, its own scripted worker) on a scenario other than the base one."""
        return episode_name(self.scenario_name, self.worker, self.base_scenario)

    def key(self, seed: int) -> str:
        return f"{self.mutation}|{self.approach}|{self.name}|{seed}"


def episode_name(scenario_name: str, worker: str,
                 base_scenario: str = DEFAULT_BASE_SCENARIO) -> str:
    """How reports name the worker of an episode (see `EpisodeTask.name`)."""
    if worker == SCRIPTED or scenario_name != base_scenario:
        return f"{scenario_name}:{worker}"
    return worker


@functools.lru_cache(maxsize=8)
def episode_setup(scenario_file: str, scenario_name: str, workers_file: str,
                  worker: str, scenario_text: str | None = None) -> StudySetup:
    """The study setup of an episode: the named scenario (with the inline override
    `scenario_text` on top, as `sims/screwing.py --scenario_text` layers it) with the named worker
    (or its own scripted one); cached, so that a worker process reuses it over its tasks."""
    scenario = load_scenario(filename=scenario_file, scenario_name=scenario_name,
                             scenario_text=scenario_text)
    if worker == SCRIPTED:
        return prepare_study(scenario)
    return prepare_study(with_worker(scenario, load_worker(worker, workers_file)))


def run_episodes(task: EpisodeTask) -> list[dict]:
    """Every seed of `task`, each as a dict: the task's names, the seed, the judge's counts
    (`JudgeReport.as_dict()`), the old monitor's violations, whether the cycle finished, the simulated
    and wall time, and an `error` (None when the episode ran)."""
    mutation = NO_MUTATION if task.mutation == NO_MUTATION.name else mutation_by_name(task.mutation)
    method = parse_method(task.approach)
    setup = episode_setup(task.scenario_file, task.scenario_name, task.workers_file, task.worker)
    parts = build_hrsf_screwing_diagram(setup, method, task.seeds[0], mutation=mutation)
    terms = slots = None
    parameters = parts.ssm_parameters
    if parameters is not None:  # each S_p term's largest value over the slots (m)
        per_slot = [parameters.slot_terms(math.inf, i) for i in range(NUM_SLOTS)]
        terms = {name: max(getattr(t, name) for t in per_slot) for name in TERM_NAMES}
        terms["t_lat_max"] = method_preset(method, setup.scenario).max_latency
        # Per region: z_dot_max, T_s and the far S_p (for `mutations.swap_size`).
        slots = {region_of_slot(i).value: {"z": setup.preset.speed(region_of_slot(i)),
                                           "t_s": parameters.stopping_time[i],
                                           "s_p": per_slot[i].total}
                 for i in range(NUM_SLOTS) if region_of_slot(i) is not None}
    rows = []
    for seed in task.seeds:
        row = {"key": task.key(seed), "mutation": task.mutation, "approach": task.approach,
               "worker": task.name, "seed": seed}
        run, fields = judged_episode(setup, method, seed, parts)
        row.update(fields)
        if run is not None:
            row.update(terms=terms, slots=slots)
        rows.append(row)
    return rows


def judged_episode(setup: StudySetup, method, seed: int, parts) -> tuple[object, dict]:
    """One episode in a built Diagram (`parts`): the run (None where it failed) and what every
    episode table records of it: the judge's counts (`JudgeReport.as_dict()`, under "judge"), the
    old monitor's violations, whether the cycle finished, the simulated and wall time, and an
    `error` (None when the episode ran; a failed episode is recorded, never dropped)."""
    start = time.perf_counter()
    try:
        run = simulate_screwing(setup, method, seed, parts=parts)
    except Exception as e:  # noqa: BLE001 - a failed episode is recorded, never dropped
        return None, {"error": f"{type(e).__name__}: {e}",
                      "wall_time_s": time.perf_counter() - start}
    return run, {"error": None, "judge": run.judge.as_dict(),
                 "monitor_violations": run.monitor.totals()["violations"],
                 "finished": run.finished, "simulated_time_s": run.simulated_time,
                 "wall_time_s": run.wall_time, "replay_wall_time_s": run.replay_wall_time}

