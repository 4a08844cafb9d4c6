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

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from hrsf_drake import (
    cell_model, contact_experiment as cx, iso15066, iso_speed_gate, line_path, speed_presets)
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.config_loading import ConfigError, add_scenario_arguments, chosen_scenario_name
from hrsf_drake.contact_study import (
    MAX_SPEED, ContactStudyConfig, RunOutcome, crossing_speed, iso_speed_for_mass, judge,
    largest_passing_speed, limits_for, load_contact_study, run_key, run_perturbation,
    simulated_preset, time_step_for)
from hrsf_drake.contact_run_log import RunLog
from hrsf_drake.diagrams.contact_experiment import (
    ContactExperimentDiagram, approach_distance, build_contact_experiment, prepare_run)
from hrsf_drake.iso15066 import Contact, iiwa_pfl_robot
from hrsf_drake.screwing_path import PathPlanningError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENARIO_FILE = Path(__file__).resolve().parent / "contact_forces.yaml"
DEFAULT_SCENARIO_NAME = "default"
QUICK_SCENARIO_NAME = "quick"
DEFAULT_OUT = ROOT / "out" / "contact_forces"
RUN_LOG_NAME = "runs.jsonl"
# The line extends this far (m) beyond the longest approach and the overtravel.
PATH_MARGIN = 0.005

Progress = Callable[[str], None]


# --- the experiments' geometry ---

@dataclasses.dataclass(frozen=True)
class ExperimentSetup:
    """One experiment: its TCP line (shared by all regions) and each region's contact point."""

    contact: Contact
    path: line_path.LinePath
    contact_points: dict[BodyRegion, np.ndarray]
    reflected_masses: dict[BodyRegion, float]  # kg, the robot's along the motion at the contact


def plan_experiment(config: ContactStudyConfig, contact: Contact) -> ExperimentSetup:
    """The line of one experiment, long enough for every region and every speed up to MAX_SPEED,
    and each region's contact point on it. It does not depend on which regions or speeds a run
    asks for, so that a check at a speed reproduces the sweep's run at that speed."""
    control_plant, _ = cell_model.make_control_plant()
    if contact is Contact.TRANSIENT:
        u = np.asarray(config.transient.direction, dtype=float)
        u = u / np.linalg.norm(u)
        points = {r: np.asarray(config.transient.contact_point, dtype=float) for r in BodyRegion}
        guess = config.transient.ik_guess
    else:
        u = np.array([0.0, 0.0, -1.0])
        top = cx.table_top_height()
        x, y = config.quasi_static.table_point
        points = {r: np.array([x, y, top + cx.specimen_thickness(r)]) for r in BodyRegion}
        guess = config.quasi_static.ik_guess
    pre = approach_distance(config, MAX_SPEED, start_phase=1.0) + PATH_MARGIN
    s_values = {r: float(np.dot(p, u)) for r, p in points.items()}
    first = min(s_values, key=s_values.get)
    last = max(s_values, key=s_values.get)
    p_start = points[first] - pre * u
    length = s_values[last] - s_values[first] + pre + config.overtravel + PATH_MARGIN
    path = line_path.plan_line_path(control_plant, p_start=p_start, direction=u, length=length,
                                    q_guess=guess, name=f"{contact.value}_line")
    context = control_plant.CreateDefaultContext()
    masses = {}
    for region, p in points.items():
        control_plant.SetPositions(context, path.q(path.s_of_point(p)))
        masses[region] = line_path.reflected_mass(control_plant, context, u)
    return ExperimentSetup(contact=contact, path=path, contact_points=points,
                           reflected_masses=masses)


# --- one run ---

class ExperimentDiagrams:
    """Builds the Diagram of each (experiment, region, time step) once and hands it out again:
    runs differ only in their contexts (`prepare_run`). Rebuilding per run would also leak
    memory: pydrake 1.51 never frees a Diagram that holds Python LeafSystems (drake issue 22515),
    some 30 MB for a meshed specimen."""

    def __init__(self, config: ContactStudyConfig):
        self._config = config
        self._setups: dict[Contact, ExperimentSetup] = {}
        self._diagrams: dict[tuple, ContactExperimentDiagram] = {}

    def setup(self, contact: Contact) -> ExperimentSetup:
        if contact not in self._setups:
            self._setups[contact] = plan_experiment(self._config, contact)
        return self._setups[contact]

    def time_step(self, contact: Contact, region: BodyRegion) -> float:
        return time_step_for(self._config, region, contact,
                             self.setup(contact).reflected_masses[region])

    def diagram(self, contact: Contact, region: BodyRegion,
                time_step: float | None = None) -> ContactExperimentDiagram:
        h = self.time_step(contact, region) if time_step is None else time_step
        key = (contact, region, h)
        if key not in self._diagrams:
            setup = self.setup(contact)
            self._diagrams[key] = build_contact_experiment(
                self._config, setup.path, region=region, contact=contact, time_step=h,
                p_WC=setup.contact_points[region])
        return self._diagrams[key]


def simulate_run(config: ContactStudyConfig, experiments: ExperimentDiagrams, contact: Contact,
                 region: BodyRegion, speed: float, repeat: int = 0, *,
                 time_step: float | None = None) -> RunOutcome:
    """Simulates one contact of `region` in experiment `contact` at `speed` (m/s) and returns
    what the monitor measured.

    Repeat 0 is the nominal run; others are perturbed (`contact_study.run_perturbation`). The time
    step follows `contact_study.time_step_for` unless `time_step` is given.
    """
    start = time.perf_counter()
    parts = experiments.diagram(contact, region, time_step)
    mass = experiments.setup(contact).reflected_masses[region]
    offset, phase = run_perturbation(config, region, contact, speed, repeat)
    diagram = parts.diagram
    root = diagram.CreateDefaultContext()
    timing = prepare_run(parts, root, config, speed=speed, lateral_offset=offset,
                         start_phase=phase)
    simulator = Simulator(diagram, root)
    plant = parts.robot.plant
    index = list(BodyRegion).index(region)
    monitor, stop = parts.monitor, parts.torque_stop
    force_port = monitor.GetOutputPort("contact_force")
    peak_time_port = monitor.GetOutputPort("peak_force_time")
    stop_time_port = stop.GetOutputPort("stop_time")
    t_motion_end = timing.profile.duration
    t_limit = timing.contact_time + config.max_contact_time
    tcp = plant.GetFrameByName(cell_model.TCP_FRAME)
    direction = parts.path.direction
    approach = {"speed": math.nan}

    def ended(context) -> bool:
        t = context.get_time()
        if t <= timing.contact_time:  # the TCP's speed along the line just before the contact
            plant_context = plant.GetMyContextFromRoot(context)
            approach["speed"] = float(tcp.CalcSpatialVelocityInWorld(plant_context).translational()
                                      @ direction)
        if t >= t_limit or t >= t_motion_end + config.settle_time:
            return True
        t_stop = stop_time_port.Eval(stop.GetMyContextFromRoot(context))[0]
        if not math.isnan(t_stop) and t >= t_stop + config.settle_time:
            return True
        if contact is Contact.TRANSIENT:
            monitor_context = monitor.GetMyContextFromRoot(context)
            t_peak = peak_time_port.Eval(monitor_context)[index]
            if (not math.isnan(t_peak) and t >= t_peak + config.settle_time
                    and force_port.Eval(monitor_context)[index] == 0.0):
                return True
        return False

    simulator.set_monitor(
        lambda context: EventStatus.ReachedTermination(diagram, "run over")
        if ended(context) else EventStatus.DidNothing())
    simulator.Initialize()
    simulator.AdvanceTo(t_limit + 1.0)

    monitor_context = monitor.GetMyContextFromRoot(root)
    stop_context = stop.GetMyContextFromRoot(root)

    def read(port_name):
        return float(monitor.GetOutputPort(port_name).Eval(monitor_context)[index])

    peak_force = read("peak_force")
    peak_pressure = read("peak_pressure")
    stop_time = float(stop_time_port.Eval(stop_context)[0])
    simulator.clear_monitor()
    return RunOutcome(
        region=region, contact=contact, speed=speed, repeat=repeat,
        peak_force=peak_force, peak_force_time=read("peak_force_time"),
        peak_pressure=peak_pressure, peak_pressure_time=read("peak_pressure_time"),
        pressure_measured=peak_pressure > 0.0 or peak_force == 0.0,
        stopped=not math.isnan(stop_time), stop_time=stop_time,
        peak_torque=float(np.max(stop.GetOutputPort("peak_torque").Eval(stop_context))),
        contact_time=timing.contact_time, approach_speed=approach["speed"],
        time_step=parts.time_step, reflected_mass=mass,
        lateral_offset=float(np.linalg.norm(offset)), wall_time=time.perf_counter() - start)


# --- the study ---

def sweep(config: ContactStudyConfig, *, speeds: dict[BodyRegion, list[float]] | None = None,
          experiments: ExperimentDiagrams | None = None, log: RunLog | None = None,
          progress: Progress | None = None) -> list[RunOutcome]:
    """Every configured region, experiment, speed (`config.speeds()` or `speeds[region]`) and
    repeat (above the first failing speed none, with `config.stop_at_first_failure`). Each run is
    appended to `log`; a run the log already has is taken from it."""
    outcomes = []
    experiments = experiments or ExperimentDiagrams(config)
    for contact in config.contact_list():
        for region in config.region_list():
            failed = False
            for speed in (speeds[region] if speeds else config.speeds()):
                if failed and config.stop_at_first_failure:
                    break
                for repeat in range(config.repeats):
                    outcome = (log.get(run_key(region, contact, speed, repeat))
                               if log is not None else None)
                    logged = outcome is not None
                    if not logged:
                        outcome = simulate_run(config, experiments, contact, region, speed,
                                               repeat)
                        if log is not None:
                            log.append(outcome)
                    outcomes.append(outcome)
                    verdict = judge(outcome, config.limits)
                    failed = failed or not verdict.passed
                    if progress:
                        progress(
                            f"{contact.value:12s} {region.value:15s} {speed * 1000:5.0f} mm/s "
                            f"#{repeat}: F {outcome.peak_force:7.1f} N  p "
                            f"{outcome.peak_pressure:6.1f} N/cm2  "
                            f"{'stop' if outcome.stopped else 'no stop':7s} "
                            f"{'PASS' if verdict.passed else 'FAIL'}  "
                            f"(h {outcome.time_step * 1e3:.3f} ms, {outcome.wall_time:.1f} s"
                            f"{', from the log' if logged else ''})")
    return outcomes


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


@dataclasses.dataclass
class StudyResult:
    outcomes: list[RunOutcome]
    summaries: list[RegionSummary]
    preset: speed_presets.SpeedPreset | None  # None unless every region of BodyRegion passed
    files: list[Path]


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


def check(*, preset: speed_presets.SpeedPreset, config: ContactStudyConfig,
          allow_above_iso: bool = False, progress: Progress | None = None) -> CheckReport:
    """Simulates each configured region and experiment at the preset's cap for that region
    (`config.repeats` repeats) and judges the worst peaks against Table A.2.

    A preset above the ISO formula speed for some region (of all twelve) is refused
    (`iso_speed_gate.AboveIsoError`, naming the regions and both speeds) unless
    `allow_above_iso`; then the report says why each such region is checked above it."""
    robot = iiwa_pfl_robot(config.probe_area_cm2)
    above = iso_speed_gate.refuse_above_iso(preset, robot, allow=allow_above_iso)
    caps = {region: [preset.speed(region)] for region in config.region_list()}
    too_fast = {r.value: v for r, (v,) in caps.items() if v > MAX_SPEED}
    if too_fast:
        raise ValueError(f"caps above the study's {MAX_SPEED} m/s cannot be simulated: {too_fast}")
    experiments = ExperimentDiagrams(config)
    reflected_iso = {a.region: {c: iso_speed_for_mass(
        config, a.region, c, experiments.setup(c).reflected_masses[a.region])
        for c in config.contact_list()} for a in above}
    allowance = iso_speed_gate.allowance_lines(preset, above, robot, reflected_iso=reflected_iso,
                                               stop=config.collision_stop.describe())
    outcomes = sweep(config, speeds=caps, experiments=experiments, progress=progress)
    rows = []
    for contact in config.contact_list():
        for region in config.region_list():
            runs = [o for o in outcomes if o.region is region and o.contact is contact]
            limits = limits_for(region, contact, config.limits)
            rows.append(CheckRow(
                region=region, contact=contact, cap=caps[region][0],
                peak_force=max(o.peak_force for o in runs),
                peak_pressure=max(o.peak_pressure for o in runs),
                force_limit=limits.force, pressure_limit=limits.pressure,
                passed=all(judge(o, config.limits).passed for o in runs)))
    return CheckReport(preset=preset, rows=rows, allowance=allowance)


# --- convergence ---

def convergence(*, config: ContactStudyConfig, speed: float, factors=(4.0, 2.0, 1.0, 0.5),
                progress: Progress | None = None) -> list[dict]:
    """The nominal run of each configured region and experiment at `speed` with the time step of
    the rule times each factor; the deviations are against the smallest step."""
    rows = []
    experiments = ExperimentDiagrams(config)
    for contact in config.contact_list():
        for region in config.region_list():
            h_rule = experiments.time_step(contact, region)
            results = []
            for factor in factors:
                outcome = simulate_run(config, experiments, contact, region, speed, 0,
                                       time_step=h_rule * factor)
                results.append((factor, outcome))
            ref = min(results, key=lambda fo: fo[0])[1]
            for factor, o in results:
                row = {"region": region.value, "contact": contact.value, "speed": speed,
                       "factor": factor, "time_step": o.time_step, "peak_force": o.peak_force,
                       "peak_pressure": o.peak_pressure,
                       "force_deviation": o.peak_force / ref.peak_force - 1.0,
                       "pressure_deviation": o.peak_pressure / ref.peak_pressure - 1.0}
                rows.append(row)
                if progress:
                    progress(f"{contact.value:12s} {region.value:15s} h {o.time_step * 1e3:.4f} ms"
                             f" (x{factor:g}): F {o.peak_force:7.2f} N ({row['force_deviation']:+.1%})"
                             f"  p {o.peak_pressure:6.2f} ({row['pressure_deviation']:+.1%})")
    return rows


# --- the command line ---

def _preset_from_argument(text: str) -> speed_presets.SpeedPreset:
    return speed_presets.preset_by_name(text)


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
    parser.add_argument("--from-json", metavar="FILE",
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
            report = check(preset=_preset_from_argument(args.check), config=config,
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
