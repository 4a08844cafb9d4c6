"""The paper's accuracy tables beside this project's accuracy study (`sims/paper_tables.py`).

From `models/perception/accuracy.json` (`sims/perception_accuracy.py`, its `report`, see
`hrsf_drake.perception.evaluation`): Table overall_prediction_error_estimation (the upper bounds
mean + std of |error| per camera axis, beside `PAPER_PRESETS`), the appendix tables (mean ± std
per axis by posture, distance and, for the body-part methods, region) and Figures Delta_x to
Delta_z (standing poses, per region against distance, with the methods' bounds).

Plain Python and matplotlib.
"""

from __future__ import annotations

from pathlib import Path

from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.paper_tables import (
    MeasurementError, Source, Table, field, fmt, paper_source, read_json, relative)
from hrsf_drake.perception.evaluation import WHOLE_BODY
from hrsf_drake.perception.methods import PAPER_METHODS, PAPER_PRESETS, Method

AXES = "xyz"


def load_accuracy(path: Path) -> tuple[dict, Source]:
    """The accuracy study's report (method -> summaries), every method present, and its Source."""
    data = read_json(path)
    report = field(data, path, "report")
    for method in PAPER_METHODS:
        for axis in AXES:
            field(report, path, method.value, "overall", f"d{axis}_bound", kind=float,
                  prefix="report.")
        groups = field(report, path, method.value, "by_category_distance_target",
                       prefix="report.")
        for key, summary in groups.items():
            where = f"report.{method.value}.by_category_distance_target"
            if len(key.split(" | ")) != 3:
                raise MeasurementError(f"{path}: {where}: key {key!r} is not "
                                       "'posture | distance | target'")
            field(summary, path, "n", kind=float, prefix=f"{where}.{key}.")
    frames_per_cell = data.get("frames_per_cell", "?")
    noise = data.get("camera", {}).get("depth_noise", {}).get("enabled")
    source = Source(
        path, data.get("command", f"python sims/perception_accuracy.py --frames {frames_per_cell} "
                                  f"--seed {data.get('seed', '?')} --out DIR"),
        f"{data.get('frames', '?')} rendered frames, {frames_per_cell} per posture and distance "
        f"band {', '.join(f'{a:g}-{b:g} m' for a, b in data.get('bins', []))}, D435i depth noise "
        f"{'on' if noise else 'off'}")
    return report, source


def _pct(value) -> str:
    text = fmt(value, 1, 100)
    return text if text == "—" else f"{text} %"


def overall_error_table(report: dict, source: Source, paper: dict) -> Table:
    rows = []
    for method in PAPER_METHODS:
        overall = report[method.value]["overall"]
        measured = [overall[f"d{a}_bound"] for a in AXES]
        bound = PAPER_PRESETS[method].error_bound
        rows.append([method.title, *(fmt(v, 0, 1e3) for v in measured),
                     " / ".join(fmt(b, 0, 1e3) for b in bound),
                     " / ".join(relative(m, b) for m, b in zip(measured, bound)),
                     _pct(overall.get("failure_rate")), str(overall.get("n", "?"))])
    return Table(
        "tab:overall_prediction_error_estimation",
        "Position prediction error: upper bounds mean + std of |error| (mm)",
        f"Δx, Δy, Δz bounds (camera axes), failure rate and samples, from {source.describe()}",
        f"Δx / Δy / Δz as printed (`hrsf_drake.perception.methods.PAPER_PRESETS`), "
        f"{paper_source(paper['overall_prediction_error_estimation'])}",
        ["method", "measured Δx", "measured Δy", "measured Δz", "paper Δx / Δy / Δz",
         "(measured - paper) / paper, x / y / z", "failure rate", "samples"],
        rows,
        ["Measured against exact ground truth in rendered frames at 1-6 m (the paper: a motion "
         "capture system, below 6 m); a failure is a visible truth without a prediction."])


def _groups(report: dict, method: Method, posture: str) -> dict[str, list[tuple[str, dict]]]:
    """target -> [(distance band, summary)] of one method and posture, in the file's order."""
    groups: dict[str, list[tuple[str, dict]]] = {}
    for key, summary in report[method.value]["by_category_distance_target"].items():
        parts = key.split(" | ")  # checked by load_accuracy
        if parts[0] == posture:
            groups.setdefault(parts[2], []).append((parts[1], summary))
    return groups


def _cell(summary: dict, axis: str) -> str:
    mean, std = summary.get(f"d{axis}_mean"), summary.get(f"d{axis}_std")
    return f"{fmt(mean, 0, 1e3)} ± {fmt(std, 0, 1e3)}"


def appendix_tables(report: dict, source: Source, paper: dict) -> list[Table]:
    """One table per appendix table of the paper (its methods and postures), measured only: the
    paper's table bodies are empty in its .tex."""
    order = {WHOLE_BODY: -1} | {r.value: i for i, r in enumerate(BodyRegion)}
    tables = []
    for name, spec in paper["appendix"].items():
        methods = [Method.parse(m) for m in spec["methods"]]
        per_region = methods[0].per_region
        rows = []
        for method in methods:
            for posture in spec["postures"]:
                groups = _groups(report, method, posture)
                for target in sorted(groups, key=lambda t: order.get(t, len(order))):
                    for band, s in groups[target]:
                        rows.append([method.title, posture,
                                     *([target] if per_region else []), band,
                                     *(_cell(s, a) for a in AXES),
                                     _pct(s.get("failure_rate")), str(s.get("n", "?"))])
        first, last = spec["source"]["lines"]
        tables.append(Table(
            spec["source"]["label"], f"Appendix: {spec['caption']}",
            f"every column, mean ± std of |error| per camera axis (mm), from "
            f"{source.describe()}",
            f"none: the table's body is empty in `hrsf_paper.tex` (lines {first}-{last}), so "
            "there is no paper value to compare with",
            ["method", "posture", *(["region"] if per_region else []), "distance",
             "Δx (mm)", "Δy (mm)", "Δz (mm)", "failure rate", "samples"],
            rows,
            ["'dynamic' is reaching, walking and bending here; the paper's dynamic movements "
             "are walking left to right, gesticulating and lifting a box."]
            if "dynamic" in spec["postures"] else []))
    return tables


def plot_standing_errors(report: dict, path: Path) -> Path:
    """Figures Delta_x, Delta_y, Delta_z: the body-part methods' mean ± std of |error| per region
    against distance for standing poses, dashed: the measured overall bound, dotted: the paper's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [m for m in PAPER_METHODS if m.per_region]
    fig, axes = plt.subplots(len(methods), 3, figsize=(15, 4 * len(methods)), squeeze=False)
    for i, method in enumerate(methods):
        groups = _groups(report, method, "standing")
        for j, axis in enumerate(AXES):
            ax = axes[i][j]
            for region in BodyRegion:
                points = [(float(band.split("-")[0]) + 0.5, s) for band, s in
                          groups.get(region.value, []) if f"d{axis}_mean" in s]
                if points:
                    ax.errorbar([p[0] for p in points],
                                [1e3 * p[1][f"d{axis}_mean"] for p in points],
                                yerr=[1e3 * p[1][f"d{axis}_std"] for p in points],
                                marker="o", ms=3, lw=1, capsize=2, label=region.value)
            ax.axhline(1e3 * report[method.value]["overall"][f"d{axis}_bound"], color="k",
                       ls="--", label="measured bound")
            ax.axhline(1e3 * PAPER_PRESETS[method].error_bound[j], color="tab:red", ls=":",
                       label="paper bound")
            ax.set(xlabel="distance to the camera [m]", ylabel=f"|Δ{axis}| [mm]",
                   title=f"{method.title}, standing: Δ{axis}")
            ax.grid(True, ls="--", alpha=0.4)
            ax.set_ylim(bottom=0)
    axes[0][0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
