"""Runs a campaign's episodes on Dask `distributed`, resumably, into the Parquet episode table.

One code path for a `LocalCluster` (one single-threaded worker process per core by default) and an
existing cluster (`scheduler`: its address). The episodes not yet in the table (with
`retry_failed`, the failed ones too) are grouped into tasks of one Diagram (`group_tasks`) and
submitted; each finished task's rows go to a new part file at once, so that a killed campaign
resumes where it stopped. A worker that dies mid-task (killed, out of memory) has its task retried
by the scheduler (`ALLOWED_FAILURES` times on a LocalCluster); when the retries are spent, its
episodes are recorded as error rows (`KilledWorker: ...`), never dropped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import os
import sys
import time
from pathlib import Path

from hrsf_drake.campaign_spec import CampaignEpisode, group_tasks
from hrsf_drake.campaign_table import read_rows, write_part
from hrsf_drake.diagrams.campaign_episodes import episode_row, run_campaign_task

# How often the scheduler of a LocalCluster reruns a task whose worker died.
ALLOWED_FAILURES = 2


@dataclasses.dataclass
class CampaignRun:
    """What one invocation did."""

    episodes: int  # in the campaign
    skipped: int  # already in the table
    ran: int  # episodes run now
    failed: int  # of those, recorded with an error
    workers: int  # worker processes (threads) the cluster had at the start
    wall_time_s: float  # from the first submission to the last result
    setup_time_s: float  # starting (or connecting to) the cluster

    @property
    def episodes_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def summary(self) -> str:
        return (f"{self.ran} episode(s) run ({self.failed} failed), {self.skipped} already done, "
                f"on {self.workers} worker(s) in {self.wall_time_s:.1f} s (+ {self.setup_time_s:.1f} s "
                f"cluster start): throughput {self.episodes_per_minute:.2f} episodes/min")


def pending(episodes: list[CampaignEpisode], out_dir: str | Path, *,
            retry_failed: bool = False) -> list[CampaignEpisode]:
    """The episodes without a row in the table (or whose row is an error, with `retry_failed`)."""
    rows = {r["key"]: r for r in read_rows(out_dir)}
    return [e for e in episodes
            if e.key not in rows or (retry_failed and rows[e.key]["error"] is not None)]


def run_campaign(episodes: list[CampaignEpisode], out_dir: str | Path, *,
                 scheduler: str | None = None, workers: int | None = None,
                 episodes_per_task: int = 4, max_tasks_per_worker: int = 6, csv: bool = False,
                 retry_failed: bool = False, progress: bool = True) -> CampaignRun:
    """Runs the campaign's missing episodes and appends their rows under `out_dir`."""
    todo = pending(episodes, out_dir, retry_failed=retry_failed)
    tasks = group_tasks(todo, episodes_per_task)
    result = CampaignRun(episodes=len(episodes), skipped=len(episodes) - len(todo), ran=0,
                         failed=0, workers=0, wall_time_s=0.0, setup_time_s=0.0)
    if not tasks:
        return result
    import dask
    from distributed import Client, LocalCluster, as_completed

    csv_dir = str(Path(out_dir).resolve() / "runs") if csv else None
    start = time.perf_counter()
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            client.wait_for_workers(1, timeout=120)
            result.workers = sum(client.nthreads().values())
            result.setup_time_s = time.perf_counter() - start
            start = time.perf_counter()
            futures = {}
            for i, task in enumerate(tasks):
                digest = hashlib.sha1("\n".join(e.key for e in task).encode()).hexdigest()[:12]
                future = client.submit(run_campaign_task, task, csv_dir=csv_dir,
                                       max_tasks=max_tasks_per_worker,
                                       key=f"hrsf-campaign-{i:05d}-{digest}", pure=False)
                futures[future.key] = (future, task)
            bar = _bar(len(todo), progress)
            for future in as_completed([f for f, _ in futures.values()]):
                task = futures.pop(future.key)[1]
                try:
                    rows = future.result()
                except Exception as e:  # noqa: BLE001 - retries spent: recorded, never dropped
                    error = {"error": f"{type(e).__name__}: {e}"}
                    rows = [episode_row(episode, None, error, 0.0) for episode in task]
                future.release()
                write_part(out_dir, rows)
                result.ran += len(rows)
                result.failed += sum(1 for r in rows if r["error"] is not None)
                bar.update(len(rows), result.failed)
            bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    result.wall_time_s = time.perf_counter() - start
    return result


class _bar:
    """A progress bar (tqdm) on stderr: episodes done, rate, ETA and the failures so far."""

    def __init__(self, total: int, enabled: bool):
        self._bar = None
        if enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=total, unit="episode", file=sys.stderr, smoothing=0.1,
                             dynamic_ncols=True)

    def update(self, n: int, failed: int) -> None:
        if self._bar is not None:
            self._bar.update(n)
            self._bar.set_postfix(failed=failed, refresh=False)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
