"""SeparationMonitor: each body point's distance to the hull against its protective distance S_p."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake import hull as hull_math
from hrsf_drake import iso13855, ssm
from hrsf_drake.body_regions import BodyRegion

# Output slots: the twelve regions in BodyRegion order, then the whole body.
REGIONS = tuple(BodyRegion)
WHOLE_BODY = len(REGIONS)
NUM_SLOTS = WHOLE_BODY + 1
SLOT_NAMES = tuple(r.value for r in REGIONS) + ("whole_body",)


def slot_of(region: BodyRegion | None) -> int:
    return WHOLE_BODY if region is None else REGIONS.index(region)


def region_of_slot(slot: int) -> BodyRegion | None:
    return None if slot == WHOLE_BODY else REGIONS[slot]


@dataclasses.dataclass(frozen=True)
class SsmParameters:
    """What S_p needs about a method and the robot (see hrsf_drake.ssm)."""

    latency: float  # s, the system's worst-case reaction time, for S_h
    stopping_time: float  # s, T_s
    robot_latency: float  # s, T_r of the robot state (for S_r)
    robot_speed: float  # m/s, v_r (the robot's full speed unless monitored)
    intrusion: float  # m, C
    human_uncertainty: tuple[float, float, float]  # m, per-axis bounds for Z_d
    robot_uncertainty: tuple[float, float, float]  # m, per-axis bounds for Z_r

    def terms(self, separation: float) -> ssm.ProtectiveDistance:
        return ssm.protective_distance(
            latency=self.latency, robot_latency=self.robot_latency, robot_speed=self.robot_speed,
            stopping_time=self.stopping_time, intrusion=self.intrusion,
            human_uncertainty=self.human_uncertainty, robot_uncertainty=self.robot_uncertainty,
            separation=separation)


class SeparationMonitor(LeafSystem):
    """Speed and separation monitoring (ISO/TS 15066 5.5.4) for every body point.

    .. pydrake_system::

        name: SeparationMonitor
        input_ports:
        - body_points
        - hull
        - capsules
        output_ports:
        - separation
        - protective_distance
        - s_h
        - s_r
        - s_s
        - c
        - z_d
        - z_r
        - violation
        - min_separation

    Vector outputs have one entry per slot: the twelve body regions (BodyRegion order), then the
    whole body (`SLOT_NAMES`).
    - ``body_points`` (abstract): the perception's `PerceptionOutput` (or None).
    - ``hull`` (6): the protective cuboid; ``capsules`` (abstract): the per-link capsules. Which one
      is used is `hull_type`; the other input may stay unconnected.
    - ``separation``: the distance (m) of the slot's point to the hull, zero inside it, the smallest
      if the slot has several points; +inf for a slot without a point; NaN everywhere when the frame
      is missing or not to be trusted (`PerceptionOutput.problem`).
    - ``protective_distance``: S_p = S_h + S_r + S_s + C + Z_d + Z_r for the slot, with each term on
      its own port. S_h uses 2.0 m/s for a slot closer than 0.5 m, else 1.6 m/s (ISO 13855).
    - ``violation``: 1 where separation < S_p or is NaN, else 0.
    - ``min_separation`` (1): the smallest separation (NaN for an untrusted frame, +inf with nobody).
    """

    def __init__(self, parameters: SsmParameters, *, hull_type: str = "cuboid"):
        super().__init__()
        if hull_type not in ("cuboid", "capsules"):
            raise ValueError(f"hull_type must be 'cuboid' or 'capsules', got {hull_type!r}")
        self._parameters = parameters
        self._hull_type = hull_type
        # S_h takes one of two values (hand/arm speed within 0.5 m, walking speed beyond).
        self._near = parameters.terms(0.0)
        self._far = parameters.terms(math.inf)
        self._points_port = self.DeclareAbstractInputPort("body_points", AbstractValue.Make(None))
        self._hull_port = self.DeclareVectorInputPort("hull", hull_math.CUBOID_SIZE)
        self._capsules_port = self.DeclareAbstractInputPort("capsules", AbstractValue.Make(None))
        used = self._hull_port if hull_type == "cuboid" else self._capsules_port
        self._separation_cache = self.DeclareCacheEntry(
            "separations",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(NUM_SLOTS)),
                          calc=lambda context, value: value.set_value(
                              self._compute_separations(context))),
            {self._points_port.ticket(), used.ticket()})
        inputs = {self._separation_cache.ticket()}
        for name, calc in (("separation", self._calc_separation),
                           ("protective_distance", self._calc_protective),
                           ("s_h", self._term_calc("s_h")), ("s_r", self._term_calc("s_r")),
                           ("s_s", self._term_calc("s_s")), ("c", self._term_calc("c")),
                           ("z_d", self._term_calc("z_d")), ("z_r", self._term_calc("z_r")),
                           ("violation", self._calc_violation)):
            self.DeclareVectorOutputPort(name, NUM_SLOTS, calc, prerequisites_of_calc=inputs)
        self.DeclareVectorOutputPort("min_separation", 1, self._calc_min_separation,
                                     prerequisites_of_calc=inputs)

    @property
    def parameters(self) -> SsmParameters:
        return self._parameters

    def separations(self, context) -> np.ndarray:
        """The separation output's value (see the class docstring)."""
        return self._separation_cache.Eval(context)

    def _compute_separations(self, context) -> np.ndarray:
        output = self._points_port.Eval(context)
        result = np.full(NUM_SLOTS, np.inf)
        if output is None or output.problem() is not None:
            return np.full(NUM_SLOTS, np.nan)
        if not output.points:
            return result
        points = np.array([p.p_W for p in output.points], dtype=float)
        if self._hull_type == "cuboid":
            distances = hull_math.distance_to_cuboid(points, self._hull_port.Eval(context))
        else:
            p_A, p_B, radii = self._capsules_port.Eval(context)
            distances = hull_math.distance_to_capsules(points, p_A, p_B, radii)
        for point, d in zip(output.points, distances):
            slot = slot_of(point.region)
            result[slot] = min(result[slot], d)
        return result

    def terms(self, separation: np.ndarray) -> dict[str, np.ndarray]:
        """Each S_p term per slot, for the given separations (NaN counts as near)."""
        near = ~(separation >= iso13855.HAND_ARM_DISTANCE)
        result = {}
        for name in ssm.TERM_NAMES:
            result[name] = np.where(near, getattr(self._near, name), getattr(self._far, name))
        result["s_p"] = np.where(near, self._near.total, self._far.total)
        return result

    def _calc_separation(self, context, output: BasicVector):
        output.SetFromVector(self.separations(context))

    def _calc_protective(self, context, output: BasicVector):
        output.SetFromVector(self.terms(self.separations(context))["s_p"])

    def _term_calc(self, name: str):
        def calc(context, output: BasicVector):
            output.SetFromVector(self.terms(self.separations(context))[name])
        return calc

    def _calc_violation(self, context, output: BasicVector):
        d = self.separations(context)
        s_p = self.terms(d)["s_p"]
        output.SetFromVector(np.where(np.isnan(d) | (d < s_p), 1.0, 0.0))

    def _calc_min_separation(self, context, output: BasicVector):
        d = self.separations(context)
        output.SetFromVector([np.nan if np.isnan(d).any() else d.min()])

