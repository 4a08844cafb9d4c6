"""The synthetic perception dataset on disk (written by `sims/render_dataset.py`) and its reader.

A dataset is a folder with `meta.json` (the seed, the camera, the generator's settings) and shards
`shard_00000.npz`, ... of `shard_size` frames each. Per frame (the first axis of every array):

| key | shape, type | meaning |
|---|---|---|
| color | H x W x 3 uint8 | RGB image |
| depth_mm | H x W uint16 | z-depth in mm, 0 = no depth (the D435i's format) |
| parts | H x W uint8 | region index: 0 not a person, i + 1 `extraction.REGIONS[i]` |
| box | 4 float32 | x0, y0, x1, y1 of the visible person (edges included), NaN if none |
| kp_uv, kp_W, kp_depth | K x 2, K x 3, K | keypoints (KEYPOINT_NAMES order): pixel, world, z |
| kp_visible, kp_in_image | K bool | visible (in the image, not occluded); projects into the image |
| closest_W, closest_depth | 13 x 3, 13 | visible point closest to the hull: whole body, then regions |
| hull | 6 | the robot's cuboid (x_min, x_max, y_min, y_max, z_min, z_max) |
| pose_class | int8 | index into scene_sampling.POSE_CLASSES; -1 nobody in view |
| distance | float32 | horizontal camera-to-worker distance, m |
| q_robot, frame_id | 7, int64 | the robot's joints; the frame's index in the dataset |

and per shard `X_WC` (4 x 4) and `intrinsics` (width, height, fx, fy, cx, cy).

Plain numpy (torch only in `TorchFrames`, imported lazily).
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.perception.extraction import KEYPOINT_NAMES  # noqa: F401 (re-exported)

FORMAT_VERSION = 1
META_NAME = "meta.json"
PER_SHARD_KEYS = ("X_WC", "intrinsics")


class DatasetError(RuntimeError):
    """A dataset folder that is missing, inconsistent or unreadable."""


def depth_to_mm(depth_m: np.ndarray) -> np.ndarray:
    """uint16 millimetres, 0 where there is no depth (0, +inf, NaN, or beyond 65.535 m)."""
    d = np.asarray(depth_m, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        mm = np.where(np.isfinite(d) & (d > 0) & (d < 65.5345), np.round(d * 1000.0), 0.0)
    return mm.astype(np.uint16)


def depth_from_mm(depth_mm: np.ndarray) -> np.ndarray:
    """float32 metres; 0 stays 0 (no depth)."""
    return np.asarray(depth_mm, dtype=np.float32) * np.float32(0.001)


def shard_path(folder: Path, index: int) -> Path:
    return Path(folder) / f"shard_{index:05d}.npz"


def shard_complete(path: Path, shard_size: int) -> bool:
    """Whether `path` is a readable shard of `shard_size` frames."""
    if not path.is_file():
        return False
    try:
        with np.load(path) as data:
            return "frame_id" in data.files and len(data["frame_id"]) == shard_size
    except (OSError, ValueError, zipfile.BadZipFile, EOFError):
        return False


def write_shard(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Writes atomically: a shard file is either complete or absent."""
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)


def write_or_check_meta(folder: Path, meta: dict) -> None:
    """Writes `meta.json`, or checks that an existing one matches (so a resumed run continues the
    same dataset)."""
    path = Path(folder) / META_NAME
    if path.is_file():
        old = json.loads(path.read_text())
        if old != json.loads(json.dumps(meta)):
            raise DatasetError(f"{path} was written with other settings: {old} (now {meta}); "
                               "use another --out folder")
        return
    path.write_text(json.dumps(meta, indent=1))


def read_meta(folder: Path) -> dict:
    path = Path(folder) / META_NAME
    if not path.is_file():
        raise DatasetError(f"{folder} is not a dataset: {META_NAME} is missing "
                           "(render one with sims/render_dataset.py)")
    return json.loads(path.read_text())


def shard_files(folder: Path) -> list[Path]:
    files = sorted(Path(folder).glob("shard_[0-9][0-9][0-9][0-9][0-9].npz"))
    if not files:
        raise DatasetError(f"{folder} holds no shards")
    return files


def load_shards(files: list[Path], keys: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """The frames of `files` concatenated (per-frame keys), plus the first shard's per-shard keys."""
    parts: dict[str, list] = {}
    single: dict[str, np.ndarray] = {}
    for path in files:
        try:
            with np.load(path) as data:
                for key in data.files:
                    if key in PER_SHARD_KEYS:
                        single.setdefault(key, data[key])
                    elif keys is None or key in keys:
                        parts.setdefault(key, []).append(data[key])
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
            raise DatasetError(f"cannot read shard {path}: {e}") from None
    result = {key: np.concatenate(value) for key, value in parts.items()}
    result.update(single)
    return result


def intrinsics_of(arrays: dict[str, np.ndarray]) -> CameraIntrinsics:
    w, h, fx, fy, cx, cy = arrays["intrinsics"]
    return CameraIntrinsics(int(w), int(h), float(fx), float(fy), float(cx), float(cy))


def split_shards(files: list[Path], validation_fraction: float) -> tuple[list[Path], list[Path]]:
    """(training, validation): the last ceil(fraction * n) shards are the held-out validation set."""
    if not 0 < validation_fraction < 1:
        raise ValueError(f"validation_fraction must be in (0, 1), got {validation_fraction}")
    if len(files) < 2:
        raise DatasetError("need at least two shards for a training / validation split")
    n_val = max(1, int(np.ceil(validation_fraction * len(files))))
    return files[:-n_val], files[-n_val:]
