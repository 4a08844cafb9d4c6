"""Runs a campaign's episodes on Dask `distributed`, resumably, into the Parquet episode table.

One code path for a `LocalCluster` (one single-threaded worker process per core by default) and an
existing cluster (`scheduler`: its address). The episodes not yet in the table (with
`retry_failed`, the failed ones too) are grouped into tasks of one Diagram (`group_tasks`) and
submitted; each finished task's rows go to a new part file at once, so that a killed campaign
resumes where it stopped. Each Dask worker runs its tasks in a child process that is replaced after
`max_tasks_per_worker` tasks (pydrake never frees a Diagram). A task whose process dies mid-task
(killed, out of memory) is retried (`ALLOWED_FAILURES` times); when the retries are spent, its
episodes are recorded as error rows (`KilledWorker: ...`, `BrokenProcessPool: ...`), never dropped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path

from hrsf_drake.campaign_spec import CampaignEpisode, group_tasks
from hrsf_drake.campaign_table import read_rows, write_part
from hrsf_drake.diagrams.campaign_episodes import episode_row, run_campaign_task

# How often the scheduler of a LocalCluster reruns a task whose worker died.
ALLOWED_FAILURES = 2
# The Dask processes only wait while a task's child process runs its episodes. With Dask's
# statistical profiler (every 10 ms), GIL monitor (every 1 ms) and frequent health and memory
# checks, an idle 2-worker LocalCluster took 4.5 % of a core per worker and 5.8 % in this process;
# with these settings 0.4 % and 1.2 % (each run's summary prints what they used).
QUIET_DASK = {"distributed.worker.profile.enabled": False,
              "distributed.admin.system-monitor.gil.enabled": False,
              "distributed.admin.system-monitor.interval": "2s",
              "distributed.admin.tick.interval": "500ms",
              "distributed.worker.memory.monitor-interval": "1s"}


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
    cpu_time_s: float = 0.0  # the episodes' own CPU time, summed (campaign_episodes)
    # The CPU time of the Dask worker processes themselves (not their tasks' child processes;
    # with max_tasks_per_worker 0 the episodes run in the workers and count here too) and of
    # this process (scheduler, client, table), while the episodes ran.
    overhead_cpu_s: float = 0.0

    @property
    def episodes_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def summary(self) -> str:
        return (f"{self.ran} episode(s) run ({self.failed} failed), {self.skipped} already done, "
                f"on {self.workers} worker(s) in {self.wall_time_s:.1f} s (+ {self.setup_time_s:.1f} s "
                f"cluster start): throughput {self.episodes_per_minute:.2f} episodes/min; "
                f"CPU time per episode {self.cpu_time_s / max(self.ran - self.failed, 1):.1f} s; "
                f"the Dask processes and this one used {self.overhead_share:.1%} of a core")

    @property
    def overhead_share(self) -> float:
        return self.overhead_cpu_s / self.wall_time_s if self.wall_time_s > 0 else 0.0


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
    from distributed import Client, LocalCluster

    csv_dir = str(Path(out_dir).resolve() / "runs") if csv else None
    start = time.perf_counter()
    # Workers that may start the child processes that run the tasks (`_task`), and that keep
    # their own CPU use low while they wait on them (`QUIET_DASK`).
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
                          "distributed.worker.daemon": False, **QUIET_DASK}):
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
            before = _overhead_cpu(client)
            bar = _Progress(len(todo), progress)
            for rows in _results(client, tasks, csv_dir, max_tasks_per_worker):
                write_part(out_dir, rows)
                result.ran += len(rows)
                result.failed += sum(1 for r in rows if r["error"] is not None)
                result.cpu_time_s += sum(r.get("cpu_time_s") or 0.0 for r in rows)
                bar.update(len(rows), result.failed)
            bar.close()
            after = _overhead_cpu(client)
            # A worker that joined meanwhile counts from its start (one that left is not known).
            result.overhead_cpu_s = sum(cpu - before.get(who, 0.0) for who, cpu in after.items())
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    result.wall_time_s = time.perf_counter() - start
    return result


def _process_cpu() -> float:
    """This process's CPU time (s), its threads' included, not its children's."""
    times = os.times()
    return times.user + times.system


def _overhead_cpu(client) -> dict[str, float]:
    """The CPU time (s) so far of each of the cluster's worker processes (an existing cluster's
    too), by address, and of this process (under "")."""
    return {**client.run(_process_cpu), "": _process_cpu()}


_POOL = None  # per Dask worker process: the child process that runs the tasks
_POOL_TASKS = 0  # the tasks that child has run


def _task(episodes, csv_dir, max_tasks: int) -> list[dict]:
    """The task as a Dask worker runs it: in a child process (spawned, replaced by a fresh one
    after `max_tasks` tasks: the Diagrams that pydrake never frees do not pile up), or in the worker
    itself where `max_tasks` is 0 or the worker may not have children (a daemonic worker: start
    workers with DASK_DISTRIBUTED__WORKER__DAEMON=False). A child that dies (killed, out of
    memory) fails the task, which the scheduler retries.

    The child is replaced here, by shutting its pool down after its last task, not by the pool's
    `max_tasks_per_child`: that respawns a child at once from the pool's own thread, which raced
    with the Dask worker's exit at the end of a campaign ("OSError: handle is closed")."""
    global _POOL, _POOL_TASKS
    if max_tasks <= 0:
        return run_campaign_task(episodes, csv_dir=csv_dir)
    pool = _POOL
    try:
        if pool is None:
            try:
                pool = _POOL = ProcessPoolExecutor(
                    max_workers=1, mp_context=get_context("spawn"),
                    initializer=_exit_with_parent, initargs=(os.getpid(),))
                _POOL_TASKS = 0
                pool.submit(os.getpid).result()
            except AssertionError:  # "daemonic processes are not allowed to have children"
                _POOL = pool = None
                return run_campaign_task(episodes, csv_dir=csv_dir)
        return pool.submit(run_campaign_task, episodes, csv_dir=csv_dir).result()
    except BrokenProcessPool:
        _POOL = None  # the next task gets a fresh process
        raise
    finally:
        _POOL_TASKS += 1
        if pool is not None and _POOL is pool and _POOL_TASKS >= max_tasks:
            _POOL = None
            pool.shutdown(wait=True)


def _exit_with_parent(parent: int) -> None:
    """In the child process: exits once the Dask worker that started it is gone (a worker closed
    or killed does not shut its pool down)."""
    import threading

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, daemon=True, name="hrsf-exit-with-parent").start()


def _results(client, tasks, csv_dir, max_tasks: int):
    """Yields each task's rows as it finishes (a task whose retries are spent gives error rows)."""
    from distributed import as_completed

    running: dict[str, tuple] = {}
    futures = []
    for i, task in enumerate(tasks):
        digest = hashlib.sha1("\n".join(e.key for e in task).encode()).hexdigest()[:12]
        future = client.submit(_task, task, csv_dir, max_tasks, retries=ALLOWED_FAILURES,
                               key=f"hrsf-campaign-{i:05d}-{digest}", pure=False)
        running[future.key] = task
        futures.append(future)
    for future in as_completed(futures):
        task = running.pop(future.key)
        try:
            rows = future.result()
        except Exception as e:  # noqa: BLE001 - retries spent: recorded, never dropped
            rows = [episode_row(episode, None, {"error": f"{type(e).__name__}: {e}"}, 0.0)
                    for episode in task]
        future.release()
        yield rows


class _Progress:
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
