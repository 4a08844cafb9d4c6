"""Approaches without a sensor: a constant speed cap.

- `no_safety`: no additional safety system, so always the most restrictive speed;
- `safety_off`: the safety logic switched off, the robot always at full speed (not a safety approach:
  for contact studies, and to show what the monitors count);
- `human_absent`: full speed with no worker in the cell (`human.enabled: false` for its runs): the
  physical limit of the cycle, what every approach's cycle time is a ratio to.
"""

from __future__ import annotations

import dataclasses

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


class HumanAbsentApproach(_ConstantCap):
    kind = SafetyKind.ABSENT
    title = "Human Absent (physical limit)"
    in_default_study = True

    def speed(self, inputs):
        if inputs.scenario.human.adversary is not None:
            raise ValueError("human_absent runs without a worker: not with human.adversary "
                             "(--worker)")
        return inputs.scenario.safety.full_speed

    def run_human(self, human):
        return dataclasses.replace(human, enabled=False)
