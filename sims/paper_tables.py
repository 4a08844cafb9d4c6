"""Every table of the paper, regenerated from this project's measurement files, beside the paper's.

Writes `--out/paper_tables.md` and its plots from the committed measurements:

- Table sep_distance (t_Lat-Max, S_h): `models/perception/latency.json`
  (sims/perception_latency.py);
- Table overall_prediction_error_estimation and the appendix tables, Figures Delta_x-z:
  `models/perception/accuracy.json` (sims/perception_accuracy.py);
- Table velocity_body: `models/presets/simulated_speeds.json` (sims/contact_forces.py
  --write-preset) and the ISO/TS 15066 formula speeds;
- Figure force_determination: `sims/results/force_determination/contact_forces.json`
  (sims/contact_forces.py, the command is in the table);
- Table cycle: `sims/results/paper_cell_cycle.json`, the summary.json of
  `python sims/screwing.py --scenario_name paper_cell --repetitions 10 --out DIR`.

The paper's numbers are in `sims/results/paper_reference.yaml` (each table with its .tex label and
lines) or, where hrsf_drake already holds them, read from there. Every table says which columns
are measured (the file and its command) and which are the paper's. A missing or malformed input
file: exit 2 with an error that names it, nothing written.

    python sims/paper_tables.py                      # -> out/paper_tables/
    python sims/paper_tables.py --cycle DIR/summary.json --out /tmp/tables
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hrsf_drake import paper_tables, paper_tables_accuracy, paper_tables_contact, speed_presets
from hrsf_drake.diagrams.approaches import paper_key
from hrsf_drake.model_paths import models_dir
from hrsf_drake.paper_tables import MeasurementError

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "sims" / "results"
DEFAULT_INPUTS = {
    "paper": RESULTS / "paper_reference.yaml",
    "latency": models_dir() / "perception" / "latency.json",
    "accuracy": models_dir() / "perception" / "accuracy.json",
    "speeds": speed_presets.simulated_preset_file(),
    "contact": RESULTS / "force_determination" / "contact_forces.json",
    "cycle": RESULTS / "paper_cell_cycle.json",
}
DEFAULT_OUT = ROOT / "out" / "paper_tables"
# What writes each input, for the error message when one is missing.
WRITERS = {
    "latency": "python sims/perception_latency.py --out DIR (then copy DIR/latency.json)",
    "accuracy": "python sims/perception_accuracy.py --out DIR (then copy DIR/accuracy.json)",
    "speeds": "python sims/contact_forces.py --write-preset",
    "contact": "python sims/contact_forces.py --scenario_text '{regions: [skull_forehead, hands, "
               "lower_arms, chest, upper_arms, thighs, lower_legs], speeds_mm_s: [50, 100, 150, "
               "200, 250, 300]}' --out DIR (then copy DIR/contact_forces.json)",
    "cycle": "python sims/screwing.py --scenario_name paper_cell --repetitions 10 --out DIR "
             "(then copy DIR/summary.json)",
}


def run(*, paper: str | Path = DEFAULT_INPUTS["paper"],
        latency: str | Path = DEFAULT_INPUTS["latency"],
        accuracy: str | Path = DEFAULT_INPUTS["accuracy"],
        speeds: str | Path = DEFAULT_INPUTS["speeds"],
        contact: str | Path = DEFAULT_INPUTS["contact"],
        cycle: str | Path = DEFAULT_INPUTS["cycle"],
        out: str | Path = DEFAULT_OUT, plots: bool = True) -> list[Path]:
    """Reads every input (MeasurementError naming the first missing or malformed one), then
    writes `out`/paper_tables.md and (with `plots`) the plots; returns the files written."""
    paper_data = paper_tables.load_paper_reference(Path(paper))
    report, accuracy_source = paper_tables_accuracy.load_accuracy(Path(accuracy))
    config, outcomes, contact_source = paper_tables_contact.load_contact(Path(contact))
    tables = [
        paper_tables.sep_distance_table(Path(latency), paper_data),
        paper_tables_accuracy.overall_error_table(report, accuracy_source, paper_data),
        paper_tables.velocity_body_table(Path(speeds), paper_data, speed_presets.iso_preset()),
        paper_tables_contact.force_determination_table(config, outcomes, contact_source,
                                                       paper_data),
        paper_tables.cycle_table(Path(cycle), paper_data, paper_key),
        *paper_tables_accuracy.appendix_tables(report, accuracy_source, paper_data),
    ]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plots = [
        paper_tables_contact.plot_force_determination(config, outcomes, paper_data,
                                                      out / "force_determination.png"),
        paper_tables_accuracy.plot_standing_errors(report, out / "delta_xyz_standing.png"),
    ] if plots else []
    lines = ["# The paper's tables beside this project's measurements", "",
             "Written by `python sims/paper_tables.py`. Each table names its measured columns "
             "(measured by this project, in simulation: the file and the command that wrote it) "
             "and the paper's (`hrsf_paper.tex`, label and lines, transcribed in "
             f"`{Path(paper).name}` or held by hrsf_drake). Plots: "
             + (", ".join(f"`{p.name}`" for p in plots) or "none") + ".", ""]
    document = "\n".join(lines) + "\n" + "\n".join(t.markdown() for t in tables)
    report_file = out / "paper_tables.md"
    report_file.write_text(document)
    return [report_file, *plots]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, default in DEFAULT_INPUTS.items():
        parser.add_argument(f"--{name}", default=str(default), metavar="FILE",
                            help=f"(default: {default})")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (%(default)s)")
    args = parser.parse_args(argv)
    try:
        files = run(**{name: getattr(args, name) for name in DEFAULT_INPUTS}, out=args.out)
    except MeasurementError as e:
        print(f"error: {e}", file=sys.stderr)
        for name, writer in WRITERS.items():
            if str(e).startswith(str(getattr(args, name))):
                print(f"({name} is written by `{writer}`)", file=sys.stderr)
        return 2
    for f in files:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
