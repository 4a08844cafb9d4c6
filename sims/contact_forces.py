"""Contact forces against velocity: the power-and-force-limiting threshold checks.

The paper's two contact experiments (its figure "force_determination"), simulated on the project's
iiwa plant for every ISO/TS 15066 body region at a sweep of Cartesian speeds, repeated, with the
robot's collision stop as the iiwa does it (`hrsf_drake.collision_stop`, scenario field
`collision_stop`): the external torque through a detection filter against 20 Nm in any joint, a
reaction latency, then a category 1 stop braking along the path (the stopping overtravel):

- transient: the tool moves towards the operator into the region, which is free to recoil (its
  effective mass m_H on a prismatic joint);
- quasi_static: a vertical move clamps the region against the table.

The iiwa's own controller (InverseDynamicsController) drives the TCP along a straight line at the
commanded speed (a joint path from inverse kinematics, time-scaled), so the contact meets the
plant's reflected mass. Each region is compliant with Table A.3's k (hydroelastic, calibrated for
the 1 cm^2 probe on the tool; `hrsf_drake.body_compliance`), and the ContactMonitor measures the
peak force and pressure. From the sweep, per region: the largest speed whose contacts all stay
inside Table A.2 (the simulated counterpart of the paper's Table "velocity_body"), beside the ISO
formula's speed and the paper's.

    python sims/contact_forces.py                    # the full study (out/contact_forces/)
    python sims/contact_forces.py --quick            # two regions, two speeds, one repeat
    python sims/contact_forces.py --write-preset     # ... and models/presets/simulated_speeds.json
    python sims/contact_forces.py --check simulated  # PASS/FAIL of a speed-cap preset (paper, iso,
                                                     # simulated or a .json); exit 1 on any FAIL;
                                                     # a preset above the ISO formula speed is
                                                     # refused (exit 2) unless --allow_above_iso
    python sims/contact_forces.py --resume           # go on with out/contact_forces/runs.jsonl
    python sims/contact_forces.py --convergence      # peak against time step
    python sims/contact_forces.py --scenario_text '{regions: [hands], repeats: 1}'
"""

# The script of the contact study: the Simulator loop is diagrams/contact_study_runs.py, the
# tables, plot, JSON and check report hrsf_drake/contact_study_report.py, the configuration
# hrsf_drake/contact_study.py (its named entries: contact_forces.yaml beside this script).

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hrsf_drake import speed_presets
from hrsf_drake.config_loading import ConfigError, add_scenario_arguments, chosen_scenario_name
from hrsf_drake.contact_run_log import RunLog
from hrsf_drake.contact_study import ContactStudyConfig, load_contact_study
from hrsf_drake.contact_study_report import (
    StudyResult, load_results, markdown_report, write_results)
from hrsf_drake.diagrams.contact_study_runs import Progress, check, convergence, sweep
from hrsf_drake.screwing_path import PathPlanningError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENARIO_FILE = Path(__file__).resolve().parent / "contact_forces.yaml"
DEFAULT_SCENARIO_NAME = "default"
QUICK_SCENARIO_NAME = "quick"
DEFAULT_OUT = ROOT / "out" / "contact_forces"
RUN_LOG_NAME = "runs.jsonl"


def run(*, config: ContactStudyConfig, out_dir: str | Path = DEFAULT_OUT,
        write_preset: bool = False, resume: bool = False,
        progress: Progress | None = None) -> StudyResult:
    """The sweep, its tables (markdown + JSON), its plot and, with `write_preset`, the simulated
    speed preset (only from a study of all twelve regions with a passing speed each). Every run is
    appended to `out_dir`/runs.jsonl as it ends; `resume` takes the runs already there."""
    log = RunLog(Path(out_dir) / RUN_LOG_NAME, config, resume=resume)
    if progress and len(log):
        progress(f"resuming: {len(log)} runs from {log.path}")
    outcomes = sweep(config, log=log, progress=progress)
    result = write_results(config, outcomes, out_dir)
    if write_preset:
        if result.preset is None:
            raise ValueError("a simulated preset needs all twelve regions, both experiments and "
                             "a passing speed for each region; add lower speeds to the sweep")
        target = speed_presets.simulated_preset_file()
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(result.preset.to_json(), indent=2) + "\n")
        result.files.append(target)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_arguments(parser, default_file=DEFAULT_SCENARIO_FILE,
                           default_name=DEFAULT_SCENARIO_NAME, quick_name=QUICK_SCENARIO_NAME,
                           what="study configuration")
    parser.add_argument("--quick", action="store_true",
                        help="the quick configuration: two regions, two speeds, one repeat")
    parser.add_argument("--out", default=str(DEFAULT_OUT),
                        help="output folder (default: %(default)s)")
    parser.add_argument("--write_preset", "--write-preset", action="store_true",
                        help="write the simulated preset to "
                             f"models/{speed_presets.SIMULATED_PRESET_PATH}")
    parser.add_argument("--check", metavar="PRESET",
                        help="check a speed-cap preset (paper, iso, simulated or a .json file)")
    parser.add_argument("--allow_above_iso", "--allow-above-iso", action="store_true",
                        help="--check a preset even where it is above the ISO/TS 15066 formula "
                             "speed, and say why per region (refused otherwise)")
    parser.add_argument("--convergence", type=float, nargs="?", const=200.0, metavar="MM_S",
                        help="peak against time step at this speed (default 200 mm/s)")
    parser.add_argument("--from_json", "--from-json", metavar="FILE",
                        help="re-render the tables and plot of a study's contact_forces.json "
                             "into --out (no simulation)")
    parser.add_argument("--resume", action="store_true",
                        help=f"take the runs of --out/{RUN_LOG_NAME} (written as the sweep goes) "
                             "instead of simulating them again")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    name = chosen_scenario_name(args)
    progress = None if args.quiet else (lambda line: print(line, flush=True))
    try:
        config = load_contact_study(filename=args.scenario_file, scenario_name=name,
                                    scenario_text=args.scenario_text)
        if args.check:
            report = check(preset=speed_presets.preset_by_name(args.check), config=config,
                           allow_above_iso=args.allow_above_iso, progress=progress)
            print(report.format())
            return 0 if report.passed else 1
        if args.convergence is not None:
            rows = convergence(config=config, speed=args.convergence / 1000.0, progress=progress)
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            (out / "convergence.json").write_text(json.dumps(rows, indent=1))
            print(f"wrote {out / 'convergence.json'}")
            return 0
        if args.from_json:
            config, outcomes = load_results(args.from_json)
            result = write_results(config, outcomes, args.out)
        else:
            result = run(config=config, out_dir=args.out, write_preset=args.write_preset,
                         resume=args.resume, progress=progress)
    except (ConfigError, PathPlanningError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print()
    print(markdown_report(config, result.outcomes, result.summaries).split("\n## ")[1])
    for f in result.files:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
