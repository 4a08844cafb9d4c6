"""The paper's accuracy study of the four perception methods, on exact ground truth.

Renders an evaluation set that the networks never saw (its own seed): for each posture category
(standing, sitting, dynamic = reaching, walking or bending) and each distance band to the camera
(1-2, ..., 5-6 m), `--frames` frames, with the D435i depth noise on (`CameraConfig.depth_noise`).
Each method runs on every frame (its network, then the paper's 3D extraction,
`hrsf_drake.perception.inference`), and its points are compared with the ground truth
(`hrsf_drake.perception.evaluation`): per axis of the camera frame the mean, std and mean + std
of |error|, per region and overall, by distance and by posture, and the failure rate (a visible
truth without a prediction in 0.5-8 m). The paper's Table "overall_prediction_error_estimation"
and its appendix tables.

Writes `--out/accuracy.json` and `--out/accuracy.md`.

    python sims/perception_accuracy.py --out out/perception            # 20 frames per cell
    python sims/perception_accuracy.py --quick --out out/perception_quick
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from hrsf_drake.camera_config import CameraConfig, DepthNoiseConfig, apply_depth_noise, frame_rng
from hrsf_drake.diagrams.render_scene import RenderedFrame, render_random_frames
from hrsf_drake.perception import evaluation
from hrsf_drake.perception.inference import PerceptionMethod
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.weights import default_weights_path

CATEGORY_POSES = {"standing": ("standing",), "sitting": ("sitting",),
                  "dynamic": ("reaching", "walking", "bending")}
DEFAULT_SEED = 1000  # the training set uses seed 0
QUICK_BINS = ((2.0, 3.0), (4.0, 5.0))


@dataclasses.dataclass
class EvalFrame:
    frame: RenderedFrame
    depth: np.ndarray  # what the methods see (noisy)
    truth: evaluation.Truth


def default_camera() -> CameraConfig:
    return CameraConfig(depth_noise=DepthNoiseConfig(enabled=True, seed=DEFAULT_SEED))


def render_eval_set(*, frames_per_cell: int, seed: int, camera: CameraConfig,
                    bins=evaluation.DISTANCE_BINS, frames_per_environment: int = 10,
                    progress=print) -> list[EvalFrame]:
    """The evaluation frames, a pure function of the arguments."""
    result = []
    index = 0
    for c, (category, poses) in enumerate(CATEGORY_POSES.items()):
        for b, (low, high) in enumerate(bins):
            rng = np.random.default_rng([seed, c, b])
            for _, sample, frame in render_random_frames(
                    rng, camera, frames_per_cell, frames_per_environment=frames_per_environment,
                    min_distance=low, max_distance=high, pose_classes=poses):
                depth = apply_depth_noise(frame.depth, camera.depth_noise,
                                          frame_rng(camera.depth_noise.seed, index))
                kp = frame.keypoints
                truth = evaluation.Truth(frame.closest_W, kp.p_W, kp.visible, frame.hull,
                                         frame.X_WC, category, sample.worker.pose_class,
                                         sample.worker.distance)
                result.append(EvalFrame(frame, depth, truth))
                index += 1
            if progress:
                progress(f"rendered {category} {evaluation.bin_name(low, high)}: "
                         f"{frames_per_cell} frames")
    return result


@dataclasses.dataclass
class AccuracyResult:
    report: dict
    comparisons: list[evaluation.Comparison]
    timings: dict  # method -> {"t_alg_ms": ..., "t_3d_ms": ...}
    files: list[Path]


def run(*, frames_per_cell: int = 20, seed: int = DEFAULT_SEED, methods: list[Method] | None = None,
        camera: CameraConfig | None = None, weights: dict[Method, Path] | None = None,
        bins=evaluation.DISTANCE_BINS, threads: int = 2, out: str | Path | None = None,
        write_errors: bool = False, progress=print) -> AccuracyResult:
    camera = camera or default_camera()
    methods = methods or list(Method)
    weights = weights or {}
    start = time.perf_counter()
    frames = render_eval_set(frames_per_cell=frames_per_cell, seed=seed, camera=camera, bins=bins,
                             progress=progress)
    render_seconds = time.perf_counter() - start
    comparisons, timings = [], {}
    for method in methods:
        runner = PerceptionMethod(method, camera.intrinsics(), frames[0].frame.X_WC,
                                  weights=weights.get(method, default_weights_path(method)),
                                  threads=threads)
        t_alg, t_3d, errors = [], [], []
        for f in frames:
            try:
                _, extracted, times = runner.run(f.frame.color, f.depth, f.frame.hull,
                                                 f.frame.known_mask)
            except Exception as e:  # noqa: BLE001 - a failed frame is counted, not fatal
                errors.append(f"{type(e).__name__}: {e}")
                comparisons += evaluation.compare_frame(method, [], True, f.truth)
                continue
            t_alg.append(times.t_alg)
            t_3d.append(times.t_3d)
            comparisons += evaluation.compare_frame(method, extracted.points, False, f.truth)
        timings[method.value] = {
            "t_alg_ms_mean": 1e3 * float(np.mean(t_alg)) if t_alg else None,
            "t_alg_ms_max": 1e3 * float(np.max(t_alg)) if t_alg else None,
            "t_3d_ms_mean": 1e3 * float(np.mean(t_3d)) if t_3d else None,
            "t_3d_ms_max": 1e3 * float(np.max(t_3d)) if t_3d else None,
            "exceptions": errors[:5], "exception_count": len(errors)}
        if progress:
            progress(f"{method.value}: {len(frames)} frames evaluated")
    report = evaluation.accuracy_report(comparisons)
    files = []
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        data = {"seed": seed, "frames_per_cell": frames_per_cell, "frames": len(frames),
                "bins": [list(b) for b in bins], "camera": dataclasses.asdict(camera),
                "render_seconds": round(render_seconds, 1), "timings": timings,
                "weights": {m.value: str(weights.get(m, default_weights_path(m)))
                            for m in methods},
                "definitions": evaluation.__doc__, "report": report}
        files.append(out / "accuracy.json")
        files[-1].write_text(json.dumps(data, indent=1, allow_nan=True))
        if write_errors:  # the per-frame errors, as sims/perception_errors.py writes them
            files.append(out / "accuracy_errors.json")
            files[-1].write_text(json.dumps(evaluation.error_samples_file(
                report, comparisons, seed=seed, frames_per_cell=frames_per_cell),
                separators=(",", ":")))
        files.append(out / "accuracy.md")
        files[-1].write_text(
            f"Evaluation set: {len(frames)} rendered frames (seed {seed}, {frames_per_cell} per "
            f"posture and distance band), D435i depth noise "
            f"{'on' if camera.depth_noise.enabled else 'off'}.\n\n"
            + evaluation.markdown_tables(report))
    return AccuracyResult(report, comparisons, timings, files)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=20,
                        help="frames per posture category and distance band (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--methods", nargs="+", type=Method.parse, default=None)
    parser.add_argument("--weights_dir", default=None,
                        help="folder of <method>.pt files (default: the committed weights)")
    parser.add_argument("--no_depth_noise", action="store_true",
                        help="exact rendered depth instead of the D435i noise model")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default="out/perception")
    parser.add_argument("--quick", action="store_true",
                        help="1 frame per posture in two distance bands, for tests")
    parser.add_argument("--errors", action="store_true",
                        help="also write --out/accuracy_errors.json (the per-frame errors, as "
                             "sims/perception_errors.py), e.g. for sims/perception_merge.py")
    args = parser.parse_args(argv)
    camera = default_camera()
    if args.no_depth_noise:
        camera = dataclasses.replace(camera, depth_noise=DepthNoiseConfig(enabled=False))
    weights = None
    if args.weights_dir:
        weights = {m: Path(args.weights_dir) / f"{m.value}.pt" for m in Method
                   if not m.pretrained}  # the real-world models: always the packaged ones
    result = run(frames_per_cell=1 if args.quick else args.frames, seed=args.seed,
                 methods=args.methods, camera=camera, weights=weights, threads=args.threads,
                 bins=QUICK_BINS if args.quick else evaluation.DISTANCE_BINS, out=args.out,
                 write_errors=args.errors)
    print(evaluation.markdown_tables(result.report).split("\n\n### Error by distance")[0])
    print("wrote", ", ".join(str(f) for f in result.files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
