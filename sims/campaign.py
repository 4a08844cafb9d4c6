"""Campaigns: a grid of episodes (approach x scenario variant x worker drawn from a population x seed)
on Dask `distributed`, resumable, into a Parquet table, with a report.

    python sims/campaign.py --name safety_1200                  # LocalCluster, a worker per core
    python sims/campaign.py --quick                             # the `quick` campaign, short episodes
    python sims/campaign.py --name safety_1200 --workers 1      # throughput on one worker
    python sims/campaign.py --name awareness_map --sweep perception.latency_scale=0.2,0.5,1.0
    python sims/campaign.py --name safety_1200 --scheduler tcp://10.0.0.5:8786   # a cluster
    python sims/campaign.py --name safety_1200 --report_only    # report.md from the table alone

The campaigns are named in --spec (sims/campaigns.yaml; schema: hrsf_drake/campaign_spec.py), the
workers in sims/populations.yaml (hrsf_drake/worker_population.py). Writes to --out/NAME:
episodes/ (Parquet part files, one per finished task: rerunning skips the episodes there; failed
ones are kept with their error and rerun only with --retry_failed), runs/ (each episode's log as
CSV, with --csv), report.md and plots/. Prints the report's main table and the throughput
(episodes per minute). Exit status 1 if any episode failed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hrsf_drake.campaign_report import approach_summary, main_table, write_report
from hrsf_drake.campaign_spec import load_campaign, parse_sweep, plan_episodes
from hrsf_drake.campaign_table import read_rows
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.campaign_runner import run_campaign

SPEC = Path(__file__).resolve().parent / "campaigns.yaml"
DEFAULT_OUT = Path("out") / "campaigns"
QUICK_NAME = "quick"
# --quick: at most this many seeds per population run, members of an `each` population, and
# simulated seconds per episode.
QUICK_SEEDS, QUICK_MEMBERS, QUICK_MAX_TIME = 1, 1, 1.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spec", default=str(SPEC), help="campaigns file (%(default)s)")
    parser.add_argument("--name", default=None,
                        help=f"campaign in the file (required, or {QUICK_NAME!r} with --quick)")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (%(default)s)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler instead of a LocalCluster")
    parser.add_argument("--workers", type=int, default=None,
                        help="LocalCluster worker processes (default: one per core)")
    parser.add_argument("--sweep", action="append", default=[], metavar="FIELD=V1,V2",
                        help="sweep a scenario field (dotted), on top of the spec's sweeps; "
                             "repeat for a grid")
    parser.add_argument("--quick", action="store_true",
                        help=f"at most {QUICK_SEEDS} seeds, {QUICK_MEMBERS} members of each "
                             f"library, {QUICK_MAX_TIME:g} s per episode")
    parser.add_argument("--csv", action="store_true", help="write each episode's log as CSV")
    parser.add_argument("--retry_failed", "--retry-failed", action="store_true",
                        help="rerun the episodes recorded with an error")
    parser.add_argument("--limit", type=int, default=None,
                        help="run at most this many of the pending episodes (a timing sample)")
    parser.add_argument("--report_only", "--report-only", action="store_true",
                        help="regenerate the report from the table, run nothing")
    parser.add_argument("--plan", action="store_true",
                        help="print the grid (episodes, Diagrams, simulated time) and stop")
    parser.add_argument("--no_progress", "--no-progress", action="store_true")
    args = parser.parse_args(argv)
    name = args.name or (QUICK_NAME if args.quick else None)
    if name is None:
        parser.error("--name is required (or --quick)")
    out = Path(args.out) / name
    try:
        for sweep in args.sweep:
            parse_sweep(sweep)
        if not args.report_only:  # the report needs the table only
            spec = load_campaign(args.spec, name)
            for approach in spec.approaches:
                parse_method(approach)
            episodes = plan_episodes(
                spec, args.spec, extra_sweeps=args.sweep,
                seeds=QUICK_SEEDS if args.quick else None,
                max_time=QUICK_MAX_TIME if args.quick else None,
                members=QUICK_MEMBERS if args.quick else None)
    except (ConfigError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.plan:
        diagrams = {e.diagram_key for e in episodes}
        print(f"campaign {name!r}: {len(episodes)} episodes, {len(diagrams)} Diagrams, "
              f"{len({e.approach for e in episodes})} approaches, "
              f"{len({e.member for e in episodes})} members")
        return 0
    if not args.report_only:
        if args.limit is not None:
            episodes = _first_pending(episodes, out, args.limit)
        result = run_campaign(
            episodes, out, scheduler=args.scheduler, workers=args.workers,
            episodes_per_task=spec.episodes_per_task,
            max_tasks_per_worker=spec.max_tasks_per_worker, csv=args.csv,
            retry_failed=args.retry_failed, progress=not args.no_progress)
    rows = read_rows(out)
    if not rows:
        print(f"error: no episodes in {out}", file=sys.stderr)
        return 2
    report = write_report(out, name)
    print(main_table(approach_summary(rows)))
    print(f"\nreport: {report}")
    if not args.report_only:
        print(result.summary())
    failed = sum(1 for r in rows if r["error"] is not None)
    if failed:
        print(f"warning: {failed} episode(s) failed (their errors are in the report)",
              file=sys.stderr)
    return 1 if failed else 0


def _first_pending(episodes, out: Path, limit: int):
    """The campaign's episodes less all but the first `limit` pending ones (--limit)."""
    from hrsf_drake.diagrams.campaign_runner import pending
    left_out = {e.key for e in pending(episodes, out)[limit:]}
    return [e for e in episodes if e.key not in left_out]


if __name__ == "__main__":
    sys.exit(main())
