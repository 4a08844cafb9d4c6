"""What the real-world methods share: a pretrained model (mediapipe's BlazePose and selfie
segmentation, `perception.realworld`) in place of a trained network, decoded to the 2D result of
the paper method it stands beside (`kind`), whose 3D extraction, scores and truth it reuses.

Not trainable: `targets` and `loss` refuse. `load` gives the `weights.LoadedModel` whose `net` is a
`realworld.RealWorldNet`; `inference.Detector` hands it the full-resolution colour image and gets a
`realworld.RealWorldResult`, which `decode` turns into a `Prediction2D`.
"""

from __future__ import annotations

import abc

from hrsf_drake.perception import realworld
from hrsf_drake.perception.method_specs.base import MethodSpec


class RealWorldSpec(MethodSpec):
    pretrained = True
    output_channels = 0
    stride = 1
    trains_on_windows = False
    wants_mask: bool  # the method needs the person mask (else the pose alone)

    @property
    @abc.abstractmethod
    def kind(self) -> MethodSpec:
        """The spec of the paper method whose extraction, scorer and truth this method shares."""

    @property
    def per_region(self) -> bool:
        return self.kind.per_region

    @property
    def truth_points(self):
        return self.kind.truth_points

    def load(self, path):
        from hrsf_drake.perception.methods import Method

        return realworld.load(Method(self.name), path)

    def targets(self, parts, boxes, kp_uv, kp_visible):
        raise TypeError(f"{self.name} is a pretrained real-world model: it is not trained here")

    def loss(self, out, batch, class_weights):
        raise TypeError(f"{self.name} is a pretrained real-world model: it is not trained here")

    def extract(self, prediction, depth, intrinsics, X_WC, hull, **options):
        return self.kind.extract(prediction, depth, intrinsics, X_WC, hull, **options)

    def scorer(self, thresholds):
        return self.kind.scorer(thresholds)

    def score_summary(self, validation):
        return self.kind.score_summary(validation)
