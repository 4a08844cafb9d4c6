"""Renders the synthetic perception dataset: the mannequin in the cell, seen by the D435i-like camera.

Each frame draws a scene (`hrsf_drake.perception.scene_sampling`): the worker standing, sitting,
reaching, walking or bending at 1 to 6 m from the camera with random clothing colours, the robot in a
random pose (it occludes), and every `--frames_per_environment` frames new lights, background colour
and clutter. It writes the colour image and the exact ground truth (`hrsf_drake.perception.
ground_truth`): per-pixel body regions (so the person mask), the person's box, the 2D and 3D
keypoints with their visibility, the visible points closest to the robot's hull cuboid per region
and for the whole body, the hull, and the depth image in the D435i's format (uint16 millimetres,
0 = no depth).

Frames are written in shards of `--shard_size` frames (`shard_00000.npz`, ...); shard k is seeded
with (seed, k) alone, so shards can be rendered in any order, by several processes
(`--worker 0/2`, `--worker 1/2`), and a run that is stopped resumes where it stopped (finished
shards are skipped). The layout is read by `hrsf_drake.perception.dataset`.

    python sims/render_dataset.py --out data/perception/train --frames 6000 --seed 0
    python sims/render_dataset.py --out data/perception/train --frames 6000 --seed 0 --worker 1/2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from hrsf_drake.camera_config import CameraConfig
from hrsf_drake.diagrams.render_scene import RenderedFrame, render_random_frames
from hrsf_drake.perception import dataset as dataset_io
from hrsf_drake.perception import scene_sampling as sampling


@dataclasses.dataclass
class RenderStats:
    shards_written: list[Path]
    shards_skipped: list[Path]
    frames: int
    seconds: float

    @property
    def seconds_per_frame(self) -> float:
        return self.seconds / self.frames if self.frames else float("nan")


def frame_record(frame: RenderedFrame, sample: sampling.SceneSample) -> dict[str, np.ndarray]:
    """The arrays of one frame, as a shard stores them (see `dataset.SHARD_KEYS`)."""
    k = len(dataset_io.KEYPOINT_NAMES)
    kp = frame.keypoints
    worker = sample.worker
    box = frame.box if frame.box is not None else np.full(4, np.nan)
    return {
        "color": frame.color,
        "depth_mm": dataset_io.depth_to_mm(frame.depth),
        "parts": frame.parts,
        "box": box.astype(np.float32),
        "kp_uv": (kp.uv if kp else np.full((k, 2), np.nan)).astype(np.float32),
        "kp_W": kp.p_W if kp else np.full((k, 3), np.nan),
        "kp_depth": kp.depth if kp else np.full(k, np.nan),
        "kp_visible": kp.visible if kp else np.zeros(k, bool),
        "kp_in_image": kp.in_image if kp else np.zeros(k, bool),
        "closest_W": frame.closest_W,
        "closest_depth": frame.closest_depth,
        "hull": frame.hull,
        "pose_class": np.int8(sampling.POSE_CLASSES.index(worker.pose_class) if worker else -1),
        "distance": np.float32(worker.distance if worker else np.nan),
        "q_robot": np.asarray(sample.q_robot, float),
    }


def render_shard(index: int, *, seed: int, shard_size: int, camera: CameraConfig,
                 frames_per_environment: int, min_distance: float, max_distance: float,
                 pose_class: str | None = None) -> dict[str, np.ndarray]:
    """The arrays of shard `index`: a pure function of its arguments."""
    rng = np.random.default_rng([seed, index])
    records = []
    for scene, sample, frame in render_random_frames(
            rng, camera, shard_size, frames_per_environment=frames_per_environment,
            min_distance=min_distance, max_distance=max_distance, pose_classes=(pose_class,)):
        records.append(frame_record(frame, sample))
    arrays = {key: np.stack([r[key] for r in records]) for key in records[0]}
    arrays["frame_id"] = np.arange(index * shard_size, (index + 1) * shard_size, dtype=np.int64)
    arrays["X_WC"] = scene.X_WC.GetAsMatrix4()
    arrays["intrinsics"] = np.array(list(dataclasses.astuple(scene.intrinsics)), float)
    return arrays


def run(*, out: str | Path, frames: int, seed: int = 0, shard_size: int = 100,
        camera: CameraConfig | None = None, frames_per_environment: int = 20,
        min_distance: float = 1.0, max_distance: float = 6.0, pose_class: str | None = None,
        worker: tuple[int, int] = (0, 1), progress: bool = True) -> RenderStats:
    """Renders the shards of `frames` frames that belong to `worker` (index, count) into `out`."""
    camera = camera or CameraConfig()
    camera.validate()
    if frames < 1 or shard_size < 1:
        raise ValueError("frames and shard_size must be >= 1")
    if pose_class is not None and pose_class not in sampling.POSE_CLASSES:
        raise ValueError(f"pose_class must be one of {sampling.POSE_CLASSES}, got {pose_class!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    num_shards = -(-frames // shard_size)
    meta = {"seed": seed, "frames": num_shards * shard_size, "shard_size": shard_size,
            "camera": dataclasses.asdict(camera), "frames_per_environment": frames_per_environment,
            "min_distance": min_distance, "max_distance": max_distance, "pose_class": pose_class,
            "format": dataset_io.FORMAT_VERSION}
    dataset_io.write_or_check_meta(out, meta)
    index, count = worker
    written, skipped, done = [], [], 0
    start = time.perf_counter()
    for shard in range(index, num_shards, count):
        path = dataset_io.shard_path(out, shard)
        if dataset_io.shard_complete(path, shard_size):
            skipped.append(path)
            continue
        arrays = render_shard(shard, seed=seed, shard_size=shard_size, camera=camera,
                              frames_per_environment=frames_per_environment,
                              min_distance=min_distance, max_distance=max_distance,
                              pose_class=pose_class)
        dataset_io.write_shard(path, arrays)
        written.append(path)
        done += shard_size
        if progress:
            elapsed = time.perf_counter() - start
            print(f"shard {shard + 1}/{num_shards}: {path.name}, {done} frames in {elapsed:.0f} s "
                  f"({elapsed / done:.3f} s/frame)", flush=True)
    return RenderStats(written, skipped, done, time.perf_counter() - start)


def _worker(text: str) -> tuple[int, int]:
    try:
        index, count = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--worker takes I/N, e.g. 0/2, got {text!r}") from None
    if not 0 <= index < count:
        raise argparse.ArgumentTypeError(f"--worker {text}: need 0 <= I < N")
    return index, count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, help="dataset folder (created; resumed if present)")
    parser.add_argument("--frames", type=int, default=6000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--shard_size", type=int, default=100)
    parser.add_argument("--frames_per_environment", type=int, default=20)
    parser.add_argument("--min_distance", type=float, default=1.0)
    parser.add_argument("--max_distance", type=float, default=6.0)
    parser.add_argument("--pose_class", choices=sampling.POSE_CLASSES, default=None)
    parser.add_argument("--worker", type=_worker, default=(0, 1), metavar="I/N",
                        help="render only shards k with k %% N == I (run N processes)")
    parser.add_argument("--camera_text", default="",
                        help="YAML overrides of the CameraConfig, e.g. '{width: 640, height: 480}'")
    parser.add_argument("--quick", action="store_true", help="4 frames, for tests")
    args = parser.parse_args(argv)
    from hrsf_drake.camera_config import load_camera_config
    camera = load_camera_config(text=args.camera_text) if args.camera_text else CameraConfig()
    frames, shard = (4, 2) if args.quick else (args.frames, args.shard_size)
    stats = run(out=args.out, frames=frames, seed=args.seed, shard_size=shard, camera=camera,
                frames_per_environment=args.frames_per_environment,
                min_distance=args.min_distance, max_distance=args.max_distance,
                pose_class=args.pose_class, worker=args.worker)
    print(json.dumps({"written": len(stats.shards_written), "skipped": len(stats.shards_skipped),
                      "frames": stats.frames, "seconds": round(stats.seconds, 1),
                      "seconds_per_frame": round(stats.seconds_per_frame, 4)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
