"""Trains the four perception networks on the CPU from a rendered dataset, each in a time budget.

The dataset (`sims/render_dataset.py`) is split by shards: the last `--validation_fraction` of
them are held out. Each method's network trains for `--time_budget` seconds
(`hrsf_drake.perception.training`), is saved to `--out/<method>.pt` with its metadata (this
command, the seed, the dataset, the training statistics), reloaded through the checked loader and
scored on the held-out frames: AP50 (boxes), mask IoU, PCK (keypoints), per-region IoU and mIoU
(parts), and the inference time per frame. The scores go into the weights file's metadata and into
`--out/training_summary.json` and `.md`.

    python sims/train_perception.py --data data/perception/train --time_budget 900 --seed 0
    python sims/train_perception.py --data data/perception/train --methods pose_estimation
    python sims/train_perception.py --data data/perception/train --time_budget 7200 \
        --checkpoint_dir data/perception/checkpoints   # stop it any time; the same command resumes
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import shlex
import sys
import time
from pathlib import Path

import torch

from hrsf_drake.perception import dataset as dataset_io
from hrsf_drake.perception import training
from hrsf_drake.perception.methods import PAPER_METHODS, Method
from hrsf_drake.perception.networks import (
    DEFAULT_DECODER, DEFAULT_FINE, DEFAULT_WIDTHS, count_parameters)
from hrsf_drake.perception.weights import file_size_mb, load_model, save_model, weights_dir


@dataclasses.dataclass
class MethodResult:
    method: Method
    path: Path
    validation: dict
    steps: int
    samples: int
    seconds: float
    parameters: int
    size_mb: float


def run(*, data: str | Path, out: str | Path | None = None, methods: list[Method] | None = None,
        time_budget: float = 900.0, seed: int = 0, batch_size: int = 8, threads: int = 2,
        validation_fraction: float = 0.1, max_validation_frames: int = 600,
        max_train_frames: int | None = None, command: str | None = None,
        init_dir: str | Path | None = None, learning_rate: float = 3e-3,
        background_probability: float = 0.0, person_texture_probability: float = 0.0,
        closeup_probability: float = 0.0, grey_probability: float = 0.0,
        checkpoint_dir: str | Path | None = None, checkpoint_every: float = 120.0,
        clock: str = "wall", progress=print) -> list[MethodResult]:
    data = Path(data)
    out = Path(out) if out is not None else weights_dir()
    methods = methods or list(PAPER_METHODS)
    pretrained = [m.value for m in methods if m.pretrained]
    if pretrained:
        raise ValueError(f"{pretrained}: the real-world methods are pretrained models, not trained "
                         "here (see models/blazepose/README.md)")
    meta = dataset_io.read_meta(data)
    train_files, val_files = dataset_io.split_shards(dataset_io.shard_files(data),
                                                     validation_fraction)
    t0 = time.perf_counter()
    train_frames = training.Frames.load(train_files)
    val_frames = training.Frames.load(val_files)
    if max_train_frames is not None:
        train_frames = training.Frames(**{f.name: getattr(train_frames, f.name)[:max_train_frames]
                                          for f in dataclasses.fields(training.Frames)})
    if len(val_frames) > max_validation_frames:
        val_frames = training.Frames(**{f.name: getattr(val_frames, f.name)[:max_validation_frames]
                                        for f in dataclasses.fields(training.Frames)})
    height, width = train_frames.parts.shape[1:]
    intrinsics = dataset_io.load_shards(train_files[:1], ("frame_id",))["intrinsics"]
    progress = progress or (lambda message: None)
    progress(f"loaded {len(train_frames)} training and {len(val_frames)} validation frames "
             f"({width} x {height}) in {time.perf_counter() - t0:.0f} s")
    command = command or "python sims/train_perception.py " + " ".join(
        shlex.quote(a) for a in sys.argv[1:])
    arch = {"widths": list(DEFAULT_WIDTHS), "decoder": DEFAULT_DECODER, "fine": DEFAULT_FINE}
    results = []
    for method in methods:
        config = training.TrainConfig(
            method=method, time_budget=time_budget, batch_size=batch_size, seed=seed,
            threads=threads, validation_fraction=validation_fraction,
            crop_size=training.DENSE_CROP if method.spec.trains_on_windows else None,
            learning_rate=learning_rate, background_probability=background_probability,
            person_texture_probability=person_texture_probability,
            closeup_probability=closeup_probability, grey_probability=grey_probability,
            checkpoint=(Path(checkpoint_dir) / f"{method.value}.ckpt"
                        if checkpoint_dir is not None else None),
            checkpoint_every=checkpoint_every, clock=clock)
        init = None
        if init_dir is not None:
            start = load_model(Path(init_dir) / f"{method.value}.pt", method)
            m = start.metadata
            init = {"path": str(start.path), "command": m["command"], "seed": m["seed"],
                    "steps": m["training"]["steps"], "samples": m["training"]["samples"],
                    "init": m.get("init"), "validation": {
                        k: v for k, v in m.get("validation", {}).items() if k != "part_iou"}}
            net = start.net
        else:
            net = None
        trained = training.train(config, train_frames, net=net, progress=progress)
        metadata = {
            "command": command, "seed": seed, "time_budget_s": time_budget, "init": init,
            "dataset": {"path": str(data), "seed": meta.get("seed"), "frames": meta.get("frames"),
                        "train_frames": len(train_frames), "validation_frames": len(val_frames),
                        "train_shards": [p.name for p in train_files[:1] + train_files[-1:]],
                        "validation_shards": [p.name for p in val_files]},
            "training": {"steps": trained.steps, "samples": trained.samples,
                         "seconds": round(trained.seconds, 1), "final_loss": trained.final_loss,
                         "batch_size": batch_size, "learning_rate": config.learning_rate,
                         "crop_size": list(config.crop_size) if config.crop_size else None,
                         "threads": threads, "clock": clock,
                         "background_probability": background_probability,
                         "person_texture_probability": person_texture_probability,
                         "closeup_probability": closeup_probability,
                         "grey_probability": grey_probability,
                         "loss_log": trained.loss_log[::max(1, len(
                             trained.loss_log) // 40)]},
            "input_size": [int(width), int(height)],
            "intrinsics": [float(v) for v in intrinsics],
            "thresholds": {"box": 0.3, "mask": 0.5, "keypoint": 0.3},
            "torch": str(torch.__version__), "python": platform.python_version(),
        }
        path = save_model(out / f"{method.value}.pt", trained.net, arch, metadata)
        model = load_model(path, method)
        validation = training.validate(model, val_frames, threads=threads)
        metadata["validation"] = validation
        save_model(path, model.net, arch, metadata)
        result = MethodResult(method, path, validation, trained.steps, trained.samples,
                              trained.seconds, count_parameters(model.net), file_size_mb(path))
        progress(f"{method.value}: saved {path} ({result.size_mb:.2f} MB), validation "
                 f"{json.dumps(_headline(validation))}")
        results.append(result)
    _write_summary(out)
    return results


def _headline(validation: dict) -> dict:
    keys = ("ap50", "mask_iou", "mask_iou_mean_per_frame", "pck@0.1", "pck@5px", "part_miou",
            "inference_ms_median")
    return {k: round(v, 4) for k, v in validation.items() if k in keys}


def _write_summary(out: Path) -> None:
    """training_summary.json and .md from the metadata of every weights file in `out` (so that runs
    that train different methods into one folder give one consistent summary)."""
    methods = {}
    for method in PAPER_METHODS:
        path = out / f"{method.value}.pt"
        if not path.is_file():
            continue
        model = load_model(path, method)
        m = model.metadata
        methods[method.value] = {
            "path": path.name, "command": m["command"], "seed": m["seed"],
            "validation": m.get("validation", {}), "steps": m["training"]["steps"],
            "samples": m["training"]["samples"], "seconds": m["training"]["seconds"],
            "parameters": count_parameters(model.net), "size_mb": round(file_size_mb(path), 3)}
    (out / "training_summary.json").write_text(json.dumps({"methods": methods}, indent=1))
    lines = ["| method | parameters | size (MB) | steps | training (s) | validation score | "
             "inference (ms, median / p95) |", "|---|---|---|---|---|---|---|"]
    for name, r in methods.items():
        v = r["validation"]
        if not v:
            continue
        score = Method.parse(name).spec.score_summary(v)
        lines.append(f"| {name} | {r['parameters']} | {r['size_mb']:.2f} | {r['steps']} | "
                     f"{r['seconds']:.0f} | {score} | {v['inference_ms_median']:.1f} / "
                     f"{v['inference_ms_p95']:.1f} |")
    (out / "training_summary.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", required=True, help="dataset folder of sims/render_dataset.py")
    parser.add_argument("--out", default=None, help="weights folder (default: models/perception)")
    parser.add_argument("--methods", nargs="+", type=Method.parse, default=None,
                        help="methods to train (default: all of "
                             f"{[m.value for m in PAPER_METHODS]})")
    parser.add_argument("--time_budget", type=float, default=900.0,
                        help="training seconds per method (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch_size", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2, help="torch threads (default: 2)")
    parser.add_argument("--validation_fraction", type=float, default=0.1)
    parser.add_argument("--max_validation_frames", type=int, default=600)
    parser.add_argument("--init_dir", default=None,
                        help="start each network from the weights in this folder (a second round)")
    parser.add_argument("--learning_rate", type=float, default=3e-3)
    parser.add_argument("--background_probability", type=float, default=0.0,
                        help="share of frames whose background is replaced by a procedural "
                             "texture (default: %(default)s)")
    parser.add_argument("--person_texture_probability", type=float, default=0.0,
                        help="share of frames whose person is modulated by a texture "
                             "(default: %(default)s)")
    parser.add_argument("--closeup_probability", type=float, default=0.0,
                        help="share of frames seen as a close-up of the person, who then fills "
                             "the frame (default: %(default)s)")
    parser.add_argument("--grey_probability", type=float, default=0.0,
                        help="share of frames made grey (default: %(default)s)")
    parser.add_argument("--checkpoint_dir", default=None,
                        help="save each method's training state here every --checkpoint_every "
                             "s and resume from it when present (a budget across several runs)")
    parser.add_argument("--checkpoint_every", type=float, default=120.0)
    parser.add_argument("--clock", choices=sorted(training.CLOCKS), default="wall",
                        help="what --time_budget counts: wall seconds, or this process's CPU "
                             "seconds (a CPU-hour budget on a shared machine; default: %(default)s)")
    parser.add_argument("--quick", action="store_true",
                        help="a few seconds per method on at most 16 frames, for tests")
    args = parser.parse_args(argv)
    command = "python sims/train_perception.py " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    kwargs = dict(time_budget=args.time_budget, max_validation_frames=args.max_validation_frames)
    if args.quick:
        kwargs = dict(time_budget=2.0, max_validation_frames=4, max_train_frames=16)
    results = run(data=args.data, out=args.out, methods=args.methods, seed=args.seed,
                  batch_size=args.batch_size, threads=args.threads,
                  validation_fraction=args.validation_fraction, command=command,
                  init_dir=args.init_dir, learning_rate=args.learning_rate,
                  background_probability=args.background_probability,
                  person_texture_probability=args.person_texture_probability,
                  closeup_probability=args.closeup_probability,
                  grey_probability=args.grey_probability,
                  checkpoint_dir=args.checkpoint_dir, checkpoint_every=args.checkpoint_every,
                  clock=args.clock,
                  **kwargs)
    for r in results:
        print(f"{r.method.value}: {json.dumps(_headline(r.validation))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
