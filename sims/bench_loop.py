"""Benchmark of the HRSF control loop: simulated seconds per wall-clock second, and per-call costs.

Prints, all measured in this one process and interleaved (nominal, floor, loop; `--repeats` times,
the medians of each and of the per-repeat ratios), so that the ratios hold on a noisy machine:
- the real-time factor of the nominal Diagram (plant and controller on the fixed trajectory, no safety
  logic) as the baseline, and of the whole HRSF loop with the method of `--method` (default: oracle
  body part segmentation; a plain method name runs the network and the camera), with their ratio;
- the floor: the same screwing Diagram with the `no_safety` approach (a constant cap: the time
  scaler, the worker, the robot's delayed state and the loggers, no safety logic), what any approach
  costs at least;
  The loop is the safety logic at its real rates (camera frames, the PLC cycle, the time scaler),
  the plant and controller, the workers and the loop's loggers; the ground-truth blocks beside it
  (SafetyMonitor, the judge's recorder) are replayed after the run from the loop's 5 ms log, as in
  a campaign (diagrams/truth_monitors.py): their time is printed apart, and the whole episode's
  real-time factor with it; with `--truth_in_loop`, the same loop with those blocks inside it is
  timed too;
- the cost per call of the ProtectiveHull (cuboid and capsules), the SeparationMonitor and the
  VelocityLimiter, evaluated on fixed inputs with the caches invalidated each call.

    python sims/bench_loop.py            # about two minutes
    python sims/bench_loop.py --quick    # a few seconds
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.body_slots import NUM_SLOTS
from hrsf_drake import display
from hrsf_drake.diagrams.approach_hrsf import describe_network_inference
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.diagrams.nominal_screwing import simulate_nominal
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus
from hrsf_drake.safety_methods import SafetyKind
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import Scenario, load_scenario
from hrsf_drake.systems.protective_hull import ProtectiveHull
from hrsf_drake.systems.separation_monitor import SeparationMonitor, SsmParameters
from hrsf_drake.systems.velocity_limiter import VelocityLimiter

SCENARIO_FILE = Path(__file__).resolve().parent / "scenarios.yaml"


def nominal_realtime_factor(scenario: Scenario, setup, duration: float) -> float:
    return duration / simulate_nominal(scenario, setup.path, duration).wall_time


def loop_realtime_factor(parts, setup, duration: float) -> float:
    """The loop of a built screwing Diagram alone (no replay), over its first `duration` s."""
    simulator = Simulator(parts.diagram, parts.new_context(0, setup.path.home))
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - start)


def _median(values) -> float:
    return float(np.median(values))


def _runs(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def per_call(fn, calls: int) -> float:
    """Median over 5 batches of the time (s) per call of fn()."""
    batches = []
    for _ in range(5):
        start = time.perf_counter()
        for i in range(calls):
            fn(i)
        batches.append((time.perf_counter() - start) / calls)
    return float(np.median(batches))


def block_costs(setup, calls: int) -> dict[str, float]:
    q_home = np.asarray(setup.path.home)
    costs = {}
    hull = ProtectiveHull(setup.robot_model, setup.spheres)
    hull_context = hull.CreateDefaultContext()
    hull_port = hull.GetOutputPort("hull")
    capsule_port = hull.GetOutputPort("capsules")

    def move(i):
        q = q_home.copy()
        q[0] += 1e-4 * (i % 100)
        hull.get_input_port().FixValue(hull_context, q)

    costs["protective_hull (cuboid)"] = per_call(lambda i: (move(i), hull_port.Eval(hull_context)),
                                                 calls)
    costs["protective_hull (capsules)"] = per_call(
        lambda i: (move(i), capsule_port.Eval(hull_context)), calls)
    costs["fix_input"] = per_call(move, calls)

    parameters = SsmParameters(latency=0.8, stopping_time=0.2, robot_latency=0.003,
                               robot_speed=1.6, intrusion=0.0,
                               human_uncertainty=(0.087, 0.071, 0.151),
                               robot_uncertainty=(0.008, 0.007, 0.011))
    monitor = SeparationMonitor(parameters)
    monitor_context = monitor.CreateDefaultContext()
    hull_value = hull_port.Eval(hull_context)
    monitor.GetInputPort("hull").FixValue(monitor_context, hull_value)
    rng = np.random.default_rng(0)

    def frame(i):
        points = tuple(BodyPoint(r, np.array([1.3, 0.0, 1.0]) + rng.normal(0, 0.1, 3), 2.5, 1.0,
                                 0.0) for r in BodyRegion)
        return PerceptionOutput("bench", 0.0, 0.0, PerceptionStatus.OK, points)

    frames = [frame(i) for i in range(16)]
    violation_port = monitor.GetOutputPort("violation")
    costs["separation_monitor (12 points)"] = per_call(
        lambda i: (monitor.GetInputPort("body_points").FixValue(monitor_context, frames[i % 16]),
                   violation_port.Eval(monitor_context)), calls)
    limiter = VelocityLimiter(setup.preset, full_speed=1.6, max_age=1.0)
    limiter_context = limiter.CreateDefaultContext()
    limiter.GetInputPort("body_points").FixValue(limiter_context, frames[0])
    cap_port = limiter.GetOutputPort("speed_cap")

    def limit(i):
        limiter.GetInputPort("violation").FixValue(
            limiter_context, (np.arange(NUM_SLOTS) == i % NUM_SLOTS).astype(float))
        cap_port.Eval(limiter_context)

    costs["velocity_limiter"] = per_call(limit, calls)
    return costs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="short runs")
    parser.add_argument("--method", default="oracle_body_part_segmentation",
                        help="safety approach in the loop (default: %(default)s)")
    parser.add_argument("--truth_in_loop", "--truth-in-loop", action="store_true",
                        help="also time the loop with the truth blocks inside it")
    parser.add_argument("--repeats", type=int, default=None,
                        help="interleaved repeats (default: 3, --quick: 1)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 3)
    if repeats < 1:
        parser.error(f"--repeats must be >= 1, got {repeats}")
    name = "quick" if args.quick else "default"
    # --quick times the first seconds of the quick scenario's cycle only.
    scenario = load_scenario(filename=SCENARIO_FILE, scenario_name=name,
                             scenario_text="{simulation: {max_time: 4.0}}" if args.quick else "")
    setup = prepare_study(scenario)
    duration = 3.0 if args.quick else min(20.0, setup.path.nominal_duration)
    method = parse_method(args.method)
    if method.kind is SafetyKind.MODEL:  # its camera ("auto") renders with GL
        display.ensure_x_display()  # where a display is set or Xvfb can start
    parts = build_hrsf_screwing_diagram(setup, method, 0)
    floor_parts = build_hrsf_screwing_diagram(setup, parse_method("no_safety"), 0)
    baselines, floors, runs = [], [], []
    for _ in range(repeats):
        baselines.append(nominal_realtime_factor(scenario, setup, duration))
        floors.append(loop_realtime_factor(floor_parts, setup, duration))
        runs.append(simulate_screwing(setup, method, seed=0, parts=parts))
    baseline = _median(baselines)
    loops = [run.realtime_factor for run in runs]
    loop = _median(loops)
    run = runs[int(np.argsort(loops)[len(loops) // 2])]  # the median run
    episode = _median([r.simulated_time / (r.wall_time + r.replay_wall_time) for r in runs])
    print(f"scenario {name!r}, method {args.method}, {repeats} interleaved repeat(s): medians, "
          f"each repeat's figure in brackets")
    if describe_network_inference(parts.systems):
        print(f"network and camera: {describe_network_inference(parts.systems)}")
    print(f"real-time factor, nominal Diagram (plant + controller, baseline): {baseline:6.2f} "
          f"[{_runs(baselines)}]")
    print(f"real-time factor, the screwing Diagram without safety logic (no_safety: time scaler, "
          f"worker, delayed robot state, loggers): {_median(floors):6.2f} [{_runs(floors)}]")
    print(f"real-time factor, whole HRSF loop ({method.title}): {loop:6.2f} [{_runs(loops)}] "
          f"({run.simulated_time:.1f} s simulated in {run.wall_time:.1f} s; the truth blocks "
          f"replayed after it in {run.replay_wall_time:.1f} s)")
    ratios = [r / b for r, b in zip(loops, baselines)]
    floor_ratios = [f / b for f, b in zip(floors, baselines)]
    print(f"ratio loop / baseline: {_median(ratios):.3f} [{_runs(ratios)}]")
    print(f"ratio without safety logic / baseline: {_median(floor_ratios):.3f} "
          f"[{_runs(floor_ratios)}]")
    print(f"real-time factor, whole episode (loop + replay of the truth blocks): {episode:6.2f}")
    if args.truth_in_loop:
        inside = simulate_screwing(setup, method, seed=0, parts=build_hrsf_screwing_diagram(
            setup, method, 0, truth_in_loop=True))
        print(f"real-time factor, the loop with the truth blocks inside it: "
              f"{inside.realtime_factor:6.2f} (ratio {inside.realtime_factor / baseline:.3f})")
    print("\ncost per call (median of 5 batches), and as a share of one 1 ms robot control step:")
    calls = 200 if args.quick else 2000
    for block, cost in block_costs(setup, calls).items():
        if block == "fix_input":
            print(f"  {'(FixValue of the input alone)':<34}{cost * 1e6:8.1f} us")
            continue
        print(f"  {block:<34}{cost * 1e6:8.1f} us  {cost / 1e-3:6.1%}")
    return 0 if math.isfinite(loop) else 1


if __name__ == "__main__":
    sys.exit(main())
