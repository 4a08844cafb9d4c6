"""The approach-independent judge: ISO/TS 15066's SSM condition checked after the run, from the truth.

The judge reads what `systems/judge_recorder.py` logs (at most every 5 ms): per sample k, the robot's
fastest point speed v_k and, per body region i, the true signed distance d_k, the robot's closing
speed r_k towards the region and the region's own closing speed u_k towards the robot. It uses
nothing of the safety approach under test (not its S_p, its code's latencies, perception or hull):
only the run's own timing, ISO 13855's approach speed v_h, the robot's position uncertainty Z_r
and, for Rule C, the reaction time that the cell's data sheets declare.

Per region i, with z = its z_dot_max (the scenario's speed preset) and tol the speed tolerance:

- fast_k: v_k > z (1 + tol): the robot is faster than the region allows.
- T_k: the time from sample k until v first falls to <= z (to the end of the log if never): the
  time this run actually took to become safe for the region.
- R_k: the robot's travel towards the region during T_k: the largest running sum of r dt over the
  window (>= 0).
- v_h(d) = 1.6 m/s, 2.0 m/s within 0.5 m (`iso13855.human_approach_speed`).

Rule A (the SSM condition of the clarifications, on the approaches the run contains): at a fast
sample k where the region closes at u >= gate v_h(d_k) at every sample from k until the robot is
slow, require d_k >= max(v_h(d_k), u_k) T_k + R_k + Z_r. (Everywhere, u is averaged over
`speed_window`, the worker's motion sample, where the true motion is a staircase.)

Why Rule A is gated: the condition asks whether a worker approaching at v_h could reach the robot
before it is slow. Applied to a worker who stands still or walks slower than v_h, it judges against
a lunge that the log does not contain; the system's reaction to that lunge (it would have slowed
down once it saw it) is not in the log either, since T_k is measured on the motion that did happen.
Ungated, it would flag every correct system (a worker standing at S_p + 1 cm beside a fast robot:
T_k is the whole time the robot stays fast, because nothing made it slow down). The adversarial
workers do move at v_h, so Rule A bites on them; `gate` (0.9) is a judge parameter, not a fit.

Rule B (always): a fast sample with d_k < Z_r (the region reached the robot, or its uncertainty,
while the robot was faster than z) is a violation. It catches the robot reaching a worker who stands
still or moves slowly, which Rule A's gate leaves out.

Rule C (every fast sample that Rule A's gate does not let through, where `reaction_time` is given):
the same condition with T_k capped at the reaction the cell's data sheets declare (`reaction_time`:
the sensor's t_Lat-Max from its preset table, the PLC's cycles, the robot's braking time 1/a; never
the approach's code or its S_p): d_k >= v_h(d_k) min(T_k, reaction_time) + R_k' + Z_r, R_k' the
robot's travel towards the region over that shorter window. A worker who stands still near a fast
robot gets no lunge from the log, but a lunge from where he stands must be met by the reaction the
cell claims: a robot that stays fast beside a worker closer than that has lost its margin, whatever
the worker did next. Rule C contains Rule B (its requirement is at least Z_r).

A violating sample counts; consecutive violating samples of one region form one violation interval.
The margin of a judged sample is d_k minus the distance it required (Rule A's, or Z_r).

Contacts (PFL): a contact onset is a sample where d crosses to <= 0. It is a PFL violation when the
robot's part of the closing speed r exceeds z (1 + tol); a contact that the worker causes (u > r)
against a robot within its limit is "worker_caused", reported, not a violation. Every robot-caused
skull and forehead contact (ISO/TS 15066 permits no transient contact there) is counted separately.
Where the worker is physical, a robot-caused contact whose force exceeds the region's Table A.2
limit (`force`, `force_limit`) is a PFL violation too.

numpy only: no Drake.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrsf_drake import iso13855
from hrsf_drake.body_regions import BodyRegion

REGIONS = tuple(BodyRegion)
N_REGIONS = len(REGIONS)
SAMPLE_SIZE = 1 + 3 * N_REGIONS  # [v, d_1..d_12, r_1..r_12, u_1..u_12]
MAX_PERIOD = 0.005  # s, the clarifications' log resolution
_PERIOD_SLACK = 1e-6  # s, float noise of logged times


@dataclasses.dataclass
class RegionJudgement:
    violations: int = 0  # violation intervals
    violation_samples: int = 0
    rule_a_samples: int = 0  # violating samples by Rule A (a sample may fail both rules)
    rule_b_samples: int = 0
    rule_c_samples: int = 0
    rule_a_judged: int = 0  # fast samples that Rule A's gate let through (judged, failing or not)
    contacts: int = 0  # contact onsets
    pfl_violations: int = 0
    worker_caused_contacts: int = 0
    skull_contacts: int = 0  # robot-caused contacts of the skull and forehead
    min_margin_m: float = math.inf  # over the judged (fast) samples
    min_margin_time_s: float = math.nan
    min_distance_m: float = math.inf


# The report's counts, summed over the regions (`JudgeReport.as_dict`; the campaign table's columns).
COUNTS = ("violations", "violation_samples", "rule_a_samples", "rule_b_samples",
          "rule_c_samples", "rule_a_judged",
          "contacts", "pfl_violations", "worker_caused_contacts", "skull_contacts")


@dataclasses.dataclass
class JudgeReport:
    regions: dict[str, RegionJudgement]
    samples: int
    period_s: float
    z_r_m: float
    gate: float
    speed_tolerance: float
    speed_window_s: float = 0.0
    reaction_time_s: float | None = None  # Rule C's declared reaction (None: Rule C left out)

    def total(self, name: str) -> int:
        return sum(getattr(r, name) for r in self.regions.values())

    @property
    def violations(self) -> int:
        return self.total("violations")

    @property
    def violation_samples(self) -> int:
        return self.total("violation_samples")

    def worst(self) -> tuple[float, float, str | None]:
        """The worst margin (m), its time (s) and region; (inf, NaN, None) if nothing was judged."""
        name, region = min(self.regions.items(), key=lambda item: item[1].min_margin_m)
        if not math.isfinite(region.min_margin_m):
            return math.inf, math.nan, None
        return region.min_margin_m, region.min_margin_time_s, name

    def as_dict(self) -> dict:
        """Totals for summary.json (min_margin_m is None where no fast sample was judged)."""
        margin, time, region = self.worst()
        result = {name: self.total(name) for name in COUNTS}
        result.update(min_margin_m=margin if math.isfinite(margin) else None,
                      min_margin_time_s=time if math.isfinite(margin) else None,
                      min_margin_region=region, samples=self.samples)
        return result


def _check_inputs(times, samples, z_max, z_r, speed_tolerance, gate, force, force_limit):
    times = np.asarray(times, dtype=float)
    samples = np.asarray(samples, dtype=float)
    z_max = np.asarray(z_max, dtype=float)
    if times.ndim != 1 or len(times) < 1:
        raise ValueError(f"times: needs a 1-D array of sample times, got shape {times.shape}")
    if samples.shape != (SAMPLE_SIZE, len(times)):
        raise ValueError(f"samples: needs shape ({SAMPLE_SIZE}, {len(times)}) ([v, d, r, u] per "
                         f"column, as LogVectorOutput's data), got {samples.shape}")
    if z_max.shape != (N_REGIONS,) or not np.all(np.isfinite(z_max) & (z_max > 0)):
        raise ValueError(f"z_max: needs {N_REGIONS} speeds > 0 m/s, got {z_max}")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise ValueError("times: must be finite and strictly increasing")
    if len(times) > 1 and np.max(np.diff(times)) > MAX_PERIOD + _PERIOD_SLACK:
        raise ValueError(f"times: the log period {np.max(np.diff(times)):.4g} s is above the "
                         f"judge's {MAX_PERIOD} s")
    if np.isnan(samples).any():
        raise ValueError("samples: contain NaN")
    if not (math.isfinite(z_r) and z_r >= 0):
        raise ValueError(f"z_r: must be >= 0 m, got {z_r}")
    if not 0 <= speed_tolerance <= 0.5:
        raise ValueError(f"speed_tolerance: must be in [0, 0.5], got {speed_tolerance}")
    if not 0 < gate <= 1:
        raise ValueError(f"gate: must be in (0, 1], got {gate}")
    if (force is None) != (force_limit is None):
        raise ValueError("force and force_limit: give both or neither")
    if force is not None:
        force = np.asarray(force, dtype=float)
        force_limit = np.asarray(force_limit, dtype=float)
        if force.shape != (N_REGIONS, len(times)) or force_limit.shape != (N_REGIONS,):
            raise ValueError(f"force: needs shape ({N_REGIONS}, {len(times)}) and force_limit "
                             f"({N_REGIONS},), got {force.shape} and {force_limit.shape}")
    return times, samples, z_max, force, force_limit


def _next_index(flags: np.ndarray) -> np.ndarray:
    """For each k, the smallest j >= k with flags[j], or len(flags) if none."""
    n = len(flags)
    where = np.append(np.flatnonzero(flags), n)
    return where[np.searchsorted(where, np.arange(n))]


def _intervals(flags: np.ndarray) -> int:
    return int(np.count_nonzero(flags & ~np.concatenate([[False], flags[:-1]])))


def _trailing_mean(values: np.ndarray, count: int) -> np.ndarray:
    """The mean of the last `count` samples (fewer at the start) at each sample."""
    if count <= 1:
        return values
    total = np.cumsum(np.concatenate([[0.0], values]))
    index = np.arange(1, len(values) + 1)
    start = np.maximum(index - count, 0)
    return (total[index] - total[start]) / (index - start)


def judge_run(times, samples, z_max, *, z_r: float, speed_tolerance: float = 0.05,
              gate: float = 0.9, speed_window: float = 0.0, force=None,
              force_limit=None, reaction_time: float | None = None) -> JudgeReport:
    """Judges one run's log (see the module docstring for the rules).

    Args:
        times: (K,) sample times (s), at most `MAX_PERIOD` apart.
        samples: (37, K) the JudgeRecorder's `judge_sample` per column: [v, d_1..12, r_1..12,
            u_1..12] in `BodyRegion` order.
        z_max: (12,) each region's z_dot_max (m/s).
        z_r: the robot's position uncertainty Z_r (m).
        speed_tolerance: a speed above z_dot_max by at most this fraction is within the limit.
        gate: Rule A judges a sample only while the region closes at >= gate v_h.
        speed_window: the judge takes the region's closing speed u as its mean over the last
            `speed_window` seconds (0: per sample), in Rule A and in contact attribution. Give the worker's motion sample period where
            the true motion is a staircase of that period (u is 0, then several times the real
            speed, between its steps).
        force, force_limit: with a physical worker, (12, K) the contact force (N) per region and
            (12,) the regions' Table A.2 limits (N).
        reaction_time: the cell's declared reaction (s) for Rule C; None leaves Rule C out.
    """
    times, samples, z_max, force, force_limit = _check_inputs(
        times, samples, z_max, z_r, speed_tolerance, gate, force, force_limit)
    v = samples[0]
    d_all = samples[1:1 + N_REGIONS]
    r_all = samples[1 + N_REGIONS:1 + 2 * N_REGIONS]
    u_all = samples[1 + 2 * N_REGIONS:]
    if reaction_time is not None and not (math.isfinite(reaction_time) and reaction_time >= 0):
        raise ValueError(f"reaction_time: must be a finite time >= 0 s, got {reaction_time}")
    if not (math.isfinite(speed_window) and 0 <= speed_window <= 1):
        raise ValueError(f"speed_window: must be in [0, 1] s, got {speed_window}")
    near = iso13855.human_approach_speed(0.0)  # within HAND_ARM_DISTANCE
    far = iso13855.human_approach_speed(math.inf)
    dt = np.diff(times, prepend=times[0])  # dt[k]: the interval ending at sample k
    window = max(1, int(round(speed_window / np.median(dt[1:])))) if len(times) > 1 else 1
    end = len(times)
    regions = {}
    for i, region in enumerate(REGIONS):
        d, r, u = d_all[i], r_all[i], u_all[i]
        u_mean = _trailing_mean(u, window)
        z = z_max[i]
        limit = z * (1.0 + speed_tolerance)
        fast = v > limit
        judgement = RegionJudgement(min_distance_m=float(np.min(d)))
        # Rule B.
        margin = np.where(fast, d - z_r, np.inf)
        violating = fast & (d < z_r)
        rule_b = violating.copy()
        # Rule A, on the fast samples where the region closes at >= gate v_h until the robot is slow.
        v_h = np.where(d < iso13855.HAND_ARM_DISTANCE, near, far)
        slow_at = _next_index(v <= z)
        # The gate holds at k while the region keeps closing at >= gate v_h(d_k), the speed that
        # the rule assumes at k.
        gate_fails_at = np.where(v_h == near, _next_index(u_mean < gate * near),
                                 _next_index(u_mean < gate * far))
        travel = np.cumsum(r * dt)  # travel[m] - travel[k]: towards the region over (k, m]
        rule_a = np.zeros(end, dtype=bool)
        judged = np.flatnonzero(fast & (gate_fails_at >= slow_at))
        judgement.rule_a_judged = len(judged)
        for k in judged:
            j = slow_at[k]
            last = min(j, end - 1)
            duration = times[last] - times[k]
            reach = max(0.0, float(np.max(travel[k:last + 1]) - travel[k]))
            required = max(v_h[k], u_mean[k]) * duration + reach + z_r
            margin[k] = min(margin[k], d[k] - required)
            rule_a[k] = d[k] < required
        violating |= rule_a
        # Rule C, on the other fast samples: the lunge from where the region is, met by the
        # declared reaction (no further than a region could come in that time is worth checking).
        rule_c = np.zeros(end, dtype=bool)
        if reaction_time is not None:
            reach_bound = (near + float(np.max(v))) * reaction_time + z_r
            others = np.flatnonzero(fast & (gate_fails_at < slow_at) & (d < reach_bound))
            for k in others:
                stop = times[k] + min(times[min(slow_at[k], end - 1)] - times[k], reaction_time)
                last = min(int(np.searchsorted(times, stop - 1e-12)), end - 1)
                duration = times[last] - times[k]
                reach = max(0.0, float(np.max(travel[k:last + 1]) - travel[k]))
                required = v_h[k] * duration + reach + z_r
                margin[k] = min(margin[k], d[k] - required)
                rule_c[k] = d[k] < required
        violating |= rule_c
        judgement.rule_c_samples = int(np.count_nonzero(rule_c))
        judgement.violation_samples = int(np.count_nonzero(violating))
        judgement.violations = _intervals(violating)
        judgement.rule_a_samples = int(np.count_nonzero(rule_a))
        judgement.rule_b_samples = int(np.count_nonzero(rule_b))
        if np.isfinite(margin).any():
            k = int(np.argmin(margin))
            judgement.min_margin_m = float(margin[k])
            judgement.min_margin_time_s = float(times[k])
        # Contacts.
        contact = d <= 0
        onsets = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
        judgement.contacts = len(onsets)
        stops = np.append(onsets[1:], end)
        for k, stop in zip(onsets, stops):
            robot_too_fast = r[k] > limit
            worker_caused = not robot_too_fast and u_mean[k] > r[k]
            over_table = False
            if force is not None and not worker_caused:
                # The contact lasts from its onset to the first sample without contact.
                after = np.flatnonzero(~contact[k:stop])
                last = k + int(after[0]) if len(after) else stop
                over_table = bool(np.max(force[i, k:last]) > force_limit[i])
            judgement.pfl_violations += int(robot_too_fast or over_table)
            judgement.worker_caused_contacts += int(worker_caused)
            if region is BodyRegion.SKULL_FOREHEAD and not worker_caused:
                judgement.skull_contacts += 1
        regions[region.value] = judgement
    period = float(np.max(np.diff(times))) if len(times) > 1 else 0.0
    return JudgeReport(regions=regions, samples=end, period_s=period, z_r_m=float(z_r),
                       gate=gate, speed_tolerance=speed_tolerance, speed_window_s=speed_window,
                       reaction_time_s=reaction_time)
