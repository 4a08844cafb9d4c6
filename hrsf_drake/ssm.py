"""Speed and separation monitoring (ISO/TS 15066:2016 clause 5.5.4): the protective distance S_p.

    S_p = S_h + S_r + S_s + C + Z_d + Z_r

each term its own function (sources: reference_numbers.md section 3, S-A, S-I, S-J, S-K):

- S_h: the human's travel while the system reacts and the robot stops, v_h (T_r + T_s), with v_h from
  `iso13855.human_approach_speed` (1.6 m/s; 2.0 m/s within 0.5 m).
- S_r: the robot's travel during the robot-state latency T_r, v_r T_r.
- S_s: the robot's stopping distance; zero by default as in the paper (the speed cap is reduced, not
  stopped), else v_r T_s / 2 for a constant deceleration over T_s.
- C: the intrusion distance of ISO 13855 (zero for the paper's RGB-D methods, whose depth error is
  in Z_d; see `iso13855` for 2D sensors).
- Z_d: the human position uncertainty, the Euclidean norm of per-axis error bounds.
- Z_r: the robot position uncertainty, likewise.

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
    """S_h = v_h (T_r + T_s): `latency` is the whole reaction time of the system (perception, the
    safety PLC and the robot's speed adjustment), `stopping_time` the robot's T_s. `human_speed`
    overrides the ISO 13855 approach speed for `separation`."""
    _check_time("latency", latency)
    _check_time("stopping_time", stopping_time)
    v_h = iso13855.human_approach_speed(separation) if human_speed is None else human_speed
    _check_speed("human_speed", v_h)
    return v_h * (latency + stopping_time)


def robot_contribution(robot_latency: float, robot_speed: float) -> float:
    """S_r = v_r T_r: the robot's travel while its state (q) is read and the hull is computed."""
    _check_time("robot_latency", robot_latency)
    _check_speed("robot_speed", robot_speed)
    return robot_speed * robot_latency


def stopping_contribution(robot_speed: float, stopping_time: float = 0.0) -> float:
    """S_s = v_r T_s / 2: the stopping distance at a constant deceleration over T_s (zero if T_s = 0)."""
    _check_time("stopping_time", stopping_time)
    _check_speed("robot_speed", robot_speed)
    return 0.5 * robot_speed * stopping_time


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

    def as_dict(self) -> dict[str, float]:
        return {**dataclasses.asdict(self), "s_p": self.total}


TERM_NAMES = ("s_h", "s_r", "s_s", "c", "z_d", "z_r")


def protective_distance(*, latency: float, robot_latency: float, robot_speed: float,
                        stopping_time: float = 0.0, intrusion: float = 0.0,
                        human_uncertainty: Sequence[float] | float = 0.0,
                        robot_uncertainty: Sequence[float] | float = 0.0,
                        separation: float = math.inf,
                        human_speed: float | None = None) -> ProtectiveDistance:
    """S_p with each of its terms (see the module docstring)."""
    if not (intrusion >= 0 and math.isfinite(intrusion)):
        raise ValueError(f"intrusion distance C must be finite and >= 0 m, got {intrusion}")
    return ProtectiveDistance(
        s_h=human_contribution(latency, stopping_time, separation=separation,
                               human_speed=human_speed),
        s_r=robot_contribution(robot_latency, robot_speed),
        s_s=stopping_contribution(robot_speed, stopping_time),
        c=intrusion,
        z_d=position_uncertainty(human_uncertainty),
        z_r=position_uncertainty(robot_uncertainty),
    )
