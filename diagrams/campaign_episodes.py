"""A campaign's unit of work: a few episodes that share one Diagram, run in a worker process.

`run_campaign_task` gets a tuple of picklable `CampaignEpisode`s (hrsf_drake/campaign_spec.py) with the
same `diagram_key`, builds that Diagram once (cached in the process: a later task of the same key
reuses it) and runs each episode in a new Context with the worker drawn for it (its walking speed
and sitting go into the run's HumanConfig, `HrsfScrewingDiagram.new_context`); it returns one flat
row per episode (the columns of `hrsf_drake.campaign_table.SCHEMA`), an error row where an episode
failed. pydrake never frees a Diagram that holds Python systems: the campaign runner
(`campaign_runner.py`) restarts a worker process after a few tasks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import time
from pathlib import Path

import numpy as np

from hrsf_drake.campaign_spec import CampaignEpisode
from hrsf_drake.human_motion import PHASES
from hrsf_drake.scenario import load_scenario
from hrsf_drake.diagrams.adversarial_episodes import episode_setup, judged_episode
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram
from hrsf_drake.diagrams.screwing_runs import ScrewingRun, write_run_csv

# A speed cap within this fraction of full speed counts as full speed.
FULL_SPEED_TOLERANCE = 1e-3

_DIAGRAMS: dict[tuple, tuple] = {}  # per process: diagram_key -> (setup, Diagram)


def _diagram(episode: CampaignEpisode):
    key = episode.diagram_key
    if key not in _DIAGRAMS:
        setup = episode_setup(episode.scenario_file, episode.scenario_name, episode.workers_file,
                              episode.worker, episode.diagram_text or None)
        method = parse_method(episode.approach)
        _DIAGRAMS[key] = (setup, build_hrsf_screwing_diagram(setup, method, episode.seed))
    return _DIAGRAMS[key]


def _run_setup(setup, episode: CampaignEpisode):
    """The Diagram's setup with the episode's own worker (the values drawn per run)."""
    if episode.scenario_text == episode.diagram_text:
        return setup
    whole = load_scenario(filename=episode.scenario_file, scenario_name=episode.scenario_name,
                          scenario_text=episode.scenario_text)
    scenario = dataclasses.replace(setup.scenario, human=whole.human)
    if scenario != whole:
        raise ValueError("the episode's override changes more than the worker's per-run values "
                         f"({episode.scenario_text!r} against {episode.diagram_text!r})")
    return dataclasses.replace(setup, scenario=scenario)


def full_speed_shares(columns: dict[str, np.ndarray], full_speed: float) -> dict[str, float]:
    """The share of a run's samples (`ScrewingRun.table()`) at full speed (the speed cap at
    `full_speed`), overall and per phase of the (first) worker (NaN for a phase not reached)."""
    at_full = columns["speed_cap"] >= full_speed * (1 - FULL_SPEED_TOLERANCE)
    shares = {"full_speed_share": float(np.mean(at_full)) if len(at_full) else np.nan}
    for index, phase in enumerate(PHASES):
        mask = columns["phase"] == index
        shares[f"full_speed_share_{phase}"] = float(np.mean(at_full[mask])) if mask.any() else np.nan
    return shares


def episode_row(episode: CampaignEpisode, run: ScrewingRun | None, fields: dict,
                full_speed: float) -> dict:
    """The episode's flat row (`campaign_table.SCHEMA`)."""
    row = {"key": episode.key, "approach": episode.approach,
           "scenario_name": episode.scenario_name, "variant": episode.variant,
           "sweep": episode.sweep, "member": episode.member, "worker": episode.worker,
           "seed": episode.seed, "stature_m": episode.stature,
           "walking_speed_m_per_s": episode.walking_speed, "sitting": episode.sitting,
           "scenario_text": episode.scenario_text, "rerun": episode.rerun_command(),
           "worker_pid": os.getpid(), "error": fields.get("error"),
           "wall_time_s": fields.get("wall_time_s")}
    if run is None:
        return row
    returned = bool(run.cycle is not None and run.cycle.returned_home)
    columns = run.table()
    row.update(cycle_time_s=run.cycle.duration if returned else np.nan, returned_home=returned,
               finished=fields["finished"], simulated_time_s=fields["simulated_time_s"],
               replay_time_s=fields["replay_wall_time_s"],
               monitor_violations=fields["monitor_violations"],
               min_true_separation_m=float(np.min(columns["true_separation"])))
    row.update({f"judge_{name}": value for name, value in fields["judge"].items()})
    row.update(full_speed_shares(columns, full_speed))
    return row


def csv_name(episode: CampaignEpisode) -> str:
    digest = hashlib.sha1(episode.key.encode()).hexdigest()[:8]
    return f"{episode.approach}_{episode.member}_seed{episode.seed}_{digest}.csv"


def run_campaign_task(episodes: tuple[CampaignEpisode, ...], *,
                      csv_dir: str | None = None) -> list[dict]:
    """Runs `episodes` (one diagram_key) and returns their rows; `csv_dir`: also each run's log
    as CSV there."""
    keys = {e.diagram_key for e in episodes}
    if len(keys) != 1:
        raise ValueError(f"a task's episodes must share one Diagram, got {len(keys)}")
    start = time.perf_counter()
    try:
        setup, parts = _diagram(episodes[0])
    except Exception as e:  # noqa: BLE001 - a failed episode is recorded, never dropped
        error = {"error": f"{type(e).__name__}: {e}", "wall_time_s": time.perf_counter() - start}
        return [episode_row(e_, None, error, 0.0) for e_ in episodes]
    method = parts.method
    rows = []
    for episode in episodes:
        try:
            run_setup = _run_setup(setup, episode)
        except Exception as e:  # noqa: BLE001
            rows.append(episode_row(episode, None, {"error": f"{type(e).__name__}: {e}"}, 0.0))
            continue
        cpu = time.process_time()
        run, fields = judged_episode(run_setup, method, episode.seed, parts)
        rows.append(episode_row(episode, run, fields, run_setup.scenario.safety.full_speed))
        # The process's CPU time for the episode with its judge and row (less sensitive than the
        # wall time to other load on the machine).
        rows[-1]["cpu_time_s"] = time.process_time() - cpu
        if run is not None and csv_dir:
            write_run_csv(run, Path(csv_dir) / csv_name(episode))
    return rows
