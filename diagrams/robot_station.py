"""Builders of the robot side of the cell: the plant with the scenario's robot in its cell, and the
joint controller."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.controllers import InverseDynamics, InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort
from pydrake.systems.primitives import Adder, Gain, MatrixGain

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
    controller: Diagram  # an InverseDynamicsController, or its PD form (`_PdInverseDynamics`)
    # The controller's own model of the robot (kept alive here: the controller holds a reference).
    control_plant: MultibodyPlant

    @property
    def desired_state(self) -> InputPort:
        return self.controller.GetInputPort("desired_state")

    @property
    def desired_acceleration(self) -> InputPort:
        return self.controller.GetInputPort("desired_acceleration")


class _PdInverseDynamics(Diagram):
    """Drake's InverseDynamicsController with reference acceleration and ki = 0, from C++
    primitives and without its PID's integral state: vd = vd_ref + kp (q_d - q) + kd (v_d - v),
    then inverse dynamics and B⁻¹ (drake: inverse_dynamics_controller.cc, pid_controller.cc). Its
    outputs are those of the controller bit for bit (x_d + (-x) is x_d - x; the zero gains add
    exact zeros); without a continuous state the simulator integrates nothing between events."""

    def __init__(self, control_plant: MultibodyPlant, kp: np.ndarray, kd: np.ndarray):
        super().__init__()
        n = len(kp)
        B = control_plant.MakeActuationMatrix()
        if not (np.isin(B, (0.0, 1.0)).all() and (B.sum(axis=0) == 1).all()
                and (B.sum(axis=1) == 1).all()):
            raise ValueError("the PD controller needs one actuator per joint (B a permutation)")
        builder = DiagramBuilder()
        negate = builder.AddNamedSystem("-x", Gain(-1.0, 2 * n))
        error = builder.AddNamedSystem("x_d - x", Adder(2, 2 * n))
        gains = builder.AddNamedSystem("kp kd", MatrixGain(np.hstack([np.diag(kp), np.diag(kd)])))
        accel = builder.AddNamedSystem("+", Adder(2, n))
        inverse_dynamics = builder.AddNamedSystem("InverseDynamics", InverseDynamics(
            control_plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics))
        b_inv = builder.AddNamedSystem("B⁻¹", MatrixGain(B.T))  # a permutation's inverse
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(error.get_output_port(), gains.get_input_port())
        builder.Connect(gains.get_output_port(), accel.get_input_port(0))
        builder.Connect(accel.get_output_port(),
                        inverse_dynamics.get_input_port_desired_acceleration())
        builder.Connect(inverse_dynamics.get_output_port_generalized_force(),
                        b_inv.get_input_port())
        state = builder.ExportInput(negate.get_input_port(), "estimated_state")
        builder.ConnectInput(state, inverse_dynamics.get_input_port_estimated_state())
        builder.ExportInput(error.get_input_port(0), "desired_state")
        builder.ExportInput(accel.get_input_port(1), "desired_acceleration")
        builder.ExportOutput(b_inv.get_output_port(), "actuation")
        builder.BuildInto(self)
        self._control_plant = control_plant  # inverse dynamics refers to it: alive with us


def add_joint_controller(builder: DiagramBuilder, robot_plant: RobotPlant,
                         robot: RobotConfig) -> JointController:
    """An InverseDynamicsController with reference acceleration on a separate plant of the same model,
    its state input and actuation output connected to the (finalized) simulation plant's robot. With
    ki = 0 (the default) it is the controller's PD form, without the integral state.

    Its `desired_state` and `desired_acceleration` inputs are left for the caller to connect.
    """
    plant, instance = robot_plant.plant, robot_plant.model.robot
    control_plant, _ = make_control_plant(robot.time_step, robot_plant.model.spec)
    n = control_plant.num_positions()
    kp, kd = np.full(n, robot.kp), np.full(n, robot.kd)
    if robot.ki == 0:
        controller = _PdInverseDynamics(control_plant, kp, kd)
    else:
        controller = InverseDynamicsController(control_plant, kp=kp, ki=np.full(n, robot.ki),
                                               kd=kd, has_reference_acceleration=True)
    builder.AddNamedSystem("iiwa_controller", controller)
    builder.Connect(plant.get_state_output_port(instance),
                    controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(instance))
    return JointController(controller, control_plant)
