"""ProtectiveHull: the robot's protective hull P_q^R from its kinematics at the measured q."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hrsf_drake import hull as hull_math
from hrsf_drake.cell_model import RobotModel
from hrsf_drake.path_speed import RobotKinematics
from hrsf_drake.robot_geometry import RobotSpheres
from hrsf_drake.systems.plant_context_cache import declare_positions_cache


class ProtectiveHull(LeafSystem):
    """The protective hull around every robot link and the tool.

    .. pydrake_system::

        name: ProtectiveHull
        input_ports:
        - robot_position
        output_ports:
        - hull
        - capsules

    - ``robot_position`` (n): the measured joint positions q.
    - ``hull`` (6): the paper's cuboid P_q^R = (x_min, x_max, y_min, y_max, z_min, z_max) in W
      enclosing every robot link and the tool, grown by `margin` (m).
    - ``capsules`` (abstract): the tighter per-link option, a tuple (p_A, p_B, radius) of arrays
      (K x 3, K x 3, K), each link's enclosing capsule grown by `margin`.

    Both enclose the robot's bounding spheres (`robot_geometry`), placed by forward kinematics of the
    robot model at q. The model's Context lives in a cache entry whose only prerequisite is the
    ``robot_position`` input, so the kinematics is computed once per new q, whoever asks.
    """

    def __init__(self, robot: RobotModel, spheres: RobotSpheres, *, margin: float = 0.0):
        super().__init__()
        if not margin >= 0:
            raise ValueError(f"hull margin must be >= 0 m, got {margin}")
        self._plant = robot.plant
        self._instance = robot.model.robot
        self._spheres = spheres
        self._kinematics = RobotKinematics(robot.plant, spheres)
        self._margin = margin
        n = self._plant.num_positions(self._instance)
        self._q_port = self.DeclareVectorInputPort("robot_position", n)
        self._context = declare_positions_cache(self, self._plant, self._instance, self._q_port)
        self._poses = self.DeclareCacheEntry(
            "link_poses",
            ValueProducer(allocate=lambda: AbstractValue.Make((np.zeros((0, 3, 3)),
                                                               np.zeros((0, 3)))),
                          calc=self._calc_poses),
            {self._q_port.ticket()})
        poses_ticket = {self._poses.ticket()}
        self.DeclareVectorOutputPort("hull", hull_math.CUBOID_SIZE, self._calc_hull,
                                     prerequisites_of_calc=poses_ticket)
        self.DeclareAbstractOutputPort(
            "capsules", lambda: AbstractValue.Make((np.zeros((0, 3)), np.zeros((0, 3)),
                                                    np.zeros(0))),
            self._calc_capsules, prerequisites_of_calc=poses_ticket)

    @property
    def margin(self) -> float:
        return self._margin

    def _calc_poses(self, context, value):
        plant_context = self._context.Eval(context).context
        value.set_value(self._kinematics.poses(plant_context))

    def _calc_hull(self, context, output: BasicVector):
        R_WB, p_WB = self._poses.Eval(context)
        centers = self._spheres.centers_W(R_WB, p_WB)
        output.SetFromVector(hull_math.cuboid_from_spheres(centers, self._spheres.radii,
                                                           self._margin))

    def _calc_capsules(self, context, output):
        R_WB, p_WB = self._poses.Eval(context)
        p_A, p_B, radii = self._spheres.link_capsules(R_WB, p_WB)
        output.set_value((p_A, p_B, radii + self._margin))
