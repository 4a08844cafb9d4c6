"""Perception: one of the paper's four deep-learning methods on the camera's images, in the loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from hrsf_drake.hull import CUBOID_SIZE
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.types import PerceptionOutput, failed_output

_TIME_EPS = 1e-9


@dataclasses.dataclass(frozen=True)
class _PipelineState:
    pending: PerceptionOutput | None = None  # processed, not yet released
    published: PerceptionOutput | None = None  # the latest released output
    busy_until: float = 0.0  # no new frame is taken before this time
    frames_processed: int = 0


class Perception(LeafSystem):
    """A perception method (network + the paper's 3D extraction) on the RGB-D camera's frames.

    .. pydrake_system::

        name: Perception
        input_ports:
        - color_image
        - depth_image
        - hull
        output_ports:
        - body_points

    - ``color_image`` (ImageRgba8U) and ``depth_image`` (ImageDepth32F, aligned to colour): the
      camera's images (`diagrams.camera.add_camera`).
    - ``hull`` (6): the robot's protective cuboid (x_min, x_max, y_min, y_max, z_min, z_max), the
      reference of "closest" in the 3D extraction.
    - ``body_points`` (abstract): the latest released `PerceptionOutput`, None before the first.

    Timing. Frames come every `frame_period` s (a periodic unrestricted update). The pipeline is
    sequential: when it is free it takes the frame (evaluating its image inputs at the capture time,
    which renders them), runs the method (`PerceptionMethod.run`) and releases the result at
    capture time + latency; frames that arrive while it is busy are skipped. The latency is either
    configured (`latency`, standing for t_Cap + t_Alg + t_3D) or measured: `t_cap` plus the real wall
    time of the network's inference and decoding (t_Alg) and of the 3D extraction (t_3D), as the
    output's `timings` report them; the render time of the simulated camera is not part of it.
    t_Adj (the robot's speed adjustment) is downstream, in the safety PLC's delay.

    Fails safe: an exception in the method gives a FAILED output with the reason, released like any
    other; a person seen without any valid depth is FAILED too, never "nobody there".
    """

    def __init__(self, method: PerceptionMethod, *, frame_period: float,
                 latency: float | None = None, t_cap: float = 0.0):
        super().__init__()
        if not frame_period > 0:
            raise ValueError(f"frame_period must be > 0 s, got {frame_period}")
        if latency is not None and not latency >= 0:
            raise ValueError(f"latency must be >= 0 s, got {latency}")
        if not t_cap >= 0:
            raise ValueError(f"t_cap must be >= 0 s, got {t_cap}")
        self._method = method
        self._frame_period = frame_period
        self._latency = latency
        self._t_cap = t_cap
        k = method.intrinsics
        self._color = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U(k.width, k.height)))
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(k.width, k.height)))
        self._hull = self.DeclareVectorInputPort("hull", BasicVector(CUBOID_SIZE))
        self._state = self.DeclareAbstractState(AbstractValue.Make(_PipelineState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(frame_period, 0.0, self._on_frame)
        self._out = self.DeclareAbstractOutputPort(
            "body_points", lambda: AbstractValue.Make(None), self._calc_body_points,
            prerequisites_of_calc={self.abstract_state_ticket(self._state), self.time_ticket()})

    @property
    def method(self) -> PerceptionMethod:
        return self._method

    @property
    def frame_period(self) -> float:
        return self._frame_period

    @property
    def latency(self) -> float | None:
        """The configured latency (s), or None when it is measured."""
        return self._latency

    def worst_case_latency(self) -> float:
        """For a configured latency L: the longest time (s) from an event to the release of an
        output that shows it, the wait for the next frame taken plus L (measured latencies are
        reported by `sims/perception_latency.py` instead)."""
        if self._latency is None:
            raise ValueError("the latency is measured; it has no configured worst case")
        ticks = max(1, math.ceil(self._latency / self._frame_period - 1e-9))
        return ticks * self._frame_period + self._latency

    def frames_processed(self, context) -> int:
        return context.get_abstract_state(self._state).get_value().frames_processed

    def process_frame(self, context, capture_time: float) -> PerceptionOutput:
        """Runs the method on the inputs of `context` as a frame captured at `capture_time`."""
        name = self._method.method.value
        try:
            color = self._color.Eval(context).data
            depth = self._depth.Eval(context).data
            hull = np.asarray(self._hull.Eval(context), dtype=float)
        except Exception as e:  # noqa: BLE001 - a missing input must fail safe as well
            release = capture_time + (self._latency if self._latency is not None else self._t_cap)
            return failed_output(name, capture_time, release, f"{type(e).__name__}: {e}")
        release = None if self._latency is None else capture_time + self._latency
        return self._method.process(color, depth, hull, capture_time, release_time=release,
                                    t_cap=self._t_cap)

    def _on_frame(self, context, state):
        current = context.get_abstract_state(self._state).get_value()
        t = context.get_time()
        pending, published = current.pending, current.published
        if pending is not None and pending.release_time <= t + _TIME_EPS:
            pending, published = None, pending
        busy_until, frames = current.busy_until, current.frames_processed
        if pending is None and t + _TIME_EPS >= busy_until:
            pending = self.process_frame(context, t)
            busy_until = pending.release_time
            frames += 1
        state.get_mutable_abstract_state(self._state).set_value(
            _PipelineState(pending, published, busy_until, frames))

    def _calc_body_points(self, context, output):
        current = context.get_abstract_state(self._state).get_value()
        latest = current.published
        if current.pending is not None and \
                current.pending.release_time <= context.get_time() + _TIME_EPS:
            latest = current.pending
        output.set_value(latest)
