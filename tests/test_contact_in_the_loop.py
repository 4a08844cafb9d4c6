"""Contact in the loop: the physical worker in the screwing Diagram, its contacts measured."""

import json

import numpy as np
import pytest

from conftest import ROOT, load_sim
from hrsf_drake.diagrams.hrsf_screwing import prepare_study
from hrsf_drake.diagrams.screwing_runs import simulate_screwing
from hrsf_drake.diagrams.approaches import parse_method
from hrsf_drake.scenario import load_scenario


@pytest.fixture(scope="module")
def contact_run():
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="contact",
                             scenario_text="{simulation: {max_time: 4.0}}")
    return simulate_screwing(prepare_study(scenario), parse_method("safety_off"), seed=0)


def test_contacts_are_measured_and_reported(contact_run):
    peaks = contact_run.contact_peaks
    assert peaks is not None and len(peaks) == 12
    touched = {r for r, c in contact_run.monitor.counts.items() if c.contacts > 0}
    assert touched, "the scenario is meant to produce contacts"
    measured = {r for r, p in peaks.items() if p["peak_force"] > 0}
    # Every region the ground-truth monitor saw in contact has a measured force, with its time.
    assert touched <= measured
    for region in measured:
        assert np.isfinite(peaks[region]["peak_force_time"])
    # Contacts at full speed trip the robot's 20 Nm collision stop.
    assert contact_run.collision_stop_time is not None
    assert not contact_run.finished


def test_the_kinematic_worker_reports_no_forces():
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="quick",
                             scenario_text="{simulation: {max_time: 1.0}}")
    run = simulate_screwing(prepare_study(scenario), parse_method("no_safety"), seed=0)
    assert run.contact_peaks is None and run.collision_stop_time is None


def test_summary_json_reports_each_contact_with_its_verdict(contact_run):
    screwing = load_sim("screwing")
    scenario = load_scenario(filename=ROOT / "sims" / "scenarios.yaml", scenario_name="contact",
                             scenario_text="{simulation: {max_time: 4.0}}")
    result = screwing.StudyResult("contact", [screwing.MethodSummary(contact_run.method,
                                                                     [contact_run])], [], 0.0)
    summary = json.loads(json.dumps(screwing.summary_json(result, prepare_study(scenario))))
    (method,) = summary["methods"]
    rows = method["runs"][0]["contacts"]
    assert len(rows) == len(contact_run.contact_verdicts) == method["contacts"]["contacts"] > 0
    for row, verdict in zip(rows, contact_run.contact_verdicts):
        assert row["region"] == verdict.event.region.value
        assert row["contact_class"] == verdict.event.contact_class
        assert row["violation"] == verdict.violation and row["reasons"] == list(verdict.reasons)
        assert row["robot_speed"] == pytest.approx(verdict.event.robot_speed)
    assert sum(r["violation"] for r in rows) == method["contacts"]["pfl_violations"]
