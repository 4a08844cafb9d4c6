"""sims/screwing.py: the main job, in its --quick mode, its outputs, and its errors."""

import csv
import io
import json
import shutil
import subprocess
import sys
from contextlib import redirect_stdout

import pytest

from conftest import ROOT, load_sim
from hrsf_drake.diagrams.hrsf_screwing import prepare_study
from hrsf_drake.diagrams.nominal_screwing import simulate_nominal
from hrsf_drake.metrics import measure_cycle_time
from hrsf_drake.diagrams.approaches import DEFAULT_METHODS
from hrsf_drake.scenario import load_scenario

SCENARIOS = ROOT / "sims" / "scenarios.yaml"
PAPER_COLUMNS = ["time"] + [f"q{i}" for i in range(1, 8)] + [f"q{i}d" for i in range(1, 8)] + [
    "separation_distance"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("screwing")
    screwing = load_sim("screwing")
    stdout = io.StringIO()
    with redirect_stdout(stdout):
        code = screwing.main(["--quick", "--out", str(out), "--no-progress"])
    return code, stdout.getvalue(), out


def test_quick_run_prints_the_cycle_table(quick_run):
    code, text, _ = quick_run
    assert code == 0, text
    for title in ("Human Body Recognition", "Human Body Segmentation", "Human Pose Estimation",
                  "Human Body Part Segmentation", "Laser Scanner", "No Additional Safety System",
                  "Human Absent (physical limit)"):
        assert title in text
    assert "vs laser" in text and "violations" in text
    assert "judge" in text and "0 / 0" in text
    # and beside the paper's Table cycle, from the summary.json it wrote
    assert "(measured - paper) / paper" in text and "26.98 ± 0.59 (Laser Scanner)" in text
    assert "| Human Absent (physical limit) | human_absent |" in text


def test_quick_run_writes_summary_csvs_plots_and_the_diagram(quick_run):
    _, _, out = quick_run
    summary = json.loads((out / "summary.json").read_text())
    assert [m["method"] for m in summary["methods"]] == list(DEFAULT_METHODS)
    times = {m["method"]: m["cycle_time_mean_s"] for m in summary["methods"]}
    # No safety system runs the whole path at the most restrictive speed: the slowest; without a
    # worker the robot runs at full speed: the physical limit, the nominal path's time (and the
    # time scaler's ramp from rest, the controller's lag: 0.1 s in 2.9 s).
    assert times["no_safety"] == max(times.values())
    assert times["human_absent"] == min(times.values())
    assert times["human_absent"] == pytest.approx(summary["nominal_path_duration_s"], rel=0.05)
    ratios = {m["method"]: m["ratio_to_human_absent"] for m in summary["methods"]}
    assert ratios["human_absent"] == 1.0
    assert ratios["no_safety"] == pytest.approx(times["no_safety"] / times["human_absent"])
    for method in summary["methods"]:
        assert method["complete"]
        assert method["safety_monitor"]["violations"] == 0
        assert method["safety_monitor"]["unsafe_contacts"] == 0
        judge = method["judge"]
        assert {"violations", "violation_samples", "pfl_violations", "skull_contacts",
                "worker_caused_contacts", "min_margin_m"} <= set(judge)
        assert judge["violations"] == judge["violation_samples"] == judge["pfl_violations"] == 0
        run_csv = out / "runs" / f"{method['method']}_seed0.csv"
        with run_csv.open() as f:
            rows = list(csv.DictReader(f))
        assert list(rows[0])[:len(PAPER_COLUMNS)] == PAPER_COLUMNS
        assert {"speed_cap", "limiting_region", "phase"} <= set(rows[0])
        if method["method"].startswith("oracle_"):  # why the cap is what it is, every sample
            dominant = {r["term_dominant"] for r in rows}
            assert dominant - {""} and dominant <= {"", "s_h", "s_r", "s_s", "c", "z_d", "z_r"}
            assert any(float(r["term_separation"]) < float(r["term_s_p"]) for r in rows)
        if method["method"] == "human_absent":  # nobody enters: never closer than 28 m
            assert {r["phase"] for r in rows} == {"coexistence"}
            assert min(float(r["true_separation"]) for r in rows) > 28.0
        else:
            assert {r["phase"] for r in rows} >= {"coexistence", "collaboration"}
        assert (out / "plots" / f"{method['method']}.png").stat().st_size > 10_000
    assert (out / "diagram.dot").read_text().startswith("digraph")
    if shutil.which("dot"):
        assert (out / "diagram.svg").is_file()


def test_nominal_diagram_follows_the_planned_timing():
    """The first Diagram (no worker, no safety logic) still tracks the nominal trajectory."""
    scenario = load_scenario(filename=SCENARIOS, scenario_name="quick")
    setup = prepare_study(scenario)
    run = simulate_nominal(scenario, setup.path, setup.path.nominal_duration + 0.5)
    cycle = measure_cycle_time(run.times, run.q, setup.path.home)
    assert cycle.returned_home
    assert cycle.duration == pytest.approx(setup.path.nominal_duration, abs=0.1)


def test_command_line_reports_bad_input():
    script = str(ROOT / "sims" / "screwing.py")
    for args, message in (
            (["--quick", "--scenario_text", "{path: {dwel: 1}}"], "path.dwel: unknown field"),
            (["--quick", "--methods", "telepathy"], "unknown safety method 'telepathy'"),
            (["--scenario_name", "nope"], "no scenario named 'nope'")):
        proc = subprocess.run([sys.executable, script, *args], capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 2, proc.stderr
        assert message in proc.stderr
