"""The S_p terms of a perception method in a study's scenario, each a bound, and their explanation.

`ssm_terms(setup, method, preset, timing)` computes every term from the scenario, the path and
the method (`hrsf_drake.ssm_bounds`, `hrsf_drake.perception.error_model`,
`hrsf_drake.keypoint_radius`, `hrsf_drake.iso13855`) and returns the SeparationMonitor's
`SsmParameters` with an explanation (each term's formula and numbers). `main` is the CLI behind
`python -m hrsf_drake.ssm --explain --method M [--scenario_name N]`.

No Diagram is built here.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from hrsf_drake import iso13855, ssm, ssm_bounds
from hrsf_drake.timing import robot_reaction_time
from hrsf_drake.body_slots import NUM_SLOTS, SLOT_NAMES, WHOLE_BODY, region_of_slot
from hrsf_drake.hull import cuboid_from_spheres
from hrsf_drake.keypoint_radius import keypoint_radii
from hrsf_drake.mannequin import make_mannequin_model
from hrsf_drake.directed_reach import PathCuboids
from hrsf_drake.path_speed import RobotKinematics, path_grid, sphere_centres_along
from hrsf_drake.perception.error_model import (
    ErrorDistribution, paper_errors, recorded_errors, target_name)
from hrsf_drake.perception.method_specs.base import TruthPoints
from hrsf_drake.perception.methods import MethodPreset
from hrsf_drake.safety_methods import SafetyMethod
from hrsf_drake.diagrams.study_setup import uses_measured_presets
from hrsf_drake.systems.separation_monitor import SsmParameters

# Path samples (s of path) at which the hull is placed to find the farthest camera range for C.
_HULL_SAMPLE_STEP = 0.05


def error_distribution(method: SafetyMethod, preset: MethodPreset, scenario) -> ErrorDistribution:
    """What the method's position errors are drawn from (and Z_d bounds)."""
    scale = scenario.perception.error_scale
    if uses_measured_presets(method, scenario):
        return recorded_errors(method.perception, scale=scale)
    return paper_errors(preset, scale)


@functools.cache
def _radii(stature: float) -> dict:
    """The keypoint radii of the mannequin model of the worker's `stature` (m): r scales with the
    body, and a taller worker's larger r is the one that keeps Z_d conservative for it."""
    return keypoint_radii(make_mannequin_model(stature=stature))


def hull_boxes(setup, s_values=None) -> np.ndarray:
    """The protective cuboid at samples of the path (rows x_min, x_max, ..., z_max): at `s_values`,
    by default every 0.05 s of the path's timing and its end."""
    plant = setup.robot_model.plant
    path = setup.geometric_path
    if s_values is None:
        s_values = np.append(np.arange(0.0, path.s_end, _HULL_SAMPLE_STEP), path.s_end)
    return np.array([cuboid_from_spheres(centres, setup.spheres.radii,
                                         setup.scenario.safety.hull_margin)
                     for centres in sphere_centres_along(
                         plant, RobotKinematics(plant, setup.spheres), setup.spheres, path,
                         s_values)])


# Grid step (s of the path's timing) of the path's cuboids for directed S_r and S_s.
DIRECTED_GRID_STEP = 0.005


def path_cuboids(setup) -> PathCuboids:
    """The protective cuboid along the path for directed S_r and S_s (`hrsf_drake.directed_reach`):
    on a grid of DIRECTED_GRID_STEP, with the sampling margin max g(s) times the step (cached on
    `setup`)."""
    cached = getattr(setup, "_path_cuboids", None)
    if cached is None:
        s_values = path_grid(setup.geometric_path.s_end, DIRECTED_GRID_STEP)
        cached = setup._path_cuboids = PathCuboids.from_boxes(
            s_values, hull_boxes(setup, s_values),
            setup.speed_table.sampling_margin(s_values[1] - s_values[0]))
    return cached


@dataclasses.dataclass(frozen=True)
class SsmTerms:
    """A method's SsmParameters and how each term was obtained."""

    parameters: SsmParameters
    lines: tuple[str, ...]  # the explanation, one line each


def ssm_terms(setup, method: SafetyMethod, preset: MethodPreset, timing) -> SsmTerms:
    """Every S_p term of `method` (see the module docstring); `timing` is the method's Timing."""
    scenario = setup.scenario
    safety, scaler = scenario.safety, scenario.time_scaler
    table = setup.speed_table
    lines = [f"S_p terms of {method.name} (preset: {preset.source})", ""]

    # S_r: the robot's whole reaction at its largest speed on this path.
    reaction = robot_reaction_time(
        robot_state_latency=safety.robot_state_latency, plc_delay=safety.plc_delay,
        control_period=safety.control_period, scaler_period=scaler.period)
    v_r = min(safety.full_speed, float(table.g.max()))
    lines += [f"S_r = v_r (T_r + T_PLC + t_Adj + T_scaler) = {v_r:.3f} m/s x "
              f"({safety.robot_state_latency:.3f} + {safety.control_period:.3f} + "
              f"{safety.plc_delay:.3f} + {scaler.period:.3f}) s = {v_r * reaction:.4f} m",
              f"    v_r = min(full_speed {safety.full_speed} m/s, the path's largest point speed "
              f"{table.g.max():.3f} m/s)"]

    # T_s and S_s per slot: the scaler's braking down to the slot's z_dot_max.
    speeds = [setup.preset.speed(region_of_slot(i)) for i in range(NUM_SLOTS)]
    configured = safety.stopping_time
    bounds = {z: ssm_bounds.braking_bound(
        table.s, table.g, max_path_acceleration=scaler.max_path_acceleration,
        period=scaler.period, z=z, full_speed=safety.full_speed) for z in sorted(set(speeds))}
    if configured is None:
        t_s = [bounds[z].stopping_time for z in speeds]
        s_s = [bounds[z].stopping_distance for z in speeds]
        lines += ["T_s, S_s = the time scaler's longest braking time and distance from full speed "
                  f"down to z_dot_max (|s_ddot| <= a = {scaler.max_path_acceleration:g}/s^2 per "
                  f"{scaler.period:g} s step, every s of the speed table, distance = sum g(s) ds):"]
        for z, b in bounds.items():
            lines.append(f"    z_dot_max {z:.3f} m/s: T_s = {b.stopping_time:.3f} s, S_s = "
                         f"{b.stopping_distance:.4f} m (worst at s = {b.worst_s:.2f}, from "
                         f"{b.start_speed:.3f} m/s)")
    else:
        t_s = [configured] * NUM_SLOTS
        s_s = [0.5 * v_r * configured] * NUM_SLOTS
        lines += [f"T_s = {configured:g} s (configured: safety.stopping_time), S_s = v_r T_s / 2 "
                  f"= {s_s[0]:.4f} m (a declared stopping time, constant deceleration)"]

    # Z_d per slot: the p99 of the error's norm, plus the body radius around keypoints (for a
    # method whose points are keypoints: joint centres inside the body).
    errors = error_distribution(method, preset, scenario)
    keypoints = method.perception.spec.truth_points is TruthPoints.KEYPOINTS
    radii = _radii(scenario.human.stature) if keypoints else {}
    z_d = []
    lines.append(f"Z_d = p{100 * ssm_bounds.Z_D_QUANTILE:g}(|e|)"
                 + (" + r (the region's radius around its keypoints)" if radii else "")
                 + f"; e: {errors.describe(target_name(None))}" if not method.perception.per_region
                 else f"Z_d = p{100 * ssm_bounds.Z_D_QUANTILE:g}(|e|) per region"
                 + (" + r (the region's surface around its keypoints)" if radii else ""))
    for i in range(NUM_SLOTS):
        region = region_of_slot(i)
        if method.perception.per_region and region is not None:
            q = errors.quantile(target_name(region))
            r = radii.get(region, 0.0)
            z_d.append(q + r)
            lines.append(f"    {SLOT_NAMES[i]:15s} {q:.4f}" + (f" + {r:.3f}" if radii else "")
                         + f" = {q + r:.4f} m  ({errors.describe(target_name(region))})")
        elif not method.perception.per_region:
            z_d.append(errors.quantile(target_name(None)))
        else:
            z_d.append(None)
    if method.perception.per_region:
        z_d[WHOLE_BODY] = max(z for z in z_d if z is not None)
    else:
        lines.append(f"    every slot: {z_d[0]:.4f} m")

    z_r = tuple(safety.robot_uncertainty)
    parameters = functools.partial(
        SsmParameters, latency=timing.reaction_latency, stopping_time=tuple(t_s),
        robot_latency=reaction, robot_speed=v_r, human_uncertainty=tuple(z_d),
        robot_uncertainty=z_r, stopping_distance=tuple(s_s))

    # C: ISO 13855 with d = two pixels' footprint at the farthest range that matters.
    intrinsics = setup.scenario.perception.camera.intrinsics()
    focal = min(intrinsics.fx, intrinsics.fy)
    if safety.intrusion_distance is not None:
        c = safety.intrusion_distance
        lines.append(f"C = {c:g} m (configured: safety.intrusion_distance)")
    else:
        boxes, camera = hull_boxes(setup), setup.X_WC.translation()
        c = 0.0
        for _ in range(10):  # C enters S_p, S_p the range, the range d: to the fixed point
            s_p = parameters(intrusion=c).terms(math.inf).total
            distance = ssm_bounds.farthest_range(camera, boxes, s_p)
            d = ssm_bounds.detection_capability(distance, focal)
            new = iso13855.intrusion_distance_orthogonal(d)
            if new == c:
                break
            c = new
        case = ("d <= 14 mm: C = 0" if d <= iso13855.INTRUSION_NEGLIGIBLE_D else
                f"d <= 40 mm: C = 8 (d - 14 mm) = 8 ({1000 * d:.1f} - 14) mm"
                if d <= iso13855.FINGER_HAND_MAX_D else "d > 40 mm: C = 850 mm")
        lines += [f"C = ISO 13855 orthogonal approach, {case} = {c:.4f} m",
                  f"    d = {ssm_bounds.DETECTION_PIXELS} px x range / f = "
                  f"{ssm_bounds.DETECTION_PIXELS} x {distance:.3f} m / {focal:.1f} px = "
                  f"{1000 * d:.1f} mm ({intrinsics.width}x{intrinsics.height} px)",
                  f"    range = the camera's distance to the farthest point within the largest "
                  f"S_p ({s_p:.3f} m) of the hull along the path"]
    result = parameters(intrusion=c)
    lines.append(f"Z_r = |({', '.join(f'{v:g}' for v in z_r)})| = "
                 f"{result.terms(math.inf, 0).z_r:.4f} m (safety.robot_uncertainty)")
    lines.append(f"S_h = v_h (T_lat + T_s), T_lat = {timing.reaction_latency:.3f} s (sensing "
                 f"{timing.sensing_latency:.3f} + staleness + t_Adj + periods), v_h = 1.6 m/s "
                 "(2.0 m/s within 0.5 m)")
    lines += ["", f"{'slot':15s} {'z_dot_max':>9s} {'T_s':>6s} {'S_h':>7s} {'S_r':>7s} "
              f"{'S_s':>7s} {'C':>7s} {'Z_d':>7s} {'Z_r':>7s} {'S_p':>7s}  (far; m, m/s, s)"]
    for i in range(NUM_SLOTS):
        t = result.terms(math.inf, i)
        lines.append(f"{SLOT_NAMES[i]:15s} {speeds[i]:9.3f} {t_s[i]:6.3f} {t.s_h:7.4f} "
                     f"{t.s_r:7.4f} {t.s_s:7.4f} {t.c:7.4f} {t.z_d:7.4f} {t.z_r:7.4f} "
                     f"{t.total:7.4f}")
    return SsmTerms(result, tuple(lines))


def limiting_slot_terms(logs: dict, times: np.ndarray) -> dict[str, np.ndarray]:
    """Columns s_h, s_r, s_s, c, z_d, z_r, s_p (m) on the time base `times`: the SeparationMonitor's
    terms of the limiting slot, or of the closest slot when none limits (NaN with nobody in view or
    an untrusted frame), with that slot's separation (`term_separation`, m) and its largest term
    (`term_dominant`, an index of `ssm.TERM_NAMES`). `logs`: name -> (times, values (k x N)) with
    the monitor's term ports, `separation` and the limiter's `limiting_slot`; empty columns
    without them."""
    names = ssm.TERM_NAMES + ("s_p",)
    if not all(name in logs for name in ssm.TERM_NAMES + ("separation", "limiting_slot")):
        return {}
    t, separation = logs["separation"]
    _, slot = logs["limiting_slot"]
    finite = np.where(np.isfinite(separation), separation, np.inf)
    closest = np.argmin(finite, axis=0)
    chosen = np.where(slot[0] >= 0, slot[0], closest).astype(int)
    valid = (slot[0] >= 0) | np.isfinite(finite.min(axis=0))
    columns = {}
    k = np.arange(len(t))
    for name in ssm.TERM_NAMES:
        columns[name] = np.where(valid, logs[name][1][chosen, k], np.nan)
    columns["s_p"] = sum(columns[name] for name in ssm.TERM_NAMES)
    # Why the cap is what it is: the slot's distance against that S_p, and its largest term.
    columns["separation"] = np.where(valid, separation[chosen, k], np.nan)
    stacked = np.array([columns[name] for name in ssm.TERM_NAMES])
    columns["dominant"] = np.where(
        valid, np.argmax(np.nan_to_num(stacked, nan=-np.inf), axis=0), np.nan)
    hold = np.clip(np.searchsorted(t, times, side="right") - 1, 0, max(len(t) - 1, 0))
    return {f"term_{name}": (columns[name][hold] if len(t) else np.full(len(times), np.nan))
            for name in names + ("separation", "dominant")}
