"""CollisionReaction: what the robot's controller is asked to do once its collision stop latches."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from hrsf_drake.collision_stop import (
    CollisionReactionConfig, compliant_reference, retract_duration,
    retract_profile, retract_step)


class CollisionReaction(LeafSystem):
    """Between the path's reference and the joint controller: passes the reference through until the
    robot's collision stop trips, then reacts as `reaction.kind` says (the kinds, their sources
    and defaults: `hrsf_drake.collision_stop`).

    .. pydrake_system::

        name: CollisionReaction
        input_ports:
        - desired_state
        - desired_acceleration
        - measured_state
        - stop
        - external_torque
        output_ports:
        - held_state
        - held_acceleration
        - stopped

    - ``desired_state`` (2n), ``desired_acceleration`` (n): the path's reference (TrajectoryTimeScaler).
    - ``measured_state`` (2n): the robot's [q; v].
    - ``stop`` (1): the safety stop (ExternalTorqueStop), latched at 1.
    - ``external_torque`` (n): the external joint torque tau_ext (N m; in simulation the plant's
      generalized contact forces of the robot), sampled once, when the stop latches (retract).
    - ``held_state`` (2n), ``held_acceleration`` (n): the reference before the stop; after it
      (q_stop the measured q at the first update that saw the stop, t_stop that update's time):

      - ``rigid_hold``: [q_stop; 0] and 0.
      - ``compliant_hold``: [q + (k_c / kp)(q_stop - q); v (1 - d_c / kd)] and 0, from the
        measured [q; v] (direct feedthrough; the plant's state output has none, so no
        algebraic loop), which makes the controller (kp, kd; inverse dynamics, no integral
        term) command the acceleration k_c (q_stop - q) - d_c v.
      - ``retract``: [q_stop + s dq; s' dq] and s'' dq, dq = `retract_step` of the external
        torque sampled at t_stop (|dq|_1 = retract_distance / reach), s the cosine ramp of
        `retract_profile` from t_stop over pi retract_distance / (2 retract_speed), then
        [q_stop + dq; 0] and 0 (a rigid hold of the retracted pose). A zero torque at t_stop
        gives dq = 0 (a rigid hold).
    - ``stopped`` (1): 1 once reacting.

    The stop is sampled every `period` seconds (a periodic discrete update); before it trips, the
    outputs are the inputs. State: [reacting (0/1), t_stop, q_stop (n), dq (n)].
    """

    def __init__(self, num_joints: int, period: float,
                 reaction: CollisionReactionConfig | None = None, *,
                 kp: np.ndarray | float | None = None, kd: np.ndarray | float | None = None,
                 reach: float | None = None):
        super().__init__()
        if num_joints < 1 or not period > 0:
            raise ValueError(f"need num_joints >= 1 and period > 0, got {num_joints}, {period}")
        reaction = CollisionReactionConfig() if reaction is None else reaction
        reaction.validate()
        self._kind = reaction.kind
        n = self._n = num_joints
        if self._kind == "compliant_hold":
            if kp is None or kd is None:
                raise ValueError("compliant_hold needs the controller's kp and kd")
            self._kp = np.broadcast_to(np.asarray(kp, dtype=float), (n,)).copy()
            self._kd = np.broadcast_to(np.asarray(kd, dtype=float), (n,)).copy()
            if not (np.all(self._kp > 0) and np.all(self._kd > 0)):
                raise ValueError(f"compliant_hold needs kp > 0 and kd > 0, got {kp}, {kd}")
            self._stiffness = reaction.compliant_stiffness
            self._damping = reaction.compliant_damping
        if self._kind == "retract":
            if reach is None or not (math.isfinite(reach) and reach > 0):
                raise ValueError(f"retract needs reach > 0 m, got {reach}")
            self._reach = float(reach)
            self._distance = reaction.retract_distance
            self._duration = retract_duration(reaction.retract_distance, reaction.retract_speed)
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._acceleration = self.DeclareVectorInputPort("desired_acceleration", n)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._stop = self.DeclareVectorInputPort("stop", 1)
        self._torque = self.DeclareVectorInputPort("external_torque", n)
        self._state = self.DeclareDiscreteState(np.concatenate([[0.0, np.nan], np.zeros(2 * n)]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        # What each kind's outputs read after the stop, besides the state and the reference.
        state_extra = {"rigid_hold": set(), "compliant_hold": {self._measured.ticket()},
                       "retract": {self.time_ticket()}}[self._kind]
        acceleration_extra = {self.time_ticket()} if self._kind == "retract" else set()
        self._held = {"rigid_hold": self._rigid, "compliant_hold": self._compliant,
                      "retract": self._retract}[self._kind]
        self.DeclareVectorOutputPort(
            "held_state", 2 * n, self._calc_state,
            prerequisites_of_calc={self.xd_ticket(), self._desired.ticket()} | state_extra)
        self.DeclareVectorOutputPort(
            "held_acceleration", n, self._calc_acceleration,
            prerequisites_of_calc={self.xd_ticket(), self._acceleration.ticket()}
            | acceleration_extra)
        self.DeclareVectorOutputPort(
            "stopped", 1, lambda context, output: output.SetFromVector(self._x(context)[:1]),
            prerequisites_of_calc={self.xd_ticket()})

    @property
    def kind(self) -> str:
        """The reaction, one of `hrsf_drake.collision_stop.REACTION_KINDS`."""
        return self._kind

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _update(self, context, discrete_state):
        x = self._x(context)
        if x[0] > 0.5 or self._stop.Eval(context)[0] < 0.5:
            return EventStatus.DidNothing()
        n = self._n
        q = self._measured.Eval(context)[:n]
        dq = np.zeros(n)
        if self._kind == "retract":
            dq = retract_step(self._torque.Eval(context), self._distance, self._reach)
        discrete_state.get_mutable_vector().SetFromVector(
            np.concatenate([[1.0, context.get_time()], q, dq]))
        return EventStatus.Succeeded()

    # Per kind: the held [q; v] and acceleration after the stop, from the state x.
    def _rigid(self, context, x):
        n = self._n
        return np.concatenate([x[2:2 + n], np.zeros(n)]), np.zeros(n)

    def _compliant(self, context, x):
        n = self._n
        measured = self._measured.Eval(context)
        q_d, v_d = compliant_reference(measured[:n], measured[n:], x[2:2 + n], self._kp,
                                       self._kd, self._stiffness, self._damping)
        return np.concatenate([q_d, v_d]), np.zeros(n)

    def _retract(self, context, x):
        n = self._n
        dq = x[2 + n:]
        s, s_dot, s_ddot = retract_profile(context.get_time() - x[1], self._duration)
        return np.concatenate([x[2:2 + n] + s * dq, s_dot * dq]), s_ddot * dq

    def _calc_state(self, context, output: BasicVector):
        x = self._x(context)
        if x[0] > 0.5:
            output.SetFromVector(self._held(context, x)[0])
        else:
            output.SetFromVector(self._desired.Eval(context))

    def _calc_acceleration(self, context, output: BasicVector):
        x = self._x(context)
        if x[0] > 0.5:
            output.SetFromVector(self._held(context, x)[1])
        else:
            output.SetFromVector(self._acceleration.Eval(context))

