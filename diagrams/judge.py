"""The approach-independent judge of a screwing run: the judgement of a finished run's log (its recorder
and log: diagrams/truth_monitors.py)."""

from __future__ import annotations

import math

import numpy as np

from hrsf_drake import timing
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.contact_classes import ContactVerdict, judge_contact
from hrsf_drake.judge import JudgeReport, judge_run
from hrsf_drake.safety_methods import SafetyMethod
from hrsf_drake.scenario import Scenario
from hrsf_drake.speed_presets import SpeedPreset
from hrsf_drake.diagrams.truth_monitors import JUDGE_LOG


def robot_uncertainty(scenario: Scenario) -> float:
    """Z_r (m): the norm of the scenario's per-axis robot uncertainty."""
    return float(np.linalg.norm(scenario.safety.robot_uncertainty))


def declared_reaction(method: SafetyMethod, scenario: Scenario) -> float:
    """The reaction time (s) the cell's data sheets declare for `method` (the judge's Rule C): the
    sensor's worst case (a perception method's t_Lat-Max from its preset table, t_Adj included; the
    laser scanner's response time plus t_Adj), two safety-PLC cycles, and the robot's braking time
    from full speed, 1 / the time scaler's path acceleration bound. Read from the scenario and the
    preset tables, never from the approach's Diagram."""
    from hrsf_drake.diagrams.approaches import approach_of  # its data sheet, not its Diagram

    return timing.declared_reaction(
        approach_of(method).declared_sensing(method, scenario),
        control_period=scenario.safety.control_period,
        max_path_acceleration=scenario.time_scaler.max_path_acceleration)


def judge_logged_run(logs: dict, scenario: Scenario, preset: SpeedPreset,
                     reaction_time: float | None = None,
                     contact_verdicts: list[ContactVerdict] | None = None) -> JudgeReport:
    """The judge's report on a run's logs (name -> (times, values)), with the scenario's Z_r and
    judge parameters and the preset's z_dot_max per region (the worker's closing speed averaged over
    its motion's sample period, on which its true motion is a staircase). With a physical worker,
    each region's contacts are those of `contact_verdicts` (`judge_contact_events` of the
    ContactMonitor's events: who caused it, its peak against Table A.2, the robot's hold) instead
    of those the distance log shows."""
    times, samples = logs[JUDGE_LOG]
    z_max = np.array([preset.speed(region) for region in BodyRegion])
    config = scenario.judge
    report = judge_run(times, samples, z_max, z_r=robot_uncertainty(scenario),
                       speed_tolerance=config.speed_tolerance, gate=config.gate,
                       speed_window=scenario.human.sample_period, reaction_time=reaction_time)
    if contact_verdicts is not None:
        for region in BodyRegion:
            mine = [v for v in contact_verdicts if v.event.region is region]
            judged = report.regions[region.value]
            judged.contacts = len(mine)
            judged.pfl_violations = sum(v.violation for v in mine)
            judged.worker_caused_contacts = sum(v.worker_caused for v in mine)
            judged.skull_contacts = sum(v.skull for v in mine)
    return report


def judge_contact_events(contact_events, preset: SpeedPreset, scenario: Scenario, *,
                         end_time: float) -> list[ContactVerdict]:
    """Every recorded contact judged (`contact_classes.judge_contact`) with the region's
    z_dot_max and the judge's speed tolerance."""
    return [judge_contact(event, preset.speed(event.region),
                          speed_tolerance=scenario.judge.speed_tolerance, end_time=end_time)
            for event in contact_events]


def min_margin(reports) -> float | None:
    """The smallest margin (m) over several reports, or None if none judged a sample."""
    margins = [r.worst()[0] for r in reports]
    margins = [m for m in margins if math.isfinite(m)]
    return min(margins) if margins else None


def judge_totals(reports) -> dict:
    """The judge's counts summed over several runs' reports, for summary.json and the table:
    violations (intervals), violation_samples, pfl_violations, skull_contacts,
    worker_caused_contacts, contacts and min_margin_m (None where no sample was judged)."""
    names = ("violations", "violation_samples", "pfl_violations", "skull_contacts",
             "worker_caused_contacts", "contacts")
    result = {name: sum(r.total(name) for r in reports) for name in names}
    result["min_margin_m"] = min_margin(reports)
    return result
