"""The first screwing Diagram: the iiwa follows the nominal screwing trajectory, with nobody in the cell.

    nominal_trajectory (q, v) ──▶ iiwa_controller ──▶ plant (iiwa + cell) ──▶ iiwa_state_log
    nominal_acceleration ─────────▶      ▲                   │
                                         └────── state ──────┘
"""

from __future__ import annotations

import dataclasses

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource, VectorLogSink

from hrsf_drake.scenario import Scenario
from hrsf_drake.screwing_path import ScrewingPath
from hrsf_drake.diagrams.robot_station import (
    JointController, RobotPlant, add_joint_controller, add_robot_plant)

STATE_LOG_PERIOD = 0.01


@dataclasses.dataclass
class NominalScrewingDiagram:
    diagram: Diagram
    robot: RobotPlant
    control: JointController
    state_log: VectorLogSink


def build_nominal_screwing_diagram(scenario: Scenario, path: ScrewingPath) -> NominalScrewingDiagram:
    builder = DiagramBuilder()
    robot = add_robot_plant(builder, scenario.robot)
    robot.plant.Finalize()
    control = add_joint_controller(builder, robot, scenario.robot)
    trajectory = path.nominal_trajectory(hold=scenario.simulation.settle_time)
    state_source = builder.AddNamedSystem(
        "nominal_trajectory", TrajectorySource(trajectory, output_derivative_order=1))
    acceleration_source = builder.AddNamedSystem(
        "nominal_acceleration", TrajectorySource(trajectory.derivative(2)))
    builder.Connect(state_source.get_output_port(),
                    control.controller.get_input_port_desired_state())
    builder.Connect(acceleration_source.get_output_port(),
                    control.controller.get_input_port_desired_acceleration())
    state_log = LogVectorOutput(robot.plant.get_state_output_port(robot.model.iiwa), builder,
                                STATE_LOG_PERIOD)
    state_log.set_name("iiwa_state_log")
    diagram = builder.Build()
    diagram.set_name("nominal_screwing")
    return NominalScrewingDiagram(diagram, robot, control, state_log)
