"""The four perception networks: small fully convolutional torch models, one per method.

All four share one design, sized to run in well under 30 ms per 424 x 240 frame on 2 CPU cores:
an encoder of depthwise-separable convolutions (strides 2 to 32), a feature-pyramid decoder to
stride 4, and for the dense outputs a light refinement to stride 2. Heads, by method:

- body_recognition (the paper: SSD): a CenterNet-style detector at stride 4: a person-centre
  heatmap, the box size (log w, log h in pixels / 4) and the centre's sub-pixel offset. Boxes with
  scores come from the heatmap's peaks (`decode_boxes`).
- body_segmentation (Mask R-CNN): one person logit per pixel at stride 2, upsampled to the image.
- pose_estimation (DeepPose): one heatmap per keypoint of `body_regions.KEYPOINTS` at stride 2; a
  keypoint is its heatmap's peak, refined to sub-pixel by a quadratic fit, with the peak's
  probability as its score.
- body_part_segmentation (body part parsing): 13 logits per pixel at stride 2 (not a person, then
  the 12 ISO/TS 15066 regions), upsampled to the image.

The networks take RGB uint8 images converted by `to_input` (N x 3 x H x W float, normalised). The
`decode_*` functions turn raw outputs into image-resolution results in numpy.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from hrsf_drake.perception.extraction import KEYPOINT_NAMES, NUM_PART_CLASSES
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


def output_channels(method: Method) -> int:
    return {Method.BODY_RECOGNITION: 5, Method.BODY_SEGMENTATION: 1,
            Method.POSE_ESTIMATION: len(KEYPOINT_NAMES),
            Method.BODY_PART_SEGMENTATION: NUM_PART_CLASSES}[method]


def output_stride(method: Method) -> int:
    return BOX_STRIDE if method is Method.BODY_RECOGNITION else DENSE_STRIDE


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
        out = output_channels(self.method)
        self.stride = output_stride(self.method)
        if self.stride == DENSE_STRIDE:
            self.reduce = nn.Conv2d(c, fine, 1)
            self.lat0 = nn.Conv2d(w0, fine, 1)
            self.dec0 = _ds(fine, fine)
            self.head = nn.Conv2d(fine, out, 1)
        else:
            self.head = nn.Sequential(_cbr(c, c), nn.Conv2d(c, out, 1))
        self._init_head()

    def _init_head(self):
        last = self.head if isinstance(self.head, nn.Conv2d) else self.head[-1]
        if self.method in (Method.BODY_RECOGNITION, Method.POSE_ESTIMATION):
            # Heatmaps start at a low probability (CenterNet's prior of 0.1 -> bias -2.19).
            with torch.no_grad():
                last.bias.zero_()
                n = 1 if self.method is Method.BODY_RECOGNITION else last.bias.numel()
                last.bias[:n] = -math.log((1 - 0.01) / 0.01)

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


def decode_mask(out: torch.Tensor, size: tuple[int, int], threshold: float = 0.5
                ) -> tuple[np.ndarray, np.ndarray]:
    """(mask bool H x W, person probability H x W) of one image's segmentation output."""
    prob = torch.sigmoid(upsample_logits(out[:1], size))[0, 0].numpy()
    return prob >= threshold, prob


def decode_parts(out: torch.Tensor, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(region index uint8 H x W, the chosen class's probability H x W) of one image."""
    prob = torch.softmax(upsample_logits(out[:1], size), dim=1)[0]
    confidence, labels = prob.max(dim=0)
    return labels.numpy().astype(np.uint8), confidence.numpy()


def _peak_refine(heat: np.ndarray, r: int, c: int) -> tuple[float, float]:
    """Sub-pixel (dx, dy) of a heatmap peak from a quadratic fit through its neighbours."""
    h, w = heat.shape

    def offset(a, b, m):
        denom = a - 2 * m + b
        return 0.0 if denom >= -1e-12 else float(np.clip(0.5 * (a - b) / denom, -0.5, 0.5))

    dx = offset(heat[r, c - 1], heat[r, c + 1], heat[r, c]) if 0 < c < w - 1 else 0.0
    dy = offset(heat[r - 1, c], heat[r + 1, c], heat[r, c]) if 0 < r < h - 1 else 0.0
    return dx, dy


def stride_to_image(coord: np.ndarray | float, stride: int) -> np.ndarray | float:
    """A coordinate in a stride-s feature map (pixel centres at integers) in image pixels."""
    return (np.asarray(coord) + 0.5) * stride - 0.5


def image_to_stride(coord: np.ndarray | float, stride: int) -> np.ndarray | float:
    return (np.asarray(coord) + 0.5) / stride - 0.5


def decode_keypoints(out: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """(uv K x 2 in image pixels, score K) of one image's pose heatmaps."""
    logits = out[0].numpy()
    prob = 1.0 / (1.0 + np.exp(-logits))
    k, h, w = prob.shape
    flat = prob.reshape(k, -1).argmax(axis=1)
    uv = np.zeros((k, 2))
    scores = np.zeros(k)
    for i, index in enumerate(flat):
        r, c = divmod(int(index), w)
        dx, dy = _peak_refine(logits[i], r, c)
        uv[i] = stride_to_image(np.array([c + dx, r + dy]), DENSE_STRIDE)
        scores[i] = prob[i, r, c]
    return uv, scores


def decode_boxes(out: torch.Tensor, *, threshold: float = 0.3, max_boxes: int = 10,
                 image_size: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(boxes N x 4 as x0, y0, x1, y1 in image pixels, scores N), best first, of one image's
    CenterNet output: local maxima of the centre heatmap (3 x 3) above `threshold`."""
    heat = torch.sigmoid(out[:1, :1])
    peaks = (heat == F.max_pool2d(heat, 3, 1, 1)) & (heat >= threshold)
    heat = heat[0, 0].numpy()
    rows, cols = np.nonzero(peaks[0, 0].numpy())
    order = np.argsort(-heat[rows, cols])[:max_boxes]
    size = out[0, 1:3].numpy()
    offset = out[0, 3:5].numpy()
    boxes, scores = [], []
    for i in order:
        r, c = rows[i], cols[i]
        cx = stride_to_image(c + offset[0, r, c], BOX_STRIDE)
        cy = stride_to_image(r + offset[1, r, c], BOX_STRIDE)
        bw, bh = np.exp(np.clip(size[:, r, c], -3, 6)) * BOX_STRIDE
        box = np.array([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2])
        if image_size is not None:
            h, w = image_size
            box = np.clip(box, [0, 0, 0, 0], [w - 1, h - 1, w - 1, h - 1])
        boxes.append(box)
        scores.append(float(heat[r, c]))
    return np.array(boxes).reshape(-1, 4), np.array(scores)


def count_parameters(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())
