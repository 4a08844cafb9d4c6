"""The contact study's results: per-region summaries, the markdown report, the plot, the JSON.

`diagrams/contact_study_runs.py` simulates the runs (`contact_study.RunOutcome`); this module turns
them into what `sims/contact_forces.py` writes: per region the largest speed whose contacts all
stay inside Table A.2, beside the ISO formula's speed and the paper's (`summarize`), the tables
(`markdown_report`), the plot of peak force and pressure against speed (`plot_sweep`), the JSON
that `load_results` reads back, and the report of the threshold check of a speed-cap preset
(`check_rows`, `CheckReport`).

Plain Python and matplotlib (no Drake Diagram).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import yaml

from hrsf_drake import iso15066, speed_presets
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_study import (
    ContactStudyConfig, RunOutcome, crossing_speed, iso_speed_for_mass, judge,
    largest_passing_speed, limits_for, load_contact_study, simulated_preset)
from hrsf_drake.iso15066 import Contact, iiwa_pfl_robot


# --- the summaries and the report ---

@dataclasses.dataclass
class RegionSummary:
    region: BodyRegion
    # The largest swept speed (m/s) inside the limits, per experiment and over both; None: none.
    allowed: dict[Contact, float | None]
    allowed_overall: float | None
    crossing: dict[Contact, float | None]  # interpolated speed where a limit is first reached
    iso_speed: float  # m/s, iso15066.allowed_speed (quasi-static) for M/2 + m_L
    iso_speed_reflected: dict[Contact, float]  # the same formula with the plant's reflected mass
    paper_speed: float | None  # m/s; None where the paper's table does not name the region
    reflected_mass: dict[Contact, float]

    def to_json(self) -> dict:
        return {"region": self.region.value,
                "allowed_m_per_s": {c.value: v for c, v in self.allowed.items()},
                "allowed_overall_m_per_s": self.allowed_overall,
                "crossing_m_per_s": {c.value: v for c, v in self.crossing.items()},
                "iso_formula_m_per_s": self.iso_speed,
                "iso_formula_reflected_mass_m_per_s": {
                    c.value: v for c, v in self.iso_speed_reflected.items()},
                "paper_m_per_s": self.paper_speed,
                "reflected_mass_kg": {c.value: v for c, v in self.reflected_mass.items()}}


def _worst_ratio(outcomes: list[RunOutcome], criterion: str) -> dict[float, float]:
    worst: dict[float, float] = {}
    for o in outcomes:
        v = judge(o, criterion)
        worst[o.speed] = max(worst.get(o.speed, 0.0), v.force_ratio, v.pressure_ratio)
    return worst


def summarize(config: ContactStudyConfig, outcomes: list[RunOutcome]) -> list[RegionSummary]:
    robot = iiwa_pfl_robot(config.probe_area_cm2)
    paper = speed_presets.paper_preset()
    summaries = []
    for region in config.region_list():
        allowed, crossing, iso_reflected, masses = {}, {}, {}, {}
        for contact in config.contact_list():
            runs = [o for o in outcomes if o.region is region and o.contact is contact]
            allowed[contact] = largest_passing_speed(runs, config.limits)
            worst = _worst_ratio(runs, config.limits)
            crossing[contact] = crossing_speed(list(worst), list(worst.values()))
            mass = runs[0].reflected_mass
            masses[contact] = mass
            iso_reflected[contact] = iso_speed_for_mass(config, region, contact, mass)
        values = list(allowed.values())
        overall = None if any(v is None for v in values) else min(values)
        summaries.append(RegionSummary(
            region=region, allowed=allowed, allowed_overall=overall, crossing=crossing,
            iso_speed=iso15066.allowed_speed(robot, region, Contact.QUASI_STATIC).speed,
            iso_speed_reflected=iso_reflected,
            paper_speed=None if region in paper.filled else paper.speed(region),
            reflected_mass=masses))
    return summaries


def _mm(v: float | None) -> str:
    return "none" if v is None else f"{v * 1000:.0f}"


def markdown_report(config: ContactStudyConfig, outcomes: list[RunOutcome],
                    summaries: list[RegionSummary]) -> str:
    contacts = config.contact_list()
    criterion = ("quasi-static limits for both experiments, as the paper"
                 if config.limits == "quasi_static"
                 else "transient limits for the transient experiment")
    lines = [
        "# Contact forces against velocity (sims/contact_forces.py)",
        "",
        f"Limits: Table A.2, judged as `{config.limits}` ({criterion}); probe "
        f"{config.probe_area_cm2:g} cm^2; {config.collision_stop.describe()}, sampled every "
        f"{config.safety_period * 1e3:g} ms; {config.repeats} repeat(s) per speed; controller "
        f"kp {config.robot.kp:g}, kd {config.robot.kd:g}.",
        "",
        "## Allowed speed per region (mm/s)",
        "",
        "Simulated: the largest swept speed at which every repeat, and every lower speed, stays "
        "inside the limits (in brackets: the interpolated speed where a limit is reached). ISO: "
        "`iso15066.allowed_speed`, quasi-static, m_R = M/2 + m_L. ISO (m_refl): the same formula "
        "with the plant's reflected mass at the contact (transient: reduced with m_H).",
        "",
    ]
    head = ["region"]
    for c in contacts:
        head += [f"sim {c.value}"]
    head += ["sim (both)", "ISO formula"] + [f"ISO m_refl {c.value}" for c in contacts] + [
        "paper", "m_refl kg"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for s in summaries:
        row = [s.region.value]
        for c in contacts:
            cross = s.crossing[c]
            row.append(_mm(s.allowed[c]) + (f" ({cross * 1000:.0f})" if cross else ""))
        row += [_mm(s.allowed_overall), _mm(s.iso_speed)]
        row += [_mm(s.iso_speed_reflected[c]) for c in contacts]
        row += ["—" if s.paper_speed is None else _mm(s.paper_speed),
                " / ".join(f"{s.reflected_mass[c]:.2f}" for c in contacts)]
        lines.append("| " + " | ".join(row) + " |")
    for c in contacts:
        speeds = config.speeds()
        lines += ["", f"## {c.value}: peak force N / peak pressure N/cm^2 (worst repeat), "
                      "* = outside the limits", ""]
        head = ["region", "limits F / p"] + [f"{v * 1000:.0f}" for v in speeds]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for region in config.region_list():
            limits = limits_for(region, c, config.limits)
            row = [region.value, f"{limits.force:.0f} / {limits.pressure:.0f}"]
            for v in speeds:
                runs = [o for o in outcomes
                        if o.region is region and o.contact is c and o.speed == v]
                if not runs:
                    row.append("")
                    continue
                f = max(o.peak_force for o in runs)
                p = max(o.peak_pressure for o in runs)
                bad = not all(judge(o, config.limits).passed for o in runs)
                row.append(f"{f:.0f} / {p:.0f}" + ("*" if bad else ""))
            lines.append("| " + " | ".join(row) + " |")
    stops = [o for o in outcomes if o.stopped]
    lines += ["", f"{len(outcomes)} runs, {len(stops)} with the torque stop tripped; "
                  f"{sum(o.wall_time for o in outcomes):.0f} s of wall time."]
    return "\n".join(lines) + "\n"


def plot_sweep(config: ContactStudyConfig, outcomes: list[RunOutcome], path: Path) -> Path:
    """Peak force and pressure against speed per region (rows), with the Table A.2 limits."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    regions = config.region_list()
    fig, axes = plt.subplots(len(regions), 2, figsize=(10, 2.4 * len(regions) + 0.6),
                             squeeze=False, sharex=True)
    styles = {Contact.TRANSIENT: ("tab:blue", "o", "transient (towards the operator)"),
              Contact.QUASI_STATIC: ("tab:red", "s", "quasi-static (clamped on the table)")}
    for i, region in enumerate(regions):
        for j, (quantity, unit) in enumerate((("force", "N"), ("pressure", "N/cm$^2$"))):
            ax = axes[i][j]
            for contact in config.contact_list():
                color, marker, label = styles[contact]
                runs = [o for o in outcomes if o.region is region and o.contact is contact]
                speeds = sorted({o.speed for o in runs})
                values = [[getattr(o, f"peak_{quantity}") for o in runs if o.speed == v]
                          for v in speeds]
                mean = np.array([np.mean(v) for v in values])
                lo = mean - np.array([np.min(v) for v in values])
                hi = np.array([np.max(v) for v in values]) - mean
                ax.errorbar(np.array(speeds) * 1000, mean, yerr=[lo, hi], color=color,
                            marker=marker, ms=4, lw=1, capsize=2, label=label)
            limits = {c: getattr(limits_for(region, c, config.limits), quantity)
                      for c in config.contact_list()}
            for contact, limit in limits.items():
                shared = len(set(limits.values())) == 1
                ax.axhline(limit, color="black" if shared else styles[contact][0], ls="--", lw=1,
                           label="Table A.2 limit" if shared else f"limit ({contact.value})")
                if shared:
                    break
            ax.set_ylabel(f"{quantity} [{unit}]")
            ax.set_title(f"{region.title}: {quantity}", fontsize=9)
            ax.grid(True, alpha=0.3)
            ax.set_ylim(bottom=0)
    for ax in axes[-1]:
        ax.set_xlabel("commanded TCP speed [mm/s]")
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Peak contact force and pressure against the commanded speed (mean, min-max "
                 f"over {config.repeats} repeat(s)); dashed: Table A.2 limits ({config.limits})",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# --- the files ---

@dataclasses.dataclass
class StudyResult:
    outcomes: list[RunOutcome]
    summaries: list[RegionSummary]
    preset: speed_presets.SpeedPreset | None  # None unless every region of BodyRegion passed
    files: list[Path]


def write_results(config: ContactStudyConfig, outcomes: list[RunOutcome],
                  out_dir: str | Path) -> StudyResult:
    """The tables (markdown + JSON) and the plot of a sweep, and its preset (None unless the sweep
    covers all twelve regions and both experiments with a passing speed each)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summaries = summarize(config, outcomes)
    allowed = {s.region: s.allowed_overall for s in summaries}
    preset = None
    if (set(allowed) == set(BodyRegion) and all(v is not None for v in allowed.values())
            and len(config.contact_list()) == 2):
        preset = simulated_preset(allowed, source=(
            f"sims/contact_forces.py: the largest of the speeds {config.speeds_mm_s} mm/s at "
            f"which both contact experiments ({config.repeats} repeats each) stay inside Table "
            f"A.2 ({config.limits} limits), probe {config.probe_area_cm2:g} cm^2, "
            f"{config.collision_stop.describe()}"))
    files = []
    report = out_dir / "contact_forces.md"
    report.write_text(markdown_report(config, outcomes, summaries))
    data = out_dir / "contact_forces.json"
    data.write_text(json.dumps({
        "config": dataclasses.asdict(config),
        "summary": [s.to_json() for s in summaries],
        "preset": preset.to_json() if preset else None,
        "runs": [o.to_json() for o in outcomes]}, indent=1))
    files += [report, data, plot_sweep(config, outcomes, out_dir / "contact_forces.png")]
    return StudyResult(outcomes=outcomes, summaries=summaries, preset=preset, files=files)


def load_results(path: str | Path) -> tuple[ContactStudyConfig, list[RunOutcome]]:
    """The configuration and runs of a study's contact_forces.json (to re-render its tables)."""
    data = json.loads(Path(path).read_text())
    config = load_contact_study(scenario_text=yaml.safe_dump(data["config"]))
    return config, [RunOutcome.from_json(run) for run in data["runs"]]


# --- the threshold check ---

@dataclasses.dataclass
class CheckRow:
    region: BodyRegion
    contact: Contact
    cap: float  # m/s
    peak_force: float  # N, worst repeat
    peak_pressure: float  # N/cm^2, worst repeat
    force_limit: float
    pressure_limit: float
    passed: bool


@dataclasses.dataclass
class CheckReport:
    preset: speed_presets.SpeedPreset
    rows: list[CheckRow]
    # Why regions above the ISO formula speed were checked (--allow_above_iso); empty: none.
    allowance: list[str] = dataclasses.field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.rows)

    def format(self) -> str:
        lines = [f"Threshold check of speed preset {self.preset.name!r} ({self.preset.source})",
                 "", *self.allowance, *([""] if self.allowance else []),
                 f"{'region':<16}{'experiment':<14}{'cap mm/s':>9}{'F N':>8}{'F lim':>7}"
                 f"{'p N/cm2':>9}{'p lim':>7}  verdict"]
        for r in self.rows:
            lines.append(
                f"{r.region.value:<16}{r.contact.value:<14}{r.cap * 1000:>9.0f}"
                f"{r.peak_force:>8.1f}{r.force_limit:>7.0f}{r.peak_pressure:>9.1f}"
                f"{r.pressure_limit:>7.0f}  {'PASS' if r.passed else 'FAIL'}")
        failed = [r for r in self.rows if not r.passed]
        lines += ["", "PASS: every contact at its cap is inside Table A.2" if not failed else
                  f"FAIL: {len(failed)} of {len(self.rows)} contacts exceed Table A.2"]
        return "\n".join(lines)




def check_rows(config: ContactStudyConfig, caps: dict[BodyRegion, float],
               outcomes: list[RunOutcome]) -> list[CheckRow]:
    """One row per configured experiment and region: the worst peaks of its runs at its cap
    (m/s) against Table A.2; it passes only if every run does."""
    rows = []
    for contact in config.contact_list():
        for region in config.region_list():
            runs = [o for o in outcomes if o.region is region and o.contact is contact]
            limits = limits_for(region, contact, config.limits)
            rows.append(CheckRow(
                region=region, contact=contact, cap=caps[region],
                peak_force=max(o.peak_force for o in runs),
                peak_pressure=max(o.peak_pressure for o in runs),
                force_limit=limits.force, pressure_limit=limits.pressure,
                passed=all(judge(o, config.limits).passed for o in runs)))
    return rows
