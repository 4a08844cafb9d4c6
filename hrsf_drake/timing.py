"""The latency chain of a safety approach, resolved in one place from the scenario and the presets.

From an event (the worker moves) to the robot acting on it:

    sensing (the sensor's worst case) ─▶ staleness (the limiter samples every control period)
        ─▶ t_Adj (the safety PLC's path, `safety.plc_delay`) ─▶ the time scaler's next period
        ─▶ braking to the region's z_dot_max (T_s)

- a camera approach: sensing is the perception's worst case (the oracle's frame cycle with its
  per-frame latency P = (t_Lat-Max - t_Adj) / 2, or the network's t_Lat-Max without t_Adj); the limiter
  accepts an output up to sensing + one control period old (`staleness_budget`); the reaction latency
  T_lat of S_h is that budget + t_Adj + one period;
- the laser scanner: sensing is its response time; no staleness check (None);
- an approach without a sensor: sensing 0, no staleness check.

S_r's robot reaction (`robot_reaction_time`) runs from the robot state that the hull is computed from
until the time scaler acts on a new cap. The judge's Rule C reads the reaction that the data sheets
declare (`declared_reaction`), never the approach's own chain: the sensor's declared worst case, two
PLC cycles and the braking time from full speed, 1 / a (`braking_time`).

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import math


def _check(name: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0 s, got {value}")


@dataclasses.dataclass(frozen=True)
class Timing:
    """The latency chain of a safety approach (s), and what S_p and the monitor take from it."""

    sensing_latency: float  # worst case from an event to the sensor's output
    # The oldest sensor output the limiter accepts; None: the approach has none to age.
    staleness_budget: float | None
    reaction_latency: float  # sensing + staleness + safety PLC (t_Adj) + sampling: T_lat of S_h
    stopping_time: float  # T_s

    def __post_init__(self):
        for name in ("sensing_latency", "reaction_latency", "stopping_time"):
            _check(name, getattr(self, name))
        if self.staleness_budget is not None:
            _check("staleness_budget", self.staleness_budget)

    @property
    def reaction_time(self) -> float:
        """T_lat + T_s: from an event until the robot is at its capped speed."""
        return self.reaction_latency + self.stopping_time


def perception_timing(sensing: float, *, plc_delay: float, control_period: float,
                      stopping_time: float) -> Timing:
    """A camera approach's chain: staleness budget = sensing + one control period (the limiter's
    sampling); T_lat = that budget + t_Adj + one period (the time scaler's next update)."""
    budget = sensing + control_period
    return Timing(sensing, budget, budget + plc_delay + control_period, stopping_time)


def sensor_timing(sensing: float, *, plc_delay: float, control_period: float,
                  stopping_time: float) -> Timing:
    """An approach whose sensor output is not aged by the limiter (the laser scanner: `sensing` its
    response time; none at all: 0): T_lat = sensing + t_Adj + one period."""
    return Timing(sensing, None, sensing + plc_delay + control_period, stopping_time)


def oracle_processing_time(max_latency: float, plc_delay: float) -> float:
    """The oracle's per-frame latency P chosen so that its worst case (the next frame it takes,
    about P later, then P) plus t_Adj matches the preset's t_Lat-Max: P = (t_Lat-Max - t_Adj) / 2."""
    return max(0.0, 0.5 * (max_latency - plc_delay))


def network_sensing(max_latency: float, *, plc_delay: float, frame_period: float) -> float:
    """A network in the loop with a measured latency: its measured t_Lat-Max without t_Adj (a
    frame that takes longer reaches the limiter stale), at least one frame period."""
    return max(frame_period, max_latency - plc_delay)


def robot_reaction_time(*, robot_state_latency: float, plc_delay: float, control_period: float,
                        scaler_period: float) -> float:
    """T_r + t_Adj + the control periods (s): from the robot state that the hull is computed from
    until the time scaler acts on a new cap. The safety logic samples the monitor once per
    `control_period` (a violation waits up to one period), the PLC path takes `plc_delay`, and the
    time scaler applies a cap at its next update (up to one `scaler_period`)."""
    for name, value in (("robot_state_latency", robot_state_latency), ("plc_delay", plc_delay),
                        ("control_period", control_period), ("scaler_period", scaler_period)):
        _check(name, value)
    return robot_state_latency + control_period + plc_delay + scaler_period


def machine_stopping_time(*, plc_delay: float, control_period: float,
                          stopping_time: float) -> float:
    """The machine's part of a guard's stopping time (ISO 13855's T without the sensor's response):
    t_Adj, one control period and T_s: the reaction time of a chain whose sensor takes no time."""
    return sensor_timing(0.0, plc_delay=plc_delay, control_period=control_period,
                         stopping_time=stopping_time).reaction_time


def braking_time(max_path_acceleration: float) -> float:
    """The time (s) the time scaler takes to brake the path speed from 1 to 0 at its acceleration
    bound a (1/s^2): 1 / a, the braking time from full speed that the judge declares."""
    if not (math.isfinite(max_path_acceleration) and max_path_acceleration > 0):
        raise ValueError(f"max_path_acceleration must be finite and > 0, got "
                         f"{max_path_acceleration}")
    return 1.0 / max_path_acceleration


def declared_reaction(declared_sensing: float, *, control_period: float,
                      max_path_acceleration: float) -> float:
    """The reaction the cell's data sheets declare (the judge's Rule C): the sensor's declared worst
    case (t_Adj included), two safety-PLC cycles, and the braking time from full speed."""
    _check("declared_sensing", declared_sensing)
    return declared_sensing + 2.0 * control_period + braking_time(max_path_acceleration)
