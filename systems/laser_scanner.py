"""LaserScanner: the safety laser scanner baseline, sensing whatever crosses its scan plane."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Role
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from hrsf_drake.laser_scanner import ScannerGeometry, intrusions, nearest_hits
from hrsf_drake.mannequin import MannequinModel
from hrsf_drake.scene_geometry import body_geometries
from hrsf_drake.systems.plant_context_cache import declare_positions_cache


class LaserScanner(LeafSystem):
    """A SICK S30A-like 2D safety laser scanner that slows the robot while its field is intruded.

    .. pydrake_system::

        name: LaserScanner
        input_ports:
        - human_position
        output_ports:
        - speed_cap
        - intrusion
        - intruding_beams

    - ``human_position`` (n): the mannequin's joint positions (its model instance's order; with
      several workers, `MannequinModel.instances`, theirs one after the other): the scanner sees
      their true geometry where it crosses the scan plane.
    - ``speed_cap`` (1): `full_speed` while the field is free, else `restrictive_speed` (m/s), as the
      scanner's safety outputs switch the robot's safe speed.
    - ``intrusion`` (1): 1 while the (response-delayed) field is intruded.
    - ``intruding_beams`` (1): the number of beams that saw the intrusion.

    Every `scan_period` a scan casts all beams against the mannequin's shapes (and the cell's static
    obstacles, `ScannerGeometry.static_range`, which shadow what lies behind them). A scan's result
    reaches the outputs `response_time` after the scan (its multiple sampling), so an object that
    enters the field is reported at worst `response_time` later. Until the first scans have gone
    through, the field counts as intruded (fail safe).

    Restart interlock (with `exit_margin`): a field that clears while its last intrusion lay deeper
    than `exit_margin` inside the field's outer edge stays intruded, as a person who disappears from
    the scan plane inside the field (sitting or crouching with the legs out of the plane, shadowed by
    the table) is still there; it clears only after an intrusion seen at the edge (the person walked
    out) or with nobody seen since. Without it, a seated worker beside the robot gets full speed.
    """

    def __init__(self, geometry: ScannerGeometry, mannequin: MannequinModel, *,
                 scan_period: float, response_time: float, full_speed: float,
                 restrictive_speed: float, exit_margin: float | None = None):
        super().__init__()
        if not scan_period > 0 or response_time < scan_period:
            raise ValueError(f"need 0 < scan_period <= response_time, got {scan_period}, "
                             f"{response_time}")
        self._geometry = geometry
        self._plant = mannequin.plant
        self._instance = mannequin.instance
        self._full = full_speed
        self._restrictive = restrictive_speed
        self._samples = max(1, int(round(response_time / scan_period)))
        if exit_margin is not None and not exit_margin >= 0:
            raise ValueError(f"exit_margin must be >= 0 m or None, got {exit_margin}")
        self._exit_margin = exit_margin
        inspector = mannequin.scene_graph.model_inspector()
        self._shapes = []  # (body index, shape, X_BG)
        instances = mannequin.instances  # every worker's shapes
        for instance in instances:
            for body_index, geometry_ids in body_geometries(self._plant, inspector, instance,
                                                            Role.kProximity):
                self._shapes += [(int(body_index), inspector.GetShape(geometry_id),
                                  inspector.GetPoseInFrame(geometry_id))
                                 for geometry_id in geometry_ids]
        n = sum(self._plant.num_positions(i) for i in instances)
        self._q_port = self.DeclareVectorInputPort("human_position", n)
        self._plant_context = declare_positions_cache(self, self._plant, instances,
                                                      self._q_port)
        # State: the last `samples` scans' results [intruded, beams], newest first; then the latch
        # (1 while the last intrusion lay deep inside the field).
        self._state = self.DeclareDiscreteState(np.append(np.tile([1.0, 0.0], self._samples), 0.0))
        self.DeclarePeriodicDiscreteUpdateEvent(scan_period, 0.0, self._scan)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("speed_cap", 1, self._calc_cap, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("intrusion", 1, self._calc_intrusion,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("intruding_beams", 1, self._calc_beams,
                                     prerequisites_of_calc=ticket)

    @property
    def geometry(self) -> ScannerGeometry:
        return self._geometry

    def scan(self, context) -> np.ndarray:
        """Per beam, True where the mannequin (at the input's joint positions) intrudes the field."""
        return intrusions(self._geometry, self._human_range(context))

    def _human_range(self, context) -> np.ndarray:
        plant_context = self._plant_context.Eval(context).context
        shapes = []
        for body, shape, X_BG in self._shapes:
            X_WB = self._plant.EvalBodyPoseInWorld(plant_context,
                                                   self._plant.get_body(BodyIndex(body)))
            shapes.append((shape, X_WB.multiply(X_BG)))
        return nearest_hits(self._geometry.origin_W, self._geometry.directions_W, shapes)

    def _scan(self, context, discrete_state):
        human_range = self._human_range(context)
        beams = intrusions(self._geometry, human_range)
        values = context.get_discrete_state(self._state).CopyToVector()
        history, latched = values[:-1].reshape(-1, 2), values[-1] > 0.5
        if self._exit_margin is not None:
            if beams.any():  # latched while any part of the intrusion is deep inside the field
                latched = bool(np.any(human_range[beams] <
                                      self._geometry.field[beams] - self._exit_margin))
        else:
            latched = False
        intruded = beams.any() or latched
        newest = np.array([[1.0 if intruded else 0.0, float(beams.sum())]])
        history = np.vstack([newest, history[:-1]])
        discrete_state.get_mutable_vector().SetFromVector(
            np.append(history.ravel(), 1.0 if latched else 0.0))

    def _delayed(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).CopyToVector()[:-1].reshape(-1, 2)[-1]

    def _calc_cap(self, context, output: BasicVector):
        intruded = self._delayed(context)[0] > 0.5
        output.SetFromVector([self._restrictive if intruded else self._full])

    def _calc_intrusion(self, context, output: BasicVector):
        output.SetFromVector([self._delayed(context)[0]])

    def _calc_beams(self, context, output: BasicVector):
        output.SetFromVector([self._delayed(context)[1]])
