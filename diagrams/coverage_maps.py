"""Every approach's coverage map of a scenario, and the command line `python -m hrsf_drake.coverage`
that draws and checks them. Above the builder (it builds each approach's Diagram), so that the
coverage gate (`cell_coverage`) stays below it."""

from __future__ import annotations

import argparse
import copy
import sys
import warnings
from pathlib import Path

from hrsf_drake import coverage
from hrsf_drake.config_loading import ConfigError, add_scenario_arguments, chosen_scenario_name
from hrsf_drake.coverage_plot import plot_coverage
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.diagrams.cell_coverage import coverage_map
from hrsf_drake.diagrams.hrsf_screwing import build_hrsf_screwing_diagram, prepare_study
from hrsf_drake.scenario import Scenario, load_scenario


def study_coverage_maps(scenario: Scenario, methods=None) -> list[coverage.CoverageMap]:
    """The maps of the camera (the HRSF oracle with the largest S_p) and the laser scanner."""
    scenario = copy.deepcopy(scenario)
    scenario.cell.enforce_coverage = False  # draw what fails, too
    setup = prepare_study(scenario)
    names = methods or ["oracle_body_recognition", "oracle_body_segmentation",
                        "oracle_pose_estimation", "oracle_body_part_segmentation",
                        "laser_scanner"]
    maps = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in names:
            maps.append(coverage_map(setup, build_hrsf_screwing_diagram(setup,
                                                                        parse_method(name))))
    camera = [m for m in maps if m.monitored is not None and m.monitored.sensor == "camera"]
    others = [m for m in maps if m not in camera]
    if methods is None and camera:
        camera = [max(camera, key=lambda m: m.protective_distance)]
    return camera + others


def main(argv: list[str] | None = None) -> int:
    """`python -m hrsf_drake.coverage`: draws each approach's map and checks it; 1 if any is
    refused, 2 for a bad scenario."""
    parser = argparse.ArgumentParser(description=coverage.__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    # The study's scenarios (sims/scenarios.yaml of the repository).
    add_scenario_arguments(parser, default_file=Path(__file__).resolve().parents[1] / "sims" /
                           "scenarios.yaml", default_name="default", quick_name="quick")
    parser.add_argument("--quick", action="store_true", help="the quick scenario")
    parser.add_argument("--out", default="coverage_map.png", help="PNG (%(default)s)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(filename=args.scenario_file,
                                 scenario_name=chosen_scenario_name(args),
                                 scenario_text=args.scenario_text)
        maps = study_coverage_maps(scenario)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    plot_coverage(maps, args.out, title=f"coverage of {chosen_scenario_name(args) or 'scenario'}")
    failed = 0
    for m in maps:
        try:
            coverage.check_coverage(m)
            print(f"{m.approach}: covered (S_p {m.protective_distance:.2f} m)")
        except coverage.CoverageError as e:
            failed += 1
            print(f"{m.approach}: REFUSED: {e}")
    print(f"map written to {args.out}")
    return 1 if failed else 0
