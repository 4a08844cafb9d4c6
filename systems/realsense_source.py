"""RealSenseSource: a RealSense camera's (or a recording's) aligned RGB-D frames as a camera's ports."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.realsense_io import RealSenseError, RgbdFrame

# Capture times closer than this (s) to a window's edge count as inside it.
_TIME_EPS = 1e-6


class RealSenseFrameError(RuntimeError):
    """The frame on the ports cannot be used (missing, without depth, the camera broken)."""


@dataclasses.dataclass(frozen=True)
class _SourceState:
    frame: RgbdFrame | None = None  # the frame on the ports
    problem: str | None = None  # why the ports have no usable frame (None: they have one)
    ahead: RgbdFrame | None = None  # read from the stream, due at a later frame time
    broken: bool = False  # the stream raised: no further reads
    ended: bool = False  # the recording has no more frames
    frames_read: int = 0

    def __deepcopy__(self, memo):
        return self  # immutable: every update makes a new one


class RealSenseSource(LeafSystem):
    """The frames of a `hrsf_drake.realsense_io.FrameStream` (a live D435i or a recording), with the
    simulated camera's image ports, for the same `Perception` system.

    .. pydrake_system::

        name: RealSenseSource
        output_ports:
        - color_image
        - depth_image
        - image_time
        - intrinsics

    - ``color_image`` (ImageRgba8U) and ``depth_image`` (ImageDepth32F, m, aligned to colour, 0
      where the camera has no depth): the frame due at the latest frame time k * `frame_period`.
    - ``image_time`` (1): that frame's capture time (s since the stream's first frame), NaN without
      a frame.
    - ``intrinsics`` (abstract): the colour stream's `CameraIntrinsics`.

    Timing. The stream is read in unrestricted updates half a frame period before each frame time
    (the first frame at initialization), so that a consumer sampling at k * `frame_period` (the
    Perception system) sees frame k. For a recording (`stream.playback`) frame k is the one whose
    capture time lies within half a period of k * `frame_period`: faster frames in between are
    skipped, and a window without a frame (a dropped frameset) is a missing frame. A live camera
    gives its next frameset (run the Simulator in real time).

    Fails safe: a missing frame, a frameset without colour or depth, a depth image without any
    valid depth, the end of a recording, or a stream that raised (a disconnected camera: no later
    read is tried) makes the image ports raise RealSenseFrameError with the reason, which the
    Perception system turns into a FAILED frame (the most restrictive speed). Never a silent old
    frame.

    The stream is external state (a device or a file read forward): one Simulator per source.
    """

    def __init__(self, stream, *, frame_period: float | None = None):
        super().__init__()
        self._stream = stream
        k: CameraIntrinsics = stream.intrinsics
        self._intrinsics = k
        period = 1.0 / stream.fps if frame_period is None else frame_period
        if not period > 0:
            raise ValueError(f"frame_period must be > 0 s, got {period}")
        self._period = float(period)
        self._strict = bool(getattr(stream, "playback", True))
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(_SourceState()))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.5 * self._period,
                                                     self._on_read)
        state_ticket = {self.abstract_state_ticket(self._state_index)}
        self.DeclareAbstractOutputPort(
            "color_image", lambda: AbstractValue.Make(ImageRgba8U(k.width, k.height)),
            self._calc_color, prerequisites_of_calc=state_ticket)
        self.DeclareAbstractOutputPort(
            "depth_image", lambda: AbstractValue.Make(ImageDepth32F(k.width, k.height)),
            self._calc_depth, prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("image_time", 1, self._calc_time,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareAbstractOutputPort(
            "intrinsics", lambda: AbstractValue.Make(k),
            lambda context, output: output.set_value(self._intrinsics),
            prerequisites_of_calc={self.nothing_ticket()})

    @property
    def frame_period(self) -> float:
        return self._period

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def frame(self, context) -> tuple[RgbdFrame | None, str | None]:
        """The frame on the ports and why it cannot be used (None: it can)."""
        state = self._state(context)
        return state.frame, state.problem

    def ended(self, context) -> bool:
        """Whether the recording ended before the frame now due."""
        return self._state(context).ended

    def frames_read(self, context) -> int:
        return self._state(context).frames_read

    def _state(self, context) -> _SourceState:
        return context.get_abstract_state(self._state_index).get_value()

    def _on_initialize(self, context, state):
        self._advance(state, _SourceState(), 0.0)

    def _on_read(self, context, state):
        self._advance(state, self._state(context), context.get_time() + 0.5 * self._period)

    def _advance(self, state, current: _SourceState, due: float):
        """Reads the frame due at `due` (s) into the state."""
        source = getattr(self._stream, "source", "RealSense stream")
        if current.broken or current.ended:
            return  # the latched failure (or the end) stays on the ports
        ahead, read = current.ahead, current.frames_read
        frame, problem, ended = None, None, False
        try:
            while True:
                candidate, ahead = (ahead, None) if ahead is not None else (
                    self._stream.next_frame(), None)
                if candidate is None:
                    problem = f"{source}: no more frames (the recording ended)"
                    ended = True
                    break
                read += 1
                if self._strict and candidate.capture_time < due - 0.5 * self._period - _TIME_EPS:
                    continue  # captured before this frame's window: skipped
                if self._strict and candidate.capture_time > due + 0.5 * self._period + _TIME_EPS:
                    ahead = candidate
                    problem = f"{source}: no frame captured at t = {due:.4f} s (dropped)"
                    break
                frame = candidate
                reason = candidate.problem()
                if reason is not None:
                    problem = f"{source}: frame {candidate.frame_number}: {reason}"
                break
        except (RealSenseError, RuntimeError) as e:
            new = _SourceState(problem=f"{source}: {e}", broken=True, frames_read=read)
        else:
            new = _SourceState(frame=frame, problem=problem, ahead=ahead, frames_read=read,
                               ended=ended)
        state.get_mutable_abstract_state(self._state_index).set_value(new)

    def _usable(self, context) -> RgbdFrame:
        frame, problem = self.frame(context)
        if problem is not None or frame is None:
            raise RealSenseFrameError(problem or "no frame")
        return frame

    def _calc_color(self, context, output):
        frame = self._usable(context)
        k = self._intrinsics
        image = ImageRgba8U(k.width, k.height)
        image.mutable_data[:, :, :3] = frame.color
        image.mutable_data[:, :, 3] = 255
        output.set_value(image)

    def _calc_depth(self, context, output):
        frame = self._usable(context)
        k = self._intrinsics
        image = ImageDepth32F(k.width, k.height)
        image.mutable_data[:, :, 0] = np.asarray(frame.depth, dtype=np.float32)
        output.set_value(image)

    def _calc_time(self, context, output: BasicVector):
        frame, _ = self.frame(context)
        output.SetFromVector([np.nan if frame is None else frame.capture_time])
