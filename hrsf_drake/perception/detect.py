"""Any perception method on colour photographs: did it find a person, where, and which body regions.

    python -m hrsf_drake.perception.detect --method pose_estimation photo.jpg other.png
    python -m hrsf_drake.perception.detect --method body_part_segmentation --json --overlay out/ *.jpg

Each image is fitted into the camera's resolution (the network's input size, 424 x 240) without
distortion: scaled to fit and padded with grey (`letterbox`), as the camera would frame it. The
method's network runs and its 2D result is decoded (`inference.Detector`); the depth steps are
skipped. Whether the method found a person is its own rule (`MethodSpec.extract`'s `detected`: a
box, mask pixels, a keypoint above its threshold, a region of enough pixels), applied to an image
without depth. Per image it prints: person found, the boxes (x0, y0, x1, y1 in the photograph's
pixels, with scores; a box around the mask or the part map for the dense methods), the keypoints
above the threshold, and the share of the photograph's pixels per region (or for the person mask);
`--json` prints a list with one object per image; `--overlay DIR` writes each image with what was
found drawn on it.

No Drake.
"""

from __future__ import annotations

import hrsf_drake.perception  # noqa: F401  (sets the OpenMP wait policy before torch loads)

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from hrsf_drake.camera_config import CameraIntrinsics
from hrsf_drake.frame_overlay import draw_overlay
from hrsf_drake.perception import extraction
from hrsf_drake.perception.ground_truth import box_from_mask
from hrsf_drake.perception.inference import Detector
from hrsf_drake.perception.method_specs.base import Prediction2D
from hrsf_drake.perception.methods import Method
from hrsf_drake.perception.weights import load_model

PAD_VALUE = 114  # grey of the letterbox


@dataclasses.dataclass(frozen=True)
class Letterbox:
    """How a photograph sits in the camera image: scale, then offset (pixels)."""
    scale: float
    dx: int
    dy: int
    photo_size: tuple[int, int]  # (H, W)

    def to_photo(self, uv: np.ndarray) -> np.ndarray:
        return (np.asarray(uv, float) - [self.dx, self.dy]) / self.scale

    def crop(self, image: np.ndarray) -> np.ndarray:
        """An image of the camera's size cut back to the photograph's area and size."""
        h, w = self.photo_size
        sh, sw = int(round(h * self.scale)), int(round(w * self.scale))
        inner = image[self.dy:self.dy + sh, self.dx:self.dx + sw]
        return cv2.resize(inner, (w, h), interpolation=cv2.INTER_NEAREST)

    def to_photo_prediction(self, prediction: Prediction2D) -> Prediction2D:
        """`prediction` (in the camera's frame) in the photograph's pixels: boxes clipped to it."""
        h, w = self.photo_size
        boxes = None
        if prediction.boxes is not None:
            corners = self.to_photo(np.reshape(prediction.boxes, (-1, 2)))
            boxes = np.clip(corners, 0, [w - 1, h - 1]).reshape(-1, 4)
        dense = {k: None if getattr(prediction, k) is None
                 else self.crop(getattr(prediction, k).astype(np.float32 if k.endswith(
                     ("prob", "confidence")) else np.uint8))
                 for k in ("mask", "mask_prob", "parts", "part_confidence")}
        if dense["mask"] is not None:
            dense["mask"] = dense["mask"] > 0
        return Prediction2D(
            boxes=boxes, box_scores=prediction.box_scores,
            keypoints=None if prediction.keypoints is None else self.to_photo(
                prediction.keypoints),
            keypoint_scores=prediction.keypoint_scores, **dense)


def read_image(path: str | Path) -> np.ndarray:
    """An RGB uint8 image from a file; a clear error naming the file if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such image file")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"{path}: not an image OpenCV can read")
    return np.ascontiguousarray(image[:, :, ::-1])


def letterbox(photo: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, Letterbox]:
    """`photo` (H x W x 3) scaled to fit `size` (W, H) and padded with grey, and how."""
    w, h = size
    ph, pw = photo.shape[:2]
    scale = min(w / pw, h / ph)
    sw, sh = int(round(pw * scale)), int(round(ph * scale))
    dx, dy = (w - sw) // 2, (h - sh) // 2
    image = np.full((h, w, 3), PAD_VALUE, np.uint8)
    image[dy:dy + sh, dx:dx + sw] = cv2.resize(photo, (sw, sh), interpolation=cv2.INTER_AREA)
    return image, Letterbox(scale, dx, dy, (ph, pw))


def _detected(method: Method, prediction: Prediction2D, image_shape,
              keypoint_threshold: float) -> bool:
    """The method's own "a person was seen" rule on an image without depth."""
    h, w = image_shape[:2]
    k = CameraIntrinsics(width=w, height=h, fx=w, fy=w, cx=w / 2, cy=h / 2)
    no_depth = np.zeros((h, w), np.float32)
    hull = np.array([10.0, 11.0, 10.0, 11.0, 10.0, 11.0])
    extracted = method.spec.extract(
        prediction, no_depth, k, np.eye(4), hull, d_thres=extraction.D_THRES,
        d_max=extraction.D_MAX, keypoint_threshold=keypoint_threshold,
        window=extraction.KEYPOINT_WINDOW)
    return bool(extracted.detected)


def describe(photo_prediction: Prediction2D, person_found: bool,
             keypoint_threshold: float) -> dict:
    """One image's result from its prediction in the photograph's pixels (see the module
    docstring)."""
    p = photo_prediction
    result: dict = {"person_found": person_found, "boxes": [], "keypoints": {},
                    "region_share": {}}
    if p.boxes is not None:
        result["boxes"] = [[round(float(v), 1) for v in b] + [round(float(s), 3)]
                           for b, s in zip(p.boxes, p.box_scores)]
    dense = p.parts if p.parts is not None else p.mask
    if dense is not None:
        labels = dense.astype(np.uint8)
        found = box_from_mask(labels > 0)
        if found is not None and not result["boxes"]:
            result["boxes"].append([float(v) for v in found])
        if p.parts is not None:
            counts = np.bincount(labels.ravel(), minlength=extraction.NUM_PART_CLASSES)
            result["region_share"] = {region.value: round(float(counts[i + 1]) / labels.size, 5)
                                      for i, region in enumerate(extraction.REGIONS)
                                      if counts[i + 1]}
        else:
            result["region_share"] = {"person": round(float((labels > 0).mean()), 5)}
    if p.keypoints is not None:
        for name, (u, v), s in zip(extraction.KEYPOINT_NAMES, p.keypoints, p.keypoint_scores):
            if s >= keypoint_threshold:
                result["keypoints"][name] = [round(float(u), 1), round(float(v), 1),
                                             round(float(s), 3)]
    return result


def overlay(photo: np.ndarray, method: Method, result: "PhotoResult",
            keypoint_threshold: float) -> np.ndarray:
    """The photograph (RGB) with what the method found drawn (`frame_overlay.draw_overlay`) under
    a caption banner."""
    h, w = photo.shape[:2]
    size = CameraIntrinsics(width=w, height=h, fx=float(w), fy=float(w), cx=w / 2, cy=h / 2)
    found = "person" if result.summary["person_found"] else "no person"
    return draw_overlay(photo, size, prediction=result.photo_prediction,
                        caption=f"{method.value}: {found}", keypoint_threshold=keypoint_threshold)


@dataclasses.dataclass
class PhotoResult:
    """One photograph's result: the printed summary (`describe`), and in the photograph's pixels
    the person mask (mask or part map > 0; None for box methods) and all keypoints (K x 3: u, v,
    score; None for methods without keypoints)."""
    summary: dict
    person_mask: np.ndarray | None
    keypoints: np.ndarray | None
    photo_prediction: Prediction2D


class PhotoDetector:
    """A method's network for photographs of any size (letterboxed into the camera's frame)."""

    def __init__(self, method: Method, *, threads: int = 2, weights: str | Path | None = None):
        self.method = method
        self.model = load_model(weights, method)
        self.detector = Detector(self.model, threads=threads)

    def __call__(self, photo: np.ndarray) -> PhotoResult:
        image, box = letterbox(photo, self.model.input_size)
        prediction = self.detector.predict(image)
        # The method's rule on its own input (the camera's frame), the rest in the photo's pixels.
        found = _detected(self.method, prediction, image.shape, self.keypoint_threshold)
        p = box.to_photo_prediction(prediction)
        summary = describe(p, found, self.keypoint_threshold)
        dense = p.parts if p.parts is not None else p.mask
        mask = dense > 0 if dense is not None else None
        keypoints = (np.column_stack([p.keypoints, p.keypoint_scores])
                     if p.keypoints is not None else None)
        return PhotoResult(summary, mask, keypoints, p)

    @property
    def keypoint_threshold(self) -> float:
        return self.detector.thresholds.keypoint


def run(method: Method, paths: list[str], *, overlay_dir: str | Path | None = None,
        threads: int = 2, weights: str | Path | None = None) -> list[dict]:
    detector = PhotoDetector(method, threads=threads, weights=weights)
    results = []
    for path in paths:
        photo = read_image(path)
        found = detector(photo)
        result = {"image": str(path), "method": method.value, **found.summary}
        if overlay_dir is not None:
            folder = Path(overlay_dir)
            folder.mkdir(parents=True, exist_ok=True)
            target = folder / f"{Path(path).stem}_{method.value}.png"
            drawn = overlay(photo, method, found, detector.keypoint_threshold)
            cv2.imwrite(str(target), drawn[:, :, ::-1])
            result["overlay"] = str(target)
        results.append(result)
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hrsf_drake.perception.detect",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--method", required=True, choices=[m.value for m in Method])
    parser.add_argument("images", nargs="+", metavar="IMAGE")
    parser.add_argument("--json", action="store_true", help="print a JSON list, one per image")
    parser.add_argument("--overlay", default=None, metavar="DIR",
                        help="write each image with the detections drawn into DIR")
    parser.add_argument("--weights", default=None, help="weights file (default: the committed)")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    try:
        results = run(Method.parse(args.method), args.images, overlay_dir=args.overlay,
                      threads=args.threads, weights=args.weights)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(results, indent=1))
        return 0
    for r in results:
        print(f"{r['image']}: {'person found' if r['person_found'] else 'no person'} "
              f"({r['method']})")
        for b in r["boxes"]:
            print(f"  box {b[:4]}" + (f" score {b[4]}" if len(b) > 4 else ""))
        if r["keypoints"]:
            print("  keypoints: " + ", ".join(f"{n} ({u:.0f}, {v:.0f})"
                                              for n, (u, v, _) in r["keypoints"].items()))
        if r["region_share"]:
            print("  pixels: " + ", ".join(f"{n} {100 * s:.1f} %"
                                           for n, s in r["region_share"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
