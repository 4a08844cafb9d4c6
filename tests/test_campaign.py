"""Campaigns: worker populations drawn from the seed, the grid and its sweeps, the report's statistics,
and a small campaign on Dask (a 2-worker LocalCluster, then a second cluster by --scheduler): the
Parquet table, resume, failed episodes, worker recycling, the report from the table alone, and an
episode's row reproduced by its rerun command."""

import json
import math
import shlex
import textwrap
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, load_sim
from hrsf_drake.campaign_report import approach_summary, sweep_savings, write_report
from hrsf_drake.campaign_spec import (
    CampaignSpec, PopulationRun, group_tasks, load_campaign, parse_sweep, plan_episodes)
from hrsf_drake.campaign_stats import (
    clopper_pearson_upper, mean_ci, reduction_ci, t_quantile, welch_difference)
from hrsf_drake.campaign_table import EPISODES_DIR, read_rows, write_part
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.worker_population import (
    STATURE_RANGE, bin_stature, draw_population, load_population)

SIMS = ROOT / "sims"
POPULATIONS = """\
mix:
  draw: weighted
  stature_bin: 0.45
  members:
    - name: scripted_worker
      weight: 3.0
      stature: [1.70, 1.80]
      walking_speed: [0.8, 1.5]
      sitting_probability: 0.5
    - name: at_tool
      weight: 1.0
      worker: walk_at_tool
    - name: broken
      weight: 1.0
      scenario_text: "{human: {work_jitter: 5.0}}"
"""


def _write(tmp_path: Path, populations: str = POPULATIONS) -> Path:
    (tmp_path / "populations.yaml").write_text(populations)
    spec = tmp_path / "campaigns.yaml"
    spec.write_text(textwrap.dedent(f"""\
        small:
          approaches: [laser_scanner, no_safety]
          scenario_file: {SIMS / 'scenarios.yaml'}
          scenario_name: quick
          max_time: 0.6
          episodes_per_task: 4
          max_tasks_per_worker: 3
          populations:
            - population: mix
              seeds: 12
        """))
    return spec


def test_population_draws_are_deterministic_per_seed_and_cover_the_members():
    workforce = load_population("workforce", SIMS / "populations.yaml")
    first = [draw_population(workforce, seed) for seed in range(40)]
    again = [draw_population(workforce, seed) for seed in range(40)]
    assert first == again
    draws = [d for episode in first for d in episode]
    assert {d.member for d in draws} == {m.name for m in workforce.members}
    statures = [d.stature for d in draws]
    assert all(STATURE_RANGE[0] <= s <= STATURE_RANGE[1] for s in statures)
    assert all(abs(s / 0.05 - round(s / 0.05)) < 1e-9 for s in statures)  # binned
    assert len(set(statures)) >= 5
    assert all(d.overrides["human"]["stature"] == d.stature for d in draws)
    assert all(d.overrides["human"]["walking_speed"] == [d.walking_speed] * 2 for d in draws)
    assert {d.sitting for d in draws if d.member == "sitting_worker"} == {True}
    assert draw_population(workforce, 1) != draw_population(workforce, 2)
    library = load_population("adversarial_library", SIMS / "populations.yaml")
    names = [d.worker for d in draw_population(library, 0)]
    assert "walk_at_tool" in names and "lunge_hand_first" in names and len(names) >= 15
    assert bin_stature(1.62, 0.05) == pytest.approx(1.60) and bin_stature(2.3, 0.05) == 1.95


@pytest.mark.parametrize("member, field", [
    ("{name: a, stature: [1.2, 1.8]}", "stature"),
    ("{name: a, walking_speed: [1.5, 1.0]}", "walking_speed"),
    ("{name: a, worker: walk_at_tool, sitting_probability: 0.5}", "sitting_probability"),
    ("{name: a, weight: 0.0}", "weight"),
    ("{name: a, heigth: 1.7}", "heigth"),
    ("{name: a, worker: no_such_worker}", "worker")])
def test_population_errors_name_the_field(tmp_path, member, field):
    path = tmp_path / "p.yaml"
    path.write_text(f"bad:\n  members:\n    - {member}\n")
    with pytest.raises(ConfigError, match=rf"members\[0\]\.{field}"):
        load_population("bad", path)


def test_sweeps_make_the_product_of_their_values_and_share_diagrams(tmp_path):
    assert parse_sweep("human.work_spot=[1.3, 0.05],[1.6, 0.05]") == (
        "human.work_spot", [[1.3, 0.05], [1.6, 0.05]])
    for bad in ("latency_scale", "a b=1", "x="):
        with pytest.raises(ConfigError, match="--sweep"):
            parse_sweep(bad)
    spec = load_campaign(_write(tmp_path), "small")
    episodes = plan_episodes(spec, tmp_path / "campaigns.yaml",
                             extra_sweeps=["perception.latency_scale=0.5,1.0",
                                           "human.work_spot=[1.3, 0.05],[1.6, 0.05]"])
    assert len(episodes) == 2 * 12 * 4 and len({e.key for e in episodes}) == len(episodes)
    points = {e.sweep for e in episodes}
    assert len(points) == 4
    assert all('"perception.latency_scale"' in p for p in points)
    # The drawn walking speed is per run: the scripted worker's episodes share Diagrams by
    # approach and sweep point; the adversary's have their own.
    scripted = [e for e in episodes if e.member == "scripted_worker"]
    assert len({e.walking_speed for e in scripted}) > 4
    assert len({e.diagram_key for e in scripted}) == 2 * 4
    assert all(e.scenario_text != e.diagram_text for e in scripted)
    tasks = group_tasks(episodes, 4)
    assert sum(len(t) for t in tasks) == len(episodes)
    assert all(len({e.diagram_key for e in t}) == 1 and len(t) <= 4 for t in tasks)
    for e in episodes[:4]:
        words = shlex.split(e.rerun_command())
        assert words[words.index("--seed") + 1] == str(e.seed)
        assert words[words.index("--methods") + 1] == e.approach
        assert ("--worker" in words) == (e.worker != "scripted")


def test_every_campaign_of_the_spec_file_plans():
    campaign = load_sim("campaign")
    for name in ("quick", "safety_1200", "awareness_map"):
        assert campaign.main(["--name", name, "--plan"]) == 0
    spec = load_campaign(SIMS / "campaigns.yaml", "safety_1200")
    episodes = plan_episodes(spec, SIMS / "campaigns.yaml")
    assert len(episodes) >= 1200
    assert {e.approach for e in episodes} == {
        "oracle_body_part_segmentation", "oracle_body_recognition", "oracle_pose_estimation",
        "oracle_body_segmentation", "laser_scanner", "no_safety"}
    from hrsf_drake.adversary import worker_names
    assert set(worker_names()) <= {e.worker for e in episodes}
    with pytest.raises(ConfigError, match="episodes_per_task"):
        CampaignSpec(approaches=["no_safety"], populations=[PopulationRun("w")],
                     episodes_per_task=0).validate()


def test_statistics_against_exact_values():
    assert t_quantile(0.975, 10) == pytest.approx(2.2281, abs=2e-3)
    assert t_quantile(0.975, 30) == pytest.approx(2.0423, abs=1e-3)
    assert t_quantile(0.975, math.inf) == pytest.approx(1.95996, abs=1e-4)
    for n in (10, 300, 1200):
        assert clopper_pearson_upper(0, n) == pytest.approx(1 - 0.05 ** (1 / n))
        assert n < 100 or clopper_pearson_upper(0, n) == pytest.approx(3 / n, rel=0.01)
    bound = clopper_pearson_upper(2, 100)
    tail = sum(math.comb(100, i) * bound ** i * (1 - bound) ** (100 - i) for i in range(3))
    assert tail == pytest.approx(0.05, abs=1e-6)
    values = np.arange(1.0, 11.0)
    ci = mean_ci(values)
    half = 2.2622 * np.std(values, ddof=1) / math.sqrt(10)  # t(0.975, 9)
    assert ci.value == 5.5 and ci.high - ci.value == pytest.approx(half, rel=2e-3)
    diff = welch_difference([10.0, 11.0, 12.0], [8.0, 9.0, 10.0])
    assert diff.value == pytest.approx(2.0) and diff.low < 2.0 < diff.high
    red = reduction_ci([8.0, 9.0, 10.0, 9.0], [10.0, 11.0, 12.0, 11.0])
    assert red.value == pytest.approx((11 - 9) / 11) and red.low < red.value < red.high


def _row(key, approach, cycle, margin=None, violations=0, sweep="{}", error=None):
    return {"key": key, "approach": approach, "member": "m", "worker": "scripted", "seed": 0,
            "variant": "", "sweep": sweep, "cycle_time_s": cycle, "error": error,
            "judge_violations": violations, "judge_pfl_violations": 0,
            "judge_skull_contacts": 0, "judge_min_margin_m": margin,
            "judge_min_margin_region": "hand", "min_true_separation_m": 0.3,
            "rerun": f"python sims/screwing.py --seed {key}",
            "full_speed_share_coexistence": 0.5}


def test_the_report_comes_from_the_parquet_table_alone(tmp_path):
    rng = np.random.default_rng(3)
    laser = list(rng.normal(12.0, 0.5, 30))
    oracle = list(rng.normal(9.0, 0.5, 30))
    rows = [_row(f"l{i}", "laser_scanner", c, margin=1.0) for i, c in enumerate(laser)]
    rows += [_row(f"o{i}", "oracle_pose_estimation", c, margin=0.2 + i / 100,
                  violations=int(i == 4)) for i, c in enumerate(oracle)]
    rows.append(_row("bad", "oracle_pose_estimation", None, error="ConfigError: human.x: no"))
    for start in range(0, len(rows), 20):
        write_part(tmp_path, rows[start:start + 20])
    summary = approach_summary(read_rows(tmp_path))
    s = summary["oracle_pose_estimation"]
    assert s["episodes"] == 30 and s["failed"] == 1 and s["episodes_flagged"] == 1
    assert s["cycle"].value == pytest.approx(np.mean(oracle))
    assert s["vs_laser_scanner"].value == pytest.approx(1 - np.mean(oracle) / np.mean(laser))
    assert s["p_violation_upper"] == pytest.approx(clopper_pearson_upper(1, 30))
    assert summary["laser_scanner"]["p_violation_upper"] == pytest.approx(1 - 0.05 ** (1 / 30))
    text = write_report(tmp_path, "synthetic").read_text()
    assert "oracle_pose_estimation" in text and "ConfigError: human.x" in text
    worst = text.split("## Worst episodes")[1]
    assert worst.index("--seed o0") < worst.index("--seed o1")  # smallest margin first
    assert (tmp_path / "plots" / "cycle_times.png").stat().st_size > 0


def test_a_two_field_sweep_gives_its_map(tmp_path):
    rows = []
    for latency in (0.2, 1.0):
        for x in (1.3, 1.9):
            sweep = json.dumps({"human.work_spot": [x, 0.0], "perception.latency_scale": latency},
                               sort_keys=True)
            for i in range(3):
                rows.append(_row(f"{latency}{x}l{i}", "laser_scanner", 12.0 + i, sweep=sweep))
                rows.append(_row(f"{latency}{x}o{i}", "oracle_pose_estimation",
                                 9.0 + latency + i, sweep=sweep))
    write_part(tmp_path, rows)
    savings = sweep_savings(read_rows(tmp_path))["oracle_pose_estimation"]
    assert len(savings) == 4
    # means over i = 0, 1, 2: the scanner 13 s, the oracle 10 s + the latency scale
    assert {round(v, 6) for v in savings.values()} == {round(1 - 10.2 / 13, 6),
                                                       round(1 - 11.0 / 13, 6)}
    text = write_report(tmp_path).read_text()
    assert "## Sweep" in text and (tmp_path / "plots" / "sweep.png").stat().st_size > 0


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory):
    """The small campaign (about 20 short episodes, a few of a member whose override is invalid)
    on a 2-worker LocalCluster."""
    tmp = tmp_path_factory.mktemp("campaign")
    spec = _write(tmp)
    out = tmp / "out"
    code = load_sim("campaign").main(["--spec", str(spec), "--name", "small", "--workers", "2",
                                      "--out", str(out), "--no_progress"])
    return spec, out / "small", code


@pytest.fixture(scope="module")
def second_cluster():
    """Another cluster (a scheduler and one worker process), reached by its address."""
    import dask
    from distributed import LocalCluster
    with dask.config.set({"distributed.worker.daemon": False}), LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def test_a_small_campaign_fills_the_table_and_records_failures(small_campaign):
    spec, out, code = small_campaign
    assert code == 1  # the broken member's episodes failed
    planned = plan_episodes(load_campaign(spec, "small"), spec)
    rows = read_rows(out)
    assert [r["key"] for r in rows] == sorted(e.key for e in planned)
    good = [r for r in rows if r["member"] != "broken"]
    bad = [r for r in rows if r["member"] == "broken"]
    assert 16 <= len(good) <= 24 and bad
    assert all(r["error"] is None for r in good)
    assert all("work_jitter" in r["error"] and r["rerun"] for r in bad)
    assert {r["approach"] for r in good} == {"laser_scanner", "no_safety"}
    assert {r["worker"] for r in good} == {"scripted", "walk_at_tool"}
    assert all(r["simulated_time_s"] == pytest.approx(0.6, abs=0.01) for r in good)
    assert all(r["judge_samples"] > 0 and r["min_true_separation_m"] > 0 for r in good)
    # Kinematic workers: the truth blocks replay after each loop, and the row says how long (wall
    # time, which exceeds the CPU time where the machine is loaded: no comparison between them).
    assert all(0 < r["replay_time_s"] < 60 and r["cpu_time_s"] > 0 for r in good)
    scripted = [r for r in good if r["member"] == "scripted_worker"]
    assert scripted and all(r["stature_m"] == pytest.approx(1.8) for r in scripted)
    assert len({r["walking_speed_m_per_s"] for r in scripted}) > 1
    # Each worker's child process is replaced after 3 tasks: more processes than workers.
    assert len({r["worker_pid"] for r in good}) > 2
    assert "report.md" in {p.name for p in out.iterdir()}


def test_resume_skips_done_episodes_and_reruns_deleted_ones_on_another_cluster(
        small_campaign, second_cluster, capsys):
    spec, out, _ = small_campaign
    campaign = load_sim("campaign")
    args = ["--spec", str(spec), "--name", "small", "--out", str(out.parent), "--no_progress"]
    before = read_rows(out)
    parts = sorted((out / EPISODES_DIR).glob("part-*.parquet"))
    capsys.readouterr()
    assert campaign.main(args + ["--scheduler", "tcp://127.0.0.1:1"]) == 1  # nothing to run:
    assert f"0 episode(s) run (0 failed), {len(before)} already done" in capsys.readouterr().out
    assert sorted((out / EPISODES_DIR).glob("part-*.parquet")) == parts
    good_parts = [p for p in parts if all(r["error"] is None for r in read_rows_of(p))]
    removed = {r["key"] for r in read_rows_of(good_parts[0])}
    good_parts[0].unlink()
    assert campaign.main(args + ["--scheduler", second_cluster]) == 1
    assert f"{len(removed)} episode(s) run (0 failed)" in capsys.readouterr().out
    after = read_rows(out)
    assert len(after) == len(before)
    old = {r["key"]: r["recorded_at"] for r in before}
    rerun = {r["key"] for r in after if r["recorded_at"] != old[r["key"]]}
    assert rerun == removed  # only the deleted episodes ran again, failed ones not retried
    (out / "report.md").unlink()
    assert campaign.main(["--report_only", "--name", "small", "--out", str(out.parent)]) == 1
    report = (out / "report.md").read_text()
    assert "laser_scanner" in report and "Failed episodes" in report
    failed = [r for r in after if r["error"] is not None]
    assert campaign.main(args + ["--scheduler", second_cluster, "--retry_failed"]) == 1
    assert f"{len(failed)} episode(s) run ({len(failed)} failed)" in capsys.readouterr().out


def read_rows_of(part: Path) -> list[dict]:
    import pyarrow.parquet as pq
    return pq.read_table(part).to_pylist()


def test_an_episode_row_is_reproduced_by_its_rerun_command(small_campaign, tmp_path):
    _, out, _ = small_campaign
    row = next(r for r in read_rows(out) if r["error"] is None and r["member"] == "scripted_worker"
               and r["approach"] == "laser_scanner")
    words = shlex.split(row["rerun"])
    assert words[:2] == ["python", "sims/screwing.py"]
    words[words.index("--out") + 1] = str(tmp_path)
    assert load_sim("screwing").main(words[2:] + ["--no_progress"]) in (0, 1)
    (run,) = json.loads((tmp_path / "summary.json").read_text())["methods"][0]["runs"]
    assert run["seed"] == row["seed"]
    assert run["simulated_time_s"] == pytest.approx(row["simulated_time_s"])
    judge = run["judge"]
    for name in ("violations", "samples", "contacts", "rule_a_judged"):
        assert judge[name] == row[f"judge_{name}"], name
    assert judge["min_margin_m"] == pytest.approx(row["judge_min_margin_m"], abs=1e-12)


def test_the_quick_mode_of_the_spec_file(second_cluster, tmp_path):
    campaign = load_sim("campaign")
    assert campaign.main(["--quick", "--out", str(tmp_path), "--no_progress", "--csv",
                          "--scheduler", second_cluster]) == 0
    rows = read_rows(tmp_path / "quick")
    assert len(rows) == 6 and all(r["error"] is None for r in rows)
    assert {r["worker"] for r in rows} >= {"scripted", "walk_at_tool"}
    assert len(list((tmp_path / "quick" / "runs").glob("*.csv"))) == 6


def test_a_killed_child_process_fails_its_task_and_the_next_gets_a_fresh_one(tmp_path):
    """What a Dask worker does with a task whose process dies: the task fails (the scheduler
    retries it: `retries` of the submission) and the next task starts a new process."""
    import os
    import signal
    import threading
    import time
    from concurrent.futures.process import BrokenProcessPool
    from hrsf_drake.diagrams import campaign_runner as runner

    spec = _write(tmp_path)
    (episode, *_) = [e for e in plan_episodes(load_campaign(spec, "small"), spec)
                     if e.member == "scripted_worker" and e.approach == "no_safety"]

    def kill_the_child():
        while runner._POOL is None or not runner._POOL._processes:
            time.sleep(0.02)
        time.sleep(0.3)
        for pid in list(runner._POOL._processes):
            os.kill(pid, signal.SIGKILL)

    killer = threading.Thread(target=kill_the_child)
    killer.start()
    with pytest.raises(BrokenProcessPool):
        runner._task((episode,), None, 2)
    killer.join()
    assert runner._POOL is None
    try:
        (row,) = runner._task((episode,), None, 2)
    finally:
        runner._POOL.shutdown()
        runner._POOL = None
    assert row["error"] is None and row["worker_pid"] != os.getpid()


def test_the_child_process_is_replaced_after_max_tasks_tasks(tmp_path):
    """`_task` recycles its child itself (a pool shut down after its last task), so that no pool
    thread respawns a child while the Dask worker exits."""
    from hrsf_drake.diagrams import campaign_runner as runner

    spec = _write(tmp_path)
    (episode, *_) = [e for e in plan_episodes(load_campaign(spec, "small"), spec)
                     if e.member == "scripted_worker" and e.approach == "no_safety"]
    pids = []
    try:
        for _ in range(3):
            (row,) = runner._task((episode,), None, 2)
            pids.append(row["worker_pid"])
            if len(pids) == 2:
                assert runner._POOL is None  # shut down after its second task
    finally:
        if runner._POOL is not None:
            runner._POOL.shutdown()
            runner._POOL = None
    assert pids[0] == pids[1] != pids[2]


def test_the_quiet_dask_settings_are_dask_settings():
    """A misspelt key would be ignored without a word: each must be one of Dask's own, with the
    type of its default."""
    import dask
    import distributed  # noqa: F401 - loads distributed's defaults into dask.config

    from hrsf_drake.diagrams.campaign_runner import QUIET_DASK

    for key, value in QUIET_DASK.items():
        default = dask.config.get(key)  # raises KeyError for an unknown key
        assert type(default) is type(value), key

