"""The RGB-D camera's depth noise, as a Drake system (the maths is `hrsf_drake.camera_config`)."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from hrsf_drake.camera_config import DepthNoiseConfig, apply_depth_noise, frame_rng


class DepthNoise(LeafSystem):
    """Adds the D435i-like depth noise of `DepthNoiseConfig` to a depth image.

    .. pydrake_system::

        name: DepthNoise
        input_ports:
        - depth_image
        output_ports:
        - depth_image

    Both ports carry an ImageDepth32F (z-depth in m; 0 and +inf mark pixels without depth).
    Valid pixels get Gaussian noise with the RMS of the D435i's formula z^2 * subpixel / (f * B), then
    holes (0) at random and at depth steps, then rounding to the depth unit
    (`camera_config.apply_depth_noise`). The noise of a frame is a pure function of the seed and
    the frame index round(t * fps): evaluating the output twice at the same time gives the same image,
    and the system has no state.
    """

    def __init__(self, noise: DepthNoiseConfig, *, width: int, height: int, fps: float):
        super().__init__()
        noise.validate()
        self._noise = noise
        self._fps = float(fps)
        self._in = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height)))
        self._out = self.DeclareAbstractOutputPort(
            "depth_image", lambda: AbstractValue.Make(ImageDepth32F(width, height)), self._calc,
            prerequisites_of_calc={self.input_port_ticket(self._in.get_index()),
                                   self.time_ticket()})

    def frame_index(self, time: float) -> int:
        return int(round(time * self._fps))

    def _calc(self, context, output):
        image = self._in.Eval(context)
        rng = frame_rng(self._noise.seed, self.frame_index(context.get_time()))
        noisy = apply_depth_noise(image.data, self._noise, rng)
        out = output.get_mutable_value()
        out.resize(image.width(), image.height())
        out.mutable_data[:] = noisy.reshape(out.mutable_data.shape)
