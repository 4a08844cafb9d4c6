"""VelocityLimiter: the speed cap from the violating body regions, failing safe on bad data."""

from __future__ import annotations

import enum
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake.body_slots import FAIL_SAFE, NO_LIMIT, NUM_SLOTS, region_of_slot
from hrsf_drake.perception.types import PerceptionStatus
from hrsf_drake.speed_presets import SpeedPreset


class FailSafe(enum.IntEnum):
    """Why the limiter fell back to the most restrictive speed (0: it did not)."""

    NONE = 0
    NO_OUTPUT = 1  # no perception output yet
    STALE = 2  # the latest output is older than its latency budget
    INVALID = 3  # a failed frame, or an invalid point (NaN, depth out of range, ...)
    EXCEPTION = 4  # evaluating the inputs raised
    PERSON_LOST = 5  # a tracked person is out of sight inside the monitored area (PresenceTracker)


class VelocityLimiter(LeafSystem):
    """The speed cap z_dot_max for the robot.

    .. pydrake_system::

        name: VelocityLimiter
        input_ports:
        - body_points
        - violation
        output_ports:
        - speed_cap
        - limiting_slot
        - fail_safe

    - ``body_points`` (abstract): the perception's latest `PerceptionOutput` (or None).
    - ``violation`` (13): the SeparationMonitor's per-slot violation flags.
    - ``speed_cap`` (1): the cap (m/s): `full_speed` when no slot violates its S_p, else the smallest
      z_dot_max of the preset among the violating slots (a whole-body slot counts as the preset's
      most restrictive speed).
    - ``limiting_slot`` (1): the slot that sets the cap, `NO_LIMIT` (-1) for none (full speed),
      `FAIL_SAFE` (-2) fail-safe (both in `hrsf_drake.body_slots`).
    - ``fail_safe`` (1): a `FailSafe` code.

    Fails safe: no output yet, an output older than `max_age` (its latency budget, s), a PERSON_LOST
    frame (the PresenceTracker's: a tracked person out of sight), a failed frame or an invalid
    point (NaN, depth outside 0.5 to 8 m, ...), a non-finite violation flag, or any exception
    while evaluating the inputs gives the preset's most restrictive speed. The outputs depend on
    time (the age check), so they are right whenever they are evaluated: the next control period
    after a failure sees the restrictive cap. A NO_PERSON frame gives full speed: the
    PresenceTracker upstream decides whether "nobody in view" may mean nobody there.
    """

    def __init__(self, preset: SpeedPreset, *, full_speed: float, max_age: float):
        super().__init__()
        if not (math.isfinite(full_speed) and full_speed >= preset.most_restrictive):
            raise ValueError(f"full_speed ({full_speed} m/s) must be finite and at least the "
                             f"preset's most restrictive speed ({preset.most_restrictive} m/s)")
        if not max_age > 0:
            raise ValueError(f"max_age must be > 0 s, got {max_age}")
        self._preset = preset
        self._full_speed = full_speed
        self._max_age = max_age
        self._slot_caps = np.array([preset.speed(region_of_slot(i)) for i in range(NUM_SLOTS)])
        self._points_port = self.DeclareAbstractInputPort("body_points", AbstractValue.Make(None))
        self._violation_port = self.DeclareVectorInputPort("violation", NUM_SLOTS)
        self._decision = self.DeclareCacheEntry(
            "decision",
            ValueProducer(allocate=lambda: AbstractValue.Make((0.0, FAIL_SAFE, FailSafe.NONE)),
                          calc=lambda context, value: value.set_value(self._decide(context))),
            {self._points_port.ticket(), self._violation_port.ticket(), self.time_ticket()})
        tickets = {self._decision.ticket()}
        self.DeclareVectorOutputPort("speed_cap", 1, self._calc_cap,
                                     prerequisites_of_calc=tickets)
        self.DeclareVectorOutputPort("limiting_slot", 1, self._calc_slot,
                                     prerequisites_of_calc=tickets)
        self.DeclareVectorOutputPort("fail_safe", 1, self._calc_fail_safe,
                                     prerequisites_of_calc=tickets)

    @property
    def most_restrictive(self) -> float:
        return self._preset.most_restrictive

    @property
    def full_speed(self) -> float:
        return self._full_speed

    def decide(self, context) -> tuple[float, int, FailSafe]:
        """(cap, limiting slot, fail-safe code) for the context."""
        return self._decision.Eval(context)

    def _decide(self, context) -> tuple[float, int, FailSafe]:
        restrictive = (self._preset.most_restrictive, FAIL_SAFE)
        try:
            output = self._points_port.Eval(context)
            if output is None:
                return (*restrictive, FailSafe.NO_OUTPUT)
            if not context.get_time() - output.capture_time <= self._max_age:
                return (*restrictive, FailSafe.STALE)
            if output.status is PerceptionStatus.PERSON_LOST:
                return (*restrictive, FailSafe.PERSON_LOST)
            if output.problem() is not None:
                return (*restrictive, FailSafe.INVALID)
            violation = np.asarray(self._violation_port.Eval(context), dtype=float)
            if violation.shape != (NUM_SLOTS,) or not np.all(np.isfinite(violation)):
                return (*restrictive, FailSafe.INVALID)
        except Exception:  # noqa: BLE001 - any failure upstream must fail safe
            return (*restrictive, FailSafe.EXCEPTION)
        violating = np.flatnonzero(violation > 0.5)
        if len(violating) == 0:
            return self._full_speed, NO_LIMIT, FailSafe.NONE
        slot = int(violating[np.argmin(self._slot_caps[violating])])
        return float(self._slot_caps[slot]), slot, FailSafe.NONE

    def _calc_cap(self, context, output: BasicVector):
        output.SetFromVector([self.decide(context)[0]])

    def _calc_slot(self, context, output: BasicVector):
        output.SetFromVector([self.decide(context)[1]])

    def _calc_fail_safe(self, context, output: BasicVector):
        output.SetFromVector([int(self.decide(context)[2])])
