"""The paper's accuracy evaluation of the perception methods against exact ground truth.

What a prediction is compared with (the paper: "each predicted body part position was compared to
its corresponding marker, whereas for human-body-centric methods, predictions were compared to the
marker closest to the camera"; here the markers are exact, and "closest" is closest to the robot's
hull, the point the safety logic needs):

- body recognition and body segmentation: the whole body's visible point closest to the hull;
- human pose estimation: per region, of the region's visible keypoints (the mannequin's joint
  frames, `body_regions.KEYPOINTS`) the one closest to the hull;
- body part segmentation: per region, the region's visible point closest to the hull.

Errors are per axis of the camera frame C (x right, y down, z the depth), absolute values: mean,
standard deviation and the upper bound mean + std (the paper's Z_d per axis). A failure is a truth
that is visible but has no prediction (nothing detected, or no valid depth in [0.5, 8] m in the
detection), or a FAILED frame. Beside the paper's numbers, the safety-relevant error: the predicted
point's distance to the hull minus the true one (`hull_error`, negative = the method thinks the
person is closer than they are, the safe side).

Plain numpy.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrsf_drake import hull as hull_math
from hrsf_drake.body_regions import KEYPOINTS, BodyRegion
from hrsf_drake.perception.extraction import KEYPOINT_NAMES, REGIONS, ExtractedPoint, to_camera
from hrsf_drake.perception.method_specs.base import TruthPoints
from hrsf_drake.perception.methods import PAPER_PRESETS, Method

DISTANCE_BINS = ((1.0, 2.0), (2.0, 3.0), (3.0, 4.0), (4.0, 5.0), (5.0, 6.0))
WHOLE_BODY = "whole_body"


def bin_name(low: float, high: float) -> str:
    return f"{low:g}-{high:g} m"


@dataclasses.dataclass(frozen=True)
class Truth:
    """The ground truth of one frame that the accuracy evaluation needs."""

    closest_W: np.ndarray  # (13, 3): whole body, then REGIONS (NaN: not visible)
    kp_W: np.ndarray  # (K, 3)
    kp_visible: np.ndarray  # (K,)
    hull: np.ndarray  # (6,)
    X_WC: np.ndarray  # (4, 4)
    category: str  # standing, sitting, dynamic
    pose_class: str
    distance: float  # m


def truth_targets(method: Method, truth: Truth) -> dict[str, np.ndarray]:
    """Target name (WHOLE_BODY or a region's value) -> the true point of `method`'s comparison:
    as the method's spec says, one whole-body point or one per region, of the body's surface or
    its keypoints."""
    spec = method.spec
    if not spec.per_region:
        if np.all(np.isfinite(truth.closest_W[0])):
            return {WHOLE_BODY: truth.closest_W[0]}
        return {}
    targets = {}
    if spec.truth_points is TruthPoints.SURFACE:
        for i, region in enumerate(REGIONS):
            if np.all(np.isfinite(truth.closest_W[i + 1])):
                targets[region.value] = truth.closest_W[i + 1]
        return targets
    for region in REGIONS:
        rows = [k for k, name in enumerate(KEYPOINT_NAMES)
                if KEYPOINTS[name] is region and truth.kp_visible[k]]
        if rows:
            points = truth.kp_W[rows]
            targets[region.value] = points[hull_math.closest_to_cuboid(points, truth.hull)]
    return targets


@dataclasses.dataclass(frozen=True)
class Comparison:
    method: str
    target: str  # WHOLE_BODY or a region's value
    category: str
    pose_class: str
    distance: float
    failed: bool
    error_C: tuple[float, float, float]  # predicted - true, camera frame (NaN when failed)
    hull_error: float  # predicted distance to the hull - true (NaN when failed)


def compare_frame(method: Method, points: list[ExtractedPoint], frame_failed: bool,
                  truth: Truth) -> list[Comparison]:
    """One comparison per visible truth target of `method` (see the module docstring)."""
    predicted: dict[str, ExtractedPoint] = {}
    if not frame_failed:
        for p in points:
            predicted[WHOLE_BODY if p.region is None else p.region.value] = p
    result = []
    for target, p_true in truth_targets(method, truth).items():
        p = predicted.get(target)
        common = dict(method=method.value, target=target, category=truth.category,
                      pose_class=truth.pose_class, distance=truth.distance)
        if p is None:
            result.append(Comparison(**common, failed=True, error_C=(math.nan,) * 3,
                                     hull_error=math.nan))
            continue
        error = to_camera(p.p_W, truth.X_WC)[0] - to_camera(p_true, truth.X_WC)[0]
        # The safety-relevant truth: the target region's (or body's) closest visible point.
        index = 0 if target == WHOLE_BODY else REGIONS.index(BodyRegion(target)) + 1
        reference = truth.closest_W[index]
        hull_error = (float(hull_math.distance_to_cuboid(p.p_W, truth.hull)[0]
                            - hull_math.distance_to_cuboid(reference, truth.hull)[0])
                      if np.all(np.isfinite(reference)) else math.nan)
        result.append(Comparison(**common, failed=False, error_C=tuple(float(e) for e in error),
                                 hull_error=hull_error))
    return result


def summarize(comparisons: list[Comparison]) -> dict:
    """Statistics of a group of comparisons: counts, failure rate, per-axis |error| mean, std and
    mean + std (m), and the hull-distance error's mean, std and 5th percentile."""
    n = len(comparisons)
    ok = [c for c in comparisons if not c.failed]
    out: dict = {"n": n, "failures": n - len(ok),
                 "failure_rate": (n - len(ok)) / n if n else math.nan}
    if ok:
        e = np.abs(np.array([c.error_C for c in ok]))
        mean, std = e.mean(axis=0), e.std(axis=0)
        for i, axis in enumerate("xyz"):
            out[f"d{axis}_mean"] = float(mean[i])
            out[f"d{axis}_std"] = float(std[i])
            out[f"d{axis}_bound"] = float(mean[i] + std[i])
        h = np.array([c.hull_error for c in ok if math.isfinite(c.hull_error)])
        if len(h):
            out.update(hull_error_mean=float(h.mean()), hull_error_std=float(h.std()),
                       hull_error_p95_over=float(np.percentile(h, 95)))
    return out


def group(comparisons: list[Comparison], key) -> dict:
    groups: dict = {}
    for c in comparisons:
        groups.setdefault(key(c), []).append(c)
    return groups


def distance_bin(distance: float) -> str | None:
    for low, high in DISTANCE_BINS:
        if low <= distance < high or (high == DISTANCE_BINS[-1][1] and distance == high):
            return bin_name(low, high)
    return None


def accuracy_report(comparisons: list[Comparison]) -> dict:
    """method -> {"overall", "by_target", "by_distance", "by_category",
    "by_category_distance_target"} summaries."""
    report = {}
    for method, items in group(comparisons, lambda c: c.method).items():
        report[method] = {
            "overall": summarize(items),
            "by_target": {k: summarize(v) for k, v in group(items, lambda c: c.target).items()},
            "by_distance": {k: summarize(v) for k, v in
                            sorted(group(items, lambda c: distance_bin(c.distance)).items(),
                                   key=lambda kv: str(kv[0]))},
            "by_category": {k: summarize(v) for k, v in group(items, lambda c: c.category).items()},
            "by_category_distance_target": {
                f"{k[0]} | {k[1]} | {k[2]}": summarize(v) for k, v in sorted(group(
                    items, lambda c: (c.category, distance_bin(c.distance), c.target)).items(),
                    key=lambda kv: tuple(str(x) for x in kv[0]))},
        }
    return report


def _mm(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{1000 * value:.0f}"


def _pct(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{100 * value:.1f} %"


# The paper's Table overall_prediction_error_estimation (mm), from its presets.
PAPER_BOUNDS_MM = {m.value: tuple(round(1000 * b) for b in PAPER_PRESETS[m].error_bound)
                   for m in PAPER_PRESETS}


def _reported(report: dict, methods) -> list[tuple[Method, dict]]:
    """(method, its part of `report`) for those of `methods` that the report has, in order."""
    return [(m, report[m.value]) for m in methods if m.value in report]


def markdown_tables(report: dict) -> str:
    lines = ["### Position prediction error (upper bounds mean + std of |error|, camera axes)", "",
             "| method | Δx (mm) | Δy (mm) | Δz (mm) | paper Δx / Δy / Δz (mm) | failure rate | "
             "samples | hull-distance error mean ± std (mm) |",
             "|---|---|---|---|---|---|---|---|"]
    for method, r in _reported(report, Method):
        o = r["overall"]
        paper = " / ".join(str(v) for v in PAPER_BOUNDS_MM.get(method.value, ("-",) * 3))
        lines.append(f"| {method.title} | {_mm(o.get('dx_bound'))} | {_mm(o.get('dy_bound'))} | "
                     f"{_mm(o.get('dz_bound'))} | {paper} | {_pct(o['failure_rate'])} | {o['n']} | "
                     f"{_mm(o.get('hull_error_mean'))} ± {_mm(o.get('hull_error_std'))} |")
    for title, key in (("by distance to the camera", "by_distance"),
                       ("by posture", "by_category"), ("by body region", "by_target")):
        lines += ["", f"### Error {title}: mean ± std of |Δx|, |Δy|, |Δz| (mm), failure rate", "",
                  "| method | group | Δx | Δy | Δz | failure rate | samples |",
                  "|---|---|---|---|---|---|---|"]
        for method, r in _reported(report, Method):
            for name, s in r[key].items():
                cells = [f"{_mm(s.get(f'd{a}_mean'))} ± {_mm(s.get(f'd{a}_std'))}" for a in "xyz"]
                lines.append(f"| {method.title} | {name} | {' | '.join(cells)} | "
                             f"{_pct(s['failure_rate'])} | {s['n']} |")
    for method, r in _reported(report, [m for m in Method if m.per_region]):
        bins = [bin_name(*b) for b in DISTANCE_BINS]
        cells: dict = {}
        for key, s in r["by_category_distance_target"].items():
            category, distance, target = key.split(" | ")
            cells.setdefault((category, target), {})[distance] = s
        lines += ["", f"### {method.title}: upper bounds Δx / Δy / Δz (mm) and failure rate by "
                  "region and distance (the paper's appendix tables)", "",
                  "| posture | region | " + " | ".join(bins) + " |",
                  "|---|---|" + "---|" * len(bins)]
        for (category, target), by_bin in sorted(cells.items()):
            row = []
            for b in bins:
                s = by_bin.get(b)
                row.append("-" if s is None else
                           f"{_mm(s.get('dx_bound'))} / {_mm(s.get('dy_bound'))} / "
                           f"{_mm(s.get('dz_bound'))} ({_pct(s['failure_rate'])})")
            lines.append(f"| {category} | {target} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


ERROR_SAMPLES_FORMAT = "hrsf_drake.accuracy_errors/1"


def error_samples_file(report: dict, comparisons: list[Comparison], *, seed: int,
                       frames_per_cell: int) -> dict:
    """The content of `models/perception/accuracy_errors.json` (`error_model` reads it): the
    overall summaries and the per-frame errors (`error_samples`) of an accuracy study."""
    return {"format": ERROR_SAMPLES_FORMAT, "seed": seed, "frames_per_cell": frames_per_cell,
            "report_overall": {m: r["overall"] for m, r in report.items()},
            "methods": error_samples(comparisons)}


def error_samples(comparisons: list[Comparison]) -> dict:
    """The per-frame errors of the successful comparisons, for drawing errors and quantiles:
    method -> target -> {"error_mm": [[dx, dy, dz], ...] (predicted - true, camera axes, 0.1 mm),
    "hull_error_mm": [...], "failures": n}."""
    result: dict = {}
    for c in comparisons:
        entry = result.setdefault(c.method, {}).setdefault(
            c.target, {"error_mm": [], "hull_error_mm": [], "failures": 0})
        if c.failed:
            entry["failures"] += 1
            continue
        entry["error_mm"].append([round(1000 * e, 1) for e in c.error_C])
        entry["hull_error_mm"].append(round(1000 * c.hull_error, 1)
                                      if math.isfinite(c.hull_error) else None)
    return result
