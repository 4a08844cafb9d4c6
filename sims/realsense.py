"""The HRSF on a RealSense camera: a recording or a live D435i through the study's perception,
separation monitor and speed limiter, against a robot posture from the scenario or a joint-state log.

    python sims/realsense.py --recording FILE.db3 [--extrinsics FILE.yaml] [--method M] [--out DIR]
    python sims/realsense.py --live --extrinsics FILE.yaml [--seconds 10] [--serial S]
    python sims/realsense.py --write_recording FILE.db3     # a recording of frames rendered by Drake

Writes per frame (`frames.csv`, `frames.json`): the perception's status and the regions it found
(with their points), the presence tracker's status, the separation, the S_p terms of the limiting
(or closest) region, the speed cap and the limiting region, the fail-safe code, the inference
time; `overlay.png`: a strip of overlays of what was detected (`overlays/` one per frame);
`summary.json`. A frame without depth, a dropped frame or a broken camera is a FAILED frame with the
most restrictive speed; an unreadable recording or a missing camera is an error naming it.

`--write_recording FILE.db3` renders a worker walking up to the robot in the scenario's cell
(`RenderScene`) and records the frames with the SDK's recorder, with `FILE.extrinsics.yaml` (the
camera's pose) and `FILE.joints.csv` (the robot's posture) beside it, which `--recording` picks up.
"""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from hrsf_drake import realsense_io as rio
from hrsf_drake.body_slots import SLOT_NAMES
from hrsf_drake.camera_extrinsics import CameraExtrinsics, load_extrinsics
from hrsf_drake.config_loading import ConfigError, add_scenario_arguments, chosen_scenario_name
from hrsf_drake.frame_overlay import draw_overlay, image_strip
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.scene_sampling import SceneSample, WorkerSample
from hrsf_drake.scenario import Scenario, load_scenario
from hrsf_drake.screwing_path import plan_screwing_path
from hrsf_drake.diagrams.realsense_perception import (
    FrameRecord, build_realsense_diagram, run_frames)
from hrsf_drake.diagrams.render_scene import RenderScene
from hrsf_drake.diagrams.screwing_runs import limiting_region_name
from hrsf_drake.diagrams.ssm_terms import limiting_slot_terms
from hrsf_drake.diagrams.study_setup import prepare_study
from hrsf_drake.systems.realsense_source import RealSenseSource
from hrsf_drake.systems.velocity_limiter import FailSafe

HERE = Path(__file__).resolve().parent
DEFAULT_SCENARIO_FILE = HERE / "scenarios.yaml"
DEFAULT_OUT = Path("out/realsense")
DEFAULT_METHOD = Method.BODY_PART_SEGMENTATION.value
QUICK_FRAMES = 12  # frames analysed (and rendered by --write_recording) with --quick
RENDERED_FRAMES = 36
STRIP_FRAMES = 12  # overlays in the strip


def sibling(recording: str | Path, suffix: str) -> Path:
    """FILE.db3 -> FILE<suffix> (the extrinsics and the joint log written beside a recording)."""
    recording = Path(recording)
    return recording.with_name(recording.stem + suffix)


def load_joint_log(path: str | Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(times (k,), q (n x k)) from a CSV with the columns time, q1..qn (a study run's CSV is one);
    ValueError naming the file and the column."""
    path = Path(path)
    try:
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise ValueError(f"{path}: cannot read the joint-state log: {e.strerror}") from None
    columns = ["time"] + [f"q{i + 1}" for i in range(n)]
    if not rows:
        raise ValueError(f"{path}: the joint-state log has no rows")
    for name in columns:
        if name not in rows[0]:
            raise ValueError(f"{path}: the joint-state log has no column {name!r} (needs "
                             f"{columns})")
    try:
        data = np.array([[float(row[name]) for name in columns] for row in rows])
    except ValueError as e:
        raise ValueError(f"{path}: the joint-state log holds a value that is not a number: "
                         f"{e}") from None
    if not np.all(np.isfinite(data)) or np.any(np.diff(data[:, 0]) < 0):
        raise ValueError(f"{path}: the joint-state log needs finite values and rising times")
    return data[:, 0], data[:, 1:].T


def render_walk(scenario: Scenario, *, frames: int = RENDERED_FRAMES, far: float = 7.0,
                near: float = 2.6):
    """Frames rendered by Drake (`RenderScene`, the scenario's camera) of a worker walking from
    `far` to `near` m in front of the camera, the robot at the scenario's home posture. Returns
    the [(colour, depth)] images, the intrinsics, X_WC and the posture."""
    scene = RenderScene(scenario.perception.camera)
    home = plan_screwing_path(scenario.path, scenario.robot).home
    p_WC, yaw = scene.X_WC.translation(), scene.view_yaw
    images = []
    for i, d in enumerate(np.linspace(far, near, frames)):
        x, y = p_WC[0] + d * math.cos(yaw + 0.1), p_WC[1] + d * math.sin(yaw + 0.1)
        step = 0.3 * math.sin(2.0 * math.pi * i / 12)  # a walking gait
        joints = dict(base_x=x, base_y=y, base_yaw=yaw + math.pi, hip_left_flexion=step,
                      hip_right_flexion=-step, shoulder_left_flexion=-0.5 * step,
                      shoulder_right_flexion=0.5 * step)
        frame = scene.render(SceneSample(WorkerSample("standing", joints, float(d), None), home,
                                         (0.55, 0.56, 0.58, 1.0)))
        images.append((frame.color, frame.depth))
    return images, scene.intrinsics, scene.X_WC, home


def write_rendered_recording(path: str | Path, *, scenario: Scenario, frames: int = RENDERED_FRAMES,
                             far: float = 7.0, near: float = 2.6, no_depth: tuple[int, ...] = (),
                             zero_depth: tuple[int, ...] = ()) -> dict[str, Path]:
    """Records `render_walk`'s frames to `path` (.db3) at the camera's fps, with the extrinsics
    and the joint log beside it; frames in `no_depth` are recorded without their depth frame, those
    in `zero_depth` with a depth image that holds no depth (the fail-safe tests). Returns the
    written files."""
    images, intrinsics, X_WC, home = render_walk(scenario, frames=frames, far=far, near=near)
    images = [(color, None if i in no_depth else
               np.zeros_like(depth) if i in zero_depth else depth)
              for i, (color, depth) in enumerate(images)]
    path = Path(path)
    rio.write_recording(path, images, intrinsics, fps=scenario.perception.camera.fps)
    files = {"recording": path, "extrinsics": sibling(path, ".extrinsics.yaml"),
             "joints": sibling(path, ".joints.csv")}
    files["extrinsics"].write_text(CameraExtrinsics.from_pose(X_WC).to_yaml())
    with files["joints"].open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time"] + [f"q{i + 1}" for i in range(len(home))])
        writer.writerow([0.0, *home])
    return files


def frame_rows(records: list[FrameRecord]) -> list[dict]:
    """The CSV rows: one per frame, the S_p terms of the limiting (or closest) slot."""
    times = np.array([r.capture_time for r in records])
    logs = {name: (times, np.array([r.terms[name] for r in records]).T)
            for name in records[0].terms if name != "s_p"}
    logs["separation"] = (times, np.array([r.separation for r in records]).T)
    logs["limiting_slot"] = (times, np.array([[r.limiting_slot for r in records]], dtype=float))
    terms = limiting_slot_terms(logs, times)
    rows = []
    for k, r in enumerate(records):
        finite = r.separation[np.isfinite(r.separation)]
        rows.append({
            "frame": r.index, "capture_time": r.capture_time, "image_time": r.image_time,
            "status": r.status, "tracked_status": r.tracked_status,
            "regions": ";".join(name for name, *_ in r.points),
            "min_separation": float(finite.min()) if len(finite) else math.nan,
            "speed_cap": r.speed_cap, "limiting_region": limiting_region_name(r.limiting_slot),
            "fail_safe": FailSafe(r.fail_safe).name,
            **{name: float(values[k]) for name, values in terms.items()},
            "t_alg": r.timings.get("t_alg", math.nan), "t_3d": r.timings.get("t_3d", math.nan),
            "message": r.message})
    return rows


def _json_frame(r: FrameRecord) -> dict:
    def listed(values):
        return [None if not math.isfinite(v) else float(v) for v in np.asarray(values, float)]

    return {"frame": r.index, "capture_time": r.capture_time,
            "image_time": None if not math.isfinite(r.image_time) else r.image_time,
            "status": r.status, "message": r.message, "tracked_status": r.tracked_status,
            "points": [{"region": name, "p_W": [float(v) for v in p], "depth": depth,
                        "confidence": confidence} for name, p, depth, confidence in r.points],
            "slots": list(SLOT_NAMES), "separation": listed(r.separation),
            "terms": {name: listed(v) for name, v in r.terms.items()},
            "violation": listed(r.violation), "speed_cap": r.speed_cap,
            "limiting_region": limiting_region_name(r.limiting_slot),
            "fail_safe": FailSafe(r.fail_safe).name, "timings": r.timings}


def analyse(stream, *, scenario: Scenario, method: str, extrinsics: CameraExtrinsics,
            joint_log: str | Path | None, path_s: float, out: Path,
            max_frames: int | None, realtime: bool = False, backend: str = "auto",
            threads: int = 2) -> dict:
    """Runs the frames of `stream` through the HRSF and writes the files (see the module)."""
    setup = prepare_study(scenario)
    X_WC = extrinsics.X_WC()
    n = setup.robot_model.plant.num_positions(setup.robot_model.model.robot)
    joint_log = load_joint_log(joint_log, n) if joint_log is not None else None
    posture = None if joint_log is not None else setup.geometric_path.evaluate(path_s)[0]
    source = RealSenseSource(stream)
    rs = build_realsense_diagram(setup, method, source, intrinsics=stream.intrinsics, X_WC=X_WC,
                                 fps=stream.fps, posture=posture, backend=backend,
                                 threads=threads)
    simulator = rs.simulator(joint_log)
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    start = time.perf_counter()
    records = run_frames(rs, simulator, max_frames, keep_color=lambda k: True)
    wall = time.perf_counter() - start
    if not records:
        raise rio.RealSenseError(f"{stream.source}: no frames to analyse")
    out.mkdir(parents=True, exist_ok=True)
    rows = frame_rows(records)
    with (out / "frames.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "frames.json").write_text(json.dumps([_json_frame(r) for r in records], indent=1))
    overlays = out / "overlays"
    overlays.mkdir(exist_ok=True)
    detector = rs.perception.runner.detector
    stride = max(1, math.ceil(len(records) / STRIP_FRAMES))
    strip = []
    for r, row in zip(records, rows):
        failed = r.fail_safe != FailSafe.NONE.value
        prediction = detector.predict(r.color) if r.color is not None else None
        caption = (f"#{r.index} {r.status} d={row['min_separation']:.2f} m "
                   f"cap={r.speed_cap:.3f} m/s {row['limiting_region']}"
                   + (f" {row['fail_safe']}" if failed else ""))
        image = draw_overlay(r.color, stream.intrinsics, prediction=prediction,
                             points=[(name, p) for name, p, *_ in r.points],
                             X_WC=X_WC.GetAsMatrix4(), caption=caption, failed=failed)
        cv2.imwrite(str(overlays / f"frame_{r.index:04d}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        if r.index % stride == 0:
            strip.append(image)
    cv2.imwrite(str(out / "overlay.png"), cv2.cvtColor(image_strip(strip), cv2.COLOR_RGB2BGR))
    caps = [r.speed_cap for r in records]
    summary = {
        "source": stream.source, "method": method, "frames": len(records),
        "failed_frames": sum(r.status == "FAILED" for r in records),
        "fail_safe_frames": sum(r.fail_safe != FailSafe.NONE.value for r in records),
        "skipped_framesets": getattr(stream, "skipped", 0),
        "speed_cap_min": min(caps), "speed_cap_max": max(caps),
        "full_speed": rs.parts.systems["limiter"].full_speed,
        "most_restrictive": rs.parts.systems["limiter"].most_restrictive,
        "t_alg_mean": float(np.nanmean([row["t_alg"] for row in rows])),
        "intrinsics": stream.intrinsics.as_dict(), "fps": stream.fps,
        "extrinsics": {"translation": list(extrinsics.translation),
                       "rpy_deg": extrinsics.rpy_deg, "quaternion_wxyz": extrinsics.quaternion_wxyz},
        "robot": "joint-state log" if joint_log is not None else f"path posture at s = {path_s}",
        "wall_time_s": wall}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return {"records": records, "rows": rows, "summary": summary}


def format_rows(rows: list[dict]) -> str:
    lines = [f"{'frame':>5} {'status':>9} {'tracked':>11} {'regions':>7} {'d_min':>7} "
             f"{'S_p':>6} {'cap':>6} {'limiting':>16} fail_safe"]
    for row in rows:
        lines.append(f"{row['frame']:>5} {row['status']:>9} {row['tracked_status']:>11} "
                     f"{len(row['regions'].split(';')) if row['regions'] else 0:>7} "
                     f"{row['min_separation']:>7.3f} {row['term_s_p']:>6.3f} "
                     f"{row['speed_cap']:>6.3f} {row['limiting_region']:>16} {row['fail_safe']}")
    return "\n".join(lines)


def run(*, scenario: Scenario, method: str = DEFAULT_METHOD, out: str | Path = DEFAULT_OUT,
        recording: str | Path | None = None, live: bool = False,
        extrinsics: str | Path | None = None, joint_log: str | Path | None = None,
        path_s: float = 0.0, max_frames: int | None = None, seconds: float = 10.0,
        serial: str | None = None, width: int = 640, height: int = 480, fps: int = 30,
        backend: str = "auto", threads: int = 2) -> dict:
    """Analyses a recording (`recording`) or a live camera (`live`; `seconds` long)."""
    Method.parse(method)
    if (recording is None) == (not live):
        raise ValueError("give a recording or live, not both")
    if extrinsics is None:
        if recording is None:
            raise ValueError("--live needs --extrinsics (the camera's pose in the cell)")
        extrinsics = sibling(recording, ".extrinsics.yaml")
        if Path(recording).is_file() and not extrinsics.is_file():
            raise ValueError(f"no --extrinsics given and no {extrinsics} beside the recording")
    if joint_log is None and recording is not None and sibling(recording, ".joints.csv").is_file():
        joint_log = sibling(recording, ".joints.csv")
    if live:
        stream = rio.open_live(width=width, height=height, fps=fps, serial=serial)
        max_frames = max_frames or int(round(seconds * fps))
    else:
        stream = rio.open_recording(recording)
    with stream:
        return analyse(stream, scenario=scenario, method=method,
                       extrinsics=load_extrinsics(extrinsics), joint_log=joint_log,
                       path_s=path_s, out=Path(out), max_frames=max_frames, realtime=live,
                       backend=backend, threads=threads)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--recording", metavar="FILE", help="a RealSense recording (.db3, .bag)")
    source.add_argument("--live", action="store_true", help="the connected RealSense camera")
    source.add_argument("--write_recording", metavar="FILE",
                        help="render frames in the scenario's cell and record them here (.db3)")
    add_scenario_arguments(parser, default_file=DEFAULT_SCENARIO_FILE, default_name="default",
                           quick_name="quick")
    parser.add_argument("--method", default=DEFAULT_METHOD, choices=[m.value for m in Method])
    parser.add_argument("--extrinsics", metavar="YAML",
                        help="the camera's pose X_WC (default: FILE.extrinsics.yaml beside it)")
    parser.add_argument("--joint_log", metavar="CSV",
                        help="the robot's joint positions over time (columns time, q1..qn; "
                             "default: FILE.joints.csv beside the recording if there, else the "
                             "scenario's path posture at --path_s)")
    parser.add_argument("--path_s", type=float, default=0.0,
                        help="the robot's posture: the path at this s (default 0: home)")
    parser.add_argument("--max_frames", type=int, default=None,
                        help=f"frames to analyse (default: all; {QUICK_FRAMES} with --quick)")
    parser.add_argument("--frames", type=int, default=None,
                        help=f"frames to render (--write_recording; default {RENDERED_FRAMES}, "
                             f"{QUICK_FRAMES} with --quick)")
    parser.add_argument("--seconds", type=float, default=10.0, help="--live: how long")
    parser.add_argument("--serial", default=None, help="--live: the camera's serial number")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--fps", type=int, default=30)
    parser.add_argument("--backend", default="auto", choices=["auto", "torch", "onnxruntime"])
    parser.add_argument("--quick", action="store_true",
                        help=f"the quick scenario and at most {QUICK_FRAMES} frames")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (%(default)s)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(filename=args.scenario_file,
                                 scenario_name=chosen_scenario_name(args),
                                 scenario_text=args.scenario_text)
        if args.write_recording:
            frames = args.frames or (QUICK_FRAMES if args.quick else RENDERED_FRAMES)
            files = write_rendered_recording(args.write_recording, scenario=scenario,
                                             frames=frames)
            print("\n".join(f"{name}: {path}" for name, path in files.items()))
            return 0
        result = run(scenario=scenario, method=args.method, out=args.out,
                     recording=args.recording, live=args.live, extrinsics=args.extrinsics,
                     joint_log=args.joint_log, path_s=args.path_s,
                     max_frames=args.max_frames or (QUICK_FRAMES if args.quick else None),
                     seconds=args.seconds, serial=args.serial, width=args.width,
                     height=args.height, fps=args.fps, backend=args.backend)
    except (ConfigError, rio.RealSenseError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(format_rows(result["rows"]))
    summary = result["summary"]
    print(f"\n{summary['frames']} frames of {summary['source']} ({summary['method']}): "
          f"{summary['fail_safe_frames']} at the fail-safe speed, cap {summary['speed_cap_min']:.3f}"
          f" to {summary['speed_cap_max']:.3f} m/s; written under {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
