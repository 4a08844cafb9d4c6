"""sims/screwing.py runs, in its quick scenario, from `run()` and from the command line."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, load_sim
from hrsf_drake.scenario import load_scenario

SCENARIOS = ROOT / "sims" / "scenarios.yaml"


def test_run_quick_scenario_measures_the_cycle(tmp_path):
    screwing = load_sim("screwing")
    scenario = load_scenario(filename=SCENARIOS, scenario_name="quick")
    result = screwing.run(scenario=scenario, graphviz=tmp_path / "diagram.dot")
    assert result.cycle.returned_home
    # The measured cycle matches the planned one to within the controller's settling.
    assert result.cycle.duration == pytest.approx(result.nominal_duration, abs=0.1)
    assert result.max_tracking_error < 2e-3
    assert (tmp_path / "diagram.dot").read_text().startswith("digraph")
    if shutil.which("dot"):
        assert (tmp_path / "diagram.svg").is_file()


def test_command_line_reports_bad_scenarios():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "sims" / "screwing.py"), "--scenario_name", "quick",
         "--scenario_text", "{path: {dwel: 1}}"],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "path.dwel: unknown field" in proc.stderr
