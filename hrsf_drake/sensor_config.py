"""The sensors' part of the scenario schema (`scenario.Scenario.perception`, `.scanner`): the
perception methods as the oracle stands in for them and the networks run in the loop, and the
laser-scanner baseline.

No `from __future__ import annotations` here: Drake's YAML loader needs real types.
"""


import dataclasses
import math
import typing

from hrsf_drake.camera_config import CameraConfig, DepthNoiseConfig
from hrsf_drake.config_loading import finite_positive as _finite_positive, require

# The networks' inference backends (perception/onnx_backend.py).
INFERENCE_BACKENDS = ("auto", "onnxruntime", "torch")


def _loop_camera() -> CameraConfig:
    """The cell's RGB-D camera as the loop runs it: the D435i-like defaults with its depth noise on,
    rendered by RenderEngineGl where an X display is set, else by VTK (renderer "auto")."""
    return CameraConfig(renderer="auto", depth_noise=DepthNoiseConfig(enabled=True))


@dataclasses.dataclass
class PerceptionConfig:
    """The perception methods: as the oracle stands in for them (systems/oracle_perception.py), and
    the trained networks in the loop (systems/perception.py)."""

    # The cell's RGB-D camera (camera_config.py): one configuration for the renderer the networks
    # see and the oracle's view and frame rate alike (its intrinsics give the field of view:
    # 68.98 x 42.5 deg at the default 424 x 240, square pixels; D435i colour: 69 +- 1 x 42 +- 1).
    # Its `depth_noise` is the D435i's depth noise and holes for the networks in the loop.
    camera: CameraConfig = dataclasses.field(default_factory=_loop_camera)
    # Scale factors on every method preset's latency t_Lat-Max and error bound (1: the paper's), to
    # ask what faster or more accurate perception would buy.
    latency_scale: float = 1.0
    error_scale: float = 1.0
    # Fractions of each method's per-axis error bound used as bias (per run) and noise (per frame).
    bias_fraction: float = 0.5
    noise_fraction: float = 0.5
    dropout_probability: float = 0.0
    # Spacing (m) of the ground-truth surface points on the mannequin.
    surface_spacing: float = 0.04
    # The method presets (Z_d and t_Lat-Max) of the oracles: "paper" (the paper's tables) or
    # "measured" (this project's networks: models/perception/measured_presets.json). The networks
    # in the loop always take the measured ones.
    presets: str = "paper"
    # The networks in the loop: their per-frame latency, measured (None: t_Cap of one frame plus
    # the real inference and 3D-extraction wall time of each frame) or configured (s).
    model_latency: typing.Optional[float] = None
    # Threads of the networks in the loop (torch's, or ONNX Runtime's intra-op threads; at most
    # the CPUs the process may use).
    threads: int = 2
    # The networks' inference backend: "onnxruntime", "torch", or "auto" (onnxruntime where it is
    # installed, else torch; perception/onnx_backend.py). Their outputs agree to about 1e-5.
    backend: str = "auto"
    # A fault for fail-safe tests: [start, end] (s) in which the camera delivers no frame (a hung
    # camera or network; systems/perception_pipeline.py). Empty: none.
    stall: list[float] = dataclasses.field(default_factory=list)

    @property
    def fps(self) -> float:
        """The camera's frame rate (frames/s)."""
        return self.camera.fps

    def fov_radians(self) -> tuple[float, float]:
        """The camera's full (horizontal, vertical) field of view (rad), from its intrinsics."""
        return tuple(math.radians(v) for v in self.camera.intrinsics().fov_degrees())

    @property
    def stall_window(self) -> tuple[float, float] | None:
        return (self.stall[0], self.stall[1]) if self.stall else None

    def validate(self):
        for name in ("bias_fraction", "noise_fraction", "dropout_probability"):
            value = getattr(self, name)
            require(0 <= value <= 1, name, f"must be in [0, 1], got {value}")
        for name in ("latency_scale", "error_scale"):
            value = getattr(self, name)
            require(math.isfinite(value) and 0 <= value <= 10, name,
                    f"must be in [0, 10], got {value}")
        require(self.presets in ("paper", "measured"), "presets",
                f"must be 'paper' or 'measured', got {self.presets!r}")
        require(self.model_latency is None or (math.isfinite(self.model_latency) and
                                               0 <= self.model_latency <= 2), "model_latency",
                f"must be null (measured) or seconds in [0, 2], got {self.model_latency}")
        require(1 <= self.threads <= 64, "threads", f"must be in [1, 64], got {self.threads}")
        require(self.backend in INFERENCE_BACKENDS, "backend",
                f"must be one of {list(INFERENCE_BACKENDS)}, got {self.backend!r}")
        require(not self.stall or (len(self.stall) == 2 and all(map(math.isfinite, self.stall))
                                   and 0 <= self.stall[0] < self.stall[1]), "stall",
                f"needs [] or [start, end] with 0 <= start < end s, got {self.stall}")
        require(0.005 <= self.surface_spacing <= 0.2, "surface_spacing",
                f"must be in [0.005, 0.2] m, got {self.surface_spacing}")


@dataclasses.dataclass
class ScannerConfig:
    """The laser-scanner baseline (SICK S30A / S3000-like; reference_numbers.md section 6)."""

    angular_resolution_deg: float = 0.5
    scan_angle_deg: float = 190.0
    max_range: float = 5.5
    # Scan cycle (s) and total response time T_S (s): 60 ms basic response, two samples.
    scan_period: float = 0.03
    response_time: float = 0.06
    # Radius (m) of the hazardous area on the floor around the robot's base axis that the field is
    # grown from by S. null (default): the cell's restricted space (`cell.restricted_space_radius`,
    # by default the task's, `hrsf_drake.restricted_space`), as a safety-rated workspace limit
    # allows, plus the field's contour margin on the cell's floor grid
    # (`diagrams/study_setup.py: field_contour_margin`); a value: that radius (1.2: the iiwa's
    # full reach, the baseline before the restricted space).
    hazard_radius: typing.Optional[float] = None

    def validate(self):
        require(0 < self.angular_resolution_deg <= 5, "angular_resolution_deg",
                f"must be in (0, 5] deg, got {self.angular_resolution_deg}")
        require(0 < self.scan_angle_deg <= 360, "scan_angle_deg",
                f"must be in (0, 360] deg, got {self.scan_angle_deg}")
        require(_finite_positive(self.max_range) and self.max_range <= 50, "max_range",
                f"must be in (0, 50] m, got {self.max_range}")
        require(0 < self.scan_period <= 1, "scan_period",
                f"must be in (0, 1] s, got {self.scan_period}")
        require(self.scan_period <= self.response_time <= 2, "response_time",
                f"must be in [scan_period, 2] s, got {self.response_time}")
        require(self.hazard_radius is None or (_finite_positive(self.hazard_radius)
                                               and self.hazard_radius <= 5), "hazard_radius",
                f"must be null (the cell's restricted space) or in (0, 5] m, "
                f"got {self.hazard_radius}")
