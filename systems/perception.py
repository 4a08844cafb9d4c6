"""Perception: one of the paper's four deep-learning methods on the camera's images, in the loop."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

from hrsf_drake.hull import CUBOID_SIZE
from hrsf_drake.perception.ground_truth import label_mask
from hrsf_drake.perception.inference import PerceptionMethod, output_status
from hrsf_drake.systems.perception_pipeline import FrameResult, PerceptionPipeline


class Perception(PerceptionPipeline):
    """A perception method (network + the paper's 3D extraction) on the RGB-D camera's frames.

    .. pydrake_system::

        name: Perception
        input_ports:
        - color_image
        - depth_image
        - hull
        - label_image (with known_labels)
        output_ports:
        - body_points

    - ``color_image`` (ImageRgba8U) and ``depth_image`` (ImageDepth32F, aligned to colour): the
      camera's images (`diagrams.camera.add_camera`).
    - ``hull`` (6): the robot's protective cuboid (x_min, x_max, y_min, y_max, z_min, z_max), the
      reference of "closest" in the 3D extraction.
    - ``label_image`` (ImageLabel16I), declared only when `known_labels` is given: the known-scene
      filter. Depth pixels whose label is one of `known_labels` (where the robot or the cell is
      seen, as a real system knows from the robot's model at its measured joint positions and a
      background image of the empty cell) are not used for the person's points.
    - ``body_points`` (abstract): the latest released `PerceptionOutput`, None before the first.

    Timing (`PerceptionPipeline`): frames every `frame_period` s; a sequential pipeline that takes a
    frame when it is free, evaluating its image inputs at the capture time (which renders them),
    and releases the result at capture time + latency; frames that arrive while it is busy are
    skipped. The latency is configured (`latency`, standing for t_Cap + t_Alg + t_3D) or measured:
    `t_cap` plus the real wall time of the network's inference and decoding (t_Alg) and of the 3D
    extraction (t_3D), both in the output's `timings`; the simulated camera's render time is left
    out. t_Adj (the robot's speed adjustment) is downstream, in the safety PLC's delay.

    Fails safe: an exception in the method, or a missing input, gives a FAILED output with the
    reason, released like any other; a person seen without any valid depth is FAILED too, never
    "nobody there".
    """

    def __init__(self, method: PerceptionMethod, *, frame_period: float,
                 latency: float | None = None, t_cap: float = 0.0,
                 known_labels: Sequence[int] | None = None,
                 stall: tuple[float, float] | None = None):
        if not t_cap >= 0:
            raise ValueError(f"t_cap must be >= 0 s, got {t_cap}")
        super().__init__(method=method.method.value, frame_period=frame_period,
                         processing_time=latency, capture_time=t_cap, stall=stall)
        self._runner = method
        k = method.intrinsics
        self._color = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U(k.width, k.height)))
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(k.width, k.height)))
        self._hull = self.DeclareVectorInputPort("hull", BasicVector(CUBOID_SIZE))
        self._known_labels = None
        if known_labels is not None:
            self._known_labels = np.asarray(list(known_labels), dtype=np.int64)
            self._label = self.DeclareAbstractInputPort(
                "label_image", AbstractValue.Make(ImageLabel16I(k.width, k.height)))

    @property
    def runner(self) -> PerceptionMethod:
        return self._runner

    def frames_processed(self, context) -> int:
        return self._state(context).frames_processed

    def _process(self, context, capture_time: float) -> FrameResult:
        color = self._color.Eval(context).data
        depth = self._depth.Eval(context).data
        hull = np.asarray(self._hull.Eval(context), dtype=float)
        known_mask = None
        if self._known_labels is not None:
            known_mask = label_mask(self._label.Eval(context).data, self._known_labels)
        _, extracted, times = self._runner.run(color, depth, hull, known_mask)
        status, message = output_status(extracted)
        return FrameResult(
            status=status, message=message,
            points=tuple((p.region, np.asarray(p.p_W, float), p.depth, p.confidence)
                         for p in extracted.points),
            timings=(("t_alg", times.t_alg), ("t_3d", times.t_3d)),
            measured_time=times.t_alg + times.t_3d)
