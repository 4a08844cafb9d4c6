"""JudgeRecorder: the ground truth that the approach-independent judge reads, sampled beside the loop."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.systems.plant_context_cache import declare_positions_cache
from hrsf_drake.systems.region_distances import REGIONS, RegionDistanceSearch

N_REGIONS = len(REGIONS)
# judge_sample = [v, d_1..d_12, r_1..r_12, u_1..u_12].
SAMPLE_SIZE = 1 + 3 * N_REGIONS


class _Tracked(typing.NamedTuple):  # a NamedTuple: one is made per region and sample
    """A region's witness points of the last sample, body-fixed (in their geometry frames) and in
    world then, with the normal from the robot towards the region then."""

    human_id: object
    robot_id: object
    p_ACa: np.ndarray
    p_BCb: np.ndarray
    p_WCa: np.ndarray
    p_WCb: np.ndarray
    nhat_BA_W: np.ndarray


@dataclasses.dataclass(frozen=True)
class RecorderState:
    """The witnesses of the last two updates (the older is the base when the newer is now)."""

    tracked: tuple  # (12,) _Tracked or None, of the latest update
    time: float  # s, of the latest update (NaN before the first)
    previous: tuple
    previous_time: float

    def __deepcopy__(self, memo):
        # Copy-on-write: an update builds a new state and never changes an old one.
        return self


@dataclasses.dataclass(frozen=True)
class _Sample:
    vector: np.ndarray  # (SAMPLE_SIZE,)
    tracked: tuple  # the witnesses found now

    def __deepcopy__(self, memo):
        return self


_NONE = (None,) * N_REGIONS


def _initial_state() -> RecorderState:
    return RecorderState(_NONE, float("nan"), _NONE, float("nan"))


class JudgeRecorder(LeafSystem):
    """Samples, from the true scene, what `hrsf_drake.judge.judge_run` judges after the run.

    .. pydrake_system::

        name: JudgeRecorder
        input_ports:
        - query_object
        - robot_state
        output_ports:
        - judge_sample

    - ``query_object`` (abstract): the SceneGraph's QueryObject (true geometry of robot and human).
    - ``robot_state`` (14): the robot's true [q; v].
    - ``judge_sample`` (37): [v, d_1..d_12, r_1..r_12, u_1..u_12] of the latest sample, per
      region in `BodyRegion` order:

      - v (m/s): the robot's fastest point speed (over its bounding spheres, as the SafetyMonitor).
      - d_i (m): the true signed distance of the region's geometries to the robot's (negative in
        penetration; a lower bound where the region is beyond `pair_distance`).
      - r_i (m/s): the robot's closing speed towards the region: the displacement, over the last
        sample, of the robot's witness point of the previous sample (fixed to its body) along the
        normal nhat_BA_W from the robot towards the region then, divided by the sample's duration.
      - u_i (m/s): the region's own closing speed towards the robot: the same for the region's
        body-fixed witness point, along -nhat_BA_W.

      r_i and u_i are 0 at the first sample and where the previous sample had no exact pair.

    Never feeds the loop, and uses nothing of the safety approach under test. The output is
    computed from the scene now (a cache entry) against the witnesses of the last periodic update
    (every `period`) before now, which its abstract state keeps: log `judge_sample` with
    LogVectorOutput at the same period, and each logged row is the sample of its own time whether
    the logger publishes before or after the update of that time. The state lives in the Context.
    """

    def __init__(self, *, robot_model, spheres, robot_geometries, human_geometries: dict,
                 geometry_bounds: dict, period: float = 0.005, pair_distance: float = 3.0):
        super().__init__()
        if not 0 < period <= 0.005:
            raise ValueError(f"period must be in (0, 0.005] s, got {period}")
        self._kinematics = RobotKinematics(robot_model.plant, spheres)
        self._search = RegionDistanceSearch(
            robot_geometries=robot_geometries, human_geometries=human_geometries,
            geometry_bounds=geometry_bounds, pair_distance=pair_distance)
        self._query_port = self.DeclareAbstractInputPort("query_object",
                                                         AbstractValue.Make(QueryObject()))
        n = robot_model.plant.num_positions(robot_model.model.robot)
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._robot_context = declare_positions_cache(
            self, robot_model.plant, robot_model.model.robot, self._state_port, state_port=True)
        self._index = self.DeclareAbstractState(AbstractValue.Make(_initial_state()))
        self._sample = self.DeclareCacheEntry(
            "sample", ValueProducer(
                allocate=lambda: AbstractValue.Make(_Sample(np.zeros(SAMPLE_SIZE), _NONE)),
                calc=self._calc),
            {self._query_port.ticket(), self._state_port.ticket(),
             self.abstract_state_ticket(self._index), self.time_ticket()})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("judge_sample", SAMPLE_SIZE, self._calc_sample,
                                     prerequisites_of_calc={self._sample.ticket()})

    def _calc(self, context, value):
        """The sample now: the search on the current scene, differenced against the witnesses of
        the last update before now."""
        old = context.get_abstract_state(self._index).get_value()
        query = self._query_port.Eval(context)
        t = context.get_time()
        base, base_time = ((old.tracked, old.time) if not old.time >= t
                           else (old.previous, old.previous_time))
        found = self._search.search(query)
        r = np.zeros(N_REGIONS)
        u = np.zeros(N_REGIONS)
        dt = t - base_time
        known = [i for i, last in enumerate(base) if last is not None]
        if dt > 0 and known:
            last = [base[i] for i in known]
            nhat = np.array([w.nhat_BA_W for w in last])
            p_WCa = found.points_in_world([w.human_id for w in last],
                                          np.array([w.p_ACa for w in last]))
            p_WCb = found.points_in_world([w.robot_id for w in last],
                                          np.array([w.p_BCb for w in last]))
            r[known] = np.sum((p_WCb - np.array([w.p_WCb for w in last])) * nhat, axis=1) / dt
            u[known] = -np.sum((p_WCa - np.array([w.p_WCa for w in last])) * nhat, axis=1) / dt
        tracked: list = [None] * N_REGIONS
        seen = [(i, w) for i, w in enumerate(found.witnesses) if w is not None]
        if seen:
            p_WCa = found.points_in_world([w.human_id for _, w in seen],
                                          np.array([w.p_ACa for _, w in seen]))
            p_WCb = found.points_in_world([w.robot_id for _, w in seen],
                                          np.array([w.p_BCb for _, w in seen]))
            for k, (i, w) in enumerate(seen):
                tracked[i] = _Tracked(w.human_id, w.robot_id, w.p_ACa, w.p_BCb, p_WCa[k],
                                      p_WCb[k], w.nhat_BA_W)
        speed = self._kinematics.max_point_speed(self._robot_context.Eval(context).context)
        value.set_value(_Sample(np.concatenate([[speed], found.distances, r, u]),
                                tuple(tracked)))

    def _update(self, context, state):
        old = context.get_abstract_state(self._index).get_value()
        t = context.get_time()
        if old.time >= t:
            return
        now = self._sample.Eval(context)
        state.get_mutable_abstract_state(self._index).set_value(
            RecorderState(now.tracked, t, old.tracked, old.time))

    def _calc_sample(self, context, output: BasicVector):
        output.SetFromVector(self._sample.Eval(context).vector)
