"""Can the safety evidence fail? The adversarial matrix and the judge's mutation matrix.

1. Baseline: every approach (the four oracles, the laser scanner, no safety) against every worker of the
   adversarial library (`sims/workers.yaml`) for `--seeds` seeds each, judged by the approach-independent
   judge (`hrsf_drake/judge.py`): the unmutated system must show zero violations.
2. Mutations: each defect of `hrsf_drake/mutations.py` injected alone into the oracle approaches, run against
   the same workers until the judge flags it (the remaining episodes of a flagged mutation are skipped). A
   mutation the judge never flags is `covered` where its size (the dropped distance, or v_h times the hidden
   delay) is below the smallest judge margin of the unmutated system over the same episodes (the numbers are
   printed), else `NOT flagged`.

    python sims/mutations.py                  # 20 seeds: the full matrix (hours on 2 cores)
    python sims/mutations.py --quick          # one seed, a few workers and approaches: minutes
    python sims/mutations.py --seeds 5 --mutations drop_z_d limiter_bypassed --no_baseline

Writes to --out: episodes.jsonl (one line per episode, as it goes: rerunning resumes and skips finished
episodes; a failed episode is recorded with its error), mutations.md (both tables) and summary.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import os
import queue
import sys
import time
from pathlib import Path

from hrsf_drake.adversary import DEFAULT_WORKERS_FILE, worker_names
from hrsf_drake.diagrams.adversarial_episodes import (
    DEFAULT_BASE_SCENARIO, SCRIPTED, EpisodeTask, episode_name, run_episodes)
from hrsf_drake.iso13855 import WALKING_SPEED
from hrsf_drake.mutations import MUTATIONS, NO_MUTATION, swap_size
from hrsf_drake.diagrams.approaches import DEFAULT_METHODS
from hrsf_drake.safety_methods import ORACLE_PREFIX, SafetyKind

SCENARIO_FILE = Path(__file__).resolve().parent / "scenarios.yaml"
DEFAULT_OUT = Path("out") / "mutations"
DEFAULT_SEEDS = 20
SEEDS_PER_TASK = 5
QUICK_WORKERS = ("walk_at_tool", "hand_thrust", "lunge_hand_first")
QUICK_APPROACHES = ("oracle_body_part_segmentation", "oracle_body_recognition", "laser_scanner")
# Every default approach that has a worker to protect (human_absent has none: no defect shows).
FULL_APPROACHES = tuple(m for m in DEFAULT_METHODS if m != SafetyKind.ABSENT.value)
# Episodes on other named scenarios (scenario, worker: a member or SCRIPTED, its own scripted
# worker) that join the library for the camera approaches only: the blind spot behind the robot,
# which the coverage check refuses and the presence logic must hold (the laser scanner has no
# presence logic, and is refused there), and a camera that hangs for 5.5 s while the worker walks
# at the tool (the limiter's age check must hold it; the scanner has no camera).
CAMERA_EPISODES = (("blind_spot", SCRIPTED), ("perception_stall", "walk_at_tool"))


def _tasks(mutation: str, approaches, workers, seeds, done: set[str], args) -> list[EpisodeTask]:
    """The episodes not yet in `done`, seed chunk by seed chunk (so that a flag comes early): every
    approach with every worker of the library on the base scenario, and the camera approaches with
    the episodes of CAMERA_EPISODES."""
    episodes = [(approach, worker, args.scenario_name) for approach in approaches
                for worker in workers]
    if not args.no_camera_scenarios:
        episodes += [(approach, worker, name) for approach in approaches
                     if approach.startswith(ORACLE_PREFIX) for name, worker in CAMERA_EPISODES]
    tasks = []
    for start in range(0, len(seeds), SEEDS_PER_TASK):
        chunk = seeds[start:start + SEEDS_PER_TASK]
        for approach, worker, scenario_name in episodes:
            task = EpisodeTask(approach, worker, mutation, (), str(args.scenario_file),
                               scenario_name, str(args.workers_file), args.scenario_name)
            todo = tuple(s for s in chunk if task.key(s) not in done)
            if todo:
                tasks.append(dataclasses.replace(task, seeds=todo))
    return tasks


def _flagged(row: dict) -> bool:
    return row.get("error") is None and row["judge"]["violations"] > 0


def run_matrix(tasks: list[EpisodeTask], rows: dict[str, dict], log, *, jobs: int,
               stop_when_flagged: bool, progress: bool) -> None:
    """Runs `tasks` on `jobs` worker processes (each recycled after a few tasks: pydrake never frees
    a Diagram), appending every episode to `rows` and to the `log` file. With `stop_when_flagged`,
    the remaining tasks of a mutation are skipped once one of its episodes is flagged."""
    if not tasks:
        return
    start, done_count = time.perf_counter(), 0
    total = sum(len(t.seeds) for t in tasks)
    results: queue.Queue = queue.Queue()
    flagged: set[str] = set()
    pending = list(reversed(tasks))
    in_flight = 0
    context = multiprocessing.get_context("spawn")
    with context.Pool(processes=jobs, maxtasksperchild=4) as pool:
        while pending or in_flight:
            while pending and in_flight < jobs:
                task = pending.pop()
                if stop_when_flagged and task.mutation in flagged:
                    total -= len(task.seeds)
                    continue
                pool.apply_async(run_episodes, (task,),
                                 callback=lambda value, t=task: results.put((t, value, None)),
                                 error_callback=lambda e, t=task: results.put((t, None, e)))
                in_flight += 1
            if not in_flight:
                break
            task, value, error = results.get()
            in_flight -= 1
            if error is not None:  # a dead worker's episodes are recorded, never dropped
                value = [{"key": task.key(s), "mutation": task.mutation, "approach": task.approach,
                          "worker": task.worker, "seed": s,
                          "error": f"{type(error).__name__}: {error}"} for s in task.seeds]
            for row in value:
                rows[row["key"]] = row
                log.write(json.dumps(row) + "\n")
            log.flush()
            done_count += len(task.seeds)
            if stop_when_flagged and any(_flagged(r) for r in value):
                flagged.add(task.mutation)
            if progress:
                rate = done_count / max(time.perf_counter() - start, 1e-9)
                print(f"\r{done_count}/{total} episodes, {rate:.2f}/s, "
                      f"ETA {max(total - done_count, 0) / max(rate, 1e-9) / 60:5.1f} min   ",
                      end="", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)


def _load(path: Path) -> dict[str, dict]:
    rows = {}
    if path.exists():
        for line in path.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                if row.get("error") is None:  # failed episodes are retried
                    rows[row["key"]] = row
    return rows


def baseline_table(rows: list[dict], approaches) -> tuple[list[dict], str]:
    lines = ["| approach | episodes | failed | judge violations (intervals / samples) | PFL | "
             "skull contacts | worker-caused contacts | smallest margin (m) | p_violation 95 % bound |",
             "|---|---|---|---|---|---|---|---|---|"]
    result = []
    for approach in approaches:
        mine = [r for r in rows if r["approach"] == approach]
        ok = [r for r in mine if r.get("error") is None]
        total = {k: sum(r["judge"][k] for r in ok) for k in (
            "violations", "violation_samples", "pfl_violations", "skull_contacts",
            "worker_caused_contacts")}
        margins = [r["judge"]["min_margin_m"] for r in ok if r["judge"]["min_margin_m"] is not None]
        margin = min(margins) if margins else None
        flagged = sum(1 for r in ok if r["judge"]["violations"] > 0)
        # Zero in N: the 95 % upper bound of the per-episode violation probability is about 3/N.
        bound = (3.0 / len(ok) if flagged == 0 else math.nan) if ok else math.nan
        result.append({"approach": approach, "episodes": len(ok), "failed": len(mine) - len(ok),
                       "episodes_flagged": flagged, "smallest_margin_m": margin, **total})
        lines.append(f"| {approach} | {len(ok)} | {len(mine) - len(ok)} | {total['violations']} / "
                     f"{total['violation_samples']} | {total['pfl_violations']} | "
                     f"{total['skull_contacts']} | {total['worker_caused_contacts']} | "
                     f"{'—' if margin is None else f'{margin:.3f}'} | "
                     f"{'—' if math.isnan(bound) else f'{bound:.4f}'} |")
    return result, "\n".join(lines)


def _sizes(name: str, baseline: list[dict]) -> dict[str, float] | None:
    """Per approach, the distance (m) a mutation takes from S_p, where it has one: the dropped term
    (its largest value over the slots), half of Z_d, v_h times the hidden delay, or the bound of a
    region swap (`hrsf_drake.mutations.swap_size`)."""
    mutation = MUTATIONS[name]
    if not (mutation.term_factors or mutation.hidden_latency or mutation.hidden_latency_fraction
            or mutation.swapped_regions):
        return None
    sizes: dict[str, float] = {}
    for row in baseline:
        terms = row.get("terms")
        if not terms or (mutation.swapped_regions and not row.get("slots")):
            continue
        if mutation.swapped_regions:
            size = swap_size(row["slots"], *mutation.swapped_regions)
        elif mutation.term_factors:
            size = sum((1 - f) * terms[term] for term, f in mutation.term_factors)
        else:
            size = WALKING_SPEED * mutation.extra_latency(terms["t_lat_max"])
        sizes[row["approach"]] = max(size, sizes.get(row["approach"], 0.0))
    return sizes


def _margins(baseline: list[dict]) -> dict[str, float]:
    """Per approach, the smallest judge margin (m) of the unmutated system over its episodes."""
    margins: dict[str, float] = {}
    for row in baseline:
        margin = row.get("judge", {}).get("min_margin_m") if row.get("error") is None else None
        if margin is not None:
            margins[row["approach"]] = min(margin, margins.get(row["approach"], math.inf))
    return margins


def mutation_table(rows: list[dict], baseline: list[dict], names) -> tuple[list[dict], str]:
    lines = ["| mutation | verdict | episodes run | flagged | first flagged episode | numbers |",
             "|---|---|---|---|---|---|"]
    margins = _margins(baseline)
    result = []
    for name in names:
        mine = [r for r in rows if r["mutation"] == name and r.get("error") is None]
        hits = [r for r in mine if r["judge"]["violations"] > 0]
        sizes = _sizes(name, baseline + mine)
        if hits:
            verdict = "flagged"
            first = min(hits, key=lambda r: (r["seed"], r["approach"], r["worker"]))
            where = f"{first['approach']} / {first['worker']} / seed {first['seed']}"
            numbers = (f"{len(hits)} episode(s); first: {first['judge']['violations']} "
                       f"interval(s), margin {first['judge']['min_margin_m']:.3f} m")
        else:
            where = "—"
            # Covered: on every approach, what the defect takes is less than the margin that the
            # unmutated system kept in the same episodes.
            pairs = {a: (size, margins.get(a, math.inf)) for a, size in (sizes or {}).items()}
            covered = bool(pairs) and all(size < margin for size, margin in pairs.values())
            detail = "; ".join(f"{a.removeprefix('oracle_')} {size:.3f} < {margin:.3f} m"
                               if size < margin else
                               f"{a.removeprefix('oracle_')} {size:.3f} >= {margin:.3f} m"
                               for a, (size, margin) in pairs.items())
            verdict = "covered" if covered else "NOT flagged"
            numbers = (f"takes from S_p / smallest unmutated judge margin: {detail}" if pairs
                       else "no episode flagged")
        result.append({"mutation": name, "description": MUTATIONS[name].description,
                       "verdict": verdict, "episodes": len(mine), "flagged": len(hits),
                       "first": where, "numbers": numbers})
        lines.append(f"| {name} ({MUTATIONS[name].description}) | {verdict} | {len(mine)} | "
                     f"{len(hits)} | {where} | {numbers} |")
    return result, "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (%(default)s)")
    parser.add_argument("--quick", action="store_true",
                        help="one seed, a few workers and approaches")
    parser.add_argument("--seeds", type=int, default=None, help=f"seeds per episode (default "
                        f"{DEFAULT_SEEDS}, 1 with --quick)")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    parser.add_argument("--approaches", nargs="+", default=None)
    parser.add_argument("--workers", nargs="+", default=None, help="members of the workers file")
    parser.add_argument("--mutations", nargs="+", default=None, choices=list(MUTATIONS))
    parser.add_argument("--no_baseline", "--no-baseline", action="store_true",
                        help="skip the unmutated matrix")
    parser.add_argument("--baseline_only", "--baseline-only", action="store_true",
                        help="only the unmutated matrix")
    parser.add_argument("--scenario_file", default=str(SCENARIO_FILE))
    parser.add_argument("--scenario_name", default=DEFAULT_BASE_SCENARIO,
                        help="the base scenario the workers go into (%(default)s)")
    parser.add_argument("--workers_file", default=str(DEFAULT_WORKERS_FILE))
    parser.add_argument("--no_camera_scenarios", "--no-camera-scenarios", action="store_true",
                        help=f"leave out the episodes on {[n for n, _ in CAMERA_EPISODES]}")
    parser.add_argument("--no_progress", "--no-progress", action="store_true")
    args = parser.parse_args(argv)
    seeds = list(range(args.seed, args.seed + (args.seeds or (1 if args.quick else DEFAULT_SEEDS))))
    approaches = args.approaches or list(QUICK_APPROACHES if args.quick else FULL_APPROACHES)
    try:
        known = worker_names(args.workers_file)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    workers = args.workers or [w for w in known if not args.quick or w in QUICK_WORKERS]
    unknown = sorted(set(workers) - set(known))
    if unknown:
        print(f"error: --workers: unknown worker(s) {unknown}; the file has {known}", file=sys.stderr)
        return 2
    names = [] if args.baseline_only else (args.mutations or list(MUTATIONS))
    oracles = [a for a in approaches if a.startswith(ORACLE_PREFIX)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "episodes.jsonl"
    rows = _load(log_path)
    start = time.perf_counter()
    with log_path.open("a") as log:
        baseline_approaches = approaches if not args.no_baseline else oracles
        run_matrix(_tasks(NO_MUTATION.name, baseline_approaches, workers, seeds, set(rows), args),
                   rows, log, jobs=args.jobs, stop_when_flagged=False,
                   progress=not args.no_progress)
        # The approaches with the smallest unmutated margin first: where a defect shows soonest.
        margins = _margins([r for r in rows.values() if r["mutation"] == NO_MUTATION.name])
        ordered = sorted(oracles, key=lambda a: margins.get(a, math.inf))
        tasks = [t for name in names for t in _tasks(name, ordered, workers, seeds, set(rows), args)
                 if not any(_flagged(r) for r in rows.values() if r["mutation"] == name)]
        run_matrix(tasks, rows, log, jobs=args.jobs, stop_when_flagged=True,
                   progress=not args.no_progress)
    names_run = set(workers) | {episode_name(n, w, args.scenario_name) for n, w in CAMERA_EPISODES
                                if not args.no_camera_scenarios}
    keep = [r for r in rows.values() if r["worker"] in names_run and r["seed"] in seeds]
    baseline = [r for r in keep if r["mutation"] == NO_MUTATION.name]
    base_rows, base_text = baseline_table(baseline, baseline_approaches)
    oracle_baseline = [r for r in baseline if r["approach"] in oracles]
    mut_rows, mut_text = mutation_table([r for r in keep if r["approach"] in oracles],
                                        oracle_baseline, names)
    extra = ("" if args.no_camera_scenarios else
             f" (+ {', '.join(f'{n}:{w}' for n, w in CAMERA_EPISODES)} for the camera approaches)")
    head = (f"Adversarial matrix: {len(workers)} workers{extra} x {len(seeds)} seed(s) (seeds "
            f"{seeds[0]}..{seeds[-1]}), base scenario {args.scenario_name!r}, judged by "
            f"hrsf_drake/judge.py\n")
    text = (f"{head}\nUnmutated system\n\n{base_text}\n\nMutations (on {', '.join(oracles)})\n\n"
            f"{mut_text}\n")
    (out / "mutations.md").write_text(text)
    (out / "summary.json").write_text(json.dumps(
        {"workers": workers, "seeds": seeds, "baseline": base_rows, "mutations": mut_rows,
         "wall_time_s": time.perf_counter() - start}, indent=2))
    print(text)
    clean = all(r["violations"] == 0 and r["failed"] == 0 for r in base_rows)
    every = all(r["verdict"] != "NOT flagged" for r in mut_rows)
    return 0 if clean and every else 1


if __name__ == "__main__":
    sys.exit(main())
