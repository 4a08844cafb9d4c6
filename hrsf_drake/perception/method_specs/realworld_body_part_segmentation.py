"""Real-world human body part segmentation: the person mask of `realworld_body_segmentation`, each
of its pixels given the region of the nearest limb of BlazePose's skeleton (`realworld.part_map`);
one point per region as `body_part_segmentation`.

Where the mask has person pixels but BlazePose found no pose, no region can be told: the frame has
no parts but counts as a detection, so the Perception output is FAILED (the most restrictive
speed), never "nobody there"."""

from __future__ import annotations

import numpy as np

from hrsf_drake.perception import extraction, realworld
from hrsf_drake.perception.method_specs import body_part_segmentation
from hrsf_drake.perception.method_specs.base import Extracted, Prediction2D
from hrsf_drake.perception.method_specs.realworld_base import RealWorldSpec


class RealWorldBodyPartSegmentation(RealWorldSpec):
    name = "realworld_body_part_segmentation"
    title = "Human Body Part Segmentation (real-world: mask + BlazePose limbs)"
    wants_mask = True

    @property
    def kind(self):
        return body_part_segmentation.SPEC

    def decode(self, out, image_size, input_size, thresholds):
        mask = out.mask_prob >= thresholds.mask
        parts = (realworld.part_map(out.pose, mask) if out.pose is not None
                 else np.zeros(mask.shape, np.uint8))
        return Prediction2D(mask=mask, mask_prob=out.mask_prob, parts=parts,
                            part_confidence=out.mask_prob)

    def extract(self, prediction, depth, intrinsics, X_WC, hull, **options):
        extracted = self.kind.extract(prediction, depth, intrinsics, X_WC, hull, **options)
        if not extracted.detected and extraction.main_blobs(prediction.mask).any():
            return Extracted([], True)  # a person without a pose: FAILED, not NO_PERSON
        return extracted


SPEC = RealWorldBodyPartSegmentation()
