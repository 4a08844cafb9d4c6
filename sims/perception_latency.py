"""The paper's latency study of the four perception methods: t_Cap, t_Alg, t_3D, t_Adj, t_Lat, S_h.

For each method the `Perception` system (`hrsf_drake.systems.perception`) runs in a Simulator with
its latency MEASURED: every frame it takes, its network and 3D extraction really run, and the
output is released at capture time + t_Cap + the measured t_Alg + t_3D; a busy pipeline skips
frames, as on the real machine. The frames are rendered once beforehand and played back
(`ImagePlayback`) at the camera's fps, so the simulated camera's render time stays out of the
measurement.

Latency of an event (the paper's light-bulb flash): the first frame captured after the event
shows it, so an event in the interval (c_{j-1}, c_j] between two processed captures is released at
r_j; t_Lat = r_j - event + t_Adj. Over the run: the mean over uniformly distributed events
(exact, interval by interval) and the maximum t_Lat-Max = max_j (r_j - c_{j-1}) + t_Adj, the
event just after a processed capture ("most processing steps are carried out twice"). S_h =
v_h t_Lat-Max with v_h = 1.6 m/s (`ssm.human_contribution`): the paper's Table "sep_distance".

t_Cap is configured (default one frame period of the D435i at 30 fps: exposure and transfer);
t_Adj is the robot's speed adjustment, configured (default 0.05 s, the scenario's safety-PLC
delay). Writes `--out/latency.json` and `--out/latency.md`.

    python sims/perception_latency.py --out out/perception      # 60 s of simulated time each
    python sims/perception_latency.py --quick --out out/perception_quick
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake import ssm
from hrsf_drake.camera_config import CameraConfig, DepthNoiseConfig, apply_depth_noise, frame_rng
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.perception import scene_sampling as sampling
from hrsf_drake.perception.inference import Detector, PerceptionMethod
from hrsf_drake.perception.methods import PAPER_PRESETS, Method
from hrsf_drake.perception.weights import default_weights_path, load_model
from hrsf_drake.systems.image_playback import ImagePlayback
from hrsf_drake.systems.perception import Perception

DEFAULT_T_ADJ = 0.05
# The paper's Table sep_distance: t_Lat-Max (ms) from its presets, and S_h = v_h t_Lat-Max (mm).
PAPER_SEP_DISTANCE = {m.value: (round(1000 * p.max_latency),
                                round(1000 * ssm.human_contribution(p.max_latency)))
                      for m, p in PAPER_PRESETS.items()}


def record_frames(count: int, seed: int, camera: CameraConfig):
    """`count` rendered frames of a worker at 1.5 to 5 m, with the camera's depth noise."""
    rng = np.random.default_rng(seed)
    probe = RenderScene(camera)
    environment = sampling.sample_environment(rng, p_WC=probe.X_WC.translation(),
                                              view_yaw=probe.view_yaw)
    scene = RenderScene(camera, environment)
    colors, depths, hulls = [], [], []
    for i in range(count):
        sample = sampling.sample_scene(rng, p_WC=scene.X_WC.translation(), view_yaw=scene.view_yaw,
                                       half_fov=scene.half_fov, min_distance=1.5, max_distance=5.0,
                                       pose_class=sampling.POSE_CLASSES[i % 5],
                                       clutter=environment.clutter)
        frame = scene.render(sample)
        colors.append(frame.color)
        depths.append(apply_depth_noise(frame.depth, camera.depth_noise,
                                        frame_rng(camera.depth_noise.seed, i)))
        hulls.append(frame.hull)
    return colors, depths, hulls, scene.X_WC


@dataclasses.dataclass
class MethodLatency:
    method: Method
    frames_offered: int
    frames_processed: int
    t_cap: float
    t_alg_mean: float
    t_alg_max: float
    t_3d_mean: float
    t_3d_max: float
    t_adj: float
    latency_mean: float  # over events, t_Adj included
    latency_max: float  # t_Lat-Max, t_Adj included
    s_h: float  # m

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["method"] = self.method.value
        return d


def event_latencies(captures: np.ndarray, releases: np.ndarray) -> tuple[float, float]:
    """(mean over uniformly distributed events, max) of release - event, for events in
    (captures[0], captures[-1]] (see the module docstring)."""
    c, r = np.asarray(captures, float), np.asarray(releases, float)
    if len(c) < 2:
        raise ValueError("need at least two processed frames")
    lengths = np.diff(c)
    # Events in (c[j-1], c[j]] are released at r[j]: mean over the interval r[j] - midpoint.
    means = r[1:] - 0.5 * (c[:-1] + c[1:])
    return float(np.sum(means * lengths) / np.sum(lengths)), float(np.max(r[1:] - c[:-1]))


def measure_method(method: Method, colors, depths, hull, X_WC, *, camera: CameraConfig,
                   sim_time: float, t_cap: float, t_adj: float, weights: Path | None = None,
                   threads: int = 2) -> MethodLatency:
    runner = PerceptionMethod(method, camera.intrinsics(), X_WC,
                              weights=weights or default_weights_path(method), threads=threads)
    builder = DiagramBuilder()
    playback = builder.AddNamedSystem("camera", ImagePlayback(colors, depths, camera.fps))
    hull_source = builder.AddNamedSystem("hull", ConstantVectorSource(np.asarray(hull, float)))
    perception = builder.AddNamedSystem("perception", Perception(
        runner, frame_period=camera.period, latency=None, t_cap=t_cap))
    builder.Connect(playback.GetOutputPort("color_image"), perception.GetInputPort("color_image"))
    builder.Connect(playback.GetOutputPort("depth_image"), perception.GetInputPort("depth_image"))
    builder.Connect(hull_source.get_output_port(), perception.GetInputPort("hull"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = perception.GetMyContextFromRoot(simulator.get_context())
    outputs = {}
    steps = int(math.ceil(sim_time / camera.period))
    # Warm-up frame (the first inference allocates), not measured.
    runner.run(colors[0], depths[0], hull)
    for k in range(steps + 1):
        simulator.AdvanceTo(k * camera.period + 0.5 * camera.period)
        output = perception.GetOutputPort("body_points").Eval(context)
        if output is not None:
            outputs[output.capture_time] = output
    ordered = [outputs[t] for t in sorted(outputs)]
    timings = [dict(o.timings) for o in ordered]
    t_alg = np.array([t.get("t_alg", 0.0) for t in timings])
    t_3d = np.array([t.get("t_3d", 0.0) for t in timings])
    mean, worst = event_latencies([o.capture_time for o in ordered],
                                  [o.release_time for o in ordered])
    return MethodLatency(
        method=method, frames_offered=steps + 1, frames_processed=len(ordered), t_cap=t_cap,
        t_alg_mean=float(t_alg.mean()), t_alg_max=float(t_alg.max()),
        t_3d_mean=float(t_3d.mean()), t_3d_max=float(t_3d.max()), t_adj=t_adj,
        latency_mean=mean + t_adj, latency_max=worst + t_adj,
        s_h=ssm.human_contribution(worst + t_adj))


def benchmark_inference(method: Method, color: np.ndarray, *, weights: Path | None = None,
                        repeats: int = 30, thread_counts=(1, 2)) -> dict:
    """Wall time (ms) of the network's forward pass and decoding on one frame, by torch thread
    count: median and minimum over `repeats` runs (the minimum is the least disturbed by other
    processes on a shared machine)."""
    model = load_model(weights or default_weights_path(method), method)
    result = {}
    for threads in thread_counts:
        detector = Detector(model, threads=threads)
        detector.predict(color)
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            detector.predict(color)
            times.append(time.perf_counter() - start)
        result[f"threads_{threads}"] = {"median_ms": 1e3 * float(np.median(times)),
                                        "min_ms": 1e3 * float(np.min(times))}
    return result


def markdown(results: list[MethodLatency], sim_time: float) -> str:
    lines = [f"Simulated run of {sim_time:g} s per method at the camera's fps; measured on "
             f"{platform.processor() or platform.machine()}, torch CPU.", "",
             "| method | t_Cap (ms) | t_Alg mean / max (ms) | t_3D mean / max (ms) | t_Adj (ms) | "
             "frames processed | t_Lat mean (ms) | t_Lat-Max (ms) | S_h (mm) | "
             "paper t_Lat-Max / S_h |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        paper = PAPER_SEP_DISTANCE.get(r.method.value)  # none for a real-world method
        paper = f"{paper[0]} ms / {paper[1]} mm" if paper else "-"
        lines.append(
            f"| {r.method.title} | {1e3 * r.t_cap:.0f} | {1e3 * r.t_alg_mean:.1f} / "
            f"{1e3 * r.t_alg_max:.1f} | {1e3 * r.t_3d_mean:.1f} / {1e3 * r.t_3d_max:.1f} | "
            f"{1e3 * r.t_adj:.0f} | {r.frames_processed} of {r.frames_offered} | "
            f"{1e3 * r.latency_mean:.0f} | {1e3 * r.latency_max:.0f} | {1e3 * r.s_h:.0f} | "
            f"{paper} |")
    return "\n".join(lines) + "\n"


def benchmark_markdown(benchmarks: dict) -> str:
    lines = ["Network inference + decoding per 424 x 240 frame (ms): median / minimum of the runs.",
             "", "| method | 1 thread | 2 threads |", "|---|---|---|"]
    for name, b in benchmarks.items():
        cells = [f"{b[k]['median_ms']:.1f} / {b[k]['min_ms']:.1f}" if k in b else "-"
                 for k in ("threads_1", "threads_2")]
        lines.append(f"| {Method.parse(name).title} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines) + "\n"


def run(*, methods: list[Method] | None = None, sim_time: float = 60.0, frames: int = 10,
        seed: int = 2000, camera: CameraConfig | None = None, t_cap: float | None = None,
        t_adj: float = DEFAULT_T_ADJ, weights: dict[Method, Path] | None = None,
        threads: int = 2, out: str | Path | None = None, progress=print) -> list[MethodLatency]:
    camera = camera or CameraConfig(depth_noise=DepthNoiseConfig(enabled=True, seed=seed))
    t_cap = camera.period if t_cap is None else t_cap
    methods = methods or list(Method)
    weights = weights or {}
    colors, depths, hulls, X_WC = record_frames(frames, seed, camera)
    results, benchmarks = [], {}
    for method in methods:
        benchmarks[method.value] = benchmark_inference(method, colors[0],
                                                       weights=weights.get(method),
                                                       repeats=5 if sim_time < 2 else 30)
        start = time.perf_counter()
        result = measure_method(method, colors, depths, hulls[0], X_WC, camera=camera,
                                sim_time=sim_time, t_cap=t_cap, t_adj=t_adj,
                                weights=weights.get(method), threads=threads)
        results.append(result)
        if progress:
            progress(f"{method.value}: t_Lat-Max {1e3 * result.latency_max:.0f} ms "
                     f"({time.perf_counter() - start:.0f} s)")
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "latency.json").write_text(json.dumps({
            "sim_time": sim_time, "fps": camera.fps, "t_cap": t_cap, "t_adj": t_adj,
            "threads": threads, "frames": frames, "seed": seed,
            "machine": platform.processor() or platform.machine(),
            "methods": {r.method.value: r.as_dict() for r in results},
            "inference_benchmark": benchmarks,
            "paper": PAPER_SEP_DISTANCE}, indent=1))
        (out / "latency.md").write_text(markdown(results, sim_time) + "\n" +
                                        benchmark_markdown(benchmarks))
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--methods", nargs="+", type=Method.parse, default=None)
    parser.add_argument("--sim_time", type=float, default=60.0,
                        help="simulated seconds per method (default: %(default)s)")
    parser.add_argument("--t_cap", type=float, default=None,
                        help="capture time t_Cap (s); default one frame period")
    parser.add_argument("--t_adj", type=float, default=DEFAULT_T_ADJ,
                        help="robot speed adjustment t_Adj (s) (default: %(default)s)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--weights_dir", default=None)
    parser.add_argument("--out", default="out/perception")
    parser.add_argument("--quick", action="store_true", help="0.5 s per method, for tests")
    args = parser.parse_args(argv)
    weights = None
    if args.weights_dir:
        weights = {m: Path(args.weights_dir) / f"{m.value}.pt" for m in Method
                   if not m.pretrained}  # the real-world models: always the packaged ones
    sim_time = 0.5 if args.quick else args.sim_time
    results = run(methods=args.methods, sim_time=sim_time,
                  frames=2 if args.quick else 10, t_cap=args.t_cap, t_adj=args.t_adj,
                  weights=weights, threads=args.threads, out=args.out)
    print(markdown(results, sim_time))
    return 0


if __name__ == "__main__":
    sys.exit(main())
