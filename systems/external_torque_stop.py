"""ExternalTorqueStop: the robot's safety stop when an external joint torque exceeds a limit."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from hrsf_drake.collision_stop import filter_gain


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
        - detection_time

    The collision detection of the iiwa's safety controller, as the paper configured it: the robot
    stops when the external torque exceeds `torque_limit` (20 Nm in the paper) in any joint. Every
    `period` seconds (the safety controller's cycle) the update samples `external_torque` (one
    entry per joint, N m; in simulation the joint torques of the contact forces, the plant's
    `generalized_contact_forces` of the robot instance, which a real robot estimates from its
    joint torque sensors), passes it through the detection filter (first order, time constant
    `filter_time_constant`, s; 0: the exact torques), and detects once |tau_hat_i| >
    `torque_limit` for some joint i. The stop latches at the first update at least
    `detection_latency` seconds after the detecting one (0: that same update). The values and
    their sources: `hrsf_drake.collision_stop`.

    `stop` is 1 once latched and 0 before; `stop_time` is the time of the update that latched it
    (NaN before); `detection_time` that of the detecting update (NaN before); `peak_torque` is the
    largest unfiltered |tau_i| sampled so far, per joint. The outputs depend only on the state, so
    a consumer that reacts to `stop` sees it one update later, like a safety controller's output.
    """

    def __init__(self, num_joints: int, torque_limit: float, period: float, *,
                 filter_time_constant: float = 0.0, detection_latency: float = 0.0):
        super().__init__()
        if num_joints < 1:
            raise ValueError(f"num_joints must be >= 1, got {num_joints}")
        if not (math.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"torque_limit must be > 0 N m, got {torque_limit}")
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        for name, value in (("filter_time_constant", filter_time_constant),
                            ("detection_latency", detection_latency)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0 s, got {value}")
        self._n = num_joints
        self._limit = float(torque_limit)
        self._alpha = filter_gain(period, filter_time_constant)
        # Half a period of slack: the latency counts whole updates, not rounding errors.
        self._latency = float(detection_latency) - 0.5 * period
        self._torque_port = self.DeclareVectorInputPort("external_torque", num_joints)
        # State: [stopped (0/1), stop_time, detection_time, peak |tau| per joint,
        # filtered tau per joint].
        self._state_index = self.DeclareDiscreteState(
            np.concatenate([[0.0, np.nan, np.nan], np.zeros(2 * num_joints)]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        state_only = {self.xd_ticket()}
        n = num_joints
        self.DeclareVectorOutputPort(
            "stop", 1, lambda c, out: out.SetFromVector(self._state(c)[0:1]),
            prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort(
            "stop_time", 1, lambda c, out: out.SetFromVector(self._state(c)[1:2]),
            prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort(
            "peak_torque", n, lambda c, out: out.SetFromVector(self._state(c)[3:3 + n]),
            prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort(
            "detection_time", 1, lambda c, out: out.SetFromVector(self._state(c)[2:3]),
            prerequisites_of_calc=state_only)

    @property
    def torque_limit(self) -> float:
        return self._limit

    def _state(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state_index).get_value()

    def _update(self, context, discrete_state):
        x = np.array(self._state(context))
        n = self._n
        tau = np.asarray(self._torque_port.Eval(context))
        filtered = x[3 + n:] + self._alpha * (tau - x[3 + n:])
        no_new_peak = bool(np.all(np.abs(tau) <= x[3:3 + n]))
        if no_new_peak and (x[0] > 0.5 or (math.isnan(x[2]) and np.array_equal(
                filtered, x[3 + n:]) and not np.any(np.abs(filtered) > self._limit))):
            return EventStatus.DidNothing()  # latched, or nothing changed
        t = context.get_time()
        if math.isnan(x[2]) and bool(np.any(np.abs(filtered) > self._limit)):
            x[2] = t
        if x[0] < 0.5 and not math.isnan(x[2]) and t - x[2] >= self._latency:
            x[0] = 1.0
            x[1] = t
        x[3:3 + n] = np.maximum(x[3:3 + n], np.abs(tau))
        x[3 + n:] = filtered
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        return EventStatus.Succeeded()
