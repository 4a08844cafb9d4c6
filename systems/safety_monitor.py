"""SafetyMonitor: ground truth beside the loop, counting every moment a body region was endangered."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.framework import BasicVector, LeafSystem

from hrsf_drake import iso13855
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.speed_presets import SpeedPreset
from hrsf_drake.systems.plant_context_cache import declare_positions_cache
from hrsf_drake.systems.judge_recorder import SAMPLE_SIZE
from hrsf_drake.systems.region_distances import REGIONS, RegionDistanceSearch


@dataclasses.dataclass(frozen=True)
class DangerModel:
    """When a region counts as endangered, from the safety logic's own promise.

    S_p is built so that a person detected at S_p cannot reach the robot before it has slowed down.
    With perfect knowledge, that promise holds for a region within `distance_near` (closer than
    0.5 m) or `distance_far` of the robot's true geometry (S_p without the perception terms Z_d and
    C) once `reaction_time` (the latency and braking that S_h covers) has passed since the region
    came that close.
    """

    distance_near: float  # m, for regions closer than 0.5 m (hand/arm speed in S_h)
    distance_far: float  # m
    reaction_time: float  # s

    def distance(self, separation: np.ndarray) -> np.ndarray:
        return np.where(separation < iso13855.HAND_ARM_DISTANCE, self.distance_near,
                        self.distance_far)


@dataclasses.dataclass
class RegionCounts:
    violations: int = 0  # intervals endangered past the reaction time while too fast
    violation_time: float = 0.0  # s
    contacts: int = 0  # intervals in contact (true distance <= 0)
    unsafe_contacts: int = 0  # contact intervals during which the robot was too fast
    min_distance: float = math.inf  # m, smallest true distance seen
    max_speed_ratio_endangered: float = 0.0  # largest robot speed / z_dot_max while endangered


@dataclasses.dataclass
class MonitorState:
    counts: dict[str, RegionCounts]
    endangered_since: dict[str, float]  # NaN when not endangered
    violating: dict[str, bool]
    in_contact: dict[str, bool]
    unsafe: dict[str, bool]  # the current (or last) contact interval was unsafe
    distances: np.ndarray  # (12,) the latest true distances (m)
    robot_speed: float = 0.0  # m/s, the latest largest point speed
    samples: int = 0

    def __deepcopy__(self, memo):
        # Copy-on-write: an update builds a new state and never changes an old one.
        return self

    def totals(self) -> dict[str, float]:
        c = self.counts.values()
        return {"violations": sum(x.violations for x in c),
                "violation_time": sum(x.violation_time for x in c),
                "contacts": sum(x.contacts for x in c),
                "unsafe_contacts": sum(x.unsafe_contacts for x in c)}


def _initial_state() -> MonitorState:
    names = [r.value for r in REGIONS]
    return MonitorState(
        counts={n: RegionCounts() for n in names},
        endangered_since={n: math.nan for n in names},
        violating={n: False for n in names}, in_contact={n: False for n in names},
        unsafe={n: False for n in names}, distances=np.full(len(REGIONS), np.inf))


class SafetyMonitor(LeafSystem):
    """Watches the true scene and counts what the safety logic should have prevented.

    .. pydrake_system::

        name: SafetyMonitor
        input_ports:
        - query_object
        - robot_state
        - judge_sample (optional)
        output_ports:
        - report
        - true_distance
        - robot_speed
        - violating

    - ``query_object`` (abstract): the SceneGraph's QueryObject (true geometry of robot and human).
    - ``robot_state`` (14): the robot's true [q; v].
    - ``judge_sample`` (37, optional): a JudgeRecorder's output on the same geometries, pair distance
      and spheres; where connected, its [v, d_1..d_12] now are taken instead of searching the scene
      again (the same numbers: the recorder's sample is computed from the scene now).
    - ``report`` (abstract): the `MonitorState` (counts per region, see `RegionCounts`).
    - ``true_distance`` (12): per region, the true distance (m) between its geometry and the
      robot's (negative in penetration).
    - ``robot_speed`` (1): the robot's largest point speed (m/s), over its bounding spheres.
    - ``violating`` (12): 1 while a region is in violation.

    Never feeds the loop. Every `period` it measures, per region, the signed distance of its
    geometries to every robot geometry (pairs further apart than `pair_distance` by their bounding
    spheres are skipped) and the robot's true largest point speed. A region is endangered while it
    is within the `DangerModel` distance; a violation is an interval in which it has been endangered
    for longer than the reaction time while the robot moves faster than that region's z_dot_max
    (by more than `speed_tolerance`). Every contact interval is counted, and those during which
    the robot was too fast are unsafe contacts.
    """

    def __init__(self, *, robot_model, spheres, robot_geometries, human_geometries: dict,
                 geometry_bounds: dict, preset: SpeedPreset, danger: DangerModel, period: float,
                 speed_tolerance: float, pair_distance: float):
        super().__init__()
        self._robot_plant = robot_model.plant
        self._kinematics = RobotKinematics(robot_model.plant, spheres)
        self._search = RegionDistanceSearch(
            robot_geometries=robot_geometries, human_geometries=human_geometries,
            geometry_bounds=geometry_bounds, pair_distance=pair_distance)
        self._z_max = np.array([preset.speed(r) for r in REGIONS])
        self._danger = danger
        self._period = period
        self._tolerance = speed_tolerance
        self._query_port = self.DeclareAbstractInputPort("query_object",
                                                         AbstractValue.Make(QueryObject()))
        n = robot_model.plant.num_positions(robot_model.model.robot)
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._sample_port = self.DeclareVectorInputPort("judge_sample", SAMPLE_SIZE)
        self._robot_context = declare_positions_cache(
            self, robot_model.plant, robot_model.model.robot, self._state_port, state_port=True)
        self._index = self.DeclareAbstractState(AbstractValue.Make(_initial_state()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._index)}
        self.DeclareAbstractOutputPort("report", lambda: AbstractValue.Make(_initial_state()),
                                       self._calc_report, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("true_distance", len(REGIONS), self._calc_distance,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("robot_speed", 1, self._calc_speed,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("violating", len(REGIONS), self._calc_violating,
                                     prerequisites_of_calc=ticket)

    def true_distances(self, context) -> np.ndarray:
        """Per region, the smallest signed distance (m) of its geometries to the robot's (see
        `RegionDistanceSearch`), from the ``judge_sample`` input where it is connected."""
        if self._sample_port.HasValue(context):
            return np.array(self._sample_port.Eval(context)[1:1 + len(REGIONS)])
        return self._search.search(self._query_port.Eval(context)).distances

    def robot_speed(self, context) -> float:
        if self._sample_port.HasValue(context):
            return float(self._sample_port.Eval(context)[0])
        return self._kinematics.max_point_speed(self._robot_context.Eval(context).context)

    def _update(self, context, state):
        old = context.get_abstract_state(self._index).get_value()
        new = MonitorState(
            counts={k: dataclasses.replace(v) for k, v in old.counts.items()},
            endangered_since=dict(old.endangered_since), violating=dict(old.violating),
            in_contact=dict(old.in_contact), unsafe=dict(old.unsafe),
            distances=old.distances, robot_speed=old.robot_speed, samples=old.samples + 1)
        t = context.get_time()
        distances = self.true_distances(context)
        speed = self.robot_speed(context)
        danger = self._danger.distance(distances)
        for i, region in enumerate(REGIONS):
            name = region.value
            counts = new.counts[name]
            counts.min_distance = min(counts.min_distance, float(distances[i]))
            too_fast = speed > self._z_max[i] * (1.0 + self._tolerance)
            endangered = distances[i] < danger[i]
            if endangered:
                if math.isnan(new.endangered_since[name]):
                    new.endangered_since[name] = t
                counts.max_speed_ratio_endangered = max(counts.max_speed_ratio_endangered,
                                                        speed / self._z_max[i])
            else:
                new.endangered_since[name] = math.nan
            overdue = endangered and t - new.endangered_since[name] >= (
                self._danger.reaction_time - 1e-9)
            violating = overdue and too_fast
            if violating and not new.violating[name]:
                counts.violations += 1
            if violating:
                counts.violation_time += self._period
            new.violating[name] = violating
            contact = distances[i] <= 0.0
            if contact and not new.in_contact[name]:
                counts.contacts += 1
                new.unsafe[name] = False
            # A contact interval counts as unsafe once, if the robot was too fast at any sample.
            if contact and too_fast and not new.unsafe[name]:
                counts.unsafe_contacts += 1
                new.unsafe[name] = True
            new.in_contact[name] = contact
        new.distances = distances
        new.robot_speed = speed
        state.get_mutable_abstract_state(self._index).set_value(new)

    def _report(self, context) -> MonitorState:
        return context.get_abstract_state(self._index).get_value()

    def _calc_report(self, context, output):
        output.set_value(self._report(context))

    def _calc_distance(self, context, output: BasicVector):
        output.SetFromVector(self._report(context).distances)

    def _calc_speed(self, context, output: BasicVector):
        output.SetFromVector([self._report(context).robot_speed])

    def _calc_violating(self, context, output: BasicVector):
        report = self._report(context)
        output.SetFromVector([1.0 if report.violating[r.value] else 0.0 for r in REGIONS])
