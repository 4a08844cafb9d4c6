"""The first screwing Diagram: the iiwa follows the nominal screwing trajectory, with nobody in the cell.

    nominal_trajectory (q, v) ──▶ iiwa_controller ──▶ plant (iiwa + cell) ──▶ iiwa_state_log
    nominal_acceleration ─────────▶      ▲                   │
                                         └────── state ──────┘
"""

from __future__ import annotations

import dataclasses

import time

import numpy as np
from pydrake.systems.analysis import Simulator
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
                    control.desired_state)
    builder.Connect(acceleration_source.get_output_port(),
                    control.desired_acceleration)
    state_log = LogVectorOutput(robot.plant.get_state_output_port(robot.model.robot), builder,
                                STATE_LOG_PERIOD)
    state_log.set_name("iiwa_state_log")
    diagram = builder.Build()
    diagram.set_name("nominal_screwing")
    return NominalScrewingDiagram(diagram, robot, control, state_log)


@dataclasses.dataclass
class NominalRun:
    times: np.ndarray
    q: np.ndarray  # 7 x N joint positions
    wall_time: float  # s spent in AdvanceTo


def simulate_nominal(scenario: Scenario, path: ScrewingPath, end_time: float) -> NominalRun:
    """Runs the nominal Diagram from home to `end_time` (s) and returns the logged joints."""
    parts = build_nominal_screwing_diagram(scenario, path)
    simulator = Simulator(parts.diagram)
    context = simulator.get_mutable_context()
    plant = parts.robot.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), parts.robot.model.robot,
                       path.home)
    simulator.set_target_realtime_rate(scenario.simulation.target_realtime_rate)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(end_time)
    wall = time.perf_counter() - start
    log = parts.state_log.FindLog(context)
    n = plant.num_positions(parts.robot.model.robot)
    return NominalRun(log.sample_times().copy(), log.data()[:n].copy(), wall)
