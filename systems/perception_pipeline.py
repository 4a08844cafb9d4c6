"""PerceptionPipeline: the frame timing shared by every perception method (oracle and models)."""

from __future__ import annotations

import dataclasses
import math
import time

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from hrsf_drake.perception.types import BodyPoint, PerceptionOutput, PerceptionStatus

# Times closer than this (s) count as equal (floating-point event times).
_TIME_EPS = 1e-9


@dataclasses.dataclass(frozen=True)
class FrameResult:
    """What a method found in one frame; the pipeline adds the timing."""

    status: PerceptionStatus
    points: tuple[tuple, ...] = ()  # (region | None, p_W, depth, confidence) per point
    message: str = ""
    # Stage durations (s) measured while processing (t_alg, t_3d, ...), for logs and latency.
    timings: tuple[tuple[str, float], ...] = ()
    # For a measured latency: the part of `_process`'s wall time that the real system spends
    # (e.g. t_Alg + t_3D without the simulated camera's render time); None counts all of it.
    measured_time: float | None = None


@dataclasses.dataclass(frozen=True)
class _PipelineState:
    pending: PerceptionOutput | None = None  # captured, not yet released
    published: PerceptionOutput | None = None  # the latest released output
    busy_until: float = 0.0  # the pipeline takes no new frame before this time
    frames_processed: int = 0

    def __deepcopy__(self, memo):
        return self  # immutable: every update makes a new one


class PerceptionPipeline(LeafSystem):
    """Base class: frames captured at a fixed rate, processed one at a time, released late.

    .. pydrake_system::

        name: PerceptionPipeline
        input_ports:
        - (declared by the subclass)
        output_ports:
        - body_points

    - ``body_points`` (abstract): the latest released `PerceptionOutput`, or None before the first
      release.

    Timing. A camera delivers a frame every `frame_period` seconds (a periodic unrestricted update).
    The pipeline is sequential: it takes a frame only when it is free, processes it (the subclass's
    `_process`, evaluated at the capture time on the inputs of that instant), and releases the result
    at capture_time + latency; frames arriving while it is busy are dropped. The latency is either
    configured (`processing_time`, covering t_Cap + t_Alg + t_3D) or measured: the wall-clock time
    `_process` took (or the part of it that the result reports as `measured_time`, which leaves
    out simulation artefacts such as rendering the camera's images), plus `capture_time`. So an
    event just after a capture is seen at worst (frame period rounded up to the latency) + latency
    later, as in the paper's measurements.

    Fails safe: an exception in `_process` becomes a FAILED output (with the exception's message),
    released like any other; the safety logic treats it as the most restrictive case.

    `stall` ([start, end) s, a fault for fail-safe tests): the camera or the network hangs: no frame
    is taken in that window, so the latest output grows stale (the limiter's age check must catch
    it; `hrsf_drake.mutations`' "stale frames accepted" is the defect that would not).
    """

    def __init__(self, *, method: str, frame_period: float, processing_time: float | None,
                 capture_time: float = 0.0, stall: tuple[float, float] | None = None):
        super().__init__()
        if not frame_period > 0:
            raise ValueError(f"frame_period must be > 0 s, got {frame_period}")
        if processing_time is not None and not processing_time >= 0:
            raise ValueError(f"processing_time must be >= 0 s, got {processing_time}")
        if stall is not None and not (len(stall) == 2 and 0 <= stall[0] < stall[1]):
            raise ValueError(f"stall needs [start, end] with 0 <= start < end s, got {stall}")
        self._stall = None if stall is None else (float(stall[0]), float(stall[1]))
        self._method = method
        self._frame_period = frame_period
        self._processing_time = processing_time
        self._capture_time = capture_time
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(_PipelineState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(frame_period, 0.0, self._on_frame)
        self.DeclareAbstractOutputPort(
            "body_points", lambda: AbstractValue.Make(None), self._calc_body_points,
            prerequisites_of_calc={self.abstract_state_ticket(self._state_index),
                                   self.time_ticket()})

    @property
    def method(self) -> str:
        return self._method

    @property
    def frame_period(self) -> float:
        return self._frame_period

    @property
    def processing_time(self) -> float | None:
        """The configured latency of one frame (s), or None when it is measured."""
        return self._processing_time

    def worst_case_latency(self) -> float:
        """The longest time (s) from an event until an output that shows it is released, for a
        configured processing time: the wait for the next frame the pipeline takes, plus the
        processing. (Measured latencies are reported by the run instead.)"""
        if self._processing_time is None:
            raise ValueError("the latency is measured; it has no configured worst case")
        ticks = max(1, math.ceil(self._processing_time / self._frame_period - 1e-9))
        return ticks * self._frame_period + self._processing_time

    @property
    def stall(self) -> tuple[float, float] | None:
        """The window [start, end) (s) in which no frame is taken (a fault), or None."""
        return self._stall

    def _stalled(self, t: float) -> bool:
        return self._stall is not None and self._stall[0] - _TIME_EPS <= t < self._stall[1]

    def _process(self, context, capture_time: float) -> FrameResult:
        raise NotImplementedError

    def _state(self, context) -> _PipelineState:
        return context.get_abstract_state(self._state_index).get_value()

    def _on_frame(self, context, state):
        current = self._state(context)
        t = context.get_time()
        pending, published = current.pending, current.published
        if pending is not None and pending.release_time <= t + _TIME_EPS:
            pending, published = None, pending
        busy_until, frames = current.busy_until, current.frames_processed
        if pending is None and t + _TIME_EPS >= busy_until and not self._stalled(t):
            start = time.perf_counter()
            try:
                result = self._process(context, t)
            except Exception as e:  # noqa: BLE001 - any failure of a method must fail safe
                result = FrameResult(PerceptionStatus.FAILED, message=f"{type(e).__name__}: {e}")
            wall = time.perf_counter() - start
            if result.measured_time is not None:
                wall = result.measured_time
            latency = (self._processing_time if self._processing_time is not None
                       else self._capture_time + wall)
            timings = result.timings
            if self._processing_time is None:
                timings = (("t_cap", self._capture_time), ("t_total", wall)) + timings
            points = tuple(BodyPoint(region, p_W, depth, confidence, t)
                           for region, p_W, depth, confidence in result.points)
            pending = PerceptionOutput(
                method=self._method, capture_time=t, release_time=t + latency,
                status=result.status, points=points, message=result.message, timings=timings)
            busy_until = t + latency
            frames += 1
        state.get_mutable_abstract_state(self._state_index).set_value(
            _PipelineState(pending, published, busy_until, frames))

    def _calc_body_points(self, context, output):
        current = self._state(context)
        latest = current.published
        if current.pending is not None and current.pending.release_time <= (
                context.get_time() + _TIME_EPS):
            latest = current.pending
        output.set_value(latest)
