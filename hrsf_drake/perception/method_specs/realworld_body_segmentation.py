"""Real-world human body segmentation: the person mask of mediapipe's models (BlazePose's
segmentation around the person it finds; `realworld.RealWorldNet`), its main blobs' box as the
person box; one whole-body point as `body_segmentation`."""

from __future__ import annotations

import numpy as np

from hrsf_drake.perception import extraction
from hrsf_drake.perception.method_specs import body_segmentation
from hrsf_drake.perception.method_specs.base import Prediction2D
from hrsf_drake.perception.method_specs.realworld_base import RealWorldSpec


def mask_prediction(prob: np.ndarray, threshold: float) -> Prediction2D:
    """The mask, its probability and the box (x0, y0, x1, y1) of its main blobs (none if empty)."""
    mask = prob >= threshold
    main = extraction.main_blobs(mask)
    if not main.any():
        return Prediction2D(mask=mask, mask_prob=prob, boxes=np.zeros((0, 4)),
                            box_scores=np.zeros(0))
    vs, us = np.nonzero(main)
    box = np.array([[us.min(), vs.min(), us.max(), vs.max()]], float)
    return Prediction2D(mask=mask, mask_prob=prob, boxes=box,
                        box_scores=np.array([float(prob[main].mean())]))


class RealWorldBodySegmentation(RealWorldSpec):
    name = "realworld_body_segmentation"
    title = "Human Body Segmentation (real-world: mediapipe)"
    wants_mask = True

    @property
    def kind(self):
        return body_segmentation.SPEC

    def decode(self, out, image_size, input_size, thresholds):
        return mask_prediction(out.mask_prob, thresholds.mask)


SPEC = RealWorldBodySegmentation()
