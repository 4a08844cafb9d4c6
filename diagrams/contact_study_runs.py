"""Simulating the contact study: plan each experiment's line, build its Diagrams once, run them.

The study (`hrsf_drake.contact_study`, run by `sims/contact_forces.py`) is the paper's two contact
experiments for each body region at a sweep of Cartesian speeds, repeated. `plan_experiment` plans
an experiment's TCP line and each region's contact point on it; `ExperimentDiagrams` builds the
Diagram of each experiment, region and time step (`diagrams.contact_experiment`) once;
`simulate_run` runs one contact to its end and reads the monitor's peaks (`RunOutcome`); `sweep`
runs the configured regions, experiments, speeds and repeats, `check` a speed-cap preset's caps,
and `convergence` the peaks against the time step. The tables, plot and check report are
`hrsf_drake.contact_study_report`'s.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from hrsf_drake import (
    cell_model, contact_experiment as cx, iso_speed_gate, line_path, speed_presets)
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_run_log import RunLog
from hrsf_drake.contact_study import (
    MAX_SPEED, ContactStudyConfig, RunOutcome, iso_speed_for_mass, judge, run_key,
    run_perturbation, time_step_for)
from hrsf_drake.contact_study_report import CheckReport, check_rows
from hrsf_drake.diagrams.contact_experiment import (
    ContactExperimentDiagram, approach_distance, build_contact_experiment, prepare_run)
from hrsf_drake.iso15066 import Contact, iiwa_pfl_robot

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


# --- the threshold check ---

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
    rows = check_rows(config, {region: v for region, (v,) in caps.items()}, outcomes)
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
                             f" (x{factor:g}): F {o.peak_force:7.2f} N "
                             f"({row['force_deviation']:+.1%})"
                             f"  p {o.peak_pressure:6.2f} ({row['pressure_deviation']:+.1%})")
    return rows
