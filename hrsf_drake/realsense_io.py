"""Intel RealSense input through `pyrealsense2`: a live D435i or a recording, as aligned RGB-D frames,
and a writer that records frames (rendered ones, for tests) with the SDK's own recorder.

- `open_recording(path)` plays back a recording: this SDK build writes ROS 2 rosbag2 files (`.db3`)
  and reads the older ROS 1 `.bag` too. Playback is not real time: the playback is set
  non-real-time and paused before the pipeline starts it, then sought to 0 and resumed before the
  first frame is read (else the first framesets are dropped), and a frameset whose depth and colour frame numbers differ (the syncer pairs
  frame i with i - 1 when timestamps do not start at 0) is skipped and counted.
- `open_live(width, height, fps)` opens the first connected camera (or `serial`).
- Both give a `FrameStream`: `next_frame()` returns the next `RgbdFrame` with the colour (RGB uint8)
  and the depth aligned to colour (`rs.align` to colour; float32 m, 0 where the camera has no
  depth), the colour stream's intrinsics, and the capture time (s since the stream's first frame).
  A frameset without depth or without colour is still returned (its image None): the consumer must
  fail safe on it, never skip it.
- `write_recording(path, frames, intrinsics, fps=...)` records frames through `rs.software_device`
  (a depth sensor, z16 with a read-only depth_units option, and a colour sensor, rgb8; the depth
  profile's extrinsics to colour registered as the identity, since the frames are aligned already)
  and `rs.recorder`. Depth is stored in the depth unit (`quantize_depth`).

Problems raise `RealSenseError`, whose message names the file or the device.

Plain Python: no Drake. `pyrealsense2` needs Debian's `libusb-1.0-0` to import.
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from hrsf_drake.camera_config import CameraIntrinsics

# The D435i's depth unit (m per z16 count).
DEPTH_SCALE = 0.001
RECORDING_SUFFIXES = (".db3", ".bag")
# How long `next_frame` waits for a frameset (ms) before a live camera counts as broken.
LIVE_TIMEOUT_MS = 2000
# Non-real-time playback: how long a read waits before the recording counts as ended (ms).
PLAYBACK_TIMEOUT_MS = 1000
_PLAYBACK_POLL_MS = 50


class RealSenseError(RuntimeError):
    """A camera or a recording that cannot be used; the message names the file or the device."""


def _rs():
    try:
        import pyrealsense2 as rs
    except ImportError as e:
        raise RealSenseError(
            f"cannot import pyrealsense2 ({e}): install it (pip install pyrealsense2) and Debian's "
            "libusb-1.0-0 (apt-get install libusb-1.0-0)") from None
    return rs


@dataclasses.dataclass(frozen=True)
class RgbdFrame:
    """One frameset: colour and depth aligned to it, either None where the frameset lacked it."""

    color: np.ndarray | None  # (H, W, 3) uint8 RGB
    depth: np.ndarray | None  # (H, W) float32 m, 0 where the camera has no depth
    capture_time: float  # s since the stream's first frame (the device's timestamps)
    frame_number: int  # the colour frame's number (the depth's where there is no colour)

    def __deepcopy__(self, memo):
        return self  # never changed after it is made

    def problem(self) -> str | None:
        """Why this frame must not be used, or None: a missing image, or no valid depth at all."""
        if self.color is None:
            return "no colour image in the frameset"
        if self.depth is None:
            return "no depth image in the frameset"
        if not np.any(np.isfinite(self.depth) & (self.depth > 0)):
            return "the depth image holds no valid depth (every pixel 0)"
        return None


def quantize_depth(depth: np.ndarray, depth_scale: float = DEPTH_SCALE) -> np.ndarray:
    """The z16 counts (uint16) of a depth image in m: rounded to the depth unit; no return (+inf,
    NaN, <= 0) and depths beyond the z16 range read 0, as the camera writes them."""
    depth = np.asarray(depth, dtype=np.float64)
    counts = np.where(np.isfinite(depth) & (depth > 0), np.rint(depth / depth_scale), 0.0)
    return np.where(counts <= np.iinfo(np.uint16).max, counts, 0.0).astype(np.uint16)


def depth_from_counts(counts: np.ndarray, depth_scale: float) -> np.ndarray:
    """A depth image in m (float32) from z16 counts."""
    return (np.asarray(counts, dtype=np.float32) * np.float32(depth_scale)).astype(np.float32)


def camera_depth(depth: np.ndarray, depth_scale: float = DEPTH_SCALE) -> np.ndarray:
    """A rendered depth image (m) as the camera delivers it: quantised to its depth unit, 0 where
    there is no depth. Rendered frames fed directly go through this, so that they equal their
    recording."""
    return depth_from_counts(quantize_depth(depth, depth_scale), depth_scale)


def camera_intrinsics(k: CameraIntrinsics) -> CameraIntrinsics:
    """`k` as a recording keeps it (the SDK stores intrinsics as float32): what rendered frames fed
    directly use to equal their recording."""
    return CameraIntrinsics(k.width, k.height, *(float(np.float32(v))
                                                 for v in (k.fx, k.fy, k.cx, k.cy)))


def _rs_intrinsics(rs, k: CameraIntrinsics):
    out = rs.intrinsics()
    out.width, out.height = k.width, k.height
    out.fx, out.fy, out.ppx, out.ppy = k.fx, k.fy, k.cx, k.cy
    out.model = rs.distortion.none
    out.coeffs = [0.0] * 5
    return out


def _intrinsics(profile) -> CameraIntrinsics:
    k = profile.as_video_stream_profile().get_intrinsics()
    return CameraIntrinsics(int(k.width), int(k.height), float(k.fx), float(k.fy), float(k.ppx),
                            float(k.ppy))


def _already_aligned(depth_profile, color_profile) -> bool:
    if _intrinsics(depth_profile) != _intrinsics(color_profile):
        return False
    try:
        X = depth_profile.get_extrinsics_to(color_profile)
    except RuntimeError:
        return False
    return (np.allclose(np.asarray(X.rotation), np.eye(3).ravel(), atol=1e-6, rtol=0)
            and np.allclose(np.asarray(X.translation), 0.0, atol=1e-6, rtol=0))


def write_recording(path: str | Path, frames: Iterable[tuple[np.ndarray, np.ndarray]],
                    intrinsics: CameraIntrinsics, *, fps: float,
                    depth_scale: float = DEPTH_SCALE) -> int:
    """Records (colour RGB uint8 H x W x 3, depth m H x W) frames, aligned to colour with
    `intrinsics`, to `path` (a `.db3`: this SDK build records ROS 2 bags), frame i at i / fps s;
    a depth of None records that frame's colour alone. Returns the number of frames written."""
    rs = _rs()
    path = Path(path)
    if path.suffix != ".db3":
        raise RealSenseError(f"{path}: a recording must end in .db3 (this SDK writes ROS 2 bags)")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        path.unlink()
    k = intrinsics
    device = rs.software_device()
    depth_sensor = device.add_sensor("Depth")
    color_sensor = device.add_sensor("Color")
    profiles = []
    for sensor, stream, fmt, bpp, uid in ((depth_sensor, rs.stream.depth, rs.format.z16, 2, 0),
                                          (color_sensor, rs.stream.color, rs.format.rgb8, 3, 1)):
        video = rs.video_stream()
        video.type, video.index, video.uid = stream, 0, uid
        video.width, video.height, video.fps = k.width, k.height, int(round(fps))
        video.bpp, video.fmt = bpp, fmt
        video.intrinsics = _rs_intrinsics(rs, k)
        profiles.append(sensor.add_video_stream(video))
    depth_profile, color_profile = profiles
    depth_sensor.add_read_only_option(rs.option.depth_units, depth_scale)
    identity = rs.extrinsics()
    identity.rotation = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    identity.translation = [0.0, 0.0, 0.0]
    depth_profile.register_extrinsics_to(color_profile, identity)
    device.create_matcher(rs.matchers.default)
    recorder = rs.recorder(str(path), device)
    queue = rs.frame_queue(64)
    depth_sensor.open(depth_profile)
    color_sensor.open(color_profile)
    depth_sensor.start(queue)
    color_sensor.start(queue)
    count = 0
    try:
        for i, (color, depth) in enumerate(frames):
            color = np.ascontiguousarray(np.asarray(color)[:, :, :3], dtype=np.uint8)
            counts = (None if depth is None
                      else np.ascontiguousarray(quantize_depth(depth, depth_scale)))
            shape = (k.height, k.width)
            if color.shape[:2] != shape or (counts is not None and counts.shape != shape):
                raise ValueError(f"frame {i}: images {color.shape[:2]} / "
                                 f"{None if counts is None else counts.shape} do not match the "
                                 f"intrinsics {shape}")
            for sensor, profile, pixels, bpp in ((depth_sensor, depth_profile, counts, 2),
                                                 (color_sensor, color_profile, color, 3)):
                if pixels is None:
                    continue  # a frame without depth (for the fail-safe tests)
                frame = rs.software_video_frame()
                frame.pixels = pixels
                frame.bpp, frame.stride = bpp, bpp * k.width
                frame.timestamp = i * 1000.0 / fps
                frame.domain = rs.timestamp_domain.system_time
                frame.frame_number = i
                frame.profile = profile.as_video_stream_profile()
                if sensor is depth_sensor:
                    frame.depth_units = depth_scale
                sensor.on_video_frame(frame)
            count += 1
    finally:
        for sensor in (depth_sensor, color_sensor):
            sensor.stop()
            sensor.close()
        del recorder  # the file is finished when the recorder goes
    return count


class FrameStream:
    """Aligned RGB-D framesets from a started `rs.pipeline` (`open_recording`, `open_live`)."""

    def __init__(self, pipeline, profile, source: str, *, playback: bool):
        rs = _rs()
        self._rs = rs
        self._pipeline = pipeline
        self.source = source  # the file or the device, for messages
        self.playback = playback
        self._align = rs.align(rs.stream.color)
        streams = {s.stream_type(): s for s in profile.get_streams()}
        if rs.stream.color not in streams:
            self.close()
            raise RealSenseError(f"{source}: has no colour stream")
        if rs.stream.depth not in streams:
            self.close()
            raise RealSenseError(f"{source}: has no depth stream")
        self.intrinsics = _intrinsics(streams[rs.stream.color])
        # rs.align to colour, unless the depth is aligned already (the same intrinsics and the
        # identity between the two: a recording of aligned frames), where it is the identity map
        # and would only add rounding holes.
        self.aligned = _already_aligned(streams[rs.stream.depth], streams[rs.stream.color])
        self.fps = float(streams[rs.stream.color].fps())
        self._device = profile.get_device()
        self.depth_scale = float(self._device.first_depth_sensor().get_depth_scale())
        self.skipped = 0  # framesets dropped because their frame numbers differ
        self._t0: float | None = None
        self._closed = False

    def next_frame(self) -> RgbdFrame | None:
        """The next frameset; None at the end of a recording. A live camera that sends nothing for
        LIVE_TIMEOUT_MS raises RealSenseError."""
        while True:
            ok, frames = self._wait()
            if not ok:
                if self.playback:
                    return None
                raise RealSenseError(f"{self.source}: no frame within {LIVE_TIMEOUT_MS} ms "
                                     "(camera disconnected or stalled?)")
            depth, color = frames.get_depth_frame(), frames.get_color_frame()
            if depth and color and depth.get_frame_number() != color.get_frame_number():
                self.skipped += 1
                continue
            if depth and color and not self.aligned:
                frames = self._align.process(frames)
                depth, color = frames.get_depth_frame(), frames.get_color_frame()
            first = color if color else depth
            if self._t0 is None:
                self._t0 = first.get_timestamp()
            return RgbdFrame(
                color=np.asanyarray(color.get_data()).copy() if color else None,
                depth=(depth_from_counts(np.asanyarray(depth.get_data()), self.depth_scale)
                       if depth else None),
                capture_time=(first.get_timestamp() - self._t0) / 1000.0,
                frame_number=int(first.get_frame_number()))

    def _wait(self):
        """(ok, frameset): a live camera's next within LIVE_TIMEOUT_MS; a recording's next, or
        not ok once the playback has stopped at its end (or PLAYBACK_TIMEOUT_MS went by)."""
        rs = self._rs
        try:
            if not self.playback:
                return self._pipeline.try_wait_for_frames(LIVE_TIMEOUT_MS)
            playback = self._device.as_playback()
            waited = 0
            while waited < PLAYBACK_TIMEOUT_MS:
                ok, frames = self._pipeline.try_wait_for_frames(_PLAYBACK_POLL_MS)
                if ok or playback.current_status() == rs.playback_status.stopped:
                    return ok, frames
                waited += _PLAYBACK_POLL_MS
            return False, None
        except RuntimeError as e:
            raise RealSenseError(f"{self.source}: reading a frame failed: {e}") from None

    def __iter__(self) -> Iterator[RgbdFrame]:
        while (frame := self.next_frame()) is not None:
            yield frame

    def close(self) -> None:
        if not getattr(self, "_closed", True):
            self._closed = True
            try:
                self._pipeline.stop()
            except RuntimeError:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_recording(path: str | Path) -> FrameStream:
    """Plays back a recording (`.db3` or `.bag`) frame by frame, not in real time."""
    rs = _rs()
    path = Path(path)
    if path.suffix not in RECORDING_SUFFIXES:
        raise RealSenseError(f"{path}: not a RealSense recording (expected one of "
                             f"{list(RECORDING_SUFFIXES)})")
    if not path.is_file():
        raise RealSenseError(f"{path}: no such recording")
    config = rs.config()
    pipeline = rs.pipeline()
    try:
        config.enable_device_from_file(str(path), repeat_playback=False)
        # The pipeline starts the device that `resolve` made: set it non-real-time and paused
        # before it plays a frame (set after `start`, frames went by in the meantime: the first
        # frameset was sometimes lost even after a seek to 0), then seek to 0 and resume.
        resolved = config.resolve(rs.pipeline_wrapper(pipeline)).get_device().as_playback()
        resolved.set_real_time(False)
        resolved.pause()
        profile = pipeline.start(config)
        playback = profile.get_device().as_playback()
        playback.pause()
        playback.set_real_time(False)
        playback.seek(datetime.timedelta(0))
        playback.resume()
    except RuntimeError as e:
        raise RealSenseError(f"{path}: cannot read the recording: {e}") from None
    return FrameStream(pipeline, profile, str(path), playback=True)


def open_live(*, width: int = 640, height: int = 480, fps: int = 30,
              serial: str | None = None) -> FrameStream:
    """Streams a connected camera (the first one, or `serial`): colour rgb8 and depth z16 at
    `width` x `height` and `fps`."""
    rs = _rs()
    name = f"RealSense camera {serial}" if serial else "RealSense camera"
    devices = rs.context().query_devices()
    if len(devices) == 0:
        raise RealSenseError(f"{name}: no RealSense device connected")
    config = rs.config()
    if serial:
        config.enable_device(serial)
    config.enable_stream(rs.stream.depth, width, height, rs.format.z16, int(fps))
    config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, int(fps))
    pipeline = rs.pipeline()
    try:
        profile = pipeline.start(config)
    except RuntimeError as e:
        raise RealSenseError(f"{name}: cannot start {width}x{height} at {fps} fps: {e}") from None
    return FrameStream(pipeline, profile, name, playback=False)


def read_frames(path: str | Path, max_frames: int | None = None) -> tuple[list[RgbdFrame],
                                                                           FrameStream]:
    """Every frame of a recording (at most `max_frames`) and its (closed) stream, whose
    intrinsics, fps, depth scale and skipped count stay readable."""
    stream = open_recording(path)
    frames = []
    with stream:
        for frame in stream:
            frames.append(frame)
            if max_frames is not None and len(frames) >= max_frames:
                break
    if not frames:
        raise RealSenseError(f"{path}: the recording holds no frames")
    return frames, stream

