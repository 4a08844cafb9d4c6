"""Approaches without a sensor: a constant speed cap.

- `no_safety`: no additional safety system, so always the most restrictive speed;
- `safety_off`: the safety logic switched off, the robot always at full speed (not a safety approach:
  for contact studies, and to show what the monitors count).
"""

from __future__ import annotations

from pydrake.systems.primitives import ConstantVectorSource

from hrsf_drake.safety_methods import SafetyKind, SafetyMethod
from hrsf_drake.diagrams.approach_base import Approach, ApproachInputs, ApproachParts
from hrsf_drake.timing import sensor_timing


class _ConstantCap(Approach):
    title: str

    def methods(self):
        return (SafetyMethod(self.kind.value, self.kind, title=self.title),)

    def speed(self, inputs: ApproachInputs) -> float:
        raise NotImplementedError

    def add(self, inputs: ApproachInputs) -> ApproachParts:
        source = inputs.builder.AddNamedSystem("constant_speed_cap",
                                               ConstantVectorSource([self.speed(inputs)]))
        safety = inputs.scenario.safety
        timing = sensor_timing(0.0, plc_delay=safety.plc_delay,
                               control_period=safety.control_period,
                               stopping_time=inputs.setup.stopping_time)
        return ApproachParts(speed_cap=source.get_output_port(), timing=timing,
                             max_latency=timing.reaction_latency)


class NoSafetyApproach(_ConstantCap):
    kind = SafetyKind.NONE
    title = "No Additional Safety System"
    in_default_study = True

    def speed(self, inputs):
        return inputs.setup.preset.most_restrictive


class SafetyOffApproach(_ConstantCap):
    kind = SafetyKind.OFF
    title = "Safety Logic Off (full speed)"

    def speed(self, inputs):
        return inputs.scenario.safety.full_speed
