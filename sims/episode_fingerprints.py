"""Fingerprints of a few adversarial episodes, to check that a speed-up changes no result.

    python sims/episode_fingerprints.py --out before.npz            # on the old code
    python sims/episode_fingerprints.py --out after.npz --compare before.npz

A fingerprint is what `run_episodes` reports (the judge's dict, the old monitor's violations, whether the
cycle finished) plus every logged signal of the run (the judge's samples included). `--compare` requires
the dicts to be equal and every log to match within `--atol` (default 1e-9), and prints the wall time
per episode of both files and their ratio. The file is a NumPy archive without pickles: the logs as
arrays, the rest as one JSON string.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

from hrsf_drake.diagrams.adversarial_episodes import EpisodeTask, episode_setup
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.mutations import NO_MUTATION
from hrsf_drake.diagrams.approaches import parse_method

WORKERS = ("walk_at_tool", "hand_thrust", "stand_outside_step_in", "two_workers_in_line")
APPROACHES = ("oracle_body_part_segmentation", "oracle_pose_estimation", "laser_scanner")
SCENARIOS = Path(__file__).resolve().parent / "scenarios.yaml"


def fingerprint(approach: str, worker: str, seed: int) -> dict:
    task = EpisodeTask(approach, worker, "none", (seed,), str(SCENARIOS))
    method = parse_method(approach)
    setup = episode_setup(task.scenario_file, task.scenario_name, task.workers_file, worker)
    parts = build_hrsf_screwing_diagram(setup, method, seed, mutation=NO_MUTATION)
    run = simulate_screwing(setup, method, seed, parts=parts)
    return {"judge": run.judge.as_dict(), "monitor": run.monitor.totals(), "finished": run.finished,
            "simulated_time": run.simulated_time,
            # The whole episode's time: the loop and the truth blocks' replay after it.
            "wall_time": run.wall_time + run.replay_wall_time,
            "logs": {name: (t, np.asarray(v)) for name, (t, v) in run.logs.items()}}


def save(path: str, prints: dict) -> None:
    """Writes fingerprints to a NumPy archive (no pickles)."""
    arrays, meta = {}, {}
    for key, p in prints.items():
        meta[key] = {k: v for k, v in p.items() if k != "logs"} | {"logs": sorted(p["logs"])}
        for i, name in enumerate(sorted(p["logs"])):
            t, v = p["logs"][name]
            arrays[f"{key}|{i}|t"], arrays[f"{key}|{i}|v"] = np.asarray(t), np.asarray(v)
    with open(path, "wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)


def load(path: str) -> dict:
    """Reads fingerprints that `save` wrote (refusing pickled objects)."""
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        return {key: {**{k: v for k, v in m.items() if k != "logs"},
                      "logs": {name: (data[f"{key}|{i}|t"], data[f"{key}|{i}|v"])
                               for i, name in enumerate(m["logs"])}}
                for key, m in meta.items()}


def compare(old: dict, new: dict, atol: float) -> list[str]:
    problems = []
    for key in sorted(old):
        a, b = old[key], new.get(key)
        if b is None:
            problems.append(f"{key}: missing")
            continue
        for field in ("judge", "monitor", "finished", "simulated_time"):
            if a[field] != b[field]:
                problems.append(f"{key}: {field} {a[field]} != {b[field]}")
        for name, (t, v) in a["logs"].items():
            t2, v2 = b["logs"][name]
            if t.shape != t2.shape or v.shape != v2.shape:
                problems.append(f"{key}: log {name} shape {v.shape} != {v2.shape}")
                continue
            err = max(float(np.max(np.abs(t - t2), initial=0.0)),
                      float(np.nanmax(np.abs(v - v2), initial=0.0)))
            if err > atol or not np.array_equal(np.isnan(v), np.isnan(v2)):
                problems.append(f"{key}: log {name} differs by {err:.3g}")
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--compare")
    parser.add_argument("--atol", type=float, default=1e-9)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--approaches", nargs="+", default=list(APPROACHES))
    args = parser.parse_args(argv)
    prints = {}
    for approach, worker in itertools.product(args.approaches, WORKERS):
        key = f"{approach}|{worker}|{args.seed}"
        prints[key] = fingerprint(approach, worker, args.seed)
        print(f"{key}: {prints[key]['wall_time']:.2f} s wall, judge {prints[key]['judge']}", flush=True)
    save(args.out, prints)
    if args.compare is None:
        return 0
    old = load(args.compare)
    wall_old = sum(p["wall_time"] for p in old.values()) / len(old)
    wall_new = sum(p["wall_time"] for p in prints.values()) / len(prints)
    print(f"wall per episode: {wall_old:.2f} s -> {wall_new:.2f} s (x{wall_old / wall_new:.2f})")
    problems = compare(old, load(args.out), args.atol)  # both as stored
    print("\n".join(problems) if problems else f"all {len(old)} episodes identical (atol {args.atol})")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
