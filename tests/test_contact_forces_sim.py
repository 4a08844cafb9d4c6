"""sims/contact_forces.py: the quick study, and the threshold check of speed-cap presets
(hrsf_drake.diagrams.contact_study_runs.check)."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT, load_sim
from hrsf_drake import iso_speed_gate, speed_presets
from hrsf_drake.body_regions import BodyRegion as R
from hrsf_drake.contact_study import load_contact_study
from hrsf_drake.diagrams.contact_study_runs import check
from hrsf_drake.iso15066 import Contact, iiwa_pfl_robot

SCRIPT = ROOT / "sims" / "contact_forces.py"


@pytest.fixture(scope="module")
def contact_forces():
    return load_sim("contact_forces")


def test_quick_study_writes_the_table_and_plot(contact_forces, tmp_path, capsys):
    assert contact_forces.main(["--quick", "--quiet", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "contact_forces.md").read_text()
    for region in ("chest", "lower_legs"):
        assert f"| {region} |" in report
    assert "ISO formula" in report and "paper" in report
    data = json.loads((tmp_path / "contact_forces.json").read_text())
    runs = data["runs"]
    # 2 regions x 2 experiments x 2 speeds x 1 repeat, each a real contact at the commanded speed.
    assert len(runs) == 8
    assert {(r["region"], r["contact"], r["speed"]) for r in runs} == {
        (region, contact, speed) for region in ("chest", "lower_legs")
        for contact in ("transient", "quasi_static") for speed in (0.1, 0.3)}
    for run in runs:
        assert run["approach_speed"] == pytest.approx(run["speed"], rel=0.01)
        assert run["peak_force"] > 5.0 and run["pressure_measured"]
    # Faster is harder, per region and experiment.
    for region in ("chest", "lower_legs"):
        for contact in ("transient", "quasi_static"):
            slow, fast = (next(r["peak_force"] for r in runs if r["region"] == region
                               and r["contact"] == contact and r["speed"] == v)
                          for v in (0.1, 0.3))
            assert fast > slow
    summary = {s["region"]: s for s in data["summary"]}
    assert summary["lower_legs"]["paper_m_per_s"] == 0.05
    # The 75 kg lower leg hit at 300 mm/s is over its 130 N, so 100 mm/s is its quick answer.
    assert summary["lower_legs"]["allowed_m_per_s"]["transient"] == 0.1
    assert data["preset"] is None  # two regions do not make a preset
    assert (tmp_path / "contact_forces.png").stat().st_size > 10_000
    assert "Allowed speed per region" in capsys.readouterr().out
    # The tables re-render from the JSON alone.
    again = tmp_path / "again"
    assert contact_forces.main(["--from-json", str(tmp_path / "contact_forces.json"),
                                "--out", str(again)]) == 0
    assert (again / "contact_forces.md").read_text() == report


def test_check_of_the_simulated_preset_passes():
    preset = speed_presets.preset_by_name("simulated")
    # The hand (the lightest region, the shortest contact) in both experiments, the nominal run:
    # the same run as the study's at that speed.
    config = load_contact_study(scenario_text="{regions: [hands], repeats: 1}")
    report = check(preset=preset, config=config)
    assert report.passed, report.format()
    assert [(r.region, r.contact) for r in report.rows] == [
        (R.HANDS, Contact.TRANSIENT), (R.HANDS, Contact.QUASI_STATIC)]
    for row in report.rows:
        assert row.cap == preset.speed(row.region)
        assert 0 < row.peak_force <= row.force_limit
        assert 0 < row.peak_pressure <= row.pressure_limit


def _preset_with_cap(tmp_path, region, cap):
    data = speed_presets.paper_preset().to_json()
    data["name"] = "too_fast"
    data["speeds_m_per_s"][region.value] = cap
    path = tmp_path / "too_fast.json"
    path.write_text(json.dumps(data))
    return path


def test_check_fails_a_cap_above_the_limit(tmp_path):
    # The face's quasi-static limit is 65 N. Clamping it at 125 mm/s, below the ISO formula's
    # 139 mm/s, gives more: the robot overtravels into it while its collision stop detects and
    # brakes (the formula has no stop and no drive pushing on).
    path = _preset_with_cap(tmp_path, R.FACE, 0.125)
    config = load_contact_study(scenario_text="{regions: [face], experiments: [quasi_static], "
                                              "repeats: 1}")
    report = check(preset=speed_presets.preset_by_name(str(path)), config=config)
    assert not report.passed
    (row,) = report.rows
    assert row.cap == 0.125 and row.peak_force > row.force_limit == 65
    assert "FAIL" in report.format()


def test_check_command_line_exits_non_zero_on_fail(tmp_path):
    path = _preset_with_cap(tmp_path, R.FACE, 0.125)
    text = "{regions: [face], experiments: [quasi_static], repeats: 1}"
    result = subprocess.run(
        [sys.executable, str(SCRIPT), "--check", str(path), "--scenario_text", text, "--quiet"],
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 1, result.stderr
    assert "FAIL" in result.stdout and "face" in result.stdout
    bad = subprocess.run([sys.executable, str(SCRIPT), "--check", "fastest", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown speed preset" in bad.stderr


def _preset_above_iso(tmp_path):
    # The preset of the earlier, idealized stop: 500 mm/s for the chest (ISO formula 285 mm/s).
    data = speed_presets.paper_preset().to_json()
    data.update(name="above_iso", source="the earlier study's idealized stop")
    data["speeds_m_per_s"].update(chest=0.5, thighs=0.5)
    path = tmp_path / "above_iso.json"
    path.write_text(json.dumps(data))
    return path


def test_check_refuses_a_preset_above_the_iso_formula(tmp_path):
    path = _preset_above_iso(tmp_path)
    config = load_contact_study(scenario_text="{regions: [chest], repeats: 1}")
    with pytest.raises(iso_speed_gate.AboveIsoError) as error:
        check(preset=speed_presets.preset_by_name(str(path)), config=config)
    # Every region above it is named with both speeds, even one the configuration does not sweep.
    assert "chest 500 mm/s > ISO 285 mm/s" in str(error.value)
    assert "thighs 500 mm/s > ISO 354 mm/s" in str(error.value)
    assert "hands" not in str(error.value)
    result = subprocess.run([sys.executable, str(SCRIPT), "--check", str(path), "--quiet"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2 and "chest 500 mm/s > ISO 285 mm/s" in result.stderr
    assert "--allow_above_iso" in result.stderr and "FAIL" not in result.stdout


def test_check_above_the_iso_formula_when_allowed_says_why(tmp_path):
    data = json.loads(_preset_above_iso(tmp_path).read_text())
    data["speeds_m_per_s"]["chest"] = 0.3
    path = tmp_path / "chest_300.json"
    path.write_text(json.dumps(data))
    text = "{regions: [chest], experiments: [quasi_static], repeats: 1}"
    result = subprocess.run(
        [sys.executable, str(SCRIPT), "--check", str(path), "--allow-above-iso", "--quiet",
         "--scenario_text", text], capture_output=True, text=True, timeout=300)
    out = result.stdout
    assert "--allow_above_iso: 2 region(s)" in out, result.stderr
    chest = next(line for line in out.splitlines() if line.startswith("- chest"))
    assert "300 mm/s, 1.05x the ISO 285 mm/s" in chest and "reflected mass" in chest
    assert any(line.startswith("- thighs") for line in out.splitlines())
    assert "collision stop 20 Nm" in out and "idealized stop" in out
    # Allowed to be checked is not passed: the clamped chest at 300 mm/s is over its 140 N.
    assert result.returncode == 1 and "FAIL" in out


def test_the_simulated_preset_is_within_the_iso_formula():
    preset = speed_presets.preset_by_name("simulated")
    robot = iiwa_pfl_robot()
    assert iso_speed_gate.regions_above_iso(preset, robot) == []
    assert "collision stop 20 Nm" in preset.source and "10 ms first-order filter" in preset.source
    assert iso_speed_gate.regions_above_iso(speed_presets.paper_preset(), robot) == []
    assert iso_speed_gate.regions_above_iso(speed_presets.iso_preset(robot), robot) == []
