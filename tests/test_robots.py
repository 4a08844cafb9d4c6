"""The robot registry (hrsf_drake/robots.py): every entry against its authored model and plant."""

import numpy as np
import pytest

from hrsf_drake import cell_model, iso15066, robot_data
from hrsf_drake.config_loading import ConfigError
from hrsf_drake.robots import IIWA7, ROBOTS, robot_spec
from hrsf_drake.scenario import RobotConfig, load_scenario


def test_unknown_robot_names_it_and_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown robot 'ur10'.*'iiwa7'"):
        robot_spec("ur10")
    with pytest.raises(ConfigError, match=r"robot.model: unknown robot 'ur10'"):
        load_scenario(scenario_text="{robot: {model: ur10}}")
    assert RobotConfig().model == "iiwa7" and RobotConfig().spec is IIWA7


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_every_robot_matches_its_plant_in_the_cell(name):
    spec = robot_spec(name)
    plant, model = cell_model.make_control_plant(robot=spec)
    assert model.spec is spec
    n = plant.num_positions(model.robot)
    assert n == plant.num_positions() == plant.num_actuators() == len(spec.joints)
    assert [plant.GetJointByName(j, model.robot).position_start() for j in spec.joints] == (
        list(range(n)))
    assert len(spec.acceleration_limits) == len(spec.home) == n and spec.acceleration_source
    context = plant.CreateDefaultContext()
    # The base frame sits on the cell's robot_base frame.
    X_WB = plant.GetFrameByName(spec.base_frame, model.robot).CalcPoseInWorld(context)
    X_WR = plant.GetFrameByName("robot_base", model.cell).CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WB.GetAsMatrix4(), X_WR.GetAsMatrix4(), atol=1e-12)
    # Home is within the joint limits; the plant's tool and tcp are there.
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    assert np.all(lower <= spec.home) and np.all(np.asarray(spec.home) <= upper)
    assert plant.HasFrameNamed(cell_model.TCP_FRAME, model.robot)
    # The URDF's masses (read without Drake) are the plant's.
    moving = sum(plant.GetBodyByName(b, model.robot).default_mass() for b in spec.moving_links)
    assert robot_data.moving_mass(spec) == pytest.approx(moving)
    assert robot_data.payload(spec) == plant.GetBodyByName(spec.tool_link, model.robot).default_mass()
    assert iso15066.pfl_robot(spec).effective_mass == pytest.approx(moving / 2 + robot_data.payload(spec))
    limits = robot_data.joints(spec)
    np.testing.assert_allclose([j.velocity for j in limits], plant.GetVelocityUpperLimits())
    np.testing.assert_allclose([j.effort for j in limits], plant.GetEffortUpperLimits())


def test_the_scenario_home_must_fit_the_robot():
    with pytest.raises(ConfigError, match=r"path.home: needs 7 joint positions for robot 'iiwa7'"):
        load_scenario(scenario_text="{path: {home: [0, 0, 0, 0, 0, 0]}}")
    assert load_scenario().path.home is None  # the robot's own home pose


def test_the_ur5e_scenario_plans_within_its_reach_with_its_own_limits_and_speeds():
    from pathlib import Path
    from hrsf_drake.diagrams.study_setup import prepare_study
    from hrsf_drake.robots import UR5E
    from hrsf_drake.screwing_path import segment_duration
    from hrsf_drake.speed_presets import iso_preset
    scenarios = Path(__file__).resolve().parents[1] / "sims" / "scenarios.yaml"
    scenario = load_scenario(filename=scenarios, scenario_name="ur5e")
    setup = prepare_study(scenario)
    plant, model = setup.robot_model.plant, setup.robot_model.model
    assert model.spec is UR5E and plant.num_positions(model.robot) == 6
    np.testing.assert_array_equal(setup.path.home, UR5E.home)
    context = plant.CreateDefaultContext()
    for waypoint in setup.path.waypoints:
        assert waypoint.q.shape == (6,)
        if waypoint.name.startswith("screw_"):
            plant.SetPositions(context, model.robot, waypoint.q)
            p_WT = plant.GetFrameByName(cell_model.TCP_FRAME).CalcPoseInWorld(context).translation()
            p_WS = plant.GetFrameByName(waypoint.name).CalcPoseInWorld(context).translation()
            assert np.linalg.norm(p_WT - p_WS) < 2e-4, waypoint.name
    fraction = scenario.robot
    first = segment_duration(setup.path.waypoints[0].q, setup.path.waypoints[1].q,
                             plant.GetVelocityUpperLimits() * fraction.joint_speed_fraction,
                             np.array(UR5E.acceleration_limits) * fraction.joint_acceleration_fraction)
    assert setup.path.segment_durations[0] == pytest.approx(first)
    # The `iso` preset of a UR5e scenario is the UR5e's, not the iiwa's.
    assert dict(setup.preset.speeds) == dict(iso_preset(iso15066.pfl_robot(UR5E)).speeds)
    assert dict(setup.preset.speeds) != dict(iso_preset().speeds)
