"""Merges the rows of some perception methods, measured alone, into the committed result files.

The accuracy and latency studies measure every method by default; to add a method (or remeasure
one) without rerunning the others, run them with `--methods` into a folder of their own, then merge
that folder's rows into `models/perception/`: `accuracy.json` (report, timings, weights),
`accuracy_errors.json` (`--errors` of the accuracy study), `latency.json` (methods, inference
benchmark). The rows of the methods not in the new files stay as they are, number for number; the
`.md` tables are written again from the merged files. The studies' settings (seed, frames, bins,
camera; simulated time, fps, t_Cap, t_Adj, threads) must be the same, else the rows would not be
comparable and the merge is refused. Then `sims/perception_presets.py` writes the presets of all.

    python sims/perception_accuracy.py --methods realworld_pose_estimation --errors --out out/rw
    python sims/perception_latency.py --methods realworld_pose_estimation --out out/rw
    python sims/perception_merge.py --new out/rw            # -> models/perception/
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hrsf_drake import model_paths
from hrsf_drake.perception import evaluation
from hrsf_drake.perception.methods import Method

sys.path.insert(0, str(Path(__file__).resolve().parent))
import perception_latency  # noqa: E402

# Per file: the settings that must agree, and the per-method sections merged.
FILES = {
    "accuracy.json": (("seed", "frames_per_cell", "frames", "bins", "camera"),
                      ("report", "timings", "weights")),
    "accuracy_errors.json": (("format", "seed", "frames_per_cell"), ("report_overall", "methods")),
    "latency.json": (("sim_time", "fps", "t_cap", "t_adj", "threads", "frames", "seed"),
                     ("methods", "inference_benchmark")),
}


def _ordered(section: dict) -> dict:
    """The section's methods in `Method`'s order (unknown names last, as they were)."""
    names = [m.value for m in Method if m.value in section]
    return {name: section[name] for name in names + [n for n in section if n not in names]}


def merge_file(new: dict, old: dict, name: str) -> tuple[dict, list[str]]:
    """`old` with the method rows of `new`; raises ValueError when their settings differ."""
    settings, sections = FILES[name]
    for key in settings:
        if new.get(key) != old.get(key):
            raise ValueError(f"{name}: {key} differs ({new.get(key)!r} new, {old.get(key)!r} "
                             "committed): rerun the study with the committed settings")
    merged = dict(old)
    methods = sorted(set().union(*(new.get(s, {}) for s in sections)))
    for section in sections:
        merged[section] = _ordered({**old.get(section, {}), **new.get(section, {})})
    return merged, methods


def _markdown(name: str, data: dict) -> str:
    if name == "accuracy.json":
        camera = data["camera"]
        noise = "on" if camera.get("depth_noise", {}).get("enabled") else "off"
        return (f"Evaluation set: {data['frames']} rendered frames (seed {data['seed']}, "
                f"{data['frames_per_cell']} per posture and distance band), D435i depth noise "
                f"{noise}.\n\n" + evaluation.markdown_tables(data["report"]))
    results = [perception_latency.MethodLatency(**{**row, "method": Method.parse(row["method"])})
               for row in data["methods"].values()]
    return (perception_latency.markdown(results, data["sim_time"]) + "\n"
            + perception_latency.benchmark_markdown(data["inference_benchmark"]))


def run(new_dir: str | Path, into: str | Path | None = None) -> list[Path]:
    new_dir = Path(new_dir)
    into = Path(into) if into is not None else model_paths.models_dir() / "perception"
    written = []
    for name in FILES:
        if not (new_dir / name).is_file():
            continue
        new = json.loads((new_dir / name).read_text())
        old = json.loads((into / name).read_text())
        merged, methods = merge_file(new, old, name)
        compact = name == "accuracy_errors.json"
        (into / name).write_text(json.dumps(merged, separators=(",", ":")) if compact
                                 else json.dumps(merged, indent=1, allow_nan=True))
        written.append(into / name)
        if not compact:
            md = into / name.replace(".json", ".md")
            md.write_text(_markdown(name, merged))
            written.append(md)
        print(f"{name}: merged {', '.join(methods)}")
    if not written:
        raise ValueError(f"{new_dir} holds none of {list(FILES)}")
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--new", required=True, help="folder of the new studies' files")
    parser.add_argument("--into", default=None,
                        help="folder of the files merged into (default: models/perception/)")
    args = parser.parse_args(argv)
    for path in run(args.new, args.into):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
