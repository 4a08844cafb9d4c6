"""The RGB-D camera's configuration (an Intel RealSense D435i-like sensor) and its plain maths.

`CameraConfig` is the schema (YAML-loadable with `config_loading.load_typed`); the builder that applies
it to a Diagram is `hrsf_drake.diagrams.camera.add_camera`. Depth is aligned to colour: both images
share the colour stream's intrinsics, as `rs2::align` to colour does on the real camera.

Intrinsics. The D435i's colour stream has a field of view of about 69 x 42.5 degrees
(reference_numbers.md section 5). With square pixels and a centred principal point, the vertical field
of view fixes the focal length at every resolution, 16:9 and 4:3 alike:
f = (height / 2) / tan(fov_y / 2): 308 px at 424 x 240, 617 px at 640 x 480 (factory values 607-615),
925 px at 1280 x 720 (factory values 905-927). Pixel (u, v) = (column, row) has its centre at the
integer coordinates (u, v) (OpenCV's convention): the principal point of a centred camera is
(width / 2 - 0.5, height / 2 - 0.5). Drake's renderers put pixel i's centre at i + 0.5 instead
(measured with a rendered sphere, tests/test_camera.py), so the camera builder hands Drake's
CameraInfo the principal point + 0.5: (width / 2, height / 2) for a centred camera, the default
of Drake's own CameraConfig.

Depth noise (optional). The D435i's theoretical RMS depth error (reference_numbers.md section 5, S-V):

    RMS(z) = z^2 * subpixel / (f_depth * B)

with the subpixel disparity accuracy (0.08 recommended), the stereo baseline B = 50 mm and the depth
imager's focal length in pixels (about 424 px at its optimal 848 x 480). Holes: a fraction of random
pixels, and pixels at depth discontinuities (where the stereo matcher sees only one imager), read 0,
as the real camera writes 0 for "no depth". Depth is quantised to the camera's 1 mm depth unit.
The noise is seeded: the same seed and frame give the same noise.

No `from __future__ import annotations` here: Drake's YAML loader needs real types. No Diagram
building here; plain numpy apart from the schema.
"""

import dataclasses
import math
import typing

import numpy as np

from hrsf_drake.config_loading import load_typed, require

RENDERERS = ("vtk", "gl", "auto")

# The D435i colour stream's vertical field of view (degrees): datasheet 42 +- 1, S-X 42.5.
D435I_COLOR_FOV_Y_DEGREES = 42.5
# Depth RMS formula parameters (reference_numbers.md section 5).
D435I_SUBPIXEL = 0.08
D435I_BASELINE = 0.050  # m
D435I_DEPTH_FOCAL_PX = 424.0  # depth imager at 848 x 480 (HFOV about 90 degrees)


def _finite_positive(value: float) -> bool:
    return math.isfinite(value) and value > 0


@dataclasses.dataclass
class DepthNoiseConfig:
    """The D435i-like depth-noise model; off by default (the rendered depth is exact)."""

    enabled: bool = False
    # RMS(z) = z^2 * subpixel / (depth_focal * baseline).
    subpixel: float = D435I_SUBPIXEL
    baseline: float = D435I_BASELINE  # m
    depth_focal: float = D435I_DEPTH_FOCAL_PX  # px, of the depth imager
    # Fraction of pixels that read 0 (no depth) at random.
    hole_fraction: float = 0.01
    # Pixels next to a depth step larger than this (m) read 0 with probability `edge_hole_probability`.
    edge_step: float = 0.10
    edge_hole_probability: float = 0.5
    # Depth unit (m): the output is rounded to a multiple of it; 0 keeps full precision.
    depth_unit: float = 0.001
    seed: int = 0

    def validate(self):
        require(_finite_positive(self.subpixel), "subpixel", f"must be > 0, got {self.subpixel}")
        require(_finite_positive(self.baseline), "baseline", f"must be > 0 m, got {self.baseline}")
        require(_finite_positive(self.depth_focal), "depth_focal",
                f"must be > 0 px, got {self.depth_focal}")
        require(0 <= self.hole_fraction < 1, "hole_fraction",
                f"must be in [0, 1), got {self.hole_fraction}")
        require(_finite_positive(self.edge_step), "edge_step", f"must be > 0 m, got {self.edge_step}")
        require(0 <= self.edge_hole_probability <= 1, "edge_hole_probability",
                f"must be in [0, 1], got {self.edge_hole_probability}")
        require(math.isfinite(self.depth_unit) and self.depth_unit >= 0, "depth_unit",
                f"must be >= 0 m, got {self.depth_unit}")
        require(self.seed >= 0, "seed", f"must be >= 0, got {self.seed}")

    def rms(self, depth: np.ndarray | float) -> np.ndarray:
        """The RMS depth error (m) at depth z (m)."""
        return d435i_depth_rms(depth, subpixel=self.subpixel, depth_focal=self.depth_focal,
                               baseline=self.baseline)


@dataclasses.dataclass
class CameraConfig:
    """An RGB-D camera with D435i-like colour intrinsics and depth aligned to colour."""

    # Image size (px). 424 x 240 is one of the D435i's colour and depth modes.
    width: int = 424
    height: int = 240
    # Frames per second (the perception pipeline captures at this rate).
    fps: float = 30.0
    # Vertical field of view (degrees); sets the focal length unless `focal` is given.
    fov_y: float = D435I_COLOR_FOV_Y_DEGREES
    # Focal length (px, fx = fy); None: from fov_y.
    focal: typing.Optional[float] = None
    # Principal point (px, pixel centres at integers); None: the image centre
    # (width / 2 - 0.5, height / 2 - 0.5).
    center_x: typing.Optional[float] = None
    center_y: typing.Optional[float] = None
    # "vtk" (RenderEngineVtk, headless), "gl" (RenderEngineGl, needs an X display: $DISPLAY, or a
    # private Xvfb started for the process), "auto" (gl where $DISPLAY is set, else vtk).
    renderer: str = "vtk"
    # Name of the plant frame at the camera's pose X_WC (Drake's camera convention: z out of the lens,
    # x right, y down); the cell model's `camera_mount`.
    frame: str = "camera_mount"
    # Render clipping planes (m) and the depth range (m) of the depth image: nearer than depth_min
    # reads 0, further than depth_max reads +inf (Drake's conventions).
    clipping_near: float = 0.05
    clipping_far: float = 20.0
    depth_min: float = 0.1
    depth_max: float = 10.0
    # Render the label image (ground truth; the oracle and the dataset generator need it).
    label: bool = True
    depth_noise: DepthNoiseConfig = dataclasses.field(default_factory=DepthNoiseConfig)

    def validate(self):
        require(isinstance(self.width, int) and 16 <= self.width <= 4096, "width",
                f"must be an integer in [16, 4096] px, got {self.width}")
        require(isinstance(self.height, int) and 16 <= self.height <= 4096, "height",
                f"must be an integer in [16, 4096] px, got {self.height}")
        require(_finite_positive(self.fps) and self.fps <= 1000, "fps",
                f"must be in (0, 1000], got {self.fps}")
        require(_finite_positive(self.fov_y) and self.fov_y < 170, "fov_y",
                f"must be in (0, 170) degrees, got {self.fov_y}")
        require(self.focal is None or _finite_positive(self.focal), "focal",
                f"must be > 0 px, got {self.focal}")
        require(self.center_x is None or -0.5 < self.center_x < self.width - 0.5, "center_x",
                f"must be inside the image (-0.5, {self.width - 0.5}), got {self.center_x}")
        require(self.center_y is None or -0.5 < self.center_y < self.height - 0.5, "center_y",
                f"must be inside the image (-0.5, {self.height - 0.5}), got {self.center_y}")
        require(self.renderer in RENDERERS, "renderer",
                f"must be one of {list(RENDERERS)}, got {self.renderer!r}")
        require(bool(self.frame), "frame", "must name a plant frame")
        require(_finite_positive(self.clipping_near) and self.clipping_near < self.clipping_far
                and math.isfinite(self.clipping_far), "clipping_near",
                f"needs 0 < clipping_near < clipping_far < inf, got {self.clipping_near}, "
                f"{self.clipping_far}")
        require(self.clipping_near <= self.depth_min < self.depth_max <= self.clipping_far,
                "depth_min", "needs clipping_near <= depth_min < depth_max <= clipping_far, got "
                f"{self.depth_min}, {self.depth_max}")

    @property
    def period(self) -> float:
        """The frame period (s)."""
        return 1.0 / self.fps

    def intrinsics(self) -> "CameraIntrinsics":
        return CameraIntrinsics.from_config(self)


def load_camera_config(*, filename=None, child_name=None, text=None,
                       defaults: CameraConfig | None = None) -> CameraConfig:
    """A CameraConfig from YAML (see `config_loading.load_typed`); errors name the field."""
    return load_typed(CameraConfig, filename=filename, child_name=child_name, text=text,
                      defaults=defaults)


@dataclasses.dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of an image (no distortion, as the D435i's factory calibration)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_config(cls, config: CameraConfig) -> "CameraIntrinsics":
        focal = config.focal
        if focal is None:
            focal = 0.5 * config.height / math.tan(0.5 * math.radians(config.fov_y))
        cx = config.width / 2 - 0.5 if config.center_x is None else config.center_x
        cy = config.height / 2 - 0.5 if config.center_y is None else config.center_y
        return cls(config.width, config.height, float(focal), float(focal), float(cx), float(cy))

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def fov_degrees(self) -> tuple[float, float]:
        """(horizontal, vertical) field of view in degrees."""
        return (math.degrees(2 * math.atan(self.width / (2 * self.fx))),
                math.degrees(2 * math.atan(self.height / (2 * self.fy))))

    def scaled(self, factor: float) -> "CameraIntrinsics":
        """The intrinsics of the image resized by `factor` (pixel centres at integers)."""
        return CameraIntrinsics(
            int(round(self.width * factor)), int(round(self.height * factor)),
            self.fx * factor, self.fy * factor,
            (self.cx + 0.5) * factor - 0.5, (self.cy + 0.5) * factor - 0.5)

    def project(self, p_C: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N x 2: u, v) of points (N x 3) in the camera frame (z > 0)."""
        p = np.asarray(p_C, dtype=float).reshape(-1, 3)
        z = p[:, 2]
        return np.column_stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy])

    def backproject(self, u: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Points (N x 3) in the camera frame at pixel coordinates (u, v) with z-depth z."""
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        z = np.asarray(z, dtype=float).ravel()
        return np.column_stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z])

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def d435i_depth_rms(depth, *, subpixel: float = D435I_SUBPIXEL,
                    depth_focal: float = D435I_DEPTH_FOCAL_PX,
                    baseline: float = D435I_BASELINE) -> np.ndarray:
    """RMS(z) = z^2 * subpixel / (f * B), all lengths in m (so RMS in m), f in px."""
    z = np.asarray(depth, dtype=float)
    return z * z * subpixel / (depth_focal * baseline)


def frame_rng(seed: int, frame_index: int) -> np.random.Generator:
    """The random generator of one frame: a pure function of (seed, frame), so that a calc that
    uses it has no hidden state."""
    return np.random.default_rng([int(seed), int(frame_index) & 0x7FFFFFFF, 0x4E4F4953])


def apply_depth_noise(depth: np.ndarray, noise: DepthNoiseConfig,
                      rng: np.random.Generator) -> np.ndarray:
    """A noisy copy of a z-depth image (H x W or H x W x 1, m; 0 and +inf mark no depth).

    Valid pixels get Gaussian noise of standard deviation `noise.rms(z)`, then holes (0) at random
    and at depth discontinuities, then rounding to the depth unit. Invalid pixels stay as they are.
    Returns the input unchanged (a copy) when the noise is disabled.
    """
    depth = np.asarray(depth, dtype=np.float32)
    out = depth.copy()
    if not noise.enabled:
        return out
    shape = depth.shape
    d = depth.reshape(shape[0], shape[1])
    o = out.reshape(shape[0], shape[1])
    valid = np.isfinite(d) & (d > 0)
    o[valid] = d[valid] + rng.standard_normal(int(valid.sum())).astype(np.float32) * \
        noise.rms(d[valid]).astype(np.float32)
    holes = rng.random(d.shape) < noise.hole_fraction
    # Depth steps: compare each pixel with its right and lower neighbours (inf counts as far).
    far = np.where(valid, d, np.float32(1e3))
    step = np.zeros(d.shape, dtype=bool)
    dx = np.abs(np.diff(far, axis=1)) > noise.edge_step
    dy = np.abs(np.diff(far, axis=0)) > noise.edge_step
    step[:, :-1] |= dx
    step[:, 1:] |= dx
    step[:-1, :] |= dy
    step[1:, :] |= dy
    holes |= step & (rng.random(d.shape) < noise.edge_hole_probability)
    o[holes & valid] = 0.0
    if noise.depth_unit > 0:
        keep = valid & ~holes
        o[keep] = np.round(o[keep] / noise.depth_unit) * noise.depth_unit
        o[keep] = np.maximum(o[keep], noise.depth_unit)
    return out
