"""HumanMotion: the worker's scripted joint trajectory as a Drake source system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from hrsf_drake import worker_reaction
from hrsf_drake.body_regions import BodyRegion
from hrsf_drake.human_motion import JOINTS, HumanScript


def mannequin_position_order(plant, model_instance) -> np.ndarray:
    """For each entry of the model instance's position vector, its index in `human_motion.JOINTS`.

    MultibodyPlant orders positions by its tree, not by the URDF's joint order; this permutation
    maps the script's joint order onto the instance's position vector.
    """
    full = np.full(plant.num_positions(), -1.0)
    for i, name in enumerate(JOINTS):
        joint = plant.GetJointByName(name, model_instance)
        if joint.num_positions() != 1:
            raise ValueError(f"mannequin joint {name!r} has {joint.num_positions()} positions")
        full[joint.position_start()] = i
    order = plant.GetPositionsFromArray(model_instance, full)
    if np.any(order < 0) or len(order) != len(JOINTS):
        raise ValueError("the mannequin model's joints do not match human_motion.JOINTS")
    return order.astype(int)


class HumanMotion(LeafSystem):
    """The worker's joint positions and velocities at time t, from a seeded script.

    .. pydrake_system::

        name: HumanMotion
        output_ports:
        - human_state
        - human_position
        - phase

    - ``human_state`` (2n): [q; v] of the mannequin model instance, in the plant's order for that
      instance (for a PD-driven mannequin's desired state).
    - ``human_position`` (n): q alone (for MultibodyPositionToGeometryPose and ground truth).
    - ``phase`` (1): 0 coexistence, 1 collaboration, 2 cooperation (`human_motion.PHASES`).

    The script (`human_motion.make_human_script`, drawn from its seed when it is made) is a
    parameter of the Context (`set_script` gives another Context another worker); this system
    samples it every `period` seconds (a periodic discrete update, and once at initialization; the
    outputs are held between samples), so its outputs depend on time alone. After the script's end
    the last pose is held with zero velocity.

    With `reaction_delay` (s) the worker reacts to a contact (`hrsf_drake.worker_reaction`): an
    input ``contact_force`` (one entry per body region, N; the ContactMonitor's) is sampled with
    the script, the first sample above `worker_reaction.TOUCH_FORCE` is the touch, and from
    `reaction_delay` after it the script runs backwards for `withdraw_time` seconds, then holds.
    """

    def __init__(self, script: HumanScript, position_order: np.ndarray, *, period: float,
                 reaction_delay: float | None = None,
                 withdraw_time: float = worker_reaction.DEFAULT_WITHDRAW_TIME,
                 regions: int = len(BodyRegion)):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        self._order = np.asarray(position_order, dtype=int)
        n = len(self._order)
        if sorted(self._order) != list(range(len(JOINTS))):
            raise ValueError("position_order must be a permutation of the script's joints")
        self._n = n
        self._script_index = self.DeclareAbstractParameter(AbstractValue.Make(script))
        self._reaction = None
        if reaction_delay is not None:
            if not (reaction_delay >= 0 and withdraw_time >= 0):
                raise ValueError(f"reaction_delay and withdraw_time must be >= 0 s, got "
                                 f"{reaction_delay}, {withdraw_time}")
            self._reaction = (float(reaction_delay), float(withdraw_time))
            self._contact = self.DeclareVectorInputPort("contact_force", regions)
        # State: [q; v; phase] at the latest sample, then the time of the first touch (NaN).
        self._state = self.DeclareDiscreteState(
            np.concatenate([self._sample(script, 0.0), [np.nan]]))
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("human_state", 2 * n, self._calc_state,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("human_position", n, self._calc_position,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("phase", 1, self._calc_phase, prerequisites_of_calc=ticket)

    def script(self, context) -> HumanScript:
        return context.get_abstract_parameter(self._script_index).get_value()

    def set_script(self, context, script: HumanScript) -> None:
        """Gives this Context another worker (takes effect at the simulator's initialization)."""
        context.get_mutable_abstract_parameter(self._script_index).set_value(script)

    def positions(self, script: HumanScript, t: float) -> np.ndarray:
        """The script's joint positions at t in the model instance's order (e.g. to place a
        physical mannequin where its script begins)."""
        return self._sample(script, t)[:self._n]

    def _sample(self, script: HumanScript, t: float) -> np.ndarray:
        """[q; v; phase] of the script at time t (positions in the model instance's order)."""
        q, v = script.sample(t)
        return np.concatenate([q[self._order], v[self._order], [script.phase_at(t)]])

    def _update(self, context, discrete_state):
        t = context.get_time()
        touched = self._x(context)[-1]
        if self._reaction is None:
            x = self._sample(self.script(context), t)
        else:
            if np.isnan(touched) and np.max(self._contact.Eval(context)) > \
                    worker_reaction.TOUCH_FORCE:
                touched = t
            tau, direction = worker_reaction.script_time(t, touched, *self._reaction)
            x = self._sample(self.script(context), tau)
            x[self._n:2 * self._n] *= direction
        discrete_state.get_mutable_vector().SetFromVector(np.concatenate([x, [touched]]))

    def touched_at(self, context) -> float:
        """When the worker first felt a contact (s), NaN before (or without a reaction)."""
        return float(self._x(context)[-1])

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _calc_position(self, context, output: BasicVector):
        output.SetFromVector(self._x(context)[:self._n])

    def _calc_state(self, context, output: BasicVector):
        output.SetFromVector(self._x(context)[:2 * self._n])

    def _calc_phase(self, context, output: BasicVector):
        output.SetFromVector(self._x(context)[2 * self._n:2 * self._n + 1])
