"""Loading the real-world `.tflite` models (`models/blazepose/`) into LiteRT interpreters.

The files come with the package (mediapipe 0.10.14's models, Apache-2.0; `models/blazepose/
README.md`): nothing is downloaded. A packaged file is checked against its SHA-256 below; any file
must parse as a TFLite model whose input is the expected shape. Every failure raises
`RealWorldModelError` naming the file.

Needs `ai-edge-litert` (`ai_edge_litert.interpreter`), imported on first load.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from hrsf_drake import model_paths

MODELS_SUBDIR = "blazepose"
# The packaged files (from mediapipe-0.10.14-cp311-...manylinux2014_x86_64.whl).
SHA256 = {
    "pose_detection.tflite": "9ba9dd3d42efaaba86b4ff0122b06f29c4122e756b329d89dca1e297fd8f866c",
    "pose_landmark_full.tflite":
        "e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f",
    "selfie_segmentation.tflite":
        "9ee168ec7c8f2a16c56fe8e1cfbc514974cbbb7e434051b455635f1bd1462f5c",
}
INPUT_SHAPES = {
    "pose_detection.tflite": (1, 224, 224, 3),
    "pose_landmark_full.tflite": (1, 256, 256, 3),
    "selfie_segmentation.tflite": (1, 256, 256, 3),
}
# The outputs read, by name, with their shapes.
OUTPUT_SHAPES = {
    "pose_detection.tflite": {"Identity": (1, 2254, 12), "Identity_1": (1, 2254, 1)},
    "pose_landmark_full.tflite": {"Identity": (1, 195), "Identity_1": (1, 1),
                                  "Identity_2": (1, 256, 256, 1), "Identity_3": (1, 64, 64, 39)},
    "selfie_segmentation.tflite": {"activation_10": (1, 256, 256, 1)},
}


class RealWorldModelError(RuntimeError):
    """A real-world model file that is missing, corrupt or not the expected model."""


def models_folder() -> Path:
    return model_paths.models_dir() / MODELS_SUBDIR


class LiteRtModel:
    """One `.tflite` model in a LiteRT interpreter; `run` takes the input, gives outputs by name."""

    def __init__(self, path: Path, interpreter):
        self.path = path
        self._interpreter = interpreter
        self._input = interpreter.get_input_details()[0]["index"]
        self._outputs = {d["name"]: d["index"] for d in interpreter.get_output_details()}

    def run(self, x: np.ndarray, names: tuple[str, ...]) -> list[np.ndarray]:
        self._interpreter.set_tensor(self._input, np.ascontiguousarray(x, dtype=np.float32))
        self._interpreter.invoke()
        return [self._interpreter.get_tensor(self._outputs[name]) for name in names]


def load_interpreter(name: str, folder=None, threads: int | None = 2) -> LiteRtModel:
    """The model file `name` of `folder` (default: the packaged `models/blazepose/`).

    Raises:
        RealWorldModelError: the file is missing, unreadable, not the packaged file (its SHA-256
            differs), not a TFLite model, or its input or outputs are not the expected ones; or
            ai-edge-litert is not installed.
    """
    packaged = folder is None
    path = (models_folder() if packaged else Path(folder)) / name
    try:
        content = path.read_bytes()
    except OSError as e:
        raise RealWorldModelError(f"cannot read the real-world model {path}: {e.strerror}; it "
                                  "ships with hrsf_drake (models/blazepose/): reinstall it"
                                  ) from None
    if packaged and hashlib.sha256(content).hexdigest() != SHA256[name]:
        raise RealWorldModelError(f"{path} is corrupt or not the packaged model: its SHA-256 "
                                  f"differs from {SHA256[name]} (models/blazepose/README.md)")
    try:
        from ai_edge_litert.interpreter import Interpreter
    except ImportError as e:
        raise RealWorldModelError(f"the real-world models need ai-edge-litert "
                                  f"(pip install ai-edge-litert): {e}") from None
    try:
        interpreter = Interpreter(model_content=content, num_threads=threads)
        interpreter.allocate_tensors()
    except (ValueError, RuntimeError) as e:
        raise RealWorldModelError(f"{path} is not a valid TFLite model: {e}") from None
    shape = tuple(int(s) for s in interpreter.get_input_details()[0]["shape"])
    outputs = {d["name"]: tuple(int(s) for s in d["shape"])
               for d in interpreter.get_output_details()}
    expected = INPUT_SHAPES.get(name)
    if expected is not None and shape != expected:
        raise RealWorldModelError(f"{path}: input shape {shape}, expected {expected}: not the "
                                  f"model {name}")
    for output, expected in OUTPUT_SHAPES.get(name, {}).items():
        if outputs.get(output) != expected:
            raise RealWorldModelError(f"{path}: output {output!r} is {outputs.get(output)}, "
                                      f"expected {expected}: not the model {name}")
    return LiteRtModel(path, interpreter)
