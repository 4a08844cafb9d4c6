"""The paper's Figure force_determination beside this project's contact study
(`sims/paper_tables.py`).

The paper measured the force and pressure of its two collision cases against the robot's speed:
(a) the robot moving towards the operator, (b) a vertical move that squeezes a body part, with the
ISO/TS 15066 thresholds of six body parts drawn as dashed lines. The contact study
(`sims/contact_forces.py`, its `contact_forces.json`, read with `contact_study_report.load_results`)
simulates the same two cases (`transient`, `quasi_static`) per body region; this module tabulates
and plots its peaks (mean ± std over the repeats) with the paper's threshold lines and the
project's Table A.2 limits. The paper's own points are not in its .tex.

Plain Python and matplotlib.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_study import ContactStudyConfig, RunOutcome, judge, limits_for
from hrsf_drake.contact_study_report import load_results
from hrsf_drake.iso15066 import Contact
from hrsf_drake.paper_tables import MeasurementError, Source, Table, fmt, paper_source

CASES = {Contact.TRANSIENT: "a) towards the operator",
         Contact.QUASI_STATIC: "b) vertical, squeezing"}
QUANTITIES = (("force", "N", "force_thresholds_n"),
              ("pressure", "N/cm²", "pressure_thresholds_n_per_cm2"))


def load_contact(path: Path) -> tuple[ContactStudyConfig, list[RunOutcome], Source]:
    """The contact study's configuration and runs, and the Source with the command that writes
    such a file; MeasurementError naming `path` if it is missing or malformed."""
    try:
        config, outcomes = load_results(path)
    except OSError as e:
        raise MeasurementError(f"{path}: cannot read the contact study: {e.strerror}") from None
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise MeasurementError(f"{path}: not a contact study's contact_forces.json: "
                               f"{type(e).__name__}: {e}") from None
    if not outcomes:
        raise MeasurementError(f"{path}: runs: empty")
    regions = f"regions: [{', '.join(config.regions)}], " if config.regions else ""
    text = (f"{{{regions}speeds_mm_s: [{', '.join(f'{v:g}' for v in config.speeds_mm_s)}], "
            f"repeats: {config.repeats}}}")
    source = Source(path, f"python sims/contact_forces.py --scenario_text '{text}' --out DIR",
                    f"{len(outcomes)} runs, limits {config.limits}, "
                    f"{config.collision_stop.describe()}; every setting is in the file's config")
    return config, outcomes, source


def _groups(outcomes: list[RunOutcome]) -> dict[tuple, list[RunOutcome]]:
    groups: dict[tuple, list[RunOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.contact, o.region, o.speed), []).append(o)
    order = {r: i for i, r in enumerate(BodyRegion)}
    return dict(sorted(groups.items(),
                       key=lambda kv: (kv[0][0] is not Contact.TRANSIENT, order[kv[0][1]],
                                       kv[0][2])))


def _thresholds(paper: dict, key: str) -> dict[BodyRegion, float]:
    return {BodyRegion.parse(region): float(line["value"])
            for line in paper["force_determination"][key] for region in line["regions"]}


def force_determination_table(config: ContactStudyConfig, outcomes: list[RunOutcome],
                              source: Source, paper: dict) -> Table:
    thresholds = {name: _thresholds(paper, key) for name, _, key in QUANTITIES}
    rows = []
    for (contact, region, speed), runs in _groups(outcomes).items():
        cells = []
        for name, _, _ in QUANTITIES:
            values = np.array([getattr(o, f"peak_{name}") for o in runs])
            cells.append(f"{values.mean():.1f} ± {values.std():.1f}")
        limits = limits_for(region, contact, config.limits)
        paper_lines = " / ".join(fmt(thresholds[name].get(region)) for name, _, _ in QUANTITIES)
        inside = all(judge(o, config.limits).passed for o in runs)
        rows.append([CASES[contact], region.value, fmt(speed, 0, 1e3), *cells, str(len(runs)),
                     f"{limits.force:.0f} / {limits.pressure:.0f}", paper_lines,
                     "yes" if inside else "NO"])
    section = paper["force_determination"]
    return Table(
        "fig:force_determination",
        "Force and pressure against the robot's speed, the paper's two collision cases",
        f"peak force and pressure (mean ± std over the repeats) per region and commanded speed, "
        f"from {source.describe()}",
        f"the ISO/TS 15066 threshold lines the figure draws, {paper_source(section)}; "
        f"its measured points: {section['measured_points']}",
        ["case", "region", "speed (mm/s)", "force (N)", "pressure (N/cm²)", "repeats",
         "Table A.2 limit F / p (this project)", "paper's threshold line F / p",
         "inside Table A.2"],
        rows,
        [f"The paper: {section['setup']}",
         "Case a is the study's `transient` experiment (the region free to recoil), case b its "
         f"`quasi_static` one (clamped against the table); both judged as `{config.limits}`."])


def plot_force_determination(config: ContactStudyConfig, outcomes: list[RunOutcome],
                             paper: dict, path: Path) -> Path:
    """Force and pressure against speed, one row per case, with the paper's dashed thresholds."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    section = paper["force_determination"]
    colours = {BodyRegion.parse(region): line["colour"]
               for line in section["force_thresholds_n"] for region in line["regions"]}
    markers = "osD^v<>ph*"
    groups = _groups(outcomes)
    contacts = [c for c in CASES if any(key[0] is c for key in groups)]
    fig, axes = plt.subplots(len(contacts), 2, figsize=(12, 4.2 * len(contacts)), squeeze=False)
    top = max(max(o.peak_force, o.peak_pressure) for o in outcomes)
    for i, contact in enumerate(contacts):
        regions = [r for r in BodyRegion if any(k[:2] == (contact, r) for k in groups)]
        for j, (name, unit, key) in enumerate(QUANTITIES):
            ax = axes[i][j]
            for n, region in enumerate(regions):
                keys = [k for k in groups if k[:2] == (contact, region)]
                values = [np.array([getattr(o, f"peak_{name}") for o in groups[k]]) for k in keys]
                ax.errorbar([1e3 * k[2] for k in keys], [v.mean() for v in values],
                            yerr=[v.std() for v in values], ls="-", lw=0.8, capsize=2, ms=4,
                            marker=markers[n % len(markers)],
                            color=colours.get(region, "gray"), label=region.value)
            for line in section[key]:
                ax.axhline(line["value"], color=line["colour"], ls="--", lw=1, alpha=0.8)
            ax.set(xlabel="Robot velocity [mm/s]", ylabel=f"{name.capitalize()} [{unit}]",
                   title=f"{CASES[contact]}: {name}", ylim=(0, max(250.0, 1.05 * top)))
            ax.grid(True, ls="--", alpha=0.3)
        axes[i][0].legend(fontsize=7, ncol=2, loc="upper left")
    fig.suptitle("Simulated contact study (mean ± std over the repeats); dashed: the paper's "
                 "ISO/TS 15066 threshold lines, in its colours", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
