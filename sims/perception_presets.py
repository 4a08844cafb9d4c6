"""Writes the measured perception presets from the accuracy and latency studies.

Per method: `error_bound` = the overall upper error bounds (mean + std of |Δx|, |Δy|, |Δz|, camera
axes) of `sims/perception_accuracy.py`, and `max_latency` = t_Lat-Max (t_Adj included) of
`sims/perception_latency.py`: the `MethodPreset` that the screwing study uses for Z_d and S_h
(`hrsf_drake.perception.methods.load_measured_presets`). The studies' settings are copied into the
file, so it says what it was measured with.

    python sims/perception_presets.py --accuracy out/perception/accuracy.json \\
        --latency out/perception/latency.json                 # -> models/perception/
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hrsf_drake.perception.methods import (
    MEASURED_PRESETS_FORMAT, Method, load_measured_presets, measured_presets_path)


def run(*, accuracy: str | Path, latency: str | Path, out: str | Path | None = None) -> Path:
    accuracy_data = json.loads(Path(accuracy).read_text())
    latency_data = json.loads(Path(latency).read_text())
    methods = {}
    for method in Method:
        try:
            overall = accuracy_data["report"][method.value]["overall"]
            timing = latency_data["methods"][method.value]
        except KeyError:
            raise ValueError(f"{method.value} is missing from {accuracy} or {latency}: run both "
                             "studies for every method (or merge a method's rows in with "
                             "sims/perception_merge.py)") from None
        if "dx_bound" not in overall:
            raise ValueError(f"{method.value}: the accuracy study has no successful prediction")
        methods[method.value] = {
            "max_latency": timing["latency_max"],
            "error_bound": [overall["dx_bound"], overall["dy_bound"], overall["dz_bound"]],
            "source": "measured (sims/perception_accuracy.py, sims/perception_latency.py)",
            "latency_mean": timing["latency_mean"], "t_alg_mean": timing["t_alg_mean"],
            "t_3d_mean": timing["t_3d_mean"], "failure_rate": overall["failure_rate"],
            "samples": overall["n"]}
    data = {"format": MEASURED_PRESETS_FORMAT,
            "accuracy": {k: accuracy_data[k] for k in ("seed", "frames", "frames_per_cell")},
            "latency": {k: latency_data[k] for k in ("sim_time", "fps", "t_cap", "t_adj",
                                                     "threads", "machine")},
            "methods": methods}
    path = Path(out) if out is not None else measured_presets_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1))
    load_measured_presets(path)  # what is written must load
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--accuracy", default="out/perception/accuracy.json")
    parser.add_argument("--latency", default="out/perception/latency.json")
    parser.add_argument("--out", default=None,
                        help="preset file (default: models/perception/measured_presets.json)")
    args = parser.parse_args(argv)
    path = run(accuracy=args.accuracy, latency=args.latency, out=args.out)
    for method, preset in load_measured_presets(path).items():
        print(f"{method.value}: max_latency {preset.max_latency:.3f} s, error_bound "
              f"{[round(b, 3) for b in preset.error_bound]} m")
    print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
