"""SeparationMonitor: each body point's distance to the hull against its protective distance S_p."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake import hull as hull_math
from hrsf_drake import iso13855, ssm
from hrsf_drake.body_slots import NUM_SLOTS
from hrsf_drake.directed_reach import PathCuboids, closest_directions

# The term ports' names and S_p.
TERMS = ssm.TERM_NAMES + ("s_p",)


def _per_slot(name: str, value) -> tuple[float, ...]:
    values = (float(value),) * NUM_SLOTS if np.ndim(value) == 0 else tuple(float(v) for v in value)
    if len(values) != NUM_SLOTS:
        raise ValueError(f"{name} needs one value or {NUM_SLOTS} (one per slot), got "
                         f"{len(values)}")
    return values


@dataclasses.dataclass(frozen=True)
class SsmParameters:
    """What S_p needs about a method and the robot (see hrsf_drake.ssm), per slot where the term
    depends on the region (a single value: every slot; `hrsf_drake.diagrams.ssm_terms` computes
    them)."""

    latency: float  # s, T_lat: the system's worst-case reaction latency, for S_h
    stopping_time: float | tuple[float, ...]  # s, T_s per slot (time to get below z_dot_max)
    robot_latency: float  # s, the robot's reaction (T_r + t_Adj + control periods), for S_r
    robot_speed: float  # m/s, v_r (the robot's full speed unless monitored)
    intrusion: float  # m, C
    # m: Z_d per slot (13 values), or per-axis bounds (3) whose norm is every slot's Z_d.
    human_uncertainty: tuple[float, ...]
    robot_uncertainty: tuple[float, float, float]  # m, per-axis bounds for Z_r
    stopping_distance: float | tuple[float, ...] = 0.0  # m, S_s per slot

    def __post_init__(self):
        object.__setattr__(self, "stopping_time", _per_slot("stopping_time", self.stopping_time))
        object.__setattr__(self, "stopping_distance",
                           _per_slot("stopping_distance", self.stopping_distance))
        z_d = tuple(self.human_uncertainty)
        if len(z_d) == 3:
            z_d = (ssm.position_uncertainty(z_d),) * NUM_SLOTS
        object.__setattr__(self, "human_uncertainty", _per_slot("human_uncertainty", z_d))

    def slot_terms(self, separation: float, slot: int) -> ssm.ProtectiveDistance:
        return ssm.protective_distance(
            latency=self.latency, robot_latency=self.robot_latency, robot_speed=self.robot_speed,
            stopping_time=self.stopping_time[slot],
            stopping_distance=self.stopping_distance[slot], intrusion=self.intrusion,
            human_uncertainty=self.human_uncertainty[slot],
            robot_uncertainty=self.robot_uncertainty, separation=separation)

    def terms(self, separation: float, slot: int | None = None) -> ssm.ProtectiveDistance:
        """The terms of `slot`, or of the slot with the largest S_p (None)."""
        if slot is not None:
            return self.slot_terms(separation, slot)
        return max((self.slot_terms(separation, i) for i in range(NUM_SLOTS)),
                   key=lambda terms: terms.total)


class SeparationMonitor(LeafSystem):
    """Speed and separation monitoring (ISO/TS 15066 5.5.4) for every body point.

    .. pydrake_system::

        name: SeparationMonitor
        input_ports:
        - body_points
        - hull
        - capsules
        output_ports:
        - separation
        - protective_distance
        - s_h
        - s_r
        - s_s
        - c
        - z_d
        - z_r
        - violation
        - min_separation

    Vector outputs have one entry per slot: the twelve body regions (BodyRegion order), then the
    whole body (`hrsf_drake.body_slots`).
    - ``body_points`` (abstract): the perception's `PerceptionOutput` (or None).
    - ``hull`` (6): the protective cuboid; ``capsules`` (abstract): the per-link capsules. Which one
      is used is `hull_type`; the other input may stay unconnected.
    - ``separation``: the distance (m) of the slot's point to the hull, zero inside it, the smallest
      if the slot has several points; +inf for a slot without a point; NaN everywhere when the frame
      is missing or not to be trusted (`PerceptionOutput.problem`).
    - ``protective_distance``: S_p = S_h + S_r + S_s + C + Z_d + Z_r for the slot, with each term on
      its own port. S_h uses 2.0 m/s for a slot closer than 0.5 m, else 1.6 m/s (ISO 13855); S_h
      (through T_s), S_s and Z_d are the slot's own (its region's z_dot_max and error).
    - ``violation``: 1 where separation < S_p or is NaN, else 0.
    - ``min_separation`` (1): the smallest separation (NaN for an untrusted frame, +inf with nobody).

    With `directed` (the path's cuboids, `hrsf_drake.directed_reach`; cuboid hull only) S_r and S_s
    are each point's own: the robot's travel towards it within its reaction (`robot_latency`) and
    within its reaction and braking (+ T_s), bounded from the path from ``path_state``'s s on (the
    time scaler's [s, s_dot, ...]), and never more than the undirected terms. A slot's separation
    and terms are then those of its point with the least margin d - S_p (not always the nearest).
    """

    def __init__(self, parameters: SsmParameters, *, hull_type: str = "cuboid",
                 term_factors: dict[str, float] | None = None,
                 directed: PathCuboids | None = None):
        super().__init__()
        if hull_type not in ("cuboid", "capsules"):
            raise ValueError(f"hull_type must be 'cuboid' or 'capsules', got {hull_type!r}")
        if directed is not None and hull_type != "cuboid":
            raise ValueError("directed S_r and S_s need the cuboid hull")
        self._parameters = parameters
        self._hull_type = hull_type
        self._directed = directed
        # Per slot, the reaction and the reaction plus braking (s) of the directed travel.
        self._windows = np.array([[parameters.robot_latency,
                                   parameters.robot_latency + parameters.stopping_time[i]]
                                  for i in range(NUM_SLOTS)])
        # Per slot, S_h takes one of two values (hand/arm speed within 0.5 m, walking speed beyond).
        self._near = {name: np.array([getattr(parameters.slot_terms(0.0, i), name)
                                      for i in range(NUM_SLOTS)]) for name in TERMS}
        self._far = {name: np.array([getattr(parameters.slot_terms(math.inf, i), name)
                                     for i in range(NUM_SLOTS)]) for name in TERMS}
        # Only for mutation tests (hrsf_drake/mutations.py): S_p with some terms scaled.
        for name, factor in (term_factors or {}).items():
            if name not in ssm.TERM_NAMES:
                raise ValueError(f"term_factors: unknown S_p term {name!r}")
            for table in (self._near, self._far):
                table[name] = table[name] * factor
        for table in (self._near, self._far):
            table["s_p"] = sum(table[name] for name in ssm.TERM_NAMES)
        self._points_port = self.DeclareAbstractInputPort("body_points", AbstractValue.Make(None))
        self._hull_port = self.DeclareVectorInputPort("hull", hull_math.CUBOID_SIZE)
        self._capsules_port = self.DeclareAbstractInputPort("capsules", AbstractValue.Make(None))
        used = self._hull_port if hull_type == "cuboid" else self._capsules_port
        tickets = {self._points_port.ticket(), used.ticket()}
        if directed is not None:
            self._path_port = self.DeclareVectorInputPort("path_state", 4)
            tickets.add(self._path_port.ticket())
        # Per slot: [separation, S_r, S_s] (the terms NaN where the undirected ones hold).
        self._separation_cache = self.DeclareCacheEntry(
            "separations",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros((3, NUM_SLOTS))),
                          calc=lambda context, value: value.set_value(
                              self._compute_separations(context))),
            tickets)
        inputs = {self._separation_cache.ticket()}
        for name, calc in (("separation", self._calc_separation),
                           ("protective_distance", self._calc_protective),
                           ("s_h", self._term_calc("s_h")), ("s_r", self._term_calc("s_r")),
                           ("s_s", self._term_calc("s_s")), ("c", self._term_calc("c")),
                           ("z_d", self._term_calc("z_d")), ("z_r", self._term_calc("z_r")),
                           ("violation", self._calc_violation)):
            self.DeclareVectorOutputPort(name, NUM_SLOTS, calc, prerequisites_of_calc=inputs)
        self.DeclareVectorOutputPort("min_separation", 1, self._calc_min_separation,
                                     prerequisites_of_calc=inputs)

    @property
    def parameters(self) -> SsmParameters:
        return self._parameters

    def separations(self, context) -> np.ndarray:
        """The separation output's value (see the class docstring)."""
        return self._separation_cache.Eval(context)[0]

    def _compute_separations(self, context) -> np.ndarray:
        output = self._points_port.Eval(context)
        result = np.full((3, NUM_SLOTS), np.nan)
        if output is None or output.problem() is not None:
            return result
        result[0] = np.inf
        if not output.points:
            return result
        points, slots = output.point_slots
        if self._hull_type == "cuboid":
            hull = self._hull_port.Eval(context)
            distances = hull_math.distance_to_cuboid(points, hull)
        else:
            p_A, p_B, radii = self._capsules_port.Eval(context)
            distances = hull_math.distance_to_capsules(points, p_A, p_B, radii)
        if self._directed is None:
            np.minimum.at(result[0], slots, distances)
            return result
        return self._directed_slots(context, points, slots, distances, hull)

    def _directed_slots(self, context, points, slots, distances, hull) -> np.ndarray:
        """Per slot [separation, S_r, S_s] of its point with the least margin, S_r and S_s directed
        where the point is outside the hull and inside its undirected S_p (elsewhere the undirected
        terms: inside the hull there is no direction, and beyond S_p no term matters)."""
        near = distances < iso13855.HAND_ARM_DISTANCE
        s_r, s_s, s_p = (np.where(near, self._near[name][slots], self._far[name][slots])
                         for name in ("s_r", "s_s", "s_p"))
        u, outside = closest_directions(points, hull)
        todo = np.flatnonzero(outside & (distances < s_p))
        if len(todo):
            s_now = float(self._path_port.Eval(context)[0])
            travel = self._directed.travel(u[todo], hull, s_now, self._windows[slots[todo]])
            reaction = np.minimum(travel[:, 0], s_r[todo])
            braking = np.maximum(np.minimum(travel[:, 1], s_r[todo] + s_s[todo]) - reaction, 0.0)
            s_p[todo] += reaction + braking - s_r[todo] - s_s[todo]
            s_r[todo], s_s[todo] = reaction, braking
        result = np.full((3, NUM_SLOTS), np.nan)
        result[0] = np.inf
        margin = distances - s_p
        order = np.lexsort((-margin, slots))  # per slot, the least margin last
        last = np.r_[slots[order][1:] != slots[order][:-1], True]
        chosen = order[last]
        result[:, slots[chosen]] = np.vstack([distances[chosen], s_r[chosen], s_s[chosen]])
        return result

    def terms(self, separation: np.ndarray) -> dict[str, np.ndarray]:
        """Each S_p term per slot, for the given separations (NaN counts as near)."""
        return {name: self._term(separation, name) for name in TERMS}

    def _term(self, separation: np.ndarray, name: str, directed=None) -> np.ndarray:
        """One entry of `terms` (a port computes only its own); `directed`: the cache's value,
        whose S_r and S_s replace the undirected ones where they are finite."""
        near = ~(separation >= iso13855.HAND_ARM_DISTANCE)
        value = np.where(near, self._near[name], self._far[name])
        if directed is None or name not in ("s_r", "s_s", "s_p"):
            return value
        if name == "s_p":
            return value + sum(self._term(separation, term, directed) - self._term(separation, term)
                               for term in ("s_r", "s_s"))
        own = directed[1 if name == "s_r" else 2]
        return np.where(np.isfinite(own), own, value)

    def _slot_term(self, context, name: str) -> np.ndarray:
        cached = self._separation_cache.Eval(context)
        return self._term(cached[0], name, cached if self._directed is not None else None)

    def _calc_separation(self, context, output: BasicVector):
        output.SetFromVector(self.separations(context))

    def _calc_protective(self, context, output: BasicVector):
        output.SetFromVector(self._slot_term(context, "s_p"))

    def _term_calc(self, name: str):
        def calc(context, output: BasicVector):
            output.SetFromVector(self._slot_term(context, name))
        return calc

    def _calc_violation(self, context, output: BasicVector):
        d = self.separations(context)
        s_p = self._slot_term(context, "s_p")
        output.SetFromVector(np.where(np.isnan(d) | (d < s_p), 1.0, 0.0))

    def _calc_min_separation(self, context, output: BasicVector):
        d = self.separations(context)
        output.SetFromVector([np.nan if np.isnan(d).any() else d.min()])
