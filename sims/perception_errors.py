"""The accuracy study's per-frame errors, for Z_d's quantiles and the oracle's error draws.

Reruns the evaluation of `sims/perception_accuracy.py` (same seed and frames, so the same numbers
as `models/perception/accuracy.json`) and writes each method's per-frame error vectors per target
(`evaluation.error_samples`) to `--out` (default: the committed
`models/perception/accuracy_errors.json`, read by `hrsf_drake.perception.error_samples`).

    python sims/perception_errors.py
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hrsf_drake import model_paths
from hrsf_drake.perception import evaluation

sys.path.insert(0, str(Path(__file__).resolve().parent))
import perception_accuracy  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--seed", type=int, default=perception_accuracy.DEFAULT_SEED)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default=str(model_paths.models_dir()
                                             / "perception" / "accuracy_errors.json"))
    args = parser.parse_args(argv)
    result = perception_accuracy.run(frames_per_cell=args.frames, seed=args.seed,
                                     threads=args.threads)
    data = evaluation.error_samples_file(result.report, result.comparisons, seed=args.seed,
                                         frames_per_cell=args.frames)
    Path(args.out).write_text(json.dumps(data, separators=(",", ":")))
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
