"""Measurements on logged runs: the cycle time.

Plain Python and numpy: no Drake.
"""

from __future__ import annotations

import dataclasses

import numpy as np

# A joint further than this from its home position (rad) counts as having left home.
HOME_TOLERANCE = 1e-3


@dataclasses.dataclass(frozen=True)
class CycleTime:
    start: float  # s, when the robot left home
    end: float  # s, when it was back home for good
    returned_home: bool

    @property
    def duration(self) -> float:
        return self.end - self.start


def measure_cycle_time(times: np.ndarray, q: np.ndarray, home: np.ndarray,
                       tolerance: float = HOME_TOLERANCE) -> CycleTime:
    """The paper's t_cycle: from leaving the home pose until being back in it, from a log.

    `times` has N samples, `q` is N x n (or n x N) joint positions. Raises ValueError if the robot
    never left home. If it has not come back by the last sample, `returned_home` is False and `end`
    is the last sample's time.
    """
    times = np.asarray(times, dtype=float)
    q = np.asarray(q, dtype=float)
    home = np.asarray(home, dtype=float)
    if q.ndim != 2:
        raise ValueError(f"q must be a 2D array of joint positions, got shape {q.shape}")
    if q.shape[0] != len(times) and q.shape[1] == len(times):
        q = q.T
    if q.shape != (len(times), len(home)):
        raise ValueError(f"q has shape {q.shape}, expected ({len(times)}, {len(home)})")
    away = np.max(np.abs(q - home), axis=1) > tolerance
    if not away.any():
        raise ValueError("the robot never left its home pose")
    first = int(np.argmax(away))
    last = len(away) - 1 - int(np.argmax(away[::-1]))
    returned = last + 1 < len(times)
    end = times[last + 1] if returned else times[-1]
    return CycleTime(start=float(times[first]), end=float(end), returned_home=returned)
