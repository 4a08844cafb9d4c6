"""The perception networks: small fully convolutional torch models, one per method.

All share one design, sized to run in well under 30 ms per 424 x 240 frame on 2 CPU cores: an
encoder of depthwise-separable convolutions (strides 2 to 32), a feature-pyramid decoder to
stride 4, and for the dense outputs a light refinement to stride 2. The head (its channels, its
stride, its initial bias) and the decoding of its output are the method's
(`method_specs.<method>`): boxes at stride 4, masks, keypoint heatmaps and part logits at stride 2.

The networks take RGB uint8 images converted by `to_input` (N x 3 x H x W float, normalised).
"""

from __future__ import annotations

import contextlib

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hrsf_drake.perception.methods import Method


@contextlib.contextmanager
def denormals_flushed():
    """Inside the block, denormal floats are flushed to zero (they make CPU convolutions an order
    of magnitude slower). The flag is CPU state of the whole thread, which Drake's and every other
    library's floating point shares, so it is restored to IEEE behaviour on leaving."""
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)

ARCH_VERSION = 1
DEFAULT_WIDTHS = (16, 32, 64, 128, 160)
DEFAULT_DECODER = 48
DEFAULT_FINE = 24
BOX_STRIDE = 4
DENSE_STRIDE = 2


def _cbr(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


def _ds(cin, cout, stride=1, dilation=1):
    """Depthwise-separable 3 x 3 convolution with batch norm and ReLU."""
    return nn.Sequential(
        nn.Conv2d(cin, cin, 3, stride, dilation, dilation=dilation, groups=cin, bias=False),
        nn.BatchNorm2d(cin), nn.ReLU(inplace=True),
        nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def _up(x, like):
    return F.interpolate(x, size=like.shape[-2:], mode="bilinear", align_corners=False)


class PerceptionNet(nn.Module):
    """Encoder, pyramid decoder and the head of `method` (see the module docstring)."""

    def __init__(self, method: Method | str, widths=DEFAULT_WIDTHS, decoder: int = DEFAULT_DECODER,
                 fine: int = DEFAULT_FINE):
        super().__init__()
        self.method = Method.parse(method) if isinstance(method, str) else method
        w0, w1, w2, w3, w4 = widths
        self.stem = _cbr(3, w0, 2)  # /2
        self.enc1 = nn.Sequential(_ds(w0, w1, 2), _ds(w1, w1))  # /4
        self.enc2 = nn.Sequential(_ds(w1, w2, 2), _ds(w2, w2))  # /8
        self.enc3 = nn.Sequential(_ds(w2, w3, 2), _ds(w3, w3), _ds(w3, w3, dilation=2))  # /16
        self.enc4 = nn.Sequential(_ds(w3, w4, 2), _ds(w4, w4))  # /32
        c = decoder
        self.lat4, self.lat3 = nn.Conv2d(w4, c, 1), nn.Conv2d(w3, c, 1)
        self.lat2, self.lat1 = nn.Conv2d(w2, c, 1), nn.Conv2d(w1, c, 1)
        self.dec3, self.dec2, self.dec1 = _ds(c, c), _ds(c, c), _cbr(c, c)
        spec = self.method.spec
        out = spec.output_channels
        self.stride = spec.stride
        if self.stride == DENSE_STRIDE:
            self.reduce = nn.Conv2d(c, fine, 1)
            self.lat0 = nn.Conv2d(w0, fine, 1)
            self.dec0 = _ds(fine, fine)
            self.head = nn.Conv2d(fine, out, 1)
        else:
            self.head = nn.Sequential(_cbr(c, c), nn.Conv2d(c, out, 1))
        spec.init_head((self.head if isinstance(self.head, nn.Conv2d) else self.head[-1]).bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x0 = self.stem(x)
        x1 = self.enc1(x0)
        x2 = self.enc2(x1)
        x3 = self.enc3(x2)
        x4 = self.enc4(x3)
        y = self.lat4(x4)
        y = self.dec3(_up(y, x3) + self.lat3(x3))
        y = self.dec2(_up(y, x2) + self.lat2(x2))
        y = self.dec1(_up(y, x1) + self.lat1(x1))
        if self.stride == DENSE_STRIDE:
            y = self.dec0(_up(self.reduce(y), x0) + self.lat0(x0))
        return self.head(y)


# ImageNet-free normalisation: the images are synthetic, so a fixed affine map to about [-2, 2].
INPUT_MEAN, INPUT_SCALE = 0.45, 1.0 / 0.25


def to_input(images: np.ndarray) -> torch.Tensor:
    """RGB uint8 images (H x W x 3, or N x H x W x 3) to the networks' N x 3 x H x W float input."""
    images = np.asarray(images)
    if images.ndim == 3:
        images = images[None]
    if images.ndim != 4 or images.shape[-1] != 3 or images.dtype != np.uint8:
        raise ValueError(f"expected RGB uint8 images (N x H x W x 3), got {images.dtype} "
                         f"{images.shape}")
    x = torch.from_numpy(np.ascontiguousarray(images)).permute(0, 3, 1, 2).float()
    return (x * (1.0 / 255.0) - INPUT_MEAN) * INPUT_SCALE


def upsample_logits(out: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Dense logits at stride 2 to the image size (H, W), pixel centres aligned."""
    return F.interpolate(out, size=size, mode="bilinear", align_corners=False)


def stride_to_image(coord: np.ndarray | float, stride: int) -> np.ndarray | float:
    """A coordinate in a stride-s feature map (pixel centres at integers) in image pixels."""
    return (np.asarray(coord) + 0.5) * stride - 0.5


def image_to_stride(coord: np.ndarray | float, stride: int) -> np.ndarray | float:
    return (np.asarray(coord) + 0.5) / stride - 0.5


def count_parameters(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())
