"""sims/paper_tables.py: every table of the paper from this project's measurement files.

It runs on small inputs (a synthetic accuracy report, the quick contact study, a trimmed screwing
summary, copies of the committed latency and speed files with a value changed) and each table must
show the input's numbers; a missing or malformed input fails with exit 2 naming the file; the
paper's numbers in sims/results/paper_reference.yaml (and those hrsf_drake holds) match the .tex.
"""

import json
import math
import re
import shutil

import pytest
import yaml

from conftest import ROOT, load_sim
from hrsf_drake import ssm
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.paper_tables import load_paper_reference
from hrsf_drake.perception import evaluation
from hrsf_drake.perception.methods import PAPER_METHODS, PAPER_PRESETS, Method
from hrsf_drake.speed_presets import PAPER_TABLE_MM_S

paper_tables = load_sim("paper_tables")
DATA = ROOT / "tests" / "data" / "paper_tables"
REFERENCE = ROOT / "sims" / "results" / "paper_reference.yaml"
TEX = next((p for p in (ROOT / "shared", ROOT.parent / "shared")
            if (p / "reference" / "hrsf_paper.tex").is_file()), None)


def _accuracy_report(scale: float = 1.0) -> dict:
    """An accuracy study's report of a few known errors per method, posture and distance."""
    comparisons = []
    for method in Method:
        targets = ([BodyRegion.HANDS.value, BodyRegion.CHEST.value] if method.per_region
                   else [evaluation.WHOLE_BODY])
        for target in targets:
            for category in ("standing", "sitting", "dynamic"):
                for distance in (1.5, 4.5):
                    for k in (1, 2):
                        error = tuple(scale * k * d * 0.01 * distance for d in (1, 2, 3))
                        comparisons.append(evaluation.Comparison(
                            method.value, target, category, category, distance, False, error, 0.0))
            comparisons.append(evaluation.Comparison(
                method.value, target, "standing", "standing", 2.5, True, (math.nan,) * 3,
                math.nan))
    return evaluation.accuracy_report(comparisons)


@pytest.fixture
def inputs(tmp_path):
    """Small input files (copies that a test may change) and the output folder."""
    files = {"paper": REFERENCE, "latency": ROOT / "models" / "perception" / "latency.json",
             "speeds": ROOT / "models" / "presets" / "simulated_speeds.json",
             "contact": DATA / "contact_forces.json", "cycle": DATA / "cycle_summary.json"}
    paths = {}
    for name, source in files.items():
        paths[name] = tmp_path / f"{name}{source.suffix}"
        shutil.copy(source, paths[name])
    paths["accuracy"] = tmp_path / "accuracy.json"
    paths["accuracy"].write_text(json.dumps({"seed": 7, "frames_per_cell": 2, "frames": 12,
                                             "bins": [[1, 2], [4, 5]],
                                             "report": _accuracy_report()}))
    return paths


def _edit(path, change):
    """Applies `change` to the data of a JSON or YAML file."""
    load, dump = (yaml.safe_load, yaml.safe_dump) if path.suffix == ".yaml" else (json.loads,
                                                                                  json.dumps)
    data = load(path.read_text())
    change(data)
    path.write_text(dump(data))


def _run(inputs, tmp_path, plots=False) -> str:
    out = tmp_path / "out"
    files = paper_tables.run(**inputs, out=out, plots=plots)
    assert files[0] == out / "paper_tables.md"
    return files[0].read_text()


def _rows(document: str, label: str) -> list[list[str]]:
    """The rows of the table headed '... (label)', as cells."""
    section = document.split(f"({label})\n", 1)[1].split("\n## ", 1)[0]
    lines = [line for line in section.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines[1:]]


def _row(document: str, label: str, *first: str) -> list[str]:
    rows = [r for r in _rows(document, label) if r[:len(first)] == list(first)]
    assert len(rows) == 1, (label, first, rows)
    return rows[0]


def test_every_table_shows_its_inputs(inputs, tmp_path):
    _edit(inputs["latency"], lambda d: d["methods"]["pose_estimation"].update(latency_max=0.4321))
    _edit(inputs["speeds"], lambda d: d["speeds_m_per_s"].update(thighs=0.437))
    _edit(inputs["contact"], lambda d: d["runs"][0].update(peak_force=77.7))
    _edit(inputs["cycle"], lambda d: d["methods"][0].update(cycle_time_mean_s=33.33))
    document = _run(inputs, tmp_path)

    row = _row(document, "tab:sep_distance", "Human Pose Estimation")
    assert row[1:3] == ["432", f"{1000 * ssm.human_contribution(0.4321):.0f}"]
    assert row[3:5] == ["305", "488"]  # the paper's

    report = json.loads(inputs["accuracy"].read_text())["report"]
    for method in PAPER_METHODS:
        bounds = [f"{1000 * report[method.value]['overall'][f'd{a}_bound']:.0f}" for a in "xyz"]
        row = _row(document, "tab:overall_prediction_error_estimation", method.title)
        assert row[1:4] == bounds

    assert _row(document, "tab:velocity_body", "Thighs")[1:4] == ["200", "thighs", "437"]

    run0 = json.loads(inputs["contact"].read_text())["runs"][0]
    case = {"transient": "a) towards the operator", "quasi_static": "b) vertical, squeezing"}
    row = _row(document, "fig:force_determination", case[run0["contact"]], run0["region"],
               f"{1000 * run0['speed']:.0f}")
    assert row[3].startswith("77.7 ±")

    summary = json.loads(inputs["cycle"].read_text())
    first = summary["methods"][0]
    row = _row(document, "tab:cycle", first["title"])
    assert row[2] == f"33.33 ± {first['cycle_time_std_s']:.2f}"
    absent = next(m for m in summary["methods"] if m["method"] == "human_absent")
    assert row[6] == f"{33.33 / absent['cycle_time_mean_s']:.3f}"
    paper = yaml.safe_load(REFERENCE.read_text())["cycle"]["t_cycle_s"]
    key = paper_tables.paper_key(first["method"])
    assert row[5] == f"{100 * (33.33 - paper[key]['mean']) / paper[key]['mean']:+.1f} %"
    assert _row(document, "tab:cycle", absent["title"])[4] == "no paper row"

    # Each table says what is measured (with the file) and what is the paper's.
    for label in ("tab:sep_distance", "tab:overall_prediction_error_estimation",
                  "tab:velocity_body", "fig:force_determination", "tab:cycle",
                  "tab:standing_poses_body_part_related"):
        section = document.split(f"({label})\n", 1)[1].split("\n## ", 1)[0]
        assert "- Measured: " in section and "- Paper: " in section, label
    assert "latency.json`, written by `python sims/perception_latency.py" in document
    assert "cycle.json`, written by `python sims/screwing.py --scenario_name" in document


def test_the_appendix_tables_come_from_the_accuracy_report(inputs, tmp_path):
    document = _run(inputs, tmp_path)
    report = json.loads(inputs["accuracy"].read_text())["report"]
    s = report["body_part_segmentation"]["by_category_distance_target"]["sitting | 4-5 m | hands"]
    row = _row(document, "tab:sitting_poses_body_part_related",
               "Human Body Part Segmentation", "sitting", "hands", "4-5 m")
    assert row[4:7] == [f"{1000 * s[f'd{a}_mean']:.0f} ± {1000 * s[f'd{a}_std']:.0f}"
                        for a in "xyz"]
    s = report["body_recognition"]["by_category_distance_target"]["standing | 2-3 m | whole_body"]
    row = _row(document, "tab:standing_poses_body_related", "Human Body Recognition",
               "standing", "2-3 m")
    assert row[6:8] == ["100.0 %", str(s["n"])]  # the one failed comparison
    assert "the table's body is empty in `hrsf_paper.tex`" in document
    # A changed input changes the table.
    inputs["accuracy"].write_text(json.dumps({"report": _accuracy_report(scale=3.0)}))
    changed = _run(inputs, tmp_path)
    assert _row(changed, "tab:sitting_poses_body_part_related", "Human Body Part Segmentation",
                "sitting", "hands", "4-5 m") != row


def test_the_command_writes_the_tables_and_plots(inputs, tmp_path, capsys):
    out = tmp_path / "cli"
    argv = [a for name, path in inputs.items() for a in (f"--{name}", str(path))]
    assert paper_tables.main([*argv, "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"paper_tables.md", "force_determination.png",
                                              "delta_xyz_standing.png"}
    assert all((out / name).stat().st_size > 1000 for name in ("force_determination.png",
                                                              "delta_xyz_standing.png"))
    assert f"wrote {out / 'paper_tables.md'}" in capsys.readouterr().out


def test_the_committed_measurements_are_read(inputs, tmp_path):
    """A fresh clone has every default input but the paper cell's cycle summary."""
    defaults = dict(paper_tables.DEFAULT_INPUTS, cycle=inputs["cycle"])
    for name, path in defaults.items():
        assert path.is_file(), name
    document = paper_tables.run(**defaults, out=tmp_path / "defaults", plots=False)[0].read_text()
    assert "fig:force_determination" in document and "tab:cycle" in document


@pytest.mark.parametrize("name, breaking", [
    ("latency", None),
    ("latency", lambda d: d["methods"].pop("body_segmentation")),
    ("latency", lambda d: d["methods"]["body_recognition"].update(latency_max="fast")),
    ("accuracy", None),
    ("accuracy", lambda d: d["report"].pop("pose_estimation")),
    ("speeds", None),
    ("speeds", lambda d: d.pop("speeds_m_per_s")),
    ("contact", None),
    ("contact", lambda d: d.pop("runs")),
    ("cycle", None),
    ("cycle", lambda d: d["methods"][0].pop("cycle_time_std_s")),
    ("paper", None),
    ("paper", lambda d: d["cycle"]["t_cycle_s"]["no_safety"].pop("std")),
    ("paper", lambda d: d["force_determination"]["force_thresholds_n"][0].update(regions=["tail"])),
    ("paper", lambda d: d["appendix"]["dynamic_poses_body_related"]["source"].update(lines=[1])),
])
def test_a_missing_or_malformed_file_fails_naming_it(inputs, tmp_path, capsys, name, breaking):
    if breaking is None:
        inputs[name] = tmp_path / f"missing_{name}.json"
    else:
        _edit(inputs[name], breaking)
    argv = [a for key, path in inputs.items() for a in (f"--{key}", str(path))]
    out = tmp_path / "out"
    assert paper_tables.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(inputs[name]) in err and "Traceback" not in err
    assert not (out / "paper_tables.md").exists()


def test_the_papers_numbers():
    """The transcription against the paper's own values (and its .tex, where it is here)."""
    paper = load_paper_reference(REFERENCE)
    cycle = {k: (v["mean"], v["std"]) for k, v in paper["cycle"]["t_cycle_s"].items()}
    assert cycle == {"body_recognition": (24.84, 2.31), "body_segmentation": (25.60, 0.41),
                     "pose_estimation": (22.81, 1.17), "body_part_segmentation": (22.78, 0.37),
                     "laser_scanner": (26.98, 0.59), "no_safety": (35.08, 0.04)}
    assert paper["sep_distance"]["s_h_mm"] == {"body_recognition": 592, "pose_estimation": 488,
                                               "body_segmentation": 894,
                                               "body_part_segmentation": 1299}
    forces = {line["body_part"]: line["value"]
              for line in paper["force_determination"]["force_thresholds_n"]}
    assert forces["skull"] == 130 and forces["upper legs"] == 220
    assert paper_tables.paper_key("oracle_body_part_segmentation") == "body_part_segmentation"
    assert paper_tables.paper_key("laser_scanner") == "laser_scanner"
    assert paper_tables.paper_key("human_absent") not in cycle


@pytest.mark.skipif(TEX is None, reason="shared/reference/hrsf_paper.tex is not here")
def test_the_transcription_matches_the_tex():
    lines = (TEX / "reference" / "hrsf_paper.tex").read_text().splitlines()
    paper = load_paper_reference(REFERENCE)

    def text(section: dict) -> str:
        first, last = section["source"]["lines"]
        block = "\n".join(lines[first - 1:last])
        assert "\\label{" + section["source"]["label"] + "}" in block
        return block

    block = text(paper["cycle"])
    for row in paper["cycle"]["t_cycle_s"].values():
        assert f"{row['title']} & {row['mean']:.2f} $\\pm$ {row['std']:.2f}" in block
    block = text(paper["sep_distance"])
    for method in PAPER_METHODS:
        latency = round(1000 * PAPER_PRESETS[method].max_latency)
        s_h = paper["sep_distance"]["s_h_mm"][method.value]
        assert re.search(rf"{method.title} & {latency} & {{?{s_h}}}?", block), method
    block = text(paper["overall_prediction_error_estimation"])
    for method in PAPER_METHODS:
        x, y, z = (round(1000 * b) for b in PAPER_PRESETS[method].error_bound)
        assert f"{method.title} & {x} & {y} & {z}" in block
    block = text(paper["velocity_body"])
    for body_part, (_, mm_s) in PAPER_TABLE_MM_S.items():
        assert f"{body_part} & {mm_s:g}" in block.replace("&  ", "& ")
    # The figure's four plots: force and pressure of case a, then of case b.
    plots = text(paper["force_determination"]).split("\\nextgroupplot")[1:]
    assert len(plots) == 4
    for key, first in (("force_thresholds_n", 0), ("pressure_thresholds_n_per_cm2", 1)):
        drawn = {(c, int(v)) for plot in plots[first::2] for c, v in
                 re.findall(r"\\draw \[dashed, color=(\w+)[^\]]*\] \(0,(\d+)\)", plot)}
        expected = {(line["colour"], line["value"]) for line in paper["force_determination"][key]}
        assert expected == drawn, key
    for spec in paper["appendix"].values():
        text(spec)
