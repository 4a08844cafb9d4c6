"""The screwing study, the project's main job.

For now (until the HRSF control loop lands) the iiwa drives through the screwing path on its own, with
nobody in the cell, and the script prints the cycle time: from leaving home, above and onto each screw
with a dwell, back home.

    python sims/screwing.py                      # the default scenario
    python sims/screwing.py --scenario_name quick
    python sims/screwing.py --scenario_text '{path: {dwell: 2.0}}' --graphviz out/screwing.dot
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from hrsf_drake.config_loading import ConfigError
from hrsf_drake.diagrams.graphviz import write_graphviz
from hrsf_drake.diagrams.nominal_screwing import build_nominal_screwing_diagram
from hrsf_drake.metrics import CycleTime, measure_cycle_time
from hrsf_drake.scenario import Scenario, load_scenario
from hrsf_drake.screwing_path import PathPlanningError, plan_screwing_path

DEFAULT_SCENARIO_FILE = Path(__file__).resolve().parent / "scenarios.yaml"
DEFAULT_SCENARIO_NAME = "default"


@dataclasses.dataclass
class RunResult:
    cycle: CycleTime
    nominal_duration: float  # s, the planned path's duration
    max_tracking_error: float  # rad, the largest joint error against the nominal trajectory
    realtime_factor: float  # simulated seconds per wall-clock second
    graphviz_files: list[Path]


def run(*, scenario: Scenario, graphviz: str | Path | None = None) -> RunResult:
    """Plans the screwing path, simulates the iiwa following it and measures the cycle time."""
    path = plan_screwing_path(scenario.path, scenario.robot)
    parts = build_nominal_screwing_diagram(scenario, path)
    files = write_graphviz(parts.diagram, graphviz) if graphviz else []
    simulator = Simulator(parts.diagram)
    plant = parts.robot.plant
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, parts.robot.model.iiwa, path.home)
    simulator.set_target_realtime_rate(scenario.simulation.target_realtime_rate)
    end_time = path.nominal_duration + scenario.simulation.settle_time
    start = time.perf_counter()
    simulator.AdvanceTo(end_time)
    wall = time.perf_counter() - start
    log = parts.state_log.FindLog(simulator.get_context())
    times, q = log.sample_times(), log.data()[:7]
    trajectory = path.nominal_trajectory()
    q_nominal = np.column_stack([trajectory.value(min(t, trajectory.end_time())).ravel()
                                 for t in times])
    return RunResult(
        cycle=measure_cycle_time(times, q, path.home),
        nominal_duration=path.nominal_duration,
        max_tracking_error=float(np.max(np.abs(q - q_nominal))),
        realtime_factor=end_time / wall,
        graphviz_files=files)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario_file", default=str(DEFAULT_SCENARIO_FILE),
                        help="YAML file of named scenarios (default: %(default)s)")
    parser.add_argument("--scenario_name", default=DEFAULT_SCENARIO_NAME,
                        help="scenario in the file (default: %(default)s)")
    parser.add_argument("--scenario_text", default="",
                        help="YAML applied on top of the named scenario, e.g. '{path: {dwell: 2}}'")
    parser.add_argument("--graphviz", metavar="FILE",
                        help="write the Diagram's .dot here (and .svg when `dot` is installed)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(filename=args.scenario_file, scenario_name=args.scenario_name,
                                 scenario_text=args.scenario_text)
        result = run(scenario=scenario, graphviz=args.graphviz)
    except (ConfigError, PathPlanningError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    cycle = result.cycle
    print(f"scenario {args.scenario_name!r}: iiwa alone (no worker, no safety system)")
    print(f"cycle time {cycle.duration:.2f} s (left home at {cycle.start:.2f} s, back at "
          f"{cycle.end:.2f} s); planned {result.nominal_duration:.2f} s")
    if not cycle.returned_home:
        print("warning: the robot did not return home before the simulation ended")
    print(f"largest joint tracking error {result.max_tracking_error:.2e} rad; "
          f"real-time factor {result.realtime_factor:.1f}")
    for f in result.graphviz_files:
        print(f"wrote {f}")
    return 0 if cycle.returned_home else 1


if __name__ == "__main__":
    sys.exit(main())
