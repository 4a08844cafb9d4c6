"""Builders of the robot side of the cell: the plant with the scenario's robot in its cell, and the
joint controller."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder

from hrsf_drake.cell_model import CellModel, add_robot_and_cell, make_control_plant
from hrsf_drake.cell_config import CellConfig
from hrsf_drake.scenario import RobotConfig


@dataclasses.dataclass
class RobotPlant:
    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: CellModel


def add_robot_plant(builder: DiagramBuilder, robot: RobotConfig,
                    cell: CellConfig | None = None) -> RobotPlant:
    """A discrete MultibodyPlant (time step from `robot`) with its SceneGraph, holding the cell (with
    the guards of `cell`, None: the default cell's) and the robot `robot.model`. The plant is not
    finalized, so that more models (the worker) can still be added."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=robot.time_step)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    return RobotPlant(plant, scene_graph, add_robot_and_cell(plant, cell, robot.spec))


@dataclasses.dataclass
class JointController:
    controller: InverseDynamicsController
    # The controller's own model of the robot (kept alive here: the controller holds a reference).
    control_plant: MultibodyPlant


def add_joint_controller(builder: DiagramBuilder, robot_plant: RobotPlant,
                         robot: RobotConfig) -> JointController:
    """An InverseDynamicsController with reference acceleration on a separate plant of the same model,
    its state input and actuation output connected to the (finalized) simulation plant's robot.

    Its `desired_state` and `desired_acceleration` inputs are left for the caller to connect.
    """
    plant, instance = robot_plant.plant, robot_plant.model.robot
    control_plant, _ = make_control_plant(robot.time_step, robot_plant.model.spec)
    n = control_plant.num_positions()
    controller = builder.AddNamedSystem("iiwa_controller", InverseDynamicsController(
        control_plant, kp=np.full(n, robot.kp), ki=np.full(n, robot.ki), kd=np.full(n, robot.kd),
        has_reference_acceleration=True))
    builder.Connect(plant.get_state_output_port(instance),
                    controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_control(), plant.get_actuation_input_port(instance))
    return JointController(controller, control_plant)
