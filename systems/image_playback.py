"""ImagePlayback: recorded RGB-D frames played back as a camera's image ports."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U


class ImagePlayback(LeafSystem):
    """Plays back recorded frames in a loop, one every 1 / fps seconds.

    .. pydrake_system::

        name: ImagePlayback
        input_ports:
        output_ports:
        - color_image
        - depth_image

    Frame k = floor(t * fps) mod N of the recorded colour (H x W x 3 uint8 RGB) and depth (H x W
    float32 m) images is on the ports at time t: a pure function of time, for studies and tests
    that need a perception system's inputs without rendering (the latency study).
    """

    def __init__(self, colors: list[np.ndarray], depths: list[np.ndarray], fps: float):
        super().__init__()
        if not colors or len(colors) != len(depths):
            raise ValueError("need as many colour as depth images, at least one")
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        h, w = np.asarray(depths[0]).shape[:2]
        self._fps = float(fps)
        self._colors, self._depths = [], []
        for color, depth in zip(colors, depths):
            image = ImageRgba8U(w, h)
            image.mutable_data[:, :, :3] = np.asarray(color)[:, :, :3]
            image.mutable_data[:, :, 3] = 255
            self._colors.append(image)
            d = ImageDepth32F(w, h)
            d.mutable_data[:, :, 0] = np.asarray(depth, dtype=np.float32).reshape(h, w)
            self._depths.append(d)
        self.DeclareAbstractOutputPort(
            "color_image", lambda: AbstractValue.Make(ImageRgba8U(w, h)),
            lambda context, out: out.set_value(self._colors[self.frame(context.get_time())]),
            prerequisites_of_calc={self.time_ticket()})
        self.DeclareAbstractOutputPort(
            "depth_image", lambda: AbstractValue.Make(ImageDepth32F(w, h)),
            lambda context, out: out.set_value(self._depths[self.frame(context.get_time())]),
            prerequisites_of_calc={self.time_ticket()})

    def frame(self, time: float) -> int:
        return int(math.floor(time * self._fps + 1e-6)) % len(self._colors)
