"""TrajectoryTimeScaler: the cap on every robot point's speed, bounded s_ddot, dwells, the end."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from hrsf_drake.cell_model import make_robot_model
from hrsf_drake.path_speed import RobotKinematics, path_speed_table
from hrsf_drake.robot_geometry import robot_bounding_spheres
from hrsf_drake.scenario import PathConfig, RobotConfig, Scenario
from hrsf_drake.screwing_path import plan_screwing_path
from hrsf_drake.diagrams.robot_station import add_joint_controller, add_robot_plant
from hrsf_drake.systems.trajectory_time_scaler import TrajectoryTimeScaler

A_MAX = 5.0
PERIOD = 0.001


@pytest.fixture(scope="module")
def path_setup():
    config = PathConfig(screws=["screw_2"], dwell=0.3)
    path = plan_screwing_path(config, RobotConfig())
    geometric = path.geometric_path()
    robot = make_robot_model()
    spheres = robot_bounding_spheres(robot.plant, robot.scene_graph.model_inspector(),
                                     robot.model.robot)
    kinematics = RobotKinematics(robot.plant, spheres)
    table = path_speed_table(robot.plant, kinematics, geometric)
    return path, geometric, table, robot, kinematics


def _scaler(path_setup):
    _, geometric, table, _, _ = path_setup
    return TrajectoryTimeScaler(geometric, table, period=PERIOD, max_path_acceleration=A_MAX)


def _step(scaler, context, cap, steps):
    """Advances the scaler's discrete state `steps` times at a fixed cap; returns the path states."""
    scaler.get_input_port().FixValue(context, [cap])
    history = []
    for _ in range(steps):
        update = scaler.EvalUniquePeriodicDiscreteUpdate(context)
        context.get_mutable_discrete_state().SetFrom(update)
        context.SetTime(context.get_time() + PERIOD)
        history.append(scaler.GetOutputPort("path_state").Eval(context).copy())
    return np.array(history)


@pytest.mark.parametrize("cap", [0.05, 0.25, 1.6])
def test_planned_point_speed_never_exceeds_the_cap(path_setup, cap):
    scaler = _scaler(path_setup)
    context = scaler.CreateDefaultContext()
    scaler.get_input_port().FixValue(context, [cap])
    speeds, sdots = [], []
    for _ in range(4000):
        update = scaler.EvalUniquePeriodicDiscreteUpdate(context)
        context.get_mutable_discrete_state().SetFrom(update)
        speeds.append(scaler.GetOutputPort("commanded_speed").Eval(context)[0])
        sdots.append(scaler.GetOutputPort("path_state").Eval(context)[1])
    assert max(speeds) <= cap * (1 + 1e-9)
    # ... and it moves: the largest point reaches the cap where the path allows it.
    assert max(speeds) > 0.9 * min(cap, path_setup[2].g.max())
    # |s_ddot| <= a (a dwell's stop is exempt: the path's velocity is zero there).
    jumps = np.abs(np.diff(sdots))
    moving = (np.array(sdots[1:]) > 0) & (np.array(sdots[:-1]) > 0)
    assert np.all(jumps[moving] <= A_MAX * PERIOD + 1e-12)


def test_a_cap_drop_is_followed_within_the_braking_time(path_setup):
    scaler = _scaler(path_setup)
    context = scaler.CreateDefaultContext()
    _step(scaler, context, 1.6, 600)
    assert scaler.GetOutputPort("commanded_speed").Eval(context)[0] > 0.3
    steps = int(np.ceil(scaler.braking_time / PERIOD))
    _step(scaler, context, 0.05, steps)
    assert scaler.GetOutputPort("commanded_speed").Eval(context)[0] <= 0.05 + 1e-9
    assert scaler.braking_time == pytest.approx(1 / A_MAX)


@pytest.mark.parametrize("cap", [np.nan, -1.0, 0.0])
def test_a_bad_or_zero_cap_stops_the_path(path_setup, cap):
    scaler = _scaler(path_setup)
    context = scaler.CreateDefaultContext()
    _step(scaler, context, 1.6, 300)
    history = _step(scaler, context, cap, 400)
    assert history[-1][1] == 0.0  # s_dot
    assert history[-1][0] == history[-50][0]  # s no longer moves


def test_dwell_then_finish_at_home(path_setup):
    path, geometric, _, _, _ = path_setup
    scaler = _scaler(path_setup)
    context = scaler.CreateDefaultContext()
    history = _step(scaler, context, 1.6, int((geometric.s_end + 1.0) / PERIOD))
    dwelling = history[:, 3] > 0.5
    assert dwelling.sum() * PERIOD == pytest.approx(0.3, abs=2 * PERIOD)
    s_dwell = geometric.dwells[0][0]
    np.testing.assert_allclose(history[dwelling, 0], s_dwell)
    assert scaler.GetOutputPort("finished").Eval(context)[0] == 1.0
    desired = scaler.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired[:7], path.home, atol=1e-12)
    np.testing.assert_allclose(desired[7:], 0.0)


def test_desired_state_is_the_path_at_s(path_setup):
    _, geometric, _, _, _ = path_setup
    scaler = _scaler(path_setup)
    context = scaler.CreateDefaultContext()
    _step(scaler, context, 0.4, 700)
    s, sdot = scaler.GetOutputPort("path_state").Eval(context)[:2]
    desired = scaler.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired[:7], geometric.q_of_s.value(s).ravel(), atol=1e-12)
    np.testing.assert_allclose(desired[7:], geometric.q_of_s.derivative(1).value(s).ravel() * sdot,
                               atol=1e-12)


def test_closed_loop_robot_surface_stays_under_the_cap(path_setup):
    """With the plant and the controller, the robot's true largest point speed (tool tip and link
    surfaces) stays within 2 % of a 0.25 m/s cap."""
    path, geometric, table, robot, kinematics = path_setup
    scenario = Scenario()
    builder = DiagramBuilder()
    robot_plant = add_robot_plant(builder, scenario.robot)
    robot_plant.plant.Finalize()
    control = add_joint_controller(builder, robot_plant, scenario.robot)
    scaler = builder.AddSystem(TrajectoryTimeScaler(geometric, table, period=PERIOD,
                                                    max_path_acceleration=A_MAX))
    cap = builder.AddSystem(ConstantVectorSource([0.25]))
    builder.Connect(cap.get_output_port(), scaler.get_input_port())
    builder.Connect(scaler.GetOutputPort("desired_state"),
                    control.desired_state)
    builder.Connect(scaler.GetOutputPort("desired_acceleration"),
                    control.desired_acceleration)
    log = LogVectorOutput(robot_plant.plant.get_state_output_port(robot_plant.model.robot),
                          builder, 0.005)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    robot_plant.plant.SetPositions(robot_plant.plant.GetMyMutableContextFromRoot(context),
                                   robot_plant.model.robot, path.home)
    simulator.AdvanceTo(4.0)
    states = log.FindLog(context).data()
    plant_context = robot.plant.CreateDefaultContext()
    speeds = []
    for x in states.T:
        robot.plant.SetPositionsAndVelocities(plant_context, robot.model.robot, x)
        speeds.append(kinematics.max_point_speed(plant_context))
    assert max(speeds) <= 0.25 * 1.02
    assert max(speeds) > 0.2
