"""ProtectiveStopHold: after the robot's collision stop, the controller holds the pose of the stop."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem


class ProtectiveStopHold(LeafSystem):
    """Between the path's reference and the joint controller: passes the reference through until the
    robot's safety stop trips, then holds the measured pose of that moment (a brake-and-hold stop,
    stop category 1 of IEC 60204-1).

    .. pydrake_system::

        name: ProtectiveStopHold
        input_ports:
        - desired_state
        - desired_acceleration
        - measured_state
        - stop
        output_ports:
        - held_state
        - held_acceleration
        - stopped

    - ``desired_state`` (2n), ``desired_acceleration`` (n): the path's reference (TrajectoryTimeScaler).
    - ``measured_state`` (2n): the robot's [q; v].
    - ``stop`` (1): the safety stop (ExternalTorqueStop), latched at 1.
    - ``held_state`` (2n), ``held_acceleration`` (n): the reference, or [q_stop; 0] and 0 once
      stopped, q_stop the measured q at the first update that saw the stop.
    - ``stopped`` (1): 1 once holding.

    The stop is sampled every `period` seconds (a periodic discrete update); before it trips, the
    outputs are the inputs.
    """

    def __init__(self, num_joints: int, period: float):
        super().__init__()
        if num_joints < 1 or not period > 0:
            raise ValueError(f"need num_joints >= 1 and period > 0, got {num_joints}, {period}")
        n = self._n = num_joints
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._acceleration = self.DeclareVectorInputPort("desired_acceleration", n)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._stop = self.DeclareVectorInputPort("stop", 1)
        # State: [holding (0/1), q_stop (n)].
        self._state = self.DeclareDiscreteState(np.zeros(1 + n))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "held_state", 2 * n, self._calc_state,
            prerequisites_of_calc={self.xd_ticket(), self._desired.ticket()})
        self.DeclareVectorOutputPort(
            "held_acceleration", n, self._calc_acceleration,
            prerequisites_of_calc={self.xd_ticket(), self._acceleration.ticket()})
        self.DeclareVectorOutputPort(
            "stopped", 1, lambda context, output: output.SetFromVector(self._x(context)[:1]),
            prerequisites_of_calc={self.xd_ticket()})

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _update(self, context, discrete_state):
        x = self._x(context)
        if x[0] > 0.5 or self._stop.Eval(context)[0] < 0.5:
            return EventStatus.DidNothing()
        q = self._measured.Eval(context)[:self._n]
        discrete_state.get_mutable_vector().SetFromVector(np.concatenate([[1.0], q]))
        return EventStatus.Succeeded()

    def _calc_state(self, context, output: BasicVector):
        x = self._x(context)
        if x[0] > 0.5:
            output.SetFromVector(np.concatenate([x[1:], np.zeros(self._n)]))
        else:
            output.SetFromVector(self._desired.Eval(context))

    def _calc_acceleration(self, context, output: BasicVector):
        if self._x(context)[0] > 0.5:
            output.SetFromVector(np.zeros(self._n))
        else:
            output.SetFromVector(self._acceleration.Eval(context))
