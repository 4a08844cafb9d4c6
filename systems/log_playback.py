"""LogPlayback: a logged vector signal played back as a zero-order hold of its samples."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem


@dataclasses.dataclass(frozen=True)
class PlaybackLog:
    """A log's sample times (k,) and values (size x k), as `VectorLog.sample_times()` and
    `.data()` give them."""

    times: np.ndarray
    values: np.ndarray

    def __deepcopy__(self, memo):
        return self  # never changed after it is made


class LogPlayback(LeafSystem):
    """Outputs, at time t, the logged sample of the latest sample time <= t (the first sample
    before it): the signal a logger saw, held between its samples.

    .. pydrake_system::

        name: LogPlayback
        output_ports:
        - y0

    The log is an abstract parameter (`set_log`), so one Diagram plays back a new log in each
    Context. A time before the first sample, or a Context without a log, raises.
    """

    def __init__(self, size: int):
        super().__init__()
        self._size = size
        self._index = self.DeclareAbstractParameter(AbstractValue.Make(
            PlaybackLog(np.zeros(0), np.zeros((size, 0)))))
        self.DeclareVectorOutputPort("y0", size, self._calc,
                                     prerequisites_of_calc={self.time_ticket(),
                                                            self.all_parameters_ticket()})

    def set_log(self, context, times: np.ndarray, values: np.ndarray) -> None:
        times = np.asarray(times, dtype=float)
        values = np.asarray(values, dtype=float).reshape(self._size, -1)
        if values.shape[1] != len(times) or len(times) == 0:
            raise ValueError(f"a log of {len(times)} times needs {self._size} x {len(times)} "
                             f"values, got {values.shape}")
        context.get_mutable_abstract_parameter(self._index).set_value(PlaybackLog(times, values))

    def _calc(self, context, output: BasicVector):
        log = context.get_abstract_parameter(self._index).get_value()
        t = context.get_time()
        k = int(np.searchsorted(log.times, t, side="right")) - 1
        if k < 0:
            raise ValueError(f"no logged sample at or before t = {t} s")
        output.SetFromVector(log.values[:, k])
