"""ExternalTorqueStop: the robot's safety stop when an external joint torque exceeds a limit."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


class ExternalTorqueStop(LeafSystem):
    """
    .. pydrake_system::

        name: ExternalTorqueStop
        input_ports:
        - external_torque
        output_ports:
        - stop
        - stop_time
        - peak_torque

    The collision detection of the iiwa's safety controller, as the paper configured it: the robot
    stops when the external torque exceeds `torque_limit` (20 Nm in the paper) in any joint. Every
    `period` seconds (the safety controller's cycle) the update samples `external_torque` (one
    entry per joint, N m; in simulation the joint torques of the contact forces, the plant's
    `generalized_contact_forces` of the robot instance, which a real robot estimates from its
    joint torque sensors) and latches the stop once |tau_i| > `torque_limit` for some joint i.

    `stop` is 1 once latched and 0 before; `stop_time` is the time of the update that latched it
    (NaN before); `peak_torque` is the largest |tau_i| sampled so far, per joint. The outputs depend
    only on the state, so a consumer that reacts to `stop` sees it one update later, like a safety
    controller's output.
    """

    def __init__(self, num_joints: int, torque_limit: float, period: float):
        super().__init__()
        if num_joints < 1:
            raise ValueError(f"num_joints must be >= 1, got {num_joints}")
        if not (math.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"torque_limit must be > 0 N m, got {torque_limit}")
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        self._n = num_joints
        self._limit = float(torque_limit)
        self._torque_port = self.DeclareVectorInputPort("external_torque", num_joints)
        # State: [stopped (0/1), stop_time, peak |tau| per joint].
        self._state_index = self.DeclareDiscreteState(
            np.concatenate([[0.0, np.nan], np.zeros(num_joints)]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        state_only = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            "stop", 1, lambda c, out: out.SetFromVector(self._state(c)[0:1]),
            prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort(
            "stop_time", 1, lambda c, out: out.SetFromVector(self._state(c)[1:2]),
            prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort(
            "peak_torque", num_joints, lambda c, out: out.SetFromVector(self._state(c)[2:]),
            prerequisites_of_calc=state_only)

    @property
    def torque_limit(self) -> float:
        return self._limit

    def _state(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state_index).get_value()

    def _update(self, context, discrete_state):
        x = np.array(self._state(context))
        tau = np.abs(np.asarray(self._torque_port.Eval(context)))
        trips = x[0] < 0.5 and bool(np.any(tau > self._limit))
        if not trips and np.all(tau <= x[2:]):
            return EventStatus.DidNothing()
        x[2:] = np.maximum(x[2:], tau)
        if trips:
            x[0] = 1.0
            x[1] = context.get_time()
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()
