"""The screwing study, the project's main job: cycle time of the paper's screwing task per safety approach.

For each approach (the HRSF with each of the four perception methods: by default ground-truth oracles
with the paper's latencies and errors, or with this project's measured ones (`--scenario_name
measured`), or the trained networks themselves on the simulated camera's images (`--methods
body_part_segmentation ...`); a safety laser scanner; no additional safety system) it
runs N seeded repetitions of the cycle with the same seeded worker motions, and prints a table like
the paper's Table "cycle": the mean and std of the cycle time, the reduction against the laser scanner
and against no safety, and the ground-truth safety monitor's counts.

    python sims/screwing.py                                  # the default scenario, 3 repetitions
    python sims/screwing.py --quick                          # a short check, under a minute
    python sims/screwing.py --methods oracle_pose_estimation laser_scanner --repetitions 10
    python sims/screwing.py --methods body_part_segmentation pose_estimation   # networks in the loop
    python sims/screwing.py --scenario_text '{safety: {speed_preset: iso}}' --out out/iso
    python sims/screwing.py --scenario_name quick --worker walk_at_tool   # an adversarial worker
    python sims/screwing.py --quick --replay   # and a 3D replay of each run to open in a browser

Writes to --out: summary.json, a CSV per run (runs/), plots of each approach's first run (plots/),
the Diagram's .dot (and .svg where Graphviz is installed), and with --replay a self-contained 3D
replay per run to open in a browser (replay/<approach>_seed<seed>.html, diagrams/replay.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from hrsf_drake import iso15066, paper_tables
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.adversary import DEFAULT_WORKERS_FILE, load_worker, with_worker
from hrsf_drake.config_loading import ConfigError, add_scenario_arguments, chosen_scenario_name
from hrsf_drake.contact_classes import contact_table, format_contact_table
from hrsf_drake.diagrams.graphviz import write_graphviz
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.judge import judge_totals
from hrsf_drake.diagrams.replay import write_replays
from hrsf_drake.diagrams.screwing_plots import plot_run
from hrsf_drake.diagrams.screwing_runs import ScrewingRun, simulate_screwing, write_run_csv
from hrsf_drake.diagrams.approaches import (
    DEFAULT_METHODS, all_method_names, paper_key, parse_method)
from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.scenario import Scenario, load_scenario
from hrsf_drake.screwing_path import PathPlanningError

DEFAULT_SCENARIO_FILE = Path(__file__).resolve().parent / "scenarios.yaml"
DEFAULT_SCENARIO_NAME = "default"
QUICK_SCENARIO_NAME = "quick"
DEFAULT_REPETITIONS = 3
DEFAULT_OUT = Path("out") / "screwing"
PAPER_REFERENCE = DEFAULT_SCENARIO_FILE.parent / "results" / "paper_reference.yaml"


@dataclasses.dataclass
class MethodSummary:
    method: SafetyMethod
    runs: list[ScrewingRun]

    @property
    def cycle_times(self) -> np.ndarray:
        return np.array([r.cycle.duration if r.cycle and r.cycle.returned_home else np.nan
                         for r in self.runs])

    @property
    def complete(self) -> bool:
        return all(r.finished and r.cycle is not None and r.cycle.returned_home
                   for r in self.runs)

    @property
    def mean(self) -> float:
        return float(np.mean(self.cycle_times))

    @property
    def std(self) -> float:
        times = self.cycle_times
        return float(np.std(times, ddof=1)) if len(times) > 1 else 0.0

    def totals(self) -> dict[str, float]:
        result = {"violations": 0, "violation_time": 0.0, "contacts": 0, "unsafe_contacts": 0}
        for run in self.runs:
            for key, value in run.monitor.totals().items():
                result[key] += value
        return result

    def judge(self) -> dict:
        """The judge's counts summed over the runs, and the smallest margin (m; None if no sample
        was judged)."""
        return judge_totals([r.judge for r in self.runs])

    def contact_peaks(self) -> dict[str, dict] | None:
        """With a physical worker: per region, the largest peak force and pressure over the runs,
        judged against ISO/TS 15066 Table A.2; None without one."""
        if self.runs[0].contact_peaks is None:
            return None
        result = {}
        for region in BodyRegion:
            force = max(r.contact_peaks[region.value]["peak_force"] for r in self.runs)
            pressure = max(r.contact_peaks[region.value]["peak_pressure"] for r in self.runs)
            verdict = {}
            for contact in iso15066.Contact:
                verdict[contact.value] = bool(
                    force <= iso15066.force_limit(region, contact)
                    and pressure <= iso15066.pressure_limit(region, contact))
            result[region.value] = {"peak_force_n": force, "peak_pressure_n_per_cm2": pressure,
                                    "within_table_a2": verdict}
        return result


@dataclasses.dataclass
class StudyResult:
    scenario_name: str
    summaries: list[MethodSummary]
    files: list[Path]
    wall_time: float

    def summary(self, name: str) -> MethodSummary | None:
        return next((s for s in self.summaries if s.method.name == name), None)

    def reduction(self, summary: MethodSummary, reference: str) -> float | None:
        """(t_ref - t) / t_ref against another approach's mean cycle time, or None."""
        ref = self.summary(reference)
        if ref is None or ref is summary or not math.isfinite(ref.mean):
            return None
        return (ref.mean - summary.mean) / ref.mean

    def ratio_to_absent(self, summary: MethodSummary) -> float | None:
        """The mean cycle time over human_absent's (the physical limit), or None without it."""
        ref = self.summary(SafetyKind.ABSENT.value)
        if ref is None or not math.isfinite(ref.mean):
            return None
        return summary.mean / ref.mean


class _Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled
        self.start = time.perf_counter()

    def step(self, label: str):
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        elapsed = time.perf_counter() - self.start
        print(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
              f"{elapsed:5.0f} s  {label:<45}", end="", file=sys.stderr, flush=True)

    def advance(self, label: str):
        self.done += 1
        self.step(label)
        if self.enabled and self.done == self.total:
            print(file=sys.stderr)


def run(*, scenario: Scenario, methods: list[str] | tuple[str, ...] = DEFAULT_METHODS,
        repetitions: int = DEFAULT_REPETITIONS, seed: int = 0, out: str | Path | None = None,
        graphviz: str | Path | None = None, scenario_name: str = "",
        progress: bool = False, replay: bool = False) -> StudyResult:
    """Runs every method `repetitions` times (seeds seed, seed + 1, ...: the same workers for every
    method) and writes the outputs to `out` (nothing is written when it is None; `replay`: each
    run's browser replay too)."""
    if repetitions < 1:
        raise ValueError(f"repetitions must be >= 1, got {repetitions}")
    parsed = [parse_method(name) for name in methods]
    if not parsed:
        raise ValueError("no methods to run")
    start = time.perf_counter()
    setup = prepare_study(scenario)
    files: list[Path] = []
    out = Path(out) if out is not None else None
    if graphviz:
        files += write_graphviz(build_hrsf_screwing_diagram(setup, parsed[0], seed).diagram,
                                graphviz)
    bar = _Progress(len(parsed) * repetitions, progress)
    summaries = []
    for method in parsed:
        parts = build_hrsf_screwing_diagram(setup, method)
        runs = []
        for k in range(repetitions):
            bar.step(f"{method.name} seed {seed + k}")
            runs.append(simulate_screwing(setup, method, seed + k, parts=parts))
            bar.advance(f"{method.name} seed {seed + k}")
        summaries.append(MethodSummary(method, runs))
    result = StudyResult(scenario_name, summaries, files, time.perf_counter() - start)
    if out is not None:
        files += write_outputs(result, setup, out, seed, replay=replay)
    return result


def write_outputs(result: StudyResult, setup, out: Path, seed: int, *,
                  replay: bool = False) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for summary in result.summaries:
        for run_ in summary.runs:
            files.append(write_run_csv(run_, out / "runs" / f"{run_.method.name}_seed{run_.seed}.csv"))
        files.append(plot_run(summary.runs[0], out / "plots" / f"{summary.method.name}.png"))
        if replay:
            files += write_replays(summary.runs, setup, out / "replay")
    files += write_graphviz(build_hrsf_screwing_diagram(
        setup, result.summaries[0].method, seed).diagram, out / "diagram.dot")
    summary_file = out / "summary.json"
    summary_file.write_text(json.dumps(summary_json(result, setup), indent=2))
    files.append(summary_file)
    return files


def _contacts(summary) -> dict | None:
    """The approach's contacts over its runs by class (contact_classes.contact_table), or None
    with a kinematic worker."""
    if summary.runs[0].contact_verdicts is None:
        return None
    return contact_table([v for r in summary.runs for v in r.contact_verdicts])


def summary_json(result: StudyResult, setup) -> dict:
    scenario = setup.scenario
    methods = []
    for s in result.summaries:
        methods.append({
            "method": s.method.name, "title": s.method.title,
            "cycle_time_mean_s": s.mean, "cycle_time_std_s": s.std,
            "cycle_times_s": s.cycle_times.tolist(), "complete": s.complete,
            "reduction_vs_laser_scanner": result.reduction(s, SafetyKind.SCANNER.value),
            "reduction_vs_no_safety": result.reduction(s, SafetyKind.NONE.value),
            "ratio_to_human_absent": result.ratio_to_absent(s),
            "safety_monitor": s.totals(),
            "judge": s.judge(),
            "timing_s": dataclasses.asdict(s.runs[0].timing),
            "contact_peaks": s.contact_peaks(),
            "contacts": _contacts(s),
            "protective_distance_m": s.runs[0].protective_distance,
            "runs": [{"seed": r.seed, "cycle_time_s": r.cycle.duration if r.cycle else None,
                      "returned_home": bool(r.cycle and r.cycle.returned_home),
                      "finished": r.finished, "simulated_time_s": r.simulated_time,
                      "wall_time_s": r.wall_time, "replay_wall_time_s": r.replay_wall_time,
                      "realtime_factor": r.realtime_factor, "network_inference": r.network_inference,
                      "contact_peaks": r.contact_peaks,
                      "collision_stop_time_s": r.collision_stop_time,
                      "contacts": [v.as_dict() for v in r.contact_verdicts or ()],
                      "judge": r.judge.as_dict(),
                      "monitor": {k: dataclasses.asdict(v) for k, v in r.monitor.counts.items()}}
                     for r in s.runs]})
    return {"scenario": result.scenario_name, "speed_preset": setup.preset.to_json(),
            "full_speed_m_per_s": scenario.safety.full_speed,
            "nominal_path_duration_s": setup.path.nominal_duration,
            "stopping_time_s": setup.stopping_time, "wall_time_s": result.wall_time,
            "collision_reaction": scenario.safety.collision_reaction.kind,
            "methods": methods}


def format_table(result: StudyResult, repetitions: int) -> str:
    lines = [f"Screwing cycle time, {repetitions} repetition(s) per method (scenario "
             f"{result.scenario_name!r})", ""]
    physical = result.summaries[0].contact_peaks() is not None
    header = (f"{'Method':<42}{'t_cycle [s]':>17}{'vs laser':>10}{'vs none':>10}{'/ absent':>9}"
              f"{'S_p [m]':>9}{'t_lat [ms]':>11}{'judge':>12}{'violations':>12}"
              f"{'contacts (unsafe)':>19}"
              + (f"{'peak F [N] (region)':>26}" if physical else ""))
    lines += [header, "-" * len(header)]
    for s in result.summaries:
        def pct(value):
            return f"{100 * value:+.1f} %" if value is not None else "—"
        s_p = s.runs[0].protective_distance
        totals = s.totals()
        judge = s.judge()
        cycle = (f"{s.mean:7.2f} ± {s.std:5.2f}" if s.complete else "incomplete")
        lines.append(
            f"{s.method.title:<42}{cycle:>17}"
            f"{pct(result.reduction(s, SafetyKind.SCANNER.value)):>10}"
            f"{pct(result.reduction(s, SafetyKind.NONE.value)):>10}"
            f"{_ratio(result.ratio_to_absent(s)):>9}"
            f"{(f'{s_p:.2f}' if s_p is not None else '—'):>9}"
            f"{1000 * s.runs[0].timing.reaction_latency:>11.0f}"
            f"{judge['violations']:>5} / {judge['violation_samples']:<4}"
            f"{totals['violations']:>12}"
            f"{totals['contacts']:>12} ({totals['unsafe_contacts']})"
            + (_peak_text(s.contact_peaks()) if physical else ""))
    lines += ["", "vs laser / vs none: cycle-time reduction against the laser scanner and against no "
              "additional safety system; / absent: the cycle time over human_absent's (no worker "
              "in the cell, full speed: the physical limit).",
              "judge: the approach-independent judge's violation intervals / violating samples, "
              "summed over the runs (hrsf_drake/judge.py).",
              "violations and contacts: the ground-truth safety "
              "monitor's counts, summed over the runs (unsafe: contact faster than z_dot_max)."]
    if physical:
        lines.append("peak F: the ContactMonitor's largest contact force on the worker (its region); "
                     "* marks a force or pressure above the region's quasi-static Table A.2 limit.")
    return "\n".join(lines)


def _ratio(value: float | None) -> str:
    return f"{value:.2f}" if value is not None and math.isfinite(value) else "—"


def _peak_text(peaks: dict[str, dict]) -> str:
    region, worst = max(peaks.items(), key=lambda item: item[1]["peak_force_n"])
    if worst["peak_force_n"] <= 0:
        return f"{'—':>26}"
    mark = "" if all(p["within_table_a2"]["quasi_static"] for p in peaks.values()) else " *"
    return f"{worst['peak_force_n']:>12.1f} ({region}){mark}".rjust(26)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_arguments(parser, default_file=DEFAULT_SCENARIO_FILE,
                           default_name=DEFAULT_SCENARIO_NAME, quick_name=QUICK_SCENARIO_NAME)
    parser.add_argument("--graphviz", metavar="FILE",
                        help="write the first method's Diagram as .dot (and .svg) here")
    parser.add_argument("--methods", nargs="+", default=list(DEFAULT_METHODS),
                        metavar="METHOD", help=f"approaches to run, of {list(all_method_names())}")
    parser.add_argument("--repetitions", type=int, default=None,
                        help=f"runs per method (default {DEFAULT_REPETITIONS}, 1 with --quick)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first repetition")
    parser.add_argument("--quick", action="store_true",
                        help="the quick scenario and one repetition: a check in under a minute")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (%(default)s)")
    parser.add_argument("--no_progress", "--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--replay", action="store_true",
                        help="write each run's 3D replay, a self-contained HTML page to open in a "
                             "browser, to OUT/replay/<approach>_seed<seed>.html")
    parser.add_argument("--worker", default=None, metavar="NAME",
                        help="an adversarial worker of --workers_file instead of the scripted one "
                             "(a short episode, capped at the worker's duration)")
    parser.add_argument("--workers_file", default=str(DEFAULT_WORKERS_FILE),
                        help="YAML file of named adversarial workers (default: %(default)s)")
    args = parser.parse_args(argv)
    name = chosen_scenario_name(args)
    repetitions = args.repetitions or (1 if args.quick else DEFAULT_REPETITIONS)
    try:
        for method in args.methods:
            parse_method(method)
        scenario = load_scenario(filename=args.scenario_file, scenario_name=name,
                                 scenario_text=args.scenario_text)
        if args.worker:
            scenario = with_worker(scenario, load_worker(args.worker, args.workers_file))
            name = f"{name}+{args.worker}"
        result = run(scenario=scenario, methods=args.methods, repetitions=repetitions,
                     seed=args.seed, out=args.out, graphviz=args.graphviz, scenario_name=name,
                     progress=not args.no_progress, replay=args.replay)
    except (ConfigError, PathPlanningError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(format_table(result, repetitions))
    summary = Path(args.out) / "summary.json"
    if all(s.complete for s in result.summaries):  # beside the paper's Table cycle
        print("\n" + paper_tables.cycle_table(
            summary, paper_tables.load_paper_reference(PAPER_REFERENCE), paper_key).markdown())
    if result.summaries[0].runs[0].contact_verdicts is not None:
        print("\n" + format_contact_table(
            [(s.method.title, _contacts(s)) for s in result.summaries],
            scenario.safety.collision_reaction.describe()))
    print(f"\n{len(result.files)} files written under {args.out} in {result.wall_time:.0f} s")
    incomplete = [s.method.name for s in result.summaries if not s.complete]
    if incomplete and not args.worker:  # an adversarial episode ends at its cap, by design
        print(f"warning: runs that did not complete their cycle: {incomplete}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
