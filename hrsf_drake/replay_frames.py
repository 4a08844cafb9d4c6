"""What a browser replay of a run shows per frame, as plain data: the frame times, the speed cap's
state, the text over the scene, and the HTML overlay that prints it.

`diagrams/replay.py` records a run into a Meshcat animation; the animation's frames are the times
`frame_times` gives (the last one is the run's end, so the animation lasts exactly as long as the
run). Each frame's signals are the logged values held from the last sample at or before it
(`held`), as the loop's zero-order holds would read them. The speed cap's state colours the S_p
envelope: `CLEAR` (the approach's full speed), `REDUCED` (a lower cap), `STOP` (zero or
NaN). Meshcat has no text object, so the text is an HTML overlay (`overlay_html`) that reads
the animation's time each browser frame and shows the frame's line; it names nothing from the
network.

No Drake here: numpy and strings.
"""

from __future__ import annotations

import dataclasses
import enum
import html
import json
import math

import numpy as np

# Frames per second of a replay (about; `frame_times` fits a whole number of frames in the run).
DEFAULT_FPS = 30.0
# m/s: a cap this close to zero is a stop, this close to full speed is full speed.
_SPEED_TOLERANCE = 1e-6


class CapState(enum.Enum):
    CLEAR = "clear"
    REDUCED = "reduced"
    STOP = "stop"


# The S_p envelope's colour (r, g, b, a) per state: green, orange, red, translucent.
STATE_RGBA = {CapState.CLEAR: (0.1, 0.75, 0.2, 0.12),
              CapState.REDUCED: (1.0, 0.55, 0.0, 0.15),
              CapState.STOP: (0.9, 0.05, 0.05, 0.18)}


def frame_times(duration: float, fps: float = DEFAULT_FPS) -> tuple[np.ndarray, float]:
    """The frames' times (s) from 0 to `duration` inclusive and the frame rate that fits a whole
    number of frames (at least one) into `duration` at about `fps`."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"a replay needs a run of positive duration, got {duration} s")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    count = max(1, round(duration * fps))
    rate = count / duration
    return np.arange(count + 1) / rate, rate


def held(times: np.ndarray, sample_times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """`values` (k x N, sampled at `sample_times`) at `times`: the last sample at or before each
    (the first sample before the log starts). Returns k x len(times)."""
    values = np.atleast_2d(values)
    if values.shape[1] != len(sample_times) or len(sample_times) == 0:
        raise ValueError(f"a log of {len(sample_times)} samples has values of shape "
                         f"{values.shape}")
    index = np.clip(np.searchsorted(sample_times, times, side="right") - 1, 0,
                    len(sample_times) - 1)
    return values[:, index]


def cap_state(cap: float, full_speed: float) -> CapState:
    """The state of a speed cap (m/s) against the approach's full speed (NaN: STOP)."""
    if not cap > _SPEED_TOLERANCE:
        return CapState.STOP
    if cap < full_speed - _SPEED_TOLERANCE:
        return CapState.REDUCED
    return CapState.CLEAR


@dataclasses.dataclass(frozen=True)
class FrameText:
    """One frame's signals for the overlay."""

    time: float  # s
    speed_cap: float  # m/s
    state: CapState
    region: str  # the limiting (or closest) region, "fail-safe", or "" (nobody in view, no S_p)
    separation: float  # m, that region's distance to the hull (NaN: none)
    s_p: float  # m, its S_p (NaN: none)

    def line(self) -> str:
        text = f"t = {self.time:6.2f} s   speed cap {self.speed_cap:.3f} m/s ({self.state.value})"
        if self.region and math.isfinite(self.s_p):
            relation = "<" if self.separation < self.s_p else ">="
            text += (f"   {self.region}: d = {self.separation:.2f} m {relation} "
                     f"S_p = {self.s_p:.2f} m")
        elif self.region:
            text += f"   {self.region}"
        return text


_OVERLAY_STYLE = ("position:fixed;left:8px;bottom:8px;z-index:10;padding:6px 10px;"
                  "font:14px monospace;white-space:pre;color:#fff;background:rgba(0,0,0,0.65);"
                  "border-radius:4px;pointer-events:none")
_SWATCH = "display:inline-block;width:10px;height:10px;margin:0 4px 0 10px;background:{}"


def _css_colour(state: CapState) -> str:
    r, g, b, _ = STATE_RGBA[state]
    return f"rgb({round(255 * r)},{round(255 * g)},{round(255 * b)})"


def overlay_html(title: str, frames: list[FrameText], fps: float, *,
                 key: str | None = "S_p envelope") -> str:
    """A <div> and a <script> to put before </body> of a Meshcat page: the title, the colour key
    of what the page colours by the cap's state (`key`: its name, e.g. the S_p envelope or the
    scanner's protective field; None: nothing), and the line of the frame at the animation's
    current time (the last frame at or before it, as the animation's own discrete tracks hold)."""
    lines = [frame.line() for frame in frames]
    colours = [_css_colour(frame.state) for frame in frames]
    key = "" if key is None else f"   {html.escape(key)}:" + "".join(
        f'<span style="{_SWATCH.format(_css_colour(s))}"></span>{s.value}' for s in CapState)
    data = json.dumps({"fps": fps, "lines": lines, "colours": colours})
    return f"""
<div id="hrsf-overlay" style="{_OVERLAY_STYLE}"><b>{html.escape(title)}</b>{key}
<span id="hrsf-line">{html.escape(lines[0])}</span></div>
<script>
(function () {{
  const data = {data};
  const line = document.getElementById("hrsf-line");
  function tick() {{
    const animator = viewer.animator;
    const t = animator.actions.reduce((m, a) => Math.max(m, a.time), 0);
    const k = Math.min(data.lines.length - 1, Math.max(0, Math.floor(t * data.fps + 1e-6)));
    if (line.dataset.frame !== String(k)) {{
      line.dataset.frame = String(k);
      line.textContent = data.lines[k];
      line.style.color = data.colours[k];
    }}
    requestAnimationFrame(tick);
  }}
  requestAnimationFrame(tick);
}})();
</script>
"""


def add_overlay(page: str, overlay: str) -> str:
    """`page` (a Meshcat StaticHtml) with `overlay` before its </body>."""
    end = page.rfind("</body>")
    if end < 0:
        raise ValueError("the Meshcat page has no </body>")
    return page[:end] + overlay + page[end:]
