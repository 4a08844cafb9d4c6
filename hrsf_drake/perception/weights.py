"""Saving and loading the trained perception networks (`models/perception/<method>.pt`).

A weights file is a plain dict that `torch.load(..., weights_only=True)` reads without unpickling
code: the format tag, the method, the architecture's arguments and version, the state_dict, a
checksum of the state_dict, and the metadata (the command and seed that trained it, the dataset,
the validation scores, the input size). Loading checks all of it and raises `WeightsError` with the
reason for a missing, corrupt or mismatched file; a network is never silently built from weights
that do not fit it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
from pathlib import Path

import numpy as np
import torch

from hrsf_drake import model_paths
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.networks import ARCH_VERSION, PerceptionNet

FORMAT = "hrsf_drake.perception.weights/1"


class WeightsError(RuntimeError):
    """A perception weights file that is missing, corrupt or does not fit the expected network."""


@dataclasses.dataclass
class LoadedModel:
    method: Method
    net: PerceptionNet  # in eval mode
    metadata: dict
    path: Path

    @property
    def input_size(self) -> tuple[int, int]:
        """(width, height) of the images the network was trained on."""
        w, h = self.metadata["input_size"]
        return int(w), int(h)


def weights_dir() -> Path:
    return model_paths.models_dir() / "perception"


def default_weights_path(method: Method) -> Path:
    """`models/perception/<method>.pt`; for a real-world method the folder of its packaged
    `.tflite` models (`litert_models.models_folder`)."""
    if method.pretrained:
        from hrsf_drake.perception import litert_models

        return litert_models.models_folder()
    return weights_dir() / f"{method.value}.pt"


def state_checksum(state_dict: dict[str, torch.Tensor]) -> str:
    """SHA-256 over the state_dict's names, shapes, dtypes and values."""
    digest = hashlib.sha256()
    for name in sorted(state_dict):
        tensor = state_dict[name].detach().cpu().contiguous()
        digest.update(f"{name}:{tuple(tensor.shape)}:{tensor.dtype};".encode())
        digest.update(tensor.numpy().tobytes() if tensor.dtype != torch.bfloat16 else
                      tensor.float().numpy().tobytes())
    return digest.hexdigest()


def save_model(path: str | Path, net: PerceptionNet, arch: dict, metadata: dict) -> Path:
    """Writes `net`'s weights with `arch` (the PerceptionNet arguments) and `metadata`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().clone() for k, v in net.state_dict().items()}
    # Plain JSON types only, so that weights_only loading accepts the metadata.
    metadata = json.loads(json.dumps(metadata, default=_json_default))
    payload = {
        "format": FORMAT,
        "method": net.method.value,
        "arch_version": ARCH_VERSION,
        "arch": {k: list(v) if isinstance(v, tuple) else v for k, v in arch.items()},
        "state_dict": state,
        "checksum": state_checksum(state),
        "metadata": metadata,
    }
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buffer.getvalue())
    tmp.replace(path)
    return path


def load_model(path: str | Path | None = None, method: Method | str | None = None) -> LoadedModel:
    """Loads a network for `method` from `path` (default: the committed weights of `method`).

    A real-world method (`Method.pretrained`) loads its `.tflite` models instead, from the folder
    `path` (default: the packaged `models/blazepose/`, checked against its SHA-256 sums); its
    errors are `litert_models.RealWorldModelError`s naming the file.

    Raises:
        WeightsError: the file is missing, unreadable or corrupt, is not a weights file of this
            format, holds another method or architecture version, or its weights do not fit the
            architecture it names.
    """
    if isinstance(method, str):
        method = Method.parse(method)
    if method is not None and method.pretrained:
        if path is not None and Path(path) == default_weights_path(method):
            path = None  # the packaged models
        return method.spec.load(path)
    if path is None:
        if method is None:
            raise ValueError("load_model needs a path or a method")
        path = default_weights_path(method)
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"no perception weights at {path}; train them with "
                           "`python sims/train_perception.py` (see its --help)")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many types for a bad file
        raise WeightsError(f"{path} is corrupt or not a torch weights file: "
                           f"{type(e).__name__}: {str(e)[:200]}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise WeightsError(f"{path} is not an HRSF-Drake perception weights file "
                           f"(format {payload.get('format') if isinstance(payload, dict) else None!r},"
                           f" expected {FORMAT!r})")
    for key in ("method", "arch_version", "arch", "state_dict", "checksum", "metadata"):
        if key not in payload:
            raise WeightsError(f"{path} lacks the entry {key!r}")
    try:
        file_method = Method.parse(payload["method"])
    except ValueError as e:
        raise WeightsError(f"{path}: {e}") from None
    if method is not None and file_method is not method:
        raise WeightsError(f"{path} holds weights for {file_method.value}, not {method.value}")
    if payload["arch_version"] != ARCH_VERSION:
        raise WeightsError(f"{path} was written for network architecture version "
                           f"{payload['arch_version']}, this code builds version {ARCH_VERSION}; "
                           "retrain with sims/train_perception.py")
    state = payload["state_dict"]
    if state_checksum(state) != payload["checksum"]:
        raise WeightsError(f"{path} is corrupt: its weights do not match their checksum")
    try:
        arch = dict(payload["arch"])
        net = PerceptionNet(file_method, **{k: tuple(v) if isinstance(v, list) else v
                                            for k, v in arch.items()})
        net.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, ValueError) as e:
        raise WeightsError(f"{path}: the weights do not fit the network "
                           f"{file_method.value} {payload['arch']}: {str(e)[:300]}") from None
    metadata = payload["metadata"]
    if "input_size" not in metadata:
        raise WeightsError(f"{path}: metadata lacks 'input_size'")
    net.eval()
    return LoadedModel(file_method, net, metadata, path)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def file_size_mb(path: Path) -> float:
    return Path(path).stat().st_size / 2 ** 20
