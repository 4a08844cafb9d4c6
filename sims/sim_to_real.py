"""The sim-to-real check: every perception method on real photographs of people.

The photographs are the public-domain and CC0 portraits that ship inside installed packages
(`hrsf_drake.perception.package_photos`: scikit-image's astronaut and camera, matplotlib's Grace
Hopper), each fitted into the camera's 424 x 240 frame (`hrsf_drake.perception.detect`). Every
method, synthetic-trained and real-world, reports per photograph whether it found the person, its
box, and its agreement with the real-world reference models (`photo_agreement`: box IoU and mask
IoU against `realworld_body_segmentation`'s mask, PCK@0.1 against `realworld_pose_estimation`'s
keypoints). Writes `--out/sim_to_real.json`, `sim_to_real.md` and the overlays; the table names
the packages' versions and the weights it ran.

    python sims/sim_to_real.py --out out/sim_to_real
    python sims/sim_to_real.py --weights_dir data/perception/weights --label retrained --out X
"""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from hrsf_drake.perception import package_photos
from hrsf_drake.perception.detect import PhotoDetector, overlay
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.photo_agreement import Reference, agreement

MASK_REFERENCE = Method.REALWORLD_BODY_SEGMENTATION
POSE_REFERENCE = Method.REALWORLD_POSE_ESTIMATION


def run(*, methods: list[Method] | None = None, weights_dir: str | Path | None = None,
        label: str = "committed weights", out: str | Path | None = None,
        threads: int = 2) -> dict:
    methods = methods or list(Method)
    photos = [(p, p.load()) for p in package_photos.PERSON_PHOTOS]
    references = {}
    mask_ref = PhotoDetector(MASK_REFERENCE, threads=threads)
    pose_ref = PhotoDetector(POSE_REFERENCE, threads=threads)
    for photo, image in photos:
        m, k = mask_ref(image), pose_ref(image)
        references[photo.name] = Reference(
            m.person_mask if m.summary["person_found"] else None,
            k.keypoints if k.summary["person_found"] else None,
            pose_ref.keypoint_threshold)
    rows = []
    for method in methods:
        weights = None
        if weights_dir is not None and not method.pretrained:
            weights = Path(weights_dir) / f"{method.value}.pt"
        detector = PhotoDetector(method, threads=threads, weights=weights)
        for photo, image in photos:
            found = detector(image)
            row = {"method": method.value, "photo": photo.name,
                   "person_found": found.summary["person_found"],
                   "box": found.summary["boxes"][0][:4] if found.summary["boxes"] else None,
                   "keypoints_found": len(found.summary["keypoints"]),
                   "person_pixels": (float(found.person_mask.mean())
                                     if found.person_mask is not None else None),
                   **agreement(found.summary, found.person_mask, found.keypoints,
                               detector.keypoint_threshold, references[photo.name])}
            rows.append(row)
            if out is not None:
                folder = Path(out) / "overlays"
                folder.mkdir(parents=True, exist_ok=True)
                drawn = overlay(image, method, found, detector.keypoint_threshold)
                cv2.imwrite(str(folder / f"{photo.name}_{method.value}.png"), drawn[:, :, ::-1])
    result = {"label": label, "weights_dir": str(weights_dir) if weights_dir else None,
              "photos": {p.name: {"source": p.source, "licence": p.licence,
                                  "description": p.description, "size": list(img.shape[:2])}
                         for p, img in photos},
              "references": {"mask": MASK_REFERENCE.value, "keypoints": POSE_REFERENCE.value},
              "rows": rows}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "sim_to_real.json").write_text(json.dumps(result, indent=1))
        (out / "sim_to_real.md").write_text(markdown(result))
    return result


def _f(value, digits=2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def markdown(result: dict) -> str:
    """The per-method summary over the photographs, then one row per method and photograph."""
    photos = result["photos"]
    lines = [f"Sim-to-real check ({result['label']}): "
             + "; ".join(f"{n} ({p['source']}, {p['licence']})" for n, p in photos.items())
             + f". References: mask {result['references']['mask']}, keypoints "
             f"{result['references']['keypoints']}.", "",
             "| method | person found | mean box IoU | mean mask IoU | mean PCK@0.1 |",
             "|---|---|---|---|---|"]
    by_method: dict[str, list] = {}
    for row in result["rows"]:
        by_method.setdefault(row["method"], []).append(row)
    for method, rows in by_method.items():
        def mean(key):
            values = [r[key] for r in rows if r[key] is not None]
            return float(np.mean(values)) if values else None
        found = sum(r["person_found"] for r in rows)
        lines.append(f"| {method} | {found} of {len(rows)} | {_f(mean('box_iou'))} | "
                     f"{_f(mean('mask_iou'))} | {_f(mean('pck'))} |")
    lines += ["", "| method | photo | person found | box (x0, y0, x1, y1) | box IoU | mask IoU | "
              "keypoints | PCK@0.1 | person pixels |", "|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        box = "-" if r["box"] is None else "(" + ", ".join(f"{v:.0f}" for v in r["box"]) + ")"
        share = "-" if r["person_pixels"] is None else f"{100 * r['person_pixels']:.1f} %"
        lines.append(f"| {r['method']} | {r['photo']} | {'yes' if r['person_found'] else 'no'} | "
                     f"{box} | {_f(r['box_iou'])} | {_f(r['mask_iou'])} | {r['keypoints_found']} "
                     f"| {_f(r['pck'])} | {share} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--methods", nargs="+", type=Method.parse, default=None)
    parser.add_argument("--weights_dir", default=None,
                        help="folder of the trained networks' <method>.pt (default: committed)")
    parser.add_argument("--label", default=None, help="what the weights are, for the table")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default="out/sim_to_real")
    parser.add_argument("--quick", action="store_true",
                        help="the same three photographs (the check is already short)")
    args = parser.parse_args(argv)
    label = args.label or (f"weights in {args.weights_dir}" if args.weights_dir
                           else "committed weights")
    result = run(methods=args.methods, weights_dir=args.weights_dir, label=label, out=args.out,
                 threads=args.threads)
    print(markdown(result))
    print("wrote", Path(args.out) / "sim_to_real.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
