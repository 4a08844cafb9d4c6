"""The latency chain of a safety approach: what S_p and the monitors take from it.

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Timing:
    """The latency chain of a safety approach (s), and what S_p and the monitor take from it."""

    sensing_latency: float  # worst case from an event to the sensor's output
    staleness_budget: float  # the oldest output the limiter accepts (perception only)
    reaction_latency: float  # sensing + safety PLC (t_Adj) + sampling: the latency in S_h
    stopping_time: float  # T_s

    @property
    def reaction_time(self) -> float:
        return self.reaction_latency + self.stopping_time
