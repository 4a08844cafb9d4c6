"""Training the perception networks on the CPU from the synthetic dataset, in a bounded time.

Per step: a batch of random training frames, augmented (random scale 0.75-1.3 and shift, a
horizontal flip with left and right keypoints swapped, brightness, contrast, gamma, per-channel
gain, saturation, noise and blur), through the network; the method's targets and loss
(`method_specs`: `MethodSpec.targets`, `MethodSpec.loss`).

The dense methods (mask, keypoints, parts: `MethodSpec.trains_on_windows`) train on 160 x 256
windows, around the person half of
the time and anywhere else otherwise (`crop`): the networks are fully convolutional, and a window
costs 40 % of a frame. A run can start from earlier weights (`init`), recorded in the metadata.
The box detector trains on whole frames (its boxes need the whole person in view).

Domain randomisation (`domain_randomisation`) replaces the background by a procedural texture in
`TrainConfig.background_probability` of the frames, modulates the person's colours by one in
`TrainConfig.person_texture_probability` and makes `TrainConfig.grey_probability` of them grey; in
`TrainConfig.closeup_probability` of the frames the random scale and shift is a close-up of the
person instead (`domain_randomisation.closeup_view`).

AdamW with a linear warm-up and a cosine decay over the time budget (the schedule follows the
training clock, wall or CPU time (`TrainConfig.clock`), so a run ends when its budget does). A run with `TrainConfig.checkpoint` saves its
whole state there every `checkpoint_every` seconds of training (the network, the optimiser, the
random generators, the clock, the log) and a run started with the same file resumes from it, so a
budget of hours can be spent across several sessions; a checkpoint made with other settings is
refused by name. Validation on held-out shards at the end gives the method's scores
(`MethodSpec.scorer`, from `scores`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from hrsf_drake.perception import dataset as dataset_io
from hrsf_drake.perception import domain_randomisation, networks
from hrsf_drake.perception.extraction import KEYPOINT_NAMES
from hrsf_drake.perception.ground_truth import box_from_mask
from hrsf_drake.perception.inference import Detector
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.weights import LoadedModel

# Left/right keypoint pairs, swapped by a horizontal flip.
FLIP_PERMUTATION = np.array([KEYPOINT_NAMES.index(
    n.replace("_left", "_TMP").replace("_right", "_left").replace("_TMP", "_right"))
    for n in KEYPOINT_NAMES])
KEYS = ("color", "parts", "box", "kp_uv", "kp_visible", "pose_class")
DENSE_CROP = (160, 256)  # training windows (h, w) of the dense methods
# Fraction of the windows centred on the person; the others are anywhere, so that the robot and
# the cell, always in the frame, are seen whole and often (they are the typical false positives).
PERSON_FRACTION = 0.5


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


@dataclasses.dataclass
class TrainConfig:
    method: Method
    time_budget: float = 600.0  # s of training (validation comes on top)
    batch_size: int = 8
    learning_rate: float = 3e-3
    weight_decay: float = 1e-4
    seed: int = 0
    threads: int = 2
    validation_fraction: float = 0.1
    max_validation_frames: int = 600
    augment: bool = True
    # Train on windows of this size (h, w) around the person or anywhere (see `crop`) instead of
    # whole frames. None: whole frames (the box detector needs them).
    crop_size: tuple[int, int] | None = None
    log_every: int = 25
    background_probability: float = 0.0
    person_texture_probability: float = 0.0
    closeup_probability: float = 0.0
    grey_probability: float = 0.0
    # The training clock that the budget, the schedule and the checkpoint period count: "wall"
    # (seconds) or "cpu" (this process's CPU seconds, all threads: a budget of CPU-hours that
    # other work on the machine does not eat into).
    clock: str = "wall"
    # Resumable training: the checkpoint file (None: none) and its period (s of training).
    checkpoint: Path | None = None
    checkpoint_every: float = 120.0

    def resume_key(self) -> dict:
        """The settings a checkpoint must share with the run that resumes it."""
        return {"method": self.method.value, "time_budget": float(self.time_budget),
                "batch_size": self.batch_size, "learning_rate": float(self.learning_rate),
                "weight_decay": float(self.weight_decay), "seed": self.seed,
                "clock": self.clock, "augment": self.augment, "crop_size": list(self.crop_size or ()),
                "background_probability": float(self.background_probability),
                "person_texture_probability": float(self.person_texture_probability),
                "closeup_probability": float(self.closeup_probability),
                "grey_probability": float(self.grey_probability)}


@dataclasses.dataclass
class Frames:
    color: np.ndarray
    parts: np.ndarray
    box: np.ndarray
    kp_uv: np.ndarray
    kp_visible: np.ndarray
    pose_class: np.ndarray

    def __len__(self) -> int:
        return len(self.color)

    @classmethod
    def load(cls, files: list[Path]) -> "Frames":
        arrays = dataset_io.load_shards(files, KEYS)
        return cls(**{k: arrays[k] for k in KEYS})


def augment(rng: np.random.Generator, color: np.ndarray, parts: np.ndarray, kp_uv: np.ndarray,
            kp_visible: np.ndarray, closeup_probability: float = 0.0):
    """A randomly transformed copy (see the module docstring) of one frame; with
    `closeup_probability` a close-up of the person (`domain_randomisation.closeup_view`) instead
    of the random scale and shift (no random draw for a probability of 0)."""
    h, w = parts.shape
    view = (domain_randomisation.closeup_view(rng, box_from_mask(parts > 0), parts.shape)
            if closeup_probability > 0 and rng.random() < closeup_probability else None)
    # The random scale, the flip, then the shift: the order of the draws of runs before close-ups.
    if view is None:
        s = rng.uniform(0.75, 1.3)
    else:
        s, (cx, cy), (px, py) = view
    flip = rng.random() < 0.5
    a = -s if flip else s
    if view is None:
        cx, cy = (w - 1) / 2, (h - 1) / 2
        px = cx + rng.uniform(-0.15, 0.15) * w
        py = cy + rng.uniform(-0.15, 0.15) * h
    # x' = a (x - cx) + px, y' = s (y - cy) + py (pixel centres).
    M = np.array([[a, 0, px - a * cx], [0, s, py - s * cy]])
    border = tuple(int(v) for v in rng.integers(0, 256, 3))
    color = cv2.warpAffine(color, M, (w, h), flags=cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_CONSTANT, borderValue=border)
    parts = cv2.warpAffine(parts, M, (w, h), flags=cv2.INTER_NEAREST,
                           borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    uv = kp_uv @ M[:, :2].T + M[:, 2]
    visible = kp_visible.copy()
    if flip:
        uv, visible = uv[FLIP_PERMUTATION], visible[FLIP_PERMUTATION]
    inside = (uv[:, 0] >= -0.5) & (uv[:, 0] < w - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] < h - 0.5)
    visible &= inside & np.all(np.isfinite(uv), axis=1)
    return color, parts, uv, visible


def photometric(x: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """Per image of a batch (N x 3 x H x W, in [0, 1]): brightness, contrast, per-channel gain,
    saturation and gamma (80 % of images), a 3 x 3 blur (30 %), Gaussian noise (50 %)."""
    n = x.shape[0]

    def u(low, high, *shape):
        return low + (high - low) * torch.rand(n, *shape, 1, 1, generator=generator)

    jitter = (torch.rand(n, 1, 1, 1, generator=generator) < 0.8).float()
    y = x * u(0.6, 1.4, 1) + u(-0.12, 0.12, 1)
    mean = y.mean(dim=(1, 2, 3), keepdim=True)
    y = (y - mean) * u(0.7, 1.3, 1) + mean
    y = y * u(0.85, 1.15, 3)
    gray = y.mean(dim=1, keepdim=True)
    y = gray + (y - gray) * u(0.5, 1.4, 1)
    y = y.clamp(0, 1) ** u(0.7, 1.4, 1)
    x = jitter * y + (1 - jitter) * x
    blur = (torch.rand(n, 1, 1, 1, generator=generator) < 0.3).float()
    x = blur * F.avg_pool2d(x, 3, 1, 1, count_include_pad=False) + (1 - blur) * x
    noisy = (torch.rand(n, 1, 1, 1, generator=generator) < 0.5).float()
    sigma = u(0.005, 0.03, 1) * noisy
    x = x + sigma * torch.randn(x.shape, generator=generator)
    return x.clamp(0, 1)


def method_loss(method: Method, out: torch.Tensor, batch: dict,
                class_weights: torch.Tensor | None) -> torch.Tensor:
    return method.spec.loss(out, batch, class_weights)


def crop(rng: np.random.Generator, color: np.ndarray, parts: np.ndarray, uv: np.ndarray,
         visible: np.ndarray, size: tuple[int, int], person_fraction: float = PERSON_FRACTION):
    """A size (h, w) window of one frame: around the person (jittered) with `person_fraction`,
    else anywhere; keypoints shifted, those outside the window hidden."""
    h, w = parts.shape
    ch, cw = size
    box = box_from_mask(parts > 0)
    if box is not None and rng.random() < person_fraction:
        cx = 0.5 * (box[0] + box[2]) + rng.uniform(-cw / 3, cw / 3)
        cy = 0.5 * (box[1] + box[3]) + rng.uniform(-ch / 3, ch / 3)
        x0, y0 = int(round(cx - cw / 2)), int(round(cy - ch / 2))
    else:
        x0, y0 = int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1))
    x0, y0 = int(np.clip(x0, 0, w - cw)), int(np.clip(y0, 0, h - ch))
    uv = uv - [x0, y0]
    inside = (uv[:, 0] >= -0.5) & (uv[:, 0] < cw - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] < ch - 0.5)
    return (color[y0:y0 + ch, x0:x0 + cw], parts[y0:y0 + ch, x0:x0 + cw], uv,
            visible & inside)


def make_batch(method: Method, frames: Frames, indices: np.ndarray, rng: np.random.Generator,
               do_augment: bool, generator: torch.Generator | None = None,
               crop_size: tuple[int, int] | None = None, background_probability: float = 0.0,
               person_texture_probability: float = 0.0, closeup_probability: float = 0.0,
               grey_probability: float = 0.0) -> dict:
    colors, parts_list, uvs, viss, boxes = [], [], [], [], []
    for i in indices:
        color, parts = frames.color[i], frames.parts[i]
        uv = frames.kp_uv[i].astype(float)
        vis = frames.kp_visible[i].copy()
        if do_augment:
            color, parts, uv, vis = augment(rng, color, parts, uv, vis, closeup_probability)
            color = domain_randomisation.randomise(
                rng, color, parts, background_probability=background_probability,
                person_probability=person_texture_probability, grey_probability=grey_probability)
        if crop_size is not None:
            color, parts, uv, vis = crop(rng, color, parts, uv, vis, crop_size)
        colors.append(color)
        parts_list.append(parts)
        uvs.append(uv)
        viss.append(vis)
        boxes.append(box_from_mask(parts > 0))
    parts_arr = np.stack(parts_list)
    x = torch.from_numpy(np.stack(colors)).permute(0, 3, 1, 2).float() * (1.0 / 255.0)
    if do_augment:
        x = photometric(x, generator if generator is not None else torch.Generator())
    batch = {"x": (x - networks.INPUT_MEAN) * networks.INPUT_SCALE, "parts": torch.from_numpy(parts_arr)}
    batch.update(method.spec.targets(parts_arr, boxes, uvs, viss))
    return batch


@dataclasses.dataclass
class TrainResult:
    net: networks.PerceptionNet
    steps: int
    samples: int
    seconds: float
    final_loss: float
    loss_log: list[tuple[int, float, float]]  # (step, seconds, mean loss)


def train(config: TrainConfig, frames: Frames, *, net: networks.PerceptionNet | None = None,
          progress=print) -> TrainResult:
    # Denormal floats made training steps 10 times slower on these CPUs: flush them to zero.
    with networks.denormals_flushed():
        return _train(config, frames, net=net, progress=progress)


def _train(config: TrainConfig, frames: Frames, *, net: networks.PerceptionNet | None,
           progress) -> TrainResult:
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    generator = torch.Generator().manual_seed(config.seed)
    net = net or networks.PerceptionNet(config.method)
    net.train()
    optimizer = torch.optim.AdamW(net.parameters(), lr=config.learning_rate,
                                  weight_decay=config.weight_decay)
    class_weights = config.method.spec.class_weights(frames.parts)
    state = _State()
    if config.checkpoint is not None and Path(config.checkpoint).is_file():
        state = _resume(config, net, optimizer, rng, generator)
        if progress:
            progress(f"{config.method.value}: resumed {config.checkpoint} at step {state.step}, "
                     f"{state.elapsed:.0f} of {config.time_budget:.0f} s")
    clock = CLOCKS[config.clock]
    start = clock() - state.elapsed
    last_save = state.elapsed
    while True:
        elapsed = clock() - start
        if config.checkpoint is not None and elapsed - last_save >= config.checkpoint_every:
            state.elapsed = elapsed
            _save_checkpoint(config, net, optimizer, rng, generator, state)
            last_save = elapsed
        if elapsed >= config.time_budget:
            break
        fraction = elapsed / config.time_budget
        lr = config.learning_rate * (min(1.0, fraction / 0.03) *
                                     0.5 * (1 + math.cos(math.pi * fraction)))
        for group in optimizer.param_groups:
            group["lr"] = max(lr, 1e-6)
        indices = rng.integers(0, len(frames), config.batch_size)
        batch = make_batch(config.method, frames, indices, rng, config.augment, generator,
                           config.crop_size, config.background_probability,
                           config.person_texture_probability, config.closeup_probability,
                           config.grey_probability)
        out = net(batch["x"])
        loss = method_loss(config.method, out, batch, class_weights)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 5.0)
        optimizer.step()
        state.losses.append(float(loss.detach()))
        state.step += 1
        state.samples += len(indices)
        if state.step % config.log_every == 0:
            mean = float(np.mean(state.losses[-config.log_every:]))
            state.log.append((state.step, clock() - start, mean))
            if progress:
                progress(f"{config.method.value}: step {state.step}, {state.samples} samples, "
                         f"{clock() - start:.0f} s, lr {lr:.2e}, loss {mean:.4f}")
    state.elapsed = max(state.elapsed, clock() - start)
    if config.checkpoint is not None and last_save < config.time_budget:
        _save_checkpoint(config, net, optimizer, rng, generator, state)
    net.eval()
    final = (float(np.mean(state.losses[-config.log_every:])) if state.losses
             else float("nan"))
    return TrainResult(net, state.step, state.samples, state.elapsed, final, state.log)


@dataclasses.dataclass
class _State:
    """What a resumed run continues: its training clock (s), counters, recent losses and log."""
    elapsed: float = 0.0
    step: int = 0
    samples: int = 0
    losses: list = dataclasses.field(default_factory=list)
    log: list = dataclasses.field(default_factory=list)


def _save_checkpoint(config: TrainConfig, net, optimizer, rng: np.random.Generator,
                     generator: torch.Generator, state: _State) -> None:
    """The whole training state into `config.checkpoint`, written to a temporary file and renamed
    (a run killed while saving leaves the previous checkpoint whole)."""
    path = Path(config.checkpoint)
    path.parent.mkdir(parents=True, exist_ok=True)
    bit_state = rng.bit_generator.state
    payload = {
        "key": config.resume_key(), "net": net.state_dict(), "optimizer": optimizer.state_dict(),
        "rng": {"bit_generator": bit_state["bit_generator"],
                "state": [str(bit_state["state"]["state"]), str(bit_state["state"]["inc"])],
                "has_uint32": int(bit_state["has_uint32"]),
                "uinteger": int(bit_state["uinteger"])},
        "generator": generator.get_state(), "elapsed": float(state.elapsed),
        "step": state.step, "samples": state.samples,
        "losses": state.losses[-config.log_every:], "log": [list(e) for e in state.log]}
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def _resume(config: TrainConfig, net, optimizer, rng: np.random.Generator,
            generator: torch.Generator) -> _State:
    path = Path(config.checkpoint)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - any unreadable file is the same error to the user
        raise ValueError(f"checkpoint {path}: not a readable training checkpoint ({error})") \
            from error
    if not isinstance(payload, dict) or "key" not in payload:
        raise ValueError(f"checkpoint {path}: not a training checkpoint (no 'key')")
    key = config.resume_key()
    differ = {k: (payload["key"].get(k), v) for k, v in key.items() if payload["key"].get(k) != v}
    if differ:
        raise ValueError(f"checkpoint {path} was made with other settings "
                         f"(checkpoint, this run): {differ}; delete it or use the same settings")
    net.load_state_dict(payload["net"])
    optimizer.load_state_dict(payload["optimizer"])
    r = payload["rng"]
    rng.bit_generator.state = {"bit_generator": r["bit_generator"],
                               "state": {"state": int(r["state"][0]), "inc": int(r["state"][1])},
                               "has_uint32": r["has_uint32"], "uinteger": r["uinteger"]}
    generator.set_state(payload["generator"])
    return _State(elapsed=payload["elapsed"], step=payload["step"], samples=payload["samples"],
                  losses=list(payload["losses"]), log=[tuple(e) for e in payload["log"]])


def validate(model: LoadedModel, frames: Frames, *, threads: int = 2) -> dict:
    """The method's validation scores (see `scores`) and its inference time per frame."""
    torch.set_num_threads(threads)
    detector = Detector(model, threads=threads)
    scorer = model.method.spec.scorer(detector.thresholds)
    times = []
    for i in range(len(frames)):
        t0 = time.perf_counter()
        prediction = detector.predict(frames.color[i])
        times.append(time.perf_counter() - t0)
        box = frames.box[i] if np.all(np.isfinite(frames.box[i])) else None
        scorer.add(prediction, parts=frames.parts[i], box=box, kp_uv=frames.kp_uv[i],
                   kp_visible=frames.kp_visible[i])
    result: dict = {"frames": len(frames),
                    "inference_ms_median": 1e3 * float(np.median(times)),
                    "inference_ms_p95": 1e3 * float(np.percentile(times, 95))}
    result.update(scorer.scores())
    return result
