"""ONNX Runtime as the perception networks' inference backend (about 2-3x faster than torch on 2 CPU
threads at 424 x 240; the outputs match torch's to about 1e-5).

A loaded torch network (`weights.LoadedModel`) is exported at load time, in memory, with torch's
TorchScript-based exporter at opset 17 for one image of the network's input size, and run by an
`onnxruntime.InferenceSession` on the CPU with sequential execution and `threads` intra-op threads
(at most the CPUs this process may use). Nothing is written to disk: the export takes a fraction of
a second, and the exported graph of a network is kept per process (keyed by the checksum of its
weights), so a campaign that builds many Diagrams exports each network once.

Backends: "torch", "onnxruntime", or "auto" (onnxruntime where it is installed, else torch).

Denormals. Like torch's forward (`networks.denormals_flushed`), inference runs with denormal floats
flushed to zero, in ORT's own threads (a session option) and in the calling thread only while it
runs: creating a session with that option sets the flag on the calling thread for good, so it is
restored at once, as the rest of the process (Drake's floating point) must keep IEEE behaviour.
"""

from __future__ import annotations

import importlib.util
import io
import os
import warnings

import numpy as np
import torch

from hrsf_drake.perception import networks
from hrsf_drake.perception.weights import LoadedModel, state_checksum
from hrsf_drake.sensor_config import INFERENCE_BACKENDS as BACKENDS

OPSET = 17
INPUT_NAME, OUTPUT_NAME = "image", "out"

# Exported graphs by (weights checksum, input size).
_EXPORTED: dict[tuple[str, tuple[int, int]], bytes] = {}


def onnxruntime_available() -> bool:
    return importlib.util.find_spec("onnxruntime") is not None


def resolve_backend(backend: str) -> str:
    """The backend to use for `backend` ("auto": onnxruntime where installed, else torch).

    Raises:
        ValueError: an unknown backend name.
        RuntimeError: "onnxruntime" where the package is not installed.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown inference backend {backend!r}; expected one of {list(BACKENDS)}")
    if backend == "auto":
        return "onnxruntime" if onnxruntime_available() else "torch"
    if backend == "onnxruntime" and not onnxruntime_available():
        raise RuntimeError("inference backend 'onnxruntime': the onnxruntime package is not "
                           "installed (pip install onnxruntime), or use the backend 'torch'")
    return backend


def available_threads() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def export_onnx(model: LoadedModel) -> bytes:
    """The ONNX graph (serialized ModelProto) of `model`'s network for one image of its input size;
    exported once per process per set of weights."""
    w, h = model.input_size
    key = (state_checksum(model.net.state_dict()), (w, h))
    if key not in _EXPORTED:
        buffer = io.BytesIO()
        example = torch.zeros(1, 3, h, w)
        with warnings.catch_warnings(), torch.inference_mode(False):
            # The TorchScript-based exporter: torch 2.13's default (dynamo) one needs onnxscript.
            warnings.filterwarnings("ignore", category=DeprecationWarning)
            torch.onnx.export(model.net.eval(), (example,), buffer, input_names=[INPUT_NAME],
                              output_names=[OUTPUT_NAME], opset_version=OPSET, dynamo=False)
        _EXPORTED[key] = buffer.getvalue()
    return _EXPORTED[key]


class OnnxNetwork:
    """`model`'s network run by ONNX Runtime: called like the torch network, on an N x 3 x H x W
    float tensor of the network's input size (N = 1), it returns the raw output as a torch tensor."""

    def __init__(self, model: LoadedModel, threads: int | None = None):
        import onnxruntime as ort

        self.model = model
        self.threads = max(1, min(threads or available_threads(), available_threads()))
        options = ort.SessionOptions()
        options.intra_op_num_threads = self.threads
        options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        # Idle intra-op threads sleep instead of spinning: the simulation shares the CPUs.
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        options.add_session_config_entry("session.set_denormal_as_zero", "1")
        try:
            self.session = ort.InferenceSession(export_onnx(model), options,
                                                providers=["CPUExecutionProvider"])
        finally:
            torch.set_flush_denormal(False)  # the session set it on this thread: restore IEEE
        w, h = model.input_size
        self.input_shape = (1, 3, h, w)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        if tuple(x.shape) != self.input_shape:
            raise ValueError(f"the ONNX network takes {self.input_shape}, got {tuple(x.shape)}")
        feed = {INPUT_NAME: np.ascontiguousarray(x.detach().numpy(), dtype=np.float32)}
        with networks.denormals_flushed():
            out = self.session.run([OUTPUT_NAME], feed)[0]
        return torch.from_numpy(out)
