"""The perception methods and the presets that describe them to the safety logic.

`Method` has one member per method of the registry (`method_specs.REGISTERED`: the paper's four,
trained here, and the real-world backend's three, `PAPER_METHODS` and `REAL_WORLD_METHODS`);
what a method does at each stage is its spec (`Method.spec`, one module per method).

A preset gives what S_p needs from a method: its worst-case latency t_Lat-Max (for S_h) and its
per-axis position error bound (for Z_d), and what the ground-truth oracle needs to stand in for it
(whole body or per region; an error model). The `paper` presets are the paper's measurements on its
hardware (Titan RTX, RealSense D435i): Table "sep_distance" and Table
"overall_prediction_error_estimation". The `measured` presets are this project's own: the latency
and error of its trained networks in the simulated cell (`load_measured_presets`).

Plain Python: no Drake.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from pathlib import Path

from hrsf_drake import model_paths
from hrsf_drake.perception import method_specs


class _MethodEnum(enum.Enum):
    """A registered perception method; its value is its name in `method_specs.REGISTERED`."""

    @property
    def spec(self):
        """The method's `method_specs.base.MethodSpec` (its module is imported on first use)."""
        return method_specs.spec(self.value)

    @property
    def per_region(self) -> bool:
        """Part methods give one point per body region; box and mask methods one whole-body point."""
        return self.spec.per_region

    @property
    def title(self) -> str:
        return self.spec.title

    @property
    def pretrained(self) -> bool:
        """A real-world pretrained model (`method_specs.REAL_WORLD`), not a network trained here."""
        return self.value in method_specs.REAL_WORLD

    @classmethod
    def parse(cls, text: str) -> "Method":
        for method in cls:
            if text == method.value:
                return method
        raise ValueError(f"unknown perception method {text!r}; expected one of "
                         f"{[m.value for m in cls]}")


# One member per registered method, in the registry's order: BODY_RECOGNITION = "body_recognition"
# (the paper: SSD), BODY_SEGMENTATION (Mask R-CNN), POSE_ESTIMATION (DeepPose),
# BODY_PART_SEGMENTATION (body part parsing).
Method = _MethodEnum("Method", [(name.upper(), name) for name in method_specs.REGISTERED],
                     module=__name__, qualname="Method")
# The paper's four methods (the networks trained here) and the real-world backend's methods
# (REALWORLD_BODY_SEGMENTATION, REALWORLD_POSE_ESTIMATION, REALWORLD_BODY_PART_SEGMENTATION).
PAPER_METHODS = tuple(Method(name) for name in method_specs.TRAINED)
REAL_WORLD_METHODS = tuple(Method(name) for name in method_specs.REAL_WORLD)


@dataclasses.dataclass(frozen=True)
class MethodPreset:
    method: Method
    # t_Lat-Max (s): the worst case from an event to the robot's speed adjustment, t_Adj included.
    max_latency: float
    # Upper error bounds (mean + std) of the predicted points (m), per axis x, y, z.
    error_bound: tuple[float, float, float]
    source: str


# The paper's Table "sep_distance" (t_Lat-Max) and Table "overall_prediction_error_estimation":
# its four methods (PAPER_METHODS) only.
PAPER_PRESETS: dict[Method, MethodPreset] = {
    Method.BODY_RECOGNITION: MethodPreset(
        Method.BODY_RECOGNITION, 0.370, (0.346, 0.767, 0.399), "paper"),
    Method.BODY_SEGMENTATION: MethodPreset(
        Method.BODY_SEGMENTATION, 0.559, (0.346, 0.416, 0.334), "paper"),
    Method.POSE_ESTIMATION: MethodPreset(
        Method.POSE_ESTIMATION, 0.305, (0.131, 0.057, 0.206), "paper"),
    Method.BODY_PART_SEGMENTATION: MethodPreset(
        Method.BODY_PART_SEGMENTATION, 0.812, (0.087, 0.071, 0.151), "paper"),
}


# The presets measured by this project's own perception (sims/perception_accuracy.py,
# sims/perception_latency.py, combined by sims/perception_presets.py).
MEASURED_PRESETS_FILE = "perception/measured_presets.json"
MEASURED_PRESETS_FORMAT = "hrsf_drake.measured_presets/1"


class PresetError(ValueError):
    """A preset file that is missing, malformed or incomplete; the message names the field."""


def measured_presets_path() -> Path:
    return model_paths.models_dir() / MEASURED_PRESETS_FILE


def load_measured_presets(path=None) -> dict[Method, MethodPreset]:
    """The measured MethodPreset of every method, from `path` (default: the committed
    `models/perception/measured_presets.json`).

    The file is JSON: {"format": ..., "methods": {<method>: {"max_latency": s,
    "error_bound": [x, y, z] m, "source": text, ...}}}, every method of `Method` present.

    Raises:
        PresetError: a missing or malformed file, a missing method or field, a value out of range.
    """
    path = Path(path) if path is not None else measured_presets_path()
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise PresetError(f"cannot read preset file {path}: {e.strerror}; write it with "
                          "sims/perception_presets.py") from None
    except json.JSONDecodeError as e:
        raise PresetError(f"{path}: invalid JSON: {e}") from None
    if not isinstance(data, dict) or data.get("format") != MEASURED_PRESETS_FORMAT:
        raise PresetError(f"{path}: format must be {MEASURED_PRESETS_FORMAT!r}")
    methods = data.get("methods")
    if not isinstance(methods, dict):
        raise PresetError(f"{path}: methods: expected a mapping of method name to preset")
    presets = {}
    for method in Method:
        entry = methods.get(method.value)
        where = f"{path}: methods.{method.value}"
        if not isinstance(entry, dict):
            raise PresetError(f"{where}: missing")
        latency = entry.get("max_latency")
        bound = entry.get("error_bound")
        if not isinstance(latency, (int, float)) or not 0 <= latency < 10:
            raise PresetError(f"{where}.max_latency: expected seconds in [0, 10), got {latency!r}")
        if not (isinstance(bound, list) and len(bound) == 3 and all(
                isinstance(b, (int, float)) and 0 <= b < 10 for b in bound)):
            raise PresetError(f"{where}.error_bound: expected 3 bounds in [0, 10) m, got {bound!r}")
        presets[method] = MethodPreset(method, float(latency), tuple(float(b) for b in bound),
                                       str(entry.get("source", "measured")))
    unknown = set(methods) - {m.value for m in Method}
    if unknown:
        raise PresetError(f"{path}: methods: unknown method(s) {sorted(unknown)}")
    return presets
