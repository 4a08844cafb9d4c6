"""TrajectoryTimeScaler: follows a fixed path q(s), advancing s no faster than the speed cap allows."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from hrsf_drake import timing
from hrsf_drake.path_speed import MIN_PATH_SPEED, PathSpeedTable
from hrsf_drake.screwing_path import GeometricPath
from hrsf_drake.ssm_bounds import next_path_speed

# Discrete state layout.
_S, _SDOT, _SDDOT, _DWELL_LEFT, _NEXT_DWELL, _FINISHED = range(6)


class TrajectoryTimeScaler(LeafSystem):
    """Speed override on a fixed path, as a robot controller's override behaves.

    .. pydrake_system::

        name: TrajectoryTimeScaler
        input_ports:
        - speed_cap
        output_ports:
        - desired_state
        - desired_acceleration
        - path_state
        - commanded_speed
        - finished

    - ``speed_cap`` (1): the largest Cartesian speed (m/s) any robot point may have. NaN or a
      negative value is taken as 0 (stop).
    - ``desired_state`` (2n): [q(s), q'(s) s_dot] for an InverseDynamicsController.
    - ``desired_acceleration`` (n): q''(s) s_dot^2 + q'(s) s_ddot, its feed-forward.
    - ``path_state`` (4): [s, s_dot, index of the waypoint last passed, 1 while dwelling].
    - ``commanded_speed`` (1): g(s) s_dot, the largest planned point speed (m/s).
    - ``finished`` (1): 1 once the path's end is reached.

    s is in seconds of the path's full-speed timing, so s_dot = 1 is full speed and s_dot <= 1
    always. Every `period` seconds (a periodic discrete update), s_dot moves towards the largest
    value that keeps every robot point at or below the cap, now and along the path ahead:

        s_dot_lim(s) = min(1, min over s' >= s of sqrt((cap / g(s'))^2 + a (s' - s)))

    with g(s) the robot's largest point speed per unit s_dot (`PathSpeedTable`, over the robot's
    bounding spheres), evaluated where the robot will be at the end of the step; its change is
    bounded by the path acceleration a: |s_ddot| <= a (braking ahead is planned with a/2, a margin
    for the discrete steps). So the
    robot slows down before a faster part of the path, and a drop of the cap is followed within
    s_dot / a seconds. At each dwell (a screw) the scaler holds s for the dwell's duration, with
    s_dot = 0 (the path's velocity is zero there, so stopping costs nothing); at the end it stops.
    """

    def __init__(self, path: GeometricPath, speed_table: PathSpeedTable, *, period: float,
                 max_path_acceleration: float):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        if not max_path_acceleration > 0:
            raise ValueError(f"max_path_acceleration must be > 0, got {max_path_acceleration}")
        self._path = path
        self._table = speed_table
        self._n = path.q_of_s.rows()
        self._h = period
        self._a = max_path_acceleration
        self._dwell_s = np.array([d[0] for d in path.dwells])
        self._dwell_t = np.array([d[1] for d in path.dwells])
        # The furthest the robot can travel in s while braking from full speed.
        self._lookahead = 1.0 / (2.0 * self._a) + 2.0 * period

        self._cap_port = self.DeclareVectorInputPort("speed_cap", 1)
        x0 = np.zeros(6)
        self._state = self.DeclareDiscreteState(x0)
        # The controller's reference, computed by the update from the new state and output from
        # the state itself (no Python on the 1 ms path between updates).
        desired, acceleration = self._reference(x0)
        self._desired = self.DeclareDiscreteState(desired)
        self._acceleration = self.DeclareDiscreteState(acceleration)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareStateOutputPort("desired_acceleration", self._acceleration)
        state_ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("path_state", 4, self._calc_path_state,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("commanded_speed", 1, self._calc_commanded_speed,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("finished", 1, self._calc_finished,
                                     prerequisites_of_calc=state_ticket)

    @property
    def period(self) -> float:
        return self._h

    @property
    def braking_time(self) -> float:
        """The longest time (s) from a drop of the cap until s_dot has followed it (from s_dot = 1
        to 0; the braking bound down to a speed is `ssm_bounds.braking_bound`)."""
        return timing.braking_time(self._a)

    def speed_limit(self, s: float, cap: float, s_reach: float | None = None) -> float:
        """s_dot_lim for a robot that is at s now and can be at most at s_reach by the end of the
        step (see the class docstring)."""
        if not cap > 0:
            return 0.0
        s_reach = s if s_reach is None else min(max(s_reach, s), self._path.s_end)
        s_grid, g = self._table.window_max(s, min(s_reach + self._lookahead, self._path.s_end))
        allowed = cap / np.maximum(g, MIN_PATH_SPEED)
        ahead = np.maximum(s_grid - s_reach, 0.0)
        # Braking is planned with half the path acceleration, a margin for the discrete steps.
        envelope = np.sqrt(allowed ** 2 + self._a * ahead)
        # g is linear between grid points: over [s, s_reach] its largest value is at a grid point
        # (in the window) or at an end.
        here = cap / max(self._table.at(s), self._table.at(s_reach), MIN_PATH_SPEED)
        return float(min(1.0, here, envelope.min()))

    def _update(self, context, discrete_state):
        x = self._state_vector(context)
        h, a = self._h, self._a
        s, sdot = x[_S], x[_SDOT]
        if x[_FINISHED] > 0:
            x[_SDOT] = x[_SDDOT] = 0.0
        elif x[_DWELL_LEFT] > 0:
            x[_DWELL_LEFT] = max(0.0, x[_DWELL_LEFT] - h)
            if x[_DWELL_LEFT] < 1e-9:
                x[_DWELL_LEFT] = 0.0
            x[_SDOT] = x[_SDDOT] = 0.0
        else:
            cap = float(self._cap_port.Eval(context)[0])
            if not math.isfinite(cap) or cap < 0:
                cap = 0.0
            # The limit over where the robot can be by the end of this step.
            target = self.speed_limit(s, cap, s + h * (sdot + a * h))
            sdot_new = float(next_path_speed(sdot, target, a, h))
            s_new = s + 0.5 * h * (sdot + sdot_new)
            k = int(x[_NEXT_DWELL])
            if k < len(self._dwell_s) and s_new >= self._dwell_s[k]:
                s_new, sdot_new = self._dwell_s[k], 0.0
                x[_DWELL_LEFT] = self._dwell_t[k]
                x[_NEXT_DWELL] = k + 1
            elif s_new >= self._path.s_end:
                s_new, sdot_new = self._path.s_end, 0.0
                x[_FINISHED] = 1.0
            x[_SDDOT] = (sdot_new - sdot) / h
            x[_S], x[_SDOT] = s_new, sdot_new
        desired, acceleration = self._reference(x)
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)
        discrete_state.get_mutable_vector(self._desired).SetFromVector(desired)
        discrete_state.get_mutable_vector(self._acceleration).SetFromVector(acceleration)

    def _reference(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The desired state [q(s), q'(s) s_dot] and acceleration q''(s) s_dot^2 + q'(s) s_ddot."""
        q, dq, ddq = self._path.evaluate(x[_S])
        return np.concatenate([q, dq * x[_SDOT]]), ddq * x[_SDOT] ** 2 + dq * x[_SDDOT]

    def _state_vector(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).CopyToVector()

    def _calc_path_state(self, context, output: BasicVector):
        x = self._state_vector(context)
        output.SetFromVector([x[_S], x[_SDOT], self._path.waypoint_index(x[_S]),
                              1.0 if x[_DWELL_LEFT] > 0 else 0.0])

    def _calc_commanded_speed(self, context, output: BasicVector):
        x = self._state_vector(context)
        output.SetFromVector([self._table.at(x[_S]) * x[_SDOT]])

    def _calc_finished(self, context, output: BasicVector):
        x = self._state_vector(context)
        output.SetFromVector([x[_FINISHED]])
