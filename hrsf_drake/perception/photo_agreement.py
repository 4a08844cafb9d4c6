"""How far a method's result on a real photograph agrees with a real-world reference model's.

Real photographs come without ground truth, so the sim-to-real check (`sims/sim_to_real.py`)
compares each method with the real-world pretrained backend, which was trained on real people:
the person mask with `realworld_body_segmentation`'s, the keypoints with
`realworld_pose_estimation`'s. Per photograph:

- `box_iou`: the method's best box (its first box; for the dense methods the box around its
  mask) against the box around the reference mask;
- `mask_iou`: the method's person mask (mask, or part map > 0) against the reference mask;
- `pck`: the share of the reference's keypoints (those above its threshold) that the method also
  finds (above its own threshold) within 0.1 of the longer side of the reference person's box.

Each is None where the method has no such output or the reference found nobody. No Drake.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrsf_drake.perception import scores
from hrsf_drake.perception.ground_truth import box_from_mask

PCK_FRACTION = 0.1


@dataclasses.dataclass(frozen=True)
class Reference:
    """The real-world models' result on one photograph (mask H x W bool or None; keypoints K x 3
    with u, v, score, or None) and their keypoint threshold."""
    mask: np.ndarray | None
    keypoints: np.ndarray | None
    keypoint_threshold: float

    @property
    def box(self) -> np.ndarray | None:
        return box_from_mask(self.mask) if self.mask is not None and self.mask.any() else None


def agreement(summary: dict, mask: np.ndarray | None, keypoints: np.ndarray | None,
              keypoint_threshold: float, reference: Reference) -> dict:
    """box_iou, mask_iou and pck (see the module docstring) of one method on one photograph,
    from its `detect.PhotoResult` parts."""
    out = {"box_iou": None, "mask_iou": None, "pck": None}
    ref_box = reference.box
    if ref_box is not None:
        if summary["boxes"]:
            out["box_iou"] = float(scores.box_iou(np.array(summary["boxes"][0][:4]),
                                                  ref_box)[0, 0])
        elif summary["person_found"] is False:
            out["box_iou"] = 0.0
        if mask is not None:
            out["mask_iou"] = scores.frame_mask_iou(reference.mask, mask)
    if keypoints is not None and reference.keypoints is not None and ref_box is not None:
        seen = reference.keypoints[:, 2] >= reference.keypoint_threshold
        if seen.any():
            tolerance = PCK_FRACTION * max(ref_box[2] - ref_box[0], ref_box[3] - ref_box[1])
            found = keypoints[:, 2] >= keypoint_threshold
            close = np.linalg.norm(keypoints[:, :2] - reference.keypoints[:, :2], axis=1)
            out["pck"] = float(np.mean(found[seen] & (close[seen] <= tolerance)))
    return out
