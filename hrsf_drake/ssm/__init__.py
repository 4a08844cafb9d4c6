"""Speed and separation monitoring (ISO/TS 15066:2016 clause 5.5.4): the protective distance S_p.

    S_p = S_h + S_r + S_s + C + Z_d + Z_r

each term its own function (sources: reference_numbers.md section 3, S-A, S-I, S-J, S-K):

- S_h: the human's travel while the system reacts and the robot slows down, v_h (T_lat + T_s), with
  v_h from `iso13855.human_approach_speed` (1.6 m/s; 2.0 m/s within 0.5 m).
- S_r: the robot's travel during its reaction, v_r (T_r + t_Adj + control periods): from the robot
  state that the hull is computed from until the cap acts (`timing.robot_reaction_time`).
- S_s: the robot's braking distance down to the region's z_dot_max, the largest the time scaler can
  produce (`ssm_bounds.braking_bound`), given as a distance.
- C: the intrusion distance of ISO 13855 from the camera's detection capability
  (`iso13855.intrusion_distance_orthogonal`, d from `ssm_bounds.detection_capability`).
- Z_d: the human position uncertainty, a high quantile of the position error (or the norm of
  per-axis bounds).
- Z_r: the robot position uncertainty, the norm of per-axis bounds.

`python -m hrsf_drake.ssm --explain --method M` prints each term of a method with its formula and
numbers (`hrsf_drake.diagrams.ssm_terms`).

Distances in m, times in s, speeds in m/s. Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from hrsf_drake import iso13855


def _check_time(name: str, value: float) -> None:
    if not (value >= 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite time >= 0 s, got {value}")


def _check_speed(name: str, value: float) -> None:
    if not (value >= 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite speed >= 0 m/s, got {value}")


def human_contribution(latency: float, stopping_time: float = 0.0, *,
                       separation: float = math.inf, human_speed: float | None = None) -> float:
    """S_h = v_h (T_lat + T_s): `latency` is the whole reaction time of the system (perception, the
    safety PLC and the robot's speed adjustment), `stopping_time` the robot's T_s (its longest time
    to get below the region's z_dot_max). `human_speed` overrides the ISO 13855 approach speed for
    `separation`."""
    _check_time("latency", latency)
    _check_time("stopping_time", stopping_time)
    v_h = iso13855.human_approach_speed(separation) if human_speed is None else human_speed
    _check_speed("human_speed", v_h)
    return v_h * (latency + stopping_time)


def robot_contribution(robot_latency: float, robot_speed: float) -> float:
    """S_r = v_r T: the robot's travel during its reaction time T (s) at speed v_r (m/s)."""
    _check_time("robot_latency", robot_latency)
    _check_speed("robot_speed", robot_speed)
    return robot_speed * robot_latency


def stopping_contribution(stopping_distance: float) -> float:
    """S_s (m): the robot's braking distance, as computed by `ssm_bounds.braking_bound`."""
    if not (stopping_distance >= 0 and math.isfinite(stopping_distance)):
        raise ValueError(f"stopping distance S_s must be finite and >= 0 m, got "
                         f"{stopping_distance}")
    return float(stopping_distance)


def _norm3(name: str, error: Sequence[float] | float) -> float:
    if isinstance(error, (int, float)):
        values = [float(error)]
    else:
        values = [float(e) for e in error]
        if len(values) != 3:
            raise ValueError(f"{name} needs 3 per-axis bounds (x, y, z) in m, got {len(values)}")
    if not all(v >= 0 and math.isfinite(v) for v in values):
        raise ValueError(f"{name} bounds must be finite and >= 0 m, got {values}")
    return math.sqrt(sum(v * v for v in values))


def position_uncertainty(error: Sequence[float] | float) -> float:
    """Z_d or Z_r (m): the norm of the per-axis error bounds (x, y, z), or a single bound as is."""
    return _norm3("position uncertainty", error)


@dataclasses.dataclass(frozen=True)
class ProtectiveDistance:
    """The six terms of S_p (m)."""

    s_h: float
    s_r: float
    s_s: float
    c: float
    z_d: float
    z_r: float

    @property
    def total(self) -> float:
        return self.s_h + self.s_r + self.s_s + self.c + self.z_d + self.z_r

    @property
    def s_p(self) -> float:
        return self.total

    def as_dict(self) -> dict[str, float]:
        return {**dataclasses.asdict(self), "s_p": self.total}


TERM_NAMES = ("s_h", "s_r", "s_s", "c", "z_d", "z_r")


def protective_distance(*, latency: float, robot_latency: float, robot_speed: float,
                        stopping_time: float = 0.0, stopping_distance: float = 0.0,
                        intrusion: float = 0.0,
                        human_uncertainty: Sequence[float] | float = 0.0,
                        robot_uncertainty: Sequence[float] | float = 0.0,
                        separation: float = math.inf,
                        human_speed: float | None = None) -> ProtectiveDistance:
    """S_p with each of its terms (see the module docstring): `latency` T_lat and `stopping_time`
    T_s for S_h, `robot_latency` (the robot's whole reaction) for S_r, `stopping_distance` S_s."""
    if not (intrusion >= 0 and math.isfinite(intrusion)):
        raise ValueError(f"intrusion distance C must be finite and >= 0 m, got {intrusion}")
    return ProtectiveDistance(
        s_h=human_contribution(latency, stopping_time, separation=separation,
                               human_speed=human_speed),
        s_r=robot_contribution(robot_latency, robot_speed),
        s_s=stopping_contribution(stopping_distance),
        c=intrusion,
        z_d=position_uncertainty(human_uncertainty),
        z_r=position_uncertainty(robot_uncertainty),
    )

