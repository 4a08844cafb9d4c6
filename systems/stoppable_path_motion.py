"""StoppablePathMotion: a joint-space reference along a TCP line, at a commanded speed, that stops."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from hrsf_drake.line_path import LinePath, TrapezoidProfile, braking


class StoppablePathMotion(LeafSystem):
    """
    .. pydrake_system::

        name: StoppablePathMotion
        input_ports:
        - stop
        output_ports:
        - desired_state
        - desired_acceleration
        - path_state

    The reference of a robot controller's linear move: the TCP along `path` (a `LinePath`) with
    a time law (a `TrapezoidProfile` in the path's arc length s; a numeric parameter of the
    context, `profile` by default, changed per context with `set_profile`), as joint positions
    q(s), velocities q'(s) s_dot and feed-forward accelerations q''(s) s_dot^2 + q'(s) s_ddot, for
    an `InverseDynamicsController`'s `desired_state` (q, v) and `desired_acceleration` inputs.

    A periodic update every `period` seconds samples `stop`; once it is >= 0.5 the motion latches
    a stop at the reference's (s, s_dot) of that moment and from then on follows
    `line_path.braking` with `stop_deceleration` (m/s^2 along the path; 0 holds the reference at
    once). `path_state` is (s, s_dot, stopped, stop_time). The outputs depend on time and state
    only, not on the input, so the stop reaches the reference one update after the stop signal.
    """

    def __init__(self, path: LinePath, profile: TrapezoidProfile, *, period: float,
                 stop_deceleration: float = 0.0):
        super().__init__()
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        if not (math.isfinite(stop_deceleration) and stop_deceleration >= 0):
            raise ValueError(f"stop_deceleration must be >= 0 m/s^2, got {stop_deceleration}")
        self._path = path
        self._deceleration = float(stop_deceleration)
        nq = path.q(0.0).size
        self._check_profile(profile)
        self._profile_index = self.DeclareNumericParameter(BasicVector(
            [profile.s0, profile.s1, profile.speed, profile.acceleration]))
        self._stop_port = self.DeclareVectorInputPort("stop", 1)
        # State: [stopped (0/1), stop_time, s at the stop, s_dot at the stop].
        self._state_index = self.DeclareDiscreteState(np.array([0.0, np.nan, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        deps = {self.time_ticket(), self.xd_ticket(), self.all_parameters_ticket()}
        self.DeclareVectorOutputPort("desired_state", 2 * nq, self._calc_desired_state,
                                     prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("desired_acceleration", nq, self._calc_desired_acceleration,
                                     prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("path_state", 4, self._calc_path_state,
                                     prerequisites_of_calc=deps)

    def _check_profile(self, profile: TrapezoidProfile) -> None:
        if profile.s0 < 0 or profile.s1 > self._path.length + 1e-12:
            raise ValueError(f"profile [{profile.s0}, {profile.s1}] m leaves the path "
                             f"[0, {self._path.length}] m")

    def set_profile(self, context, profile: TrapezoidProfile) -> None:
        """Sets the time law of the motion in `context` (this system's context)."""
        self._check_profile(profile)
        context.get_mutable_numeric_parameter(self._profile_index).SetFromVector(
            [profile.s0, profile.s1, profile.speed, profile.acceleration])

    def profile(self, context) -> TrapezoidProfile:
        return TrapezoidProfile(*context.get_numeric_parameter(self._profile_index).get_value())

    def _state(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state_index).get_value()

    def _s(self, context) -> tuple[float, float, float]:
        x = self._state(context)
        t = context.get_time()
        if x[0] < 0.5:
            return self.profile(context).at(t)
        return braking(x[2], x[3], self._deceleration, t - x[1])

    def _update(self, context, discrete_state):
        if self._state(context)[0] >= 0.5 or self._stop_port.Eval(context)[0] < 0.5:
            return EventStatus.DidNothing()
        s, s_dot, _ = self.profile(context).at(context.get_time())
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            [1.0, context.get_time(), s, s_dot])
        return EventStatus.Succeeded()

    def _calc_desired_state(self, context, output):
        s, s_dot, _ = self._s(context)
        output.SetFromVector(np.concatenate([self._path.q(s), self._path.dq_ds(s) * s_dot]))

    def _calc_desired_acceleration(self, context, output):
        s, s_dot, s_ddot = self._s(context)
        output.SetFromVector(self._path.d2q_ds2(s) * s_dot ** 2 + self._path.dq_ds(s) * s_ddot)

    def _calc_path_state(self, context, output):
        s, s_dot, _ = self._s(context)
        x = self._state(context)
        output.SetFromVector([s, s_dot, x[0], x[1]])
